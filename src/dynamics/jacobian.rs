//! Geometric Jacobian of the flange.

use nalgebra::SMatrix;

use super::kinematics::forward_kinematics;
use super::{JointVector, Workspace};
use crate::model::RobotModel;

/// Geometric Jacobian of the flange in the base frame, rows `[v; ω]` (linear velocity of the
/// flange origin in m/s, then angular velocity in rad/s, per unit joint rate):
/// column `j` is `[z_j × (p_flange - o_j); z_j]`, `z_j` and `o_j` the axis and origin of
/// joint `j` in the base frame.
pub fn flange_jacobian<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> SMatrix<f64, 6, N> {
    forward_kinematics(model, ws, q);
    let last = &ws.body_to_world[N - 1];
    let p_flange = last.transform_point(&model.flange.translation);
    let mut jac = SMatrix::<f64, 6, N>::zeros();
    for j in 0..N {
        let body = &ws.body_to_world[j];
        let z = body.rotation * model.joints[j].axis;
        let lin = z.cross(&(p_flange - body.translation));
        jac.fixed_view_mut::<3, 1>(0, j).copy_from(&lin);
        jac.fixed_view_mut::<3, 1>(3, j).copy_from(&z);
    }
    jac
}
