//! Gravity torque.

use nalgebra::Vector3;

use super::kinematics::update_joint_angles;
use super::spatial::Force;
use super::{joint, JointVector, Workspace};
use crate::model::RobotModel;

/// Gravity torque `g(q) = ∂P/∂q` (N m), the static torque that holds the arm: RNEA with
/// `q̇ = q̈ = 0`, where every body feels the same uniform field `a_i = R_iᵀ a_{i-1}`
/// (`a_0 = -g`, m/s², body `i`'s coordinates). The subtree of joint `i` then pushes back
/// with `f_i = (h_i × a_i, m_i a_i)`, where `m_i` is its mass and `h_i` its first moment
/// about body `i`'s origin (kg m): `h_i = m_i^body c_i + R_{i+1} h_{i+1} + m_{i+1} p_{i+1}`,
/// tip to base. So `g_i = s_i · f_i`, with no spatial inertia or force moved at all.
pub fn gravity<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> JointVector<N> {
    update_joint_angles(model, ws, q);
    let mut field = [Vector3::zeros(); N];
    let mut a = -model.gravity;
    for (i, field_i) in field.iter_mut().enumerate() {
        a = joint!(ws, i).vector_to_child(&a);
        *field_i = a;
    }
    let mut g = JointVector::<N>::zeros();
    let mut mass = 0.0;
    let mut first_moment_from_child = Vector3::zeros();
    for i in (0..N).rev() {
        let body = &ws.body_inertia[i];
        mass += body.mass;
        let first_moment = body.h + first_moment_from_child;
        let a = field[i];
        let x = joint!(ws, i);
        let f = Force {
            ang: first_moment.cross(&a),
            lin: a * mass,
        };
        g[i] = x.axis_dot(&ws.axis[i], &f);
        first_moment_from_child =
            x.vector_to_parent(&first_moment) + model.joints[i].placement.translation * mass;
    }
    g
}
