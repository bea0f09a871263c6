//! The immutable description of a serial robot arm with revolute joints.
//!
//! Frames: body `i` is rigid with link `i` and has its origin on joint axis `i`; at `q_i = 0`
//! it coincides with the joint frame, placed in body `i-1` (or the base) by
//! [`JointModel::placement`]. The joint rotates body `i` about [`JointModel::axis`] (a unit
//! vector in the joint frame) by `q_i`. A model is built only by the loaders in
//! [`crate::config`], which validate every number.

mod placement;

pub use placement::{rotation_about_axis, rotation_about_axis_cos_sin, Placement};

use nalgebra::{Matrix3, Vector3};

/// Mass properties of one link, expressed in its body frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinkInertia {
    /// Mass, kg.
    pub mass: f64,
    /// Centre of mass in the body frame, m.
    pub com: Vector3<f64>,
    /// Inertia tensor about the centre of mass, axes parallel to the body frame, kg m².
    pub inertia_com: Matrix3<f64>,
}

impl LinkInertia {
    /// Expresses the same mass properties in a frame in which the current frame has pose `x`.
    pub fn transformed(&self, x: &Placement) -> LinkInertia {
        LinkInertia {
            mass: self.mass,
            com: x.transform_point(&self.com),
            inertia_com: x.rotation * self.inertia_com * x.rotation.transpose(),
        }
    }

    /// Lumps two bodies rigidly joined (both given in the same frame) into one
    /// (parallel-axis theorem: `I = Σ I_k + m_k (|d_k|² 1 - d_k d_kᵀ)`, `d_k = c_k - c`).
    pub fn combined(&self, other: &LinkInertia) -> LinkInertia {
        let mass = self.mass + other.mass;
        if mass <= 0.0 {
            return *self;
        }
        let com = (self.com * self.mass + other.com * other.mass) / mass;
        let shifted = |l: &LinkInertia| {
            let d = l.com - com;
            l.inertia_com + (Matrix3::identity() * d.norm_squared() - d * d.transpose()) * l.mass
        };
        LinkInertia {
            mass,
            com,
            inertia_com: shifted(self) + shifted(other),
        }
    }
}

/// Joint friction parameters of eq. 21 (Simscape rotational friction).
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct FrictionParams {
    /// Breakaway torque `τ_brk = τ_S(0) + τ_C`, N m (the peak of the Stribeck curve).
    pub breakaway_torque: f64,
    /// Coulomb torque `τ_C`, N m.
    pub coulomb_torque: f64,
    /// Viscous coefficient `k_v`, N m s/rad.
    pub viscous_coefficient: f64,
    /// Breakaway velocity `ω_brk`, rad/s (where the Stribeck peak sits).
    pub breakaway_velocity: f64,
}

/// One revolute joint and the limits of its drive.
#[derive(Clone, Debug, PartialEq)]
pub struct JointModel {
    /// Name from the config or URDF.
    pub name: String,
    /// Pose of the joint frame (at `q = 0`) in the parent body frame.
    pub placement: Placement,
    /// Unit rotation axis in the joint frame.
    pub axis: Vector3<f64>,
    /// Lower and upper position limit, rad.
    pub position_limits: [f64; 2],
    /// Velocity limit (symmetric), rad/s.
    pub velocity_limit: f64,
    /// Motor torque limit (symmetric), N m.
    pub effort_limit: f64,
    /// Reflected rotor inertia added to `M_ii`, kg m².
    pub armature: f64,
    /// Friction of eq. 21.
    pub friction: FrictionParams,
}

/// An immutable serial chain of `N` revolute joints.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotModel<const N: usize> {
    /// Human-readable robot name.
    pub name: String,
    /// Joints, base to tip.
    pub joints: [JointModel; N],
    /// Link `i`'s mass properties in body frame `i`.
    pub links: [LinkInertia; N],
    /// The frame reported as link frame `i` (e.g. D-H frame `i`) in body frame `i`.
    pub link_frames: [Placement; N],
    /// The flange (tool) frame in the last body frame.
    pub flange: Placement,
    /// Gravity acceleration in the base frame, m/s².
    pub gravity: Vector3<f64>,
}

impl<const N: usize> RobotModel<N> {
    /// Number of joints.
    pub const DOF: usize = N;

    /// Per-joint position limits, rad.
    pub fn position_limits(&self) -> [[f64; 2]; N] {
        std::array::from_fn(|i| self.joints[i].position_limits)
    }

    /// A copy of the model with each link's mass, centroid and inertia scaled, as a
    /// controller's imperfect model of the plant: `m' = k_m m`, `c' = k_c c`, `I' = k_I I`.
    pub fn with_scaled_links(&self, mass: [f64; N], com: [f64; N], inertia: [f64; N]) -> Self {
        let mut scaled = self.clone();
        for (i, link) in scaled.links.iter_mut().enumerate() {
            link.mass *= mass[i];
            link.com *= com[i];
            link.inertia_com *= inertia[i];
        }
        scaled
    }
}
