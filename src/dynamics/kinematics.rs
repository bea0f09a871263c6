//! Forward kinematics: joint transforms, body poses, link frames and the flange pose.

use nalgebra::Matrix4;

use super::joint_transform::JointFrame;
use super::{sincos, JointVector, Workspace};
use crate::model::{Placement, RobotModel};

/// Updates `(cos q_i, sin q_i)` of every joint ([`sincos::sin_cos_each`]) and the dense
/// pose in its parent (`X_i = P_i R(axis_i, q_i)`) of each joint without the factored form
/// (`joint_transform::JointTransform`), which is all that the factored operations read.
#[inline]
pub(crate) fn update_joint_angles<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) {
    update(model, ws, q, JointFrame::needs_dense_pose);
}

/// [`update_joint_angles`] and the dense pose of every body in its parent, factored joints
/// too (for the algorithms that transform by the dense pose).
#[inline]
pub(crate) fn update_joint_transforms<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) {
    update(model, ws, q, |_| true);
}

/// Every joint's `(cos q_i, sin q_i)`, and the dense pose of the joints that `dense` picks.
#[inline(always)]
fn update<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
    dense: impl Fn(&JointFrame) -> bool,
) {
    let sin_cos = sincos::sin_cos_each(&q.data.0[0]);
    for i in 0..N {
        let (s, c) = sin_cos[i];
        ws.joint_cos_sin[i] = (c, s);
        if dense(&ws.joint_frame[i]) {
            ws.parent_to_body[i] = ws.joint_frame[i].dense_pose(&model.joints[i], (c, s));
        }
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
    update_joint_angles(model, ws, q);
    update_world_poses(model, ws);
}

/// Chains the joint transforms into base-frame poses (after [`update_joint_angles`]).
#[inline]
pub(crate) fn update_world_poses<const N: usize>(model: &RobotModel<N>, ws: &mut Workspace<N>) {
    ws.body_to_world[0] = ws.joint_frame[0].dense_pose(&model.joints[0], ws.joint_cos_sin[0]);
    for i in 1..N {
        ws.body_to_world[i] = joint!(ws, i).child_pose(&ws.body_to_world[i - 1]);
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
