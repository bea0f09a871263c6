//! What the plant models, each effect switched on or off.

use serde::{Deserialize, Serialize};

/// Integration scheme for the rigid-body part of a substep.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Integrator {
    /// Classic 4th-order Runge-Kutta for `(q, q̇)` with the friction torque of the substep's
    /// implicit (backward-Euler) friction solve held constant over it; not a Strang
    /// splitting, which let sticking joints creep (README, "The plant step").
    #[default]
    Rk4,
    /// Symplectic (semi-implicit) Euler: `q̇⁺ = q̇ + h q̈`, implicit friction, `q⁺ = q + h q̇⁺`.
    SemiImplicitEuler,
}

/// What to do with a commanded torque that is NaN or ±inf.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum NonFiniteTorque {
    /// Keep applying the last valid command of that joint.
    #[default]
    HoldLast,
    /// Apply zero torque on that joint.
    Zero,
}

/// What to do with a commanded torque above `PlantOptions::max_command_torque`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum OutOfRangeTorque {
    /// Clamp it to ±`max_command_torque`.
    #[default]
    Clamp,
    /// Ignore it: keep the last valid command of that joint.
    Reject,
}

/// End stops: a stiff one-sided spring-damper beyond each position limit,
/// `τ_stop = -I_i (ω_s² δ + 2 ζ ω_s δ̇)` (never pulling into the stop), `δ` the penetration and
/// `I_i = M_ii(q = 0)` the joint's own inertia, so every joint sees the same stop dynamics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EndStops {
    /// Natural frequency of a joint resting on its stop, rad/s.
    pub natural_frequency: f64,
    /// Damping ratio of the contact.
    pub damping_ratio: f64,
}

impl Default for EndStops {
    fn default() -> Self {
        EndStops {
            natural_frequency: 200.0,
            damping_ratio: 1.0,
        }
    }
}

/// Encoder and noise model of the reported state.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct SensorOptions {
    /// Encoder resolution; 0 reports the exact position. With quantization on, the reported
    /// velocity is the backward difference of quantized positions over one period.
    pub counts_per_rev: u32,
    /// Standard deviation of Gaussian noise added to the reported position, rad.
    pub position_noise_std: f64,
    /// Standard deviation of Gaussian noise added to the reported velocity, rad/s.
    pub velocity_noise_std: f64,
    /// Seed of the noise generator (equal seeds give equal runs).
    pub seed: u64,
}

/// Everything the plant does on top of rigid-body dynamics.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlantOptions {
    pub integrator: Integrator,
    /// Integration substeps per control period.
    pub substeps: u32,
    /// Joint friction of eq. 21 with the model's parameters.
    pub friction: bool,
    /// Clamp the applied torque to each joint's effort limit.
    pub saturation: bool,
    /// Cut motor torque that would drive a joint further past its velocity limit.
    pub velocity_limits: bool,
    /// Spring-damper end stops at the position limits (absent: no stops).
    pub end_stops: Option<EndStops>,
    pub sensor: SensorOptions,
    /// Commands above this magnitude (N m) are out of range (a wire or controller fault).
    pub max_command_torque: f64,
    pub non_finite_torque: NonFiniteTorque,
    pub out_of_range_torque: OutOfRangeTorque,
}

impl Default for PlantOptions {
    fn default() -> Self {
        PlantOptions {
            integrator: Integrator::Rk4,
            substeps: 1,
            friction: true,
            saturation: false,
            velocity_limits: false,
            end_stops: None,
            sensor: SensorOptions::default(),
            max_command_torque: 1e4,
            non_finite_torque: NonFiniteTorque::HoldLast,
            out_of_range_torque: OutOfRangeTorque::Clamp,
        }
    }
}

impl PlantOptions {
    /// The ideal mathematical model of the paper: rigid bodies only.
    pub fn ideal() -> Self {
        PlantOptions {
            friction: false,
            ..PlantOptions::default()
        }
    }
}
