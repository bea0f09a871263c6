//! The paper's Euler-Lagrange formulation (eqs. 2-4, 14): everything from the link Jacobians.
//!
//! An independent second path to `M`, `g` and `C`: a controller's mathematical model can use
//! it while the plant uses the recursive algorithms, as in the paper.

use nalgebra::{Matrix3, SMatrix, Vector3};

use super::kinematics::forward_kinematics;
use super::{JointMatrix, JointVector, Workspace};
use crate::model::RobotModel;

/// Translational (centroid) and rotational Jacobians of every link in the base frame, with
/// the pieces the derivatives need.
struct LinkJacobians<const N: usize> {
    /// `J_Ti`: column `j ≤ i` is `z_j × (c_i - o_j)`, m/rad.
    translational: [SMatrix<f64, 3, N>; N],
    /// `J_Ri`: column `j ≤ i` is `z_j`.
    rotational: [SMatrix<f64, 3, N>; N],
    /// Link inertia about its centroid in base axes, `R_i I_i R_iᵀ`, kg m².
    inertia_world: [Matrix3<f64>; N],
    /// Joint axes `z_j` and origins `o_j`, base frame.
    axis: [Vector3<f64>; N],
    origin: [Vector3<f64>; N],
    /// Link centroids `c_i`, base frame, m.
    com: [Vector3<f64>; N],
}

fn link_jacobians<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> LinkJacobians<N> {
    forward_kinematics(model, ws, q);
    let axis: [Vector3<f64>; N] =
        std::array::from_fn(|j| ws.body_to_world[j].rotation * model.joints[j].axis);
    let origin: [Vector3<f64>; N] = std::array::from_fn(|j| ws.body_to_world[j].translation);
    let com: [Vector3<f64>; N] =
        std::array::from_fn(|i| ws.body_to_world[i].transform_point(&model.links[i].com));
    let mut jacobians = LinkJacobians {
        translational: [SMatrix::zeros(); N],
        rotational: [SMatrix::zeros(); N],
        inertia_world: std::array::from_fn(|i| {
            let r = ws.body_to_world[i].rotation;
            r * model.links[i].inertia_com * r.transpose()
        }),
        axis,
        origin,
        com,
    };
    for i in 0..N {
        for j in 0..=i {
            let jt = axis[j].cross(&(com[i] - origin[j]));
            jacobians.translational[i].set_column(j, &jt);
            jacobians.rotational[i].set_column(j, &axis[j]);
        }
    }
    jacobians
}

/// Eq. 14: `M = Σ_i m_i J_Tiᵀ J_Ti + J_Riᵀ (R_i I_i R_iᵀ) J_Ri`, plus the armature, kg m².
pub fn mass_matrix<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> JointMatrix<N> {
    let jac = link_jacobians(model, ws, q);
    mass_from(model, &jac)
}

fn mass_from<const N: usize>(model: &RobotModel<N>, jac: &LinkJacobians<N>) -> JointMatrix<N> {
    let mut m = JointMatrix::<N>::zeros();
    for i in 0..N {
        let jt = &jac.translational[i];
        let jr = &jac.rotational[i];
        m += jt.transpose() * jt * model.links[i].mass + jr.transpose() * jac.inertia_world[i] * jr;
    }
    for i in 0..N {
        m[(i, i)] += model.joints[i].armature;
    }
    m
}

/// Gravity torque from the potential energy, `g = ∂P/∂q = -Σ_i m_i J_Tiᵀ g₀`, N m.
pub fn gravity<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> JointVector<N> {
    let jac = link_jacobians(model, ws, q);
    let mut g = JointVector::<N>::zeros();
    for i in 0..N {
        g -= jac.translational[i].transpose() * model.gravity * model.links[i].mass;
    }
    g
}

/// `∂M/∂q_k` for every `k`, differentiating eq. 14 analytically:
/// `∂z_j/∂q_k = z_k × z_j` and `∂(c_i - o_j)/∂q_k = z_k × (c_i - o_j)` for `k ≤ j`;
/// `∂c_i/∂q_k = z_k × (c_i - o_k)` for `j < k ≤ i`; `∂(R I Rᵀ)/∂q_k = [z_k]x I_w - I_w [z_k]x`.
pub fn mass_matrix_derivatives<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
) -> [JointMatrix<N>; N] {
    let jac = link_jacobians(model, ws, q);
    let mut dm = [JointMatrix::<N>::zeros(); N];
    for (k, dm_k) in dm.iter_mut().enumerate() {
        let zk = jac.axis[k];
        for i in k..N {
            let mut djt = SMatrix::<f64, 3, N>::zeros();
            let mut djr = SMatrix::<f64, 3, N>::zeros();
            for j in 0..=i {
                let col = if k <= j {
                    zk.cross(&jac.translational[i].column(j).into_owned())
                } else {
                    jac.axis[j].cross(&zk.cross(&(jac.com[i] - jac.origin[k])))
                };
                djt.set_column(j, &col);
                if k < j {
                    djr.set_column(j, &zk.cross(&jac.axis[j]));
                }
            }
            let jt = &jac.translational[i];
            let jr = &jac.rotational[i];
            let iw = &jac.inertia_world[i];
            let zx = zk.cross_matrix();
            let diw = zx * iw - iw * zx;
            let mass = model.links[i].mass;
            let djt_term = djt.transpose() * jt * mass;
            let djr_term = djr.transpose() * iw * jr;
            *dm_k += djt_term
                + djt_term.transpose()
                + djr_term
                + djr_term.transpose()
                + jr.transpose() * diw * jr;
        }
    }
    dm
}

/// Christoffel-form Coriolis matrix `C_ij = Σ_k ½ (∂_k M_ij + ∂_j M_ik - ∂_i M_jk) q̇_k`
/// from the analytic `∂M/∂q` of eq. 14, N m s/rad.
pub fn coriolis_matrix<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
    qd: &JointVector<N>,
) -> JointMatrix<N> {
    let dm = mass_matrix_derivatives(model, ws, q);
    let mut c = JointMatrix::<N>::zeros();
    for i in 0..N {
        for j in 0..N {
            let mut cij = 0.0;
            for k in 0..N {
                cij += 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k];
            }
            c[(i, j)] = cij;
        }
    }
    c
}

/// Forward dynamics `q̈ = M⁻¹ (τ - C q̇ - g)` with every term from this formulation, solved
/// by Cholesky; `None` when `M` is not positive definite (a corrupted state).
pub fn forward_dynamics<const N: usize>(
    model: &RobotModel<N>,
    ws: &mut Workspace<N>,
    q: &JointVector<N>,
    qd: &JointVector<N>,
    tau: &JointVector<N>,
) -> Option<JointVector<N>> {
    let m = mass_matrix(model, ws, q);
    let rhs = tau - coriolis_matrix(model, ws, q, qd) * qd - gravity(model, ws, q);
    m.cholesky().map(|chol| chol.solve(&rhs))
}
