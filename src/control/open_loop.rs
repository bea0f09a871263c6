//! Open-loop torque profiles (the paper's eq. 19 is missing from its text; this is the one
//! armhil uses, documented in configs/scenarios/).

use super::{Controller, MathematicalModel};
use crate::dynamics::JointVector;
use crate::plant::TorqueInput;

/// `τ(t) = [g(q)] + A sin(2π f t)`: a sinusoid per joint, optionally on top of the gravity
/// torque of the controller's model at the current configuration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OpenLoopProfile<const N: usize> {
    /// N m.
    pub amplitude: JointVector<N>,
    pub frequency_hz: f64,
    pub gravity_compensation: bool,
}

/// The profile with the model it compensates gravity with.
#[derive(Clone, Debug)]
pub struct OpenLoopTorque<const N: usize> {
    pub profile: OpenLoopProfile<N>,
    model: MathematicalModel<N>,
}

impl<const N: usize> OpenLoopTorque<N> {
    pub fn new(profile: OpenLoopProfile<N>, model: MathematicalModel<N>) -> Self {
        OpenLoopTorque { profile, model }
    }

    fn evaluate(&mut self, t: f64, q: &JointVector<N>) -> JointVector<N> {
        let s = (std::f64::consts::TAU * self.profile.frequency_hz * t).sin();
        let mut tau = self.profile.amplitude * s;
        if self.profile.gravity_compensation {
            tau += self.model.gravity(q);
        }
        tau
    }
}

impl<const N: usize> Controller<N> for OpenLoopTorque<N> {
    fn update(&mut self, t: f64, q: &JointVector<N>, _qd: &JointVector<N>) -> JointVector<N> {
        self.evaluate(t, q)
    }
}

/// Evaluated inside the integrator: the continuous-time input of the reference simulation.
impl<const N: usize> TorqueInput<N> for OpenLoopTorque<N> {
    fn torque(&mut self, t: f64, q: &JointVector<N>, _qd: &JointVector<N>) -> JointVector<N> {
        self.evaluate(t, q)
    }
}
