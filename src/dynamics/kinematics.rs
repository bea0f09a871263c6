//! Forward kinematics: joint transforms, body poses, link frames and the flange pose.

use nalgebra::Matrix4;

use super::{JointVector, Workspace};
use crate::model::{Placement, RobotModel};

/// Updates the pose of each body in its parent: `X_i = P_i R(axis_i, q_i)`, factored
/// (`joint_transform::JointTransform`) and dense.
#[inline]
pub(crate) fn update_joint_transforms<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) {
    for i in 0..N {
        (ws.parent_to_body[i], ws.joint_cos_sin[i]) = ws.joint_frame[i].at(&model.joints[i], q[i]);
    }
}

/// Forward kinematics: the pose of every body in the base frame,
/// `⁰T_i = ⁰T_{i-1} P_i R(axis_i, q_i)`. Read them with [`Workspace::body_pose`],
/// [`link_frame_pose`] and [`flange_pose`].
pub fn forward_kinematics<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) {
    update_joint_transforms(model, ws, q);
    update_world_poses(ws);
}

/// Chains the parent-relative poses into base-frame poses.
#[inline]
pub(crate) fn update_world_poses<const N: usize>(ws: &mut Workspace<N>) {
    for i in 0..N {
        ws.body_to_world[i] = if i == 0 {
            ws.parent_to_body[0]
        } else {
            joint!(ws, i).child_pose(&ws.body_to_world[i - 1])
        };
    }
}

/// Pose of link frame `i` (the model's reported frame, e.g. D-H frame `i`) in the base frame,
/// from the last [`forward_kinematics`].
pub fn link_frame_pose<const N: usize>(
    model: &RobotModel<N>,
    ws: &Workspace<N>,
    i: usize,
) -> Placement {
    ws.body_to_world[i] * model.link_frames[i]
}

/// The flange pose `⁰T_flange` as a 4x4 homogeneous matrix, from the last
/// [`forward_kinematics`].
pub fn flange_pose<const N: usize>(model: &RobotModel<N>, ws: &Workspace<N>) -> Matrix4<f64> {
    (ws.body_to_world[N - 1] * model.flange).to_homogeneous()
}
