//! Kinetic and potential energy.

use super::kinematics::{forward_kinematics, update_joint_transforms};
use super::{JointVector, Workspace};
use crate::model::RobotModel;

/// Kinetic energy `T = ½ Σ v_iᵀ I_i v_i + ½ Σ armature_i q̇_i² = ½ q̇ᵀ M q̇`, J.
pub fn kinetic_energy<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
    qd: &JointVector<N>,
) -> f64 {
    update_joint_transforms(model, ws, q);
    let mut energy = 0.0;
    for i in 0..N {
        let vj = ws.axis[i] * qd[i];
        let v = if i == 0 {
            vj
        } else {
            ws.parent_to_body[i].motion_to_child(&ws.velocity[i - 1]) + vj
        };
        ws.velocity[i] = v;
        energy +=
            0.5 * v.dot(&(ws.body_inertia[i] * v)) + 0.5 * model.joints[i].armature * qd[i] * qd[i];
    }
    energy
}

/// Potential energy `P = -Σ m_i gᵀ c_i` (J), `c_i` the centroid of link `i` in the base frame
/// (zero at the base frame origin's height for `g = [0, 0, -g₀]`).
pub fn potential_energy<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> f64 {
    forward_kinematics(model, ws, q);
    (0..N)
        .map(|i| {
            let com = ws.body_to_world[i].transform_point(&model.links[i].com);
            -model.links[i].mass * model.gravity.dot(&com)
        })
        .sum()
}
