//! Gravity torque.

use super::kinematics::update_joint_transforms;
use super::spatial::Motion;
use super::{JointVector, Workspace};
use crate::model::RobotModel;

/// Gravity torque `g(q) = ∂P/∂q` (N m), the static torque that holds the arm: RNEA with
/// `q̇ = q̈ = 0`, where only `a_i = X_i a_{i-1}` (`a_0 = -g`) and `f_i = I_i a_i` remain.
pub fn gravity<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> JointVector<N> {
    update_joint_transforms(model, ws, q);
    let mut a = Motion::new(nalgebra::Vector3::zeros(), -model.gravity);
    for i in 0..N {
        // With no velocity the acceleration stays a pure linear field: rotate it only.
        a = Motion::new(
            nalgebra::Vector3::zeros(),
            ws.parent_to_body[i].rotation.transpose() * a.lin,
        );
        ws.force[i] = ws.body_inertia[i] * a;
    }
    let mut g = JointVector::<N>::zeros();
    for i in (0..N).rev() {
        let f = ws.force[i];
        g[i] = ws.axis[i].dot(&f);
        if i > 0 {
            let f_parent = ws.parent_to_body[i].force_to_parent(&f);
            ws.force[i - 1] = ws.force[i - 1] + f_parent;
        }
    }
    g
}
