//! Rigid-body dynamics as free functions over an immutable [`RobotModel`] and a preallocated
//! [`Workspace`] (the Pinocchio/MuJoCo split of model and data). After the workspace is built,
//! no function here allocates.
//!
//! Equation of motion (no friction): `τ = M(q) q̈ + C(q, q̇) q̇ + g(q)`, with `M` including the
//! joints' armature on its diagonal.
//!
//! Two independent formulations are provided:
//! - recursive (Featherstone): [`rnea`], [`crba`], [`aba`], [`gravity`], [`coriolis_matrix`];
//! - the paper's Euler-Lagrange path (eqs. 2 and 14, M from the link Jacobians):
//!   [`euler_lagrange`].

pub mod aba;
pub(crate) mod articulated;
pub mod coriolis;
pub mod crba;
pub mod energy;
pub mod euler_lagrange;
pub mod gravity;
pub mod jacobian;
pub(crate) mod joint_transform;
pub(crate) mod sincos;
pub mod symmetric;

/// The transform across joint `i` of workspace `ws` for the last `q`
/// ([`joint_transform::JointTransform`]); borrows only the three fields it reads, so the
/// others stay writable.
macro_rules! joint {
    ($ws:expr, $i:expr) => {
        $crate::dynamics::joint_transform::JointTransform::new(
            &$ws.joint_frame[$i],
            $ws.joint_cos_sin[$i],
            &$ws.parent_to_body[$i],
        )
    };
}
pub(crate) use joint;
pub mod kinematics;
pub mod rnea;
pub mod spatial;

pub use aba::aba;
pub use coriolis::coriolis_matrix;
pub use crba::crba;
pub use energy::{kinetic_energy, potential_energy};
pub use gravity::gravity;
pub use jacobian::flange_jacobian;
pub use kinematics::{flange_pose, forward_kinematics, link_frame_pose};
pub use rnea::{nonlinear_effects, rnea};

use articulated::ArticulatedInertia;
use joint_transform::JointFrame;
use nalgebra::{SMatrix, SVector};
use spatial::{Force, Inertia, Motion};

use crate::model::{Placement, RobotModel};

/// Joint-space vector of an `N`-joint arm.
pub type JointVector<const N: usize> = SVector<f64, N>;
/// Joint-space `N x N` matrix.
pub type JointMatrix<const N: usize> = SMatrix<f64, N, N>;

/// Scratch space for every algorithm in this module, sized at compile time.
#[derive(Clone, Debug)]
pub struct Workspace<const N: usize> {
    /// Link spatial inertias in body coordinates (copied from the model at construction).
    pub(crate) body_inertia: [Inertia; N],
    /// The constant part of each joint, factored where it can be (built with the workspace).
    pub(crate) joint_frame: [JointFrame; N],
    /// `(cos q_i, sin q_i)` for the last `q` (the factored joints' transforms).
    pub(crate) joint_cos_sin: [(f64, f64); N],
    /// Pose of body `i` in body `i-1` (or the base) for the last `q`, dense. The recursive
    /// algorithms fill it only for the joints without the factored form
    /// (`kinematics::update_joint_angles`); the energies and the live view's scene, which
    /// transform by it, fill all (`kinematics::update_joint_transforms`).
    pub(crate) parent_to_body: [Placement; N],
    /// Pose of body `i` in the base frame for the last `q`.
    pub(crate) body_to_world: [Placement; N],
    /// Spatial velocity of body `i`, body coordinates.
    pub(crate) velocity: [Motion; N],
    /// Spatial acceleration of body `i`, body coordinates.
    pub(crate) acceleration: [Motion; N],
    /// Spatial force transmitted to body `i` by its joint, body coordinates (ABA: the
    /// articulated bias force).
    pub(crate) force: [Force; N],
    /// Articulated-body inertia, body coordinates (ABA).
    pub(crate) articulated: [ArticulatedInertia; N],
    /// `U_i = I^A_i s_i` (ABA).
    pub(crate) u_vec: [Force; N],
    /// `D_i = s_iᵀ U_i + armature_i` (ABA).
    pub(crate) d_inv: [f64; N],
    /// `u_i = τ_i - s_iᵀ p^A_i` (ABA).
    pub(crate) u_scalar: [f64; N],
    /// Joint motion subspace `s_i = (axis_i, 0)` in body coordinates.
    pub(crate) axis: [Motion; N],
    /// The joint-space inertia matrix of the last [`crba`] (kg m²).
    pub(crate) mass_matrix: JointMatrix<N>,
}

impl<const N: usize> Workspace<N> {
    /// Allocates every buffer the algorithms need for `model`.
    pub fn new(model: &RobotModel<N>) -> Self {
        Workspace {
            body_inertia: std::array::from_fn(|i| {
                let l = &model.links[i];
                Inertia::from_com(l.mass, &l.com, &l.inertia_com)
            }),
            joint_frame: std::array::from_fn(|i| JointFrame::of(&model.joints[i])),
            joint_cos_sin: [(1.0, 0.0); N],
            parent_to_body: [Placement::IDENTITY; N],
            body_to_world: [Placement::IDENTITY; N],
            velocity: [Motion::ZERO; N],
            acceleration: [Motion::ZERO; N],
            force: [Force::ZERO; N],
            articulated: [ArticulatedInertia::ZERO; N],
            u_vec: [Force::ZERO; N],
            d_inv: [0.0; N],
            u_scalar: [0.0; N],
            axis: std::array::from_fn(|i| {
                Motion::new(model.joints[i].axis, nalgebra::Vector3::zeros())
            }),
            mass_matrix: JointMatrix::<N>::zeros(),
        }
    }

    /// Pose of body `i` in the base frame after the last kinematics update.
    pub fn body_pose(&self, i: usize) -> &Placement {
        &self.body_to_world[i]
    }
}
