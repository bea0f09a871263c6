//! Forward kinematics: joint transforms, body poses, link frames and the flange pose.

use nalgebra::{Matrix3, Matrix4};

use super::{JointVector, Workspace};
use crate::model::{rotation_about_axis, Placement, RobotModel};

/// `P R(axis, q)`: the joint placement's rotation times the joint rotation, with the common
/// z-axis case written out (`[c p₀ + s p₁, c p₁ - s p₀, p₂]` on the columns `p_k` of `P`).
#[inline]
fn rotate_by_joint(
    placement: &Matrix3<f64>,
    axis: &nalgebra::Vector3<f64>,
    q: f64,
) -> Matrix3<f64> {
    if axis.x == 0.0 && axis.y == 0.0 && axis.z == 1.0 {
        let (s, c) = q.sin_cos();
        let p0 = placement.column(0);
        let p1 = placement.column(1);
        Matrix3::from_columns(&[
            p0 * c + p1 * s,
            p1 * c - p0 * s,
            placement.column(2).into_owned(),
        ])
    } else {
        placement * rotation_about_axis(axis, q)
    }
}

/// Updates the pose of each body in its parent: `X_i = P_i R(axis_i, q_i)`.
#[inline]
pub(crate) fn update_joint_transforms<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) {
    for i in 0..N {
        let joint = &model.joints[i];
        ws.parent_to_body[i] = Placement::new(
            rotate_by_joint(&joint.placement.rotation, &joint.axis, q[i]),
            joint.placement.translation,
        );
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
            ws.body_to_world[i - 1] * ws.parent_to_body[i]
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
