//! Articulated-body algorithm for forward dynamics.

use super::articulated::ArticulatedInertia;
use super::kinematics::update_joint_angles;
use super::spatial::Motion;
use super::{joint, JointVector, Workspace};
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
    update_joint_angles(model, ws, q);
    // Pass 1: velocities, velocity-product accelerations c_i and bias forces p_i.
    for i in 0..N {
        let x = joint!(ws, i);
        let axis = &ws.axis[i];
        let v_parent = if i == 0 {
            Motion::ZERO
        } else {
            x.motion_to_child(&ws.velocity[i - 1])
        };
        let v = x.plus_axis_times(&v_parent, axis, qd[i]);
        ws.velocity[i] = v;
        ws.acceleration[i] = x.cross_axis_times(&v, axis, qd[i]); // c_i, reused as storage
        let inertia = ws.body_inertia[i];
        ws.articulated[i] = ArticulatedInertia::rigid(&inertia);
        ws.force[i] = v.cross_force(&(inertia * v)); // p_i, reused as storage
    }
    // Pass 2: articulated inertias and bias forces, tip to base.
    for i in (0..N).rev() {
        let x = joint!(ws, i);
        let axis = &ws.axis[i];
        let ia = &ws.articulated[i];
        let u_vec = x.articulated_times_axis(ia, axis);
        let d = x.axis_dot(axis, &u_vec) + model.joints[i].armature;
        let d_inv = 1.0 / d;
        let u = tau[i] - x.axis_dot(axis, &ws.force[i]);
        ws.u_vec[i] = u_vec;
        ws.d_inv[i] = d_inv;
        ws.u_scalar[i] = u;
        if i > 0 {
            let ia_reduced = ia.minus_outer(&u_vec, d_inv);
            let bias_reduced =
                ws.force[i] + ia_reduced.times(&ws.acceleration[i]) + u_vec * (u * d_inv);
            let ia_parent = ia_reduced.moved_to_parent(&x);
            let bias_parent = x.force_to_parent(&bias_reduced);
            ws.articulated[i - 1] += ia_parent;
            ws.force[i - 1] = ws.force[i - 1] + bias_parent;
        }
    }
    // Pass 3: accelerations, base to tip.
    let mut qdd = JointVector::<N>::zeros();
    let mut a_parent = Motion::new(nalgebra::Vector3::zeros(), -model.gravity);
    for i in 0..N {
        let x = joint!(ws, i);
        let a_prime = x.motion_to_child(&a_parent) + ws.acceleration[i];
        let qdd_i = (ws.u_scalar[i] - a_prime.dot(&ws.u_vec[i])) * ws.d_inv[i];
        qdd[i] = qdd_i;
        a_parent = x.plus_axis_times(&a_prime, &ws.axis[i], qdd_i);
    }
    qdd
}
