//! Computed-torque control, the paper's eq. 22.

use super::{Controller, MathematicalModel, Trajectory, TrajectorySample};
use crate::dynamics::JointVector;

/// PD gains of the error dynamics `ë + K_d ė + K_p e = 0` (eq. 23).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComputedTorqueGains<const N: usize> {
    /// 1/s².
    pub kp: JointVector<N>,
    /// 1/s.
    pub kd: JointVector<N>,
}

impl<const N: usize> ComputedTorqueGains<N> {
    /// Critically damped gains from natural frequencies (rad/s): `k_p = ω_n²`, `k_d = 2 ω_n`.
    /// The paper uses `ω_n = [15, 15, 15, 25, 25, 30]`.
    pub fn from_natural_frequencies(omega_n: &JointVector<N>) -> Self {
        ComputedTorqueGains {
            kp: omega_n.component_mul(omega_n),
            kd: omega_n * 2.0,
        }
    }
}

/// `τ = M(q) (q̈_d + K_d ė + K_p e) + C(q, q̇) q̇ + g(q)`, `e = q_d - q` (eq. 22), with the
/// controller's own model.
#[derive(Clone, Debug)]
pub struct ComputedTorque<const N: usize> {
    pub gains: ComputedTorqueGains<N>,
    pub trajectory: Trajectory<N>,
    model: MathematicalModel<N>,
}

impl<const N: usize> ComputedTorque<N> {
    pub fn new(
        gains: ComputedTorqueGains<N>,
        trajectory: Trajectory<N>,
        model: MathematicalModel<N>,
    ) -> Self {
        ComputedTorque {
            gains,
            trajectory,
            model,
        }
    }
}

impl<const N: usize> Controller<N> for ComputedTorque<N> {
    fn update(&mut self, t: f64, q: &JointVector<N>, qd: &JointVector<N>) -> JointVector<N> {
        let d = self.trajectory.sample(t);
        let e = d.q - q;
        let e_dot = d.qd - qd;
        let v = d.qdd + self.gains.kd.component_mul(&e_dot) + self.gains.kp.component_mul(&e);
        self.model.inverse_dynamics(q, qd, &v)
    }

    fn desired(&self, t: f64) -> Option<TrajectorySample<N>> {
        Some(self.trajectory.sample(t))
    }
}
