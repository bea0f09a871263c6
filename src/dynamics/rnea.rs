//! Recursive Newton-Euler inverse dynamics.

use super::kinematics::update_joint_angles;
use super::spatial::Motion;
use super::{JointVector, Workspace};
use crate::model::RobotModel;

/// Inverse dynamics `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)` (N m), by RNEA in body coordinates:
/// forward `v_i = X_i v_{i-1} + s_i q̇_i`, `a_i = X_i a_{i-1} + s_i q̈_i + v_i ×ₘ s_i q̇_i`
/// (with `a_0 = -g` for gravity), `f_i = I_i a_i + v_i ×* I_i v_i`; backward
/// `τ_i = s_iᵀ f_i + armature_i q̈_i`, `f_{i-1} += X_iᵀ f_i`.
pub fn rnea<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
    qd: &JointVector<N>,
    qdd: &JointVector<N>,
) -> JointVector<N> {
    update_joint_angles(model, ws, q);
    let base_acceleration = Motion::new(nalgebra::Vector3::zeros(), -model.gravity);
    for i in 0..N {
        let x = joint!(ws, i);
        let s = ws.axis[i];
        let (v_parent, a_parent) = if i == 0 {
            (Motion::ZERO, base_acceleration)
        } else {
            (ws.velocity[i - 1], ws.acceleration[i - 1])
        };
        let v = x.plus_axis_times(&x.motion_to_child(&v_parent), &s, qd[i]);
        let a = x.plus_axis_times(
            &(x.motion_to_child(&a_parent) + x.cross_axis_times(&v, &s, qd[i])),
            &s,
            qdd[i],
        );
        let inertia = ws.body_inertia[i];
        ws.force[i] = inertia * a + v.cross_force(&(inertia * v));
        ws.velocity[i] = v;
        ws.acceleration[i] = a;
    }
    let mut tau = JointVector::<N>::zeros();
    for i in (0..N).rev() {
        let f = ws.force[i];
        let x = joint!(ws, i);
        tau[i] = x.axis_dot(&ws.axis[i], &f) + model.joints[i].armature * qdd[i];
        if i > 0 {
            let f_parent = x.force_to_parent(&f);
            ws.force[i - 1] = ws.force[i - 1] + f_parent;
        }
    }
    tau
}

/// Nonlinear effects `h(q, q̇) = C(q, q̇) q̇ + g(q) = rnea(q, q̇, 0)`, N m.
pub fn nonlinear_effects<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
    qd: &JointVector<N>,
) -> JointVector<N> {
    rnea(model, ws, q, qd, &JointVector::<N>::zeros())
}
