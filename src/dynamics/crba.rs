//! Composite-rigid-body algorithm for the joint-space inertia matrix.

use super::joint;
use super::kinematics::update_joint_angles;
use super::{JointMatrix, JointVector, Workspace};
use crate::model::RobotModel;

/// Joint-space inertia matrix `M(q)` (kg m²), symmetric positive definite, by CRBA:
/// composite inertias `I^c_i = I_i + X_{i+1}ᵀ I^c_{i+1} X_{i+1}`, then
/// `M_ij = s_jᵀ (ʲX_i)ᵀ I^c_i s_i` for `j ≤ i`, plus the armature on the diagonal.
///
/// Tip to base, one level `j` at a time: every column force `F_i = I^c_i s_i` (`i ≥ j`) is
/// in body `j`'s coordinates there, gives `M_ij = s_j · F_i`, and moves on to the parent
/// with the same transform `X_jᵀ`; the moves within a level are independent of each other
/// (no chain of dependent products through the arm).
pub fn crba<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> JointMatrix<N> {
    update_joint_angles(model, ws, q);
    let mut m = JointMatrix::<N>::zeros();
    let mut composite = ws.body_inertia[N - 1];
    for j in (0..N).rev() {
        if j + 1 < N {
            composite = ws.body_inertia[j] + joint!(ws, j + 1).inertia_to_parent(&composite);
        }
        let x = joint!(ws, j);
        ws.force[j] = x.inertia_times_axis(&composite, &ws.axis[j]);
        m[(j, j)] = x.axis_dot(&ws.axis[j], &ws.force[j]) + model.joints[j].armature;
        for i in j + 1..N {
            let mij = x.axis_dot(&ws.axis[j], &ws.force[i]);
            m[(i, j)] = mij;
            m[(j, i)] = mij;
        }
        if j > 0 {
            x.forces_to_parent(&mut ws.force[j..]);
        }
    }
    m
}
