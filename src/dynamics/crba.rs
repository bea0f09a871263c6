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
/// (no chain of dependent products through the arm). Only the lower triangle is computed;
/// the upper is copied from it at the end.
///
/// `M` is written into the workspace and returned by reference, as Pinocchio's `crba` fills
/// `data.M`: a caller that keeps it copies it (`*crba(..)`), one that only reads it does not.
pub fn crba<'w, const N: usize>(
    model: &RobotModel<N>,
    ws: &'w mut Workspace<N>,
    q: &JointVector<N>,
) -> &'w JointMatrix<N> {
    update_joint_angles(model, ws, q);
    let m = &mut ws.mass_matrix;
    let mut composite = ws.body_inertia[N - 1];
    for j in (0..N).rev() {
        let x = joint!(ws, j);
        ws.force[j] = x.inertia_times_axis(&composite, &ws.axis[j]);
        // Column j from the diagonal down (`M_ij`, i ≥ j) is contiguous in column-major order.
        let below_diagonal = &mut m.as_mut_slice()[j * N + j..(j + 1) * N];
        x.axis_dots(&ws.axis[j], &ws.force[j..], below_diagonal);
        m[(j, j)] += model.joints[j].armature;
        if j > 0 {
            composite =
                ws.body_inertia[j - 1] + x.subtree_to_parent(&composite, &mut ws.force[j..]);
        }
    }
    m.fill_upper_triangle_with_lower_triangle();
    m
}
