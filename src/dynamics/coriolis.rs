//! The Coriolis/centrifugal matrix in Christoffel form.

use nalgebra::{Matrix6, Vector6};

use super::kinematics::forward_kinematics;
use super::spatial::Motion;
use super::{JointMatrix, JointVector, Workspace};
use crate::model::RobotModel;

/// Coriolis matrix `C(q, q̇)` (N m s/rad) with Christoffel symbols of the first kind,
/// `C_ij = Σ_k ½ (∂M_ij/∂q_k + ∂M_ik/∂q_j - ∂M_jk/∂q_i) q̇_k`, so that `C q̇` is the
/// Coriolis/centrifugal torque and `Ṁ - 2C` is skew-symmetric (the paper's eq. 15 is wrong
/// as printed).
///
/// Computed in O(N²) by the body-level factorisation of Echeandia & Wensing (2021), all in
/// base coordinates: `C = Σ_l J_lᵀ (I_l J̇_l + B_l J_l)` with
/// `B_l = ½ [(v_l ×*) I_l + (I_l v_l) ×̄* - I_l (v_l ×ₘ)]`, `J_l` the columns `S_j` (`j ≤ l`)
/// and `Ṡ_j = v_j ×ₘ S_j`.
pub fn coriolis_matrix<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
    qd: &JointVector<N>,
) -> JointMatrix<N> {
    forward_kinematics(model, ws, q);
    let mut s = [Vector6::<f64>::zeros(); N];
    let mut s_dot = [Vector6::<f64>::zeros(); N];
    let mut inertia_c = [Matrix6::<f64>::zeros(); N];
    let mut b_c = [Matrix6::<f64>::zeros(); N];
    let mut v = Motion::ZERO;
    for j in 0..N {
        let body = &ws.body_to_world[j];
        let z = body.rotation * model.joints[j].axis;
        let s_j = Motion::new(z, body.translation.cross(&z));
        v = v + s_j * qd[j];
        s[j] = s_j.to_vector();
        s_dot[j] = v.cross_motion(&s_j).to_vector();
        let inertia = ws.body_inertia[j].to_parent(body).to_matrix();
        let momentum = super::spatial::Force::from_vector(&(inertia * v.to_vector()));
        inertia_c[j] = inertia;
        b_c[j] = (v.cross_force_matrix() * inertia + momentum.cross_bar_matrix()
            - inertia * v.cross_motion_matrix())
            * 0.5;
    }
    for j in (0..N.saturating_sub(1)).rev() {
        let (lower, upper) = inertia_c.split_at_mut(j + 1);
        lower[j] += upper[0];
        let (lower, upper) = b_c.split_at_mut(j + 1);
        lower[j] += upper[0];
    }
    let mut c = JointMatrix::<N>::zeros();
    for j in 0..N {
        // Column j above and on the diagonal: C_ij = S_iᵀ (I^c_j Ṡ_j + B^c_j S_j), i ≤ j.
        let f = inertia_c[j] * s_dot[j] + b_c[j] * s[j];
        for i in 0..=j {
            c[(i, j)] = s[i].dot(&f);
        }
    }
    for i in 1..N {
        // Row i left of the diagonal: C_ij = (I^c_i S_i)ᵀ Ṡ_j + (B^cᵀ_i S_i)ᵀ S_j, j < i.
        let g = inertia_c[i] * s[i];
        let h = b_c[i].transpose() * s[i];
        for j in 0..i {
            c[(i, j)] = g.dot(&s_dot[j]) + h.dot(&s[j]);
        }
    }
    c
}
