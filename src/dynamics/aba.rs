//! Articulated-body algorithm for forward dynamics.

use nalgebra::{Matrix3, Matrix6, Vector6};

use super::joint;
use super::kinematics::update_joint_transforms;
use super::spatial::{Force, Motion};
use super::{JointVector, Workspace};
use crate::model::Placement;
use crate::model::RobotModel;

/// Forward dynamics `q̈ = M⁻¹ (τ - C q̇ - g)` (rad/s²) by Featherstone's ABA in O(N):
/// articulated inertias `I^A_{i-1} += Xᵀ (I^A_i - U_i U_iᵀ / D_i) X` with `U_i = I^A_i s_i`,
/// `D_i = s_iᵀ U_i + armature_i`, then `q̈_i = (u_i - U_iᵀ a'_i) / D_i` on the way out.
pub fn aba<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
    qd: &JointVector<N>,
    tau: &JointVector<N>,
) -> JointVector<N> {
    update_joint_transforms(model, ws, q);
    // Pass 1: velocities, velocity-product accelerations c_i and bias forces p_i.
    for i in 0..N {
        let vj = ws.axis[i] * qd[i];
        let v = if i == 0 {
            vj
        } else {
            ws.parent_to_body[i].motion_to_child(&ws.velocity[i - 1]) + vj
        };
        ws.velocity[i] = v;
        ws.acceleration[i] = v.cross_motion(&vj); // c_i, reused as storage
        let inertia = ws.body_inertia[i];
        ws.articulated[i] = inertia.to_matrix();
        ws.bias[i] = v.cross_force(&(inertia * v)).to_vector();
    }
    // Pass 2: articulated inertias, tip to base.
    for i in (0..N).rev() {
        let s = ws.axis[i].to_vector();
        let x = joint!(ws, i);
        let ia = ws.articulated[i];
        let u_vec = x.times_axis6(&ia, &s);
        let d = x.axis_dot6(&s, &u_vec) + model.joints[i].armature;
        let d_inv = 1.0 / d;
        let u = tau[i] - x.axis_dot6(&s, &ws.bias[i]);
        ws.u_vec[i] = u_vec;
        ws.d_inv[i] = d_inv;
        ws.u_scalar[i] = u;
        if i > 0 {
            let ia_reduced = ia - u_vec * u_vec.transpose() * d_inv;
            let c = ws.acceleration[i].to_vector();
            let p_reduced = ws.bias[i] + ia_reduced * c + u_vec * (u * d_inv);
            let ia_parent = articulated_to_parent(&ia_reduced, &ws.parent_to_body[i]);
            let p_parent = x.force_to_parent(&Force::from_vector(&p_reduced));
            ws.articulated[i - 1] += ia_parent;
            ws.bias[i - 1] += p_parent.to_vector();
        }
    }
    // Pass 3: accelerations, base to tip.
    let mut qdd = JointVector::<N>::zeros();
    let mut a_parent = Motion::new(nalgebra::Vector3::zeros(), -model.gravity);
    for i in 0..N {
        let a_prime: Vector6<f64> = ws.parent_to_body[i].motion_to_child(&a_parent).to_vector()
            + ws.acceleration[i].to_vector();
        let qdd_i = (ws.u_scalar[i] - ws.u_vec[i].dot(&a_prime)) * ws.d_inv[i];
        qdd[i] = qdd_i;
        a_parent = Motion::from_vector(&(a_prime + ws.axis[i].to_vector() * qdd_i));
    }
    qdd
}

/// `Xᵀ I X` for a symmetric 6x6 inertia `I = [[A B]; [Bᵀ C]]` in child coordinates, with
/// `Xᵀ = [[1 [p]x]; [0 1]] diag(R, R)`: first `A' = R A Rᵀ`, `B' = R B Rᵀ`, `C' = R C Rᵀ`,
/// then `A'' = A' + [p]B'ᵀ - B'[p] - [p]C'[p]`, `B'' = B' + [p]C'`, `C'' = C'` (a third of
/// the flops of the dense product). The rotations stay dense: nalgebra's 3x3 products beat
/// the factored `P R_z` form here (measured).
#[inline]
fn articulated_to_parent(ia: &Matrix6<f64>, x: &Placement) -> Matrix6<f64> {
    let r = &x.rotation;
    let rt = r.transpose();
    let a = r * ia.fixed_view::<3, 3>(0, 0) * rt;
    let b = r * ia.fixed_view::<3, 3>(0, 3) * rt;
    let c = r * ia.fixed_view::<3, 3>(3, 3) * rt;
    let px = x.translation.cross_matrix();
    let pc = px * c;
    let b_new = b + pc;
    let pbt = px * b.transpose();
    let a_new: Matrix3<f64> = a + pbt + pbt.transpose() - pc * px;
    let mut out = Matrix6::zeros();
    out.fixed_view_mut::<3, 3>(0, 0).copy_from(&a_new);
    out.fixed_view_mut::<3, 3>(0, 3).copy_from(&b_new);
    out.fixed_view_mut::<3, 3>(3, 0)
        .copy_from(&b_new.transpose());
    out.fixed_view_mut::<3, 3>(3, 3).copy_from(&c);
    out
}
