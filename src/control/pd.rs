//! Joint-space PD with gravity compensation.

use super::{Controller, MathematicalModel, Trajectory, TrajectorySample};
use crate::dynamics::JointVector;

/// Diagonal PD gains.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PdGains<const N: usize> {
    /// N m/rad.
    pub kp: JointVector<N>,
    /// N m s/rad.
    pub kd: JointVector<N>,
}

/// `τ = K_p e + K_d ė + g(q)`, `e = q_d - q`.
#[derive(Clone, Debug)]
pub struct PdGravity<const N: usize> {
    pub gains: PdGains<N>,
    pub trajectory: Trajectory<N>,
    model: MathematicalModel<N>,
}

impl<const N: usize> PdGravity<N> {
    pub fn new(gains: PdGains<N>, trajectory: Trajectory<N>, model: MathematicalModel<N>) -> Self {
        PdGravity {
            gains,
            trajectory,
            model,
        }
    }
}

impl<const N: usize> Controller<N> for PdGravity<N> {
    fn update(&mut self, t: f64, q: &JointVector<N>, qd: &JointVector<N>) -> JointVector<N> {
        let d = self.trajectory.sample(t);
        self.gains.kp.component_mul(&(d.q - q))
            + self.gains.kd.component_mul(&(d.qd - qd))
            + self.model.gravity(q)
    }

    fn desired(&self, t: f64) -> Option<TrajectorySample<N>> {
        Some(self.trajectory.sample(t))
    }
}
