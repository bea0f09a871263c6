//! Composite-rigid-body algorithm for the joint-space inertia matrix.

use super::kinematics::update_joint_transforms;
use super::{JointMatrix, JointVector, Workspace};
use crate::model::RobotModel;

/// Joint-space inertia matrix `M(q)` (kg m²), symmetric positive definite, by CRBA:
/// composite inertias `I^c_i = I_i + X_{i+1}ᵀ I^c_{i+1} X_{i+1}`, then
/// `M_ij = s_jᵀ (ʲX_i)ᵀ I^c_i s_i` for `j ≤ i`, plus the armature on the diagonal.
pub fn crba<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> JointMatrix<N> {
    update_joint_transforms(model, ws, q);
    for i in (0..N).rev() {
        ws.composite[i] = if i + 1 < N {
            ws.body_inertia[i] + ws.composite[i + 1].to_parent(&ws.parent_to_body[i + 1])
        } else {
            ws.body_inertia[i]
        };
    }
    let mut m = JointMatrix::<N>::zeros();
    for i in 0..N {
        let mut f = ws.composite[i] * ws.axis[i];
        m[(i, i)] = ws.axis[i].dot(&f) + model.joints[i].armature;
        for j in (0..i).rev() {
            f = ws.parent_to_body[j + 1].force_to_parent(&f);
            let mij = ws.axis[j].dot(&f);
            m[(i, j)] = mij;
            m[(j, i)] = mij;
        }
    }
    m
}
