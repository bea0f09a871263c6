//! The controllers a scenario can name, behind one type.

use super::{ComputedTorque, Controller, OpenLoopTorque, PdGravity, Trajectory, TrajectorySample};
use crate::dynamics::JointVector;
use crate::plant::TorqueInput;

/// Any of the built-in controllers.
#[derive(Clone, Debug)]
pub enum BuiltinController<const N: usize> {
    ComputedTorque(ComputedTorque<N>),
    PdGravity(PdGravity<N>),
    OpenLoop(OpenLoopTorque<N>),
}

impl<const N: usize> BuiltinController<N> {
    /// The trajectory the controller tracks (none for an open-loop profile).
    pub fn reference(&self) -> Option<&Trajectory<N>> {
        match self {
            BuiltinController::ComputedTorque(c) => Some(&c.trajectory),
            BuiltinController::PdGravity(c) => Some(&c.trajectory),
            BuiltinController::OpenLoop(_) => None,
        }
    }
}

impl<const N: usize> Controller<N> for BuiltinController<N> {
    fn reset(&mut self) {
        match self {
            BuiltinController::ComputedTorque(c) => c.reset(),
            BuiltinController::PdGravity(c) => c.reset(),
            BuiltinController::OpenLoop(c) => c.reset(),
        }
    }

    fn update(&mut self, t: f64, q: &JointVector<N>, qd: &JointVector<N>) -> JointVector<N> {
        match self {
            BuiltinController::ComputedTorque(c) => c.update(t, q, qd),
            BuiltinController::PdGravity(c) => c.update(t, q, qd),
            BuiltinController::OpenLoop(c) => c.update(t, q, qd),
        }
    }

    fn desired(&self, t: f64) -> Option<TrajectorySample<N>> {
        self.reference().map(|r| r.sample(t))
    }
}

/// Evaluated inside the integrator (`continuous` open-loop profiles of the offline loop).
impl<const N: usize> TorqueInput<N> for BuiltinController<N> {
    fn torque(&mut self, t: f64, q: &JointVector<N>, qd: &JointVector<N>) -> JointVector<N> {
        self.update(t, q, qd)
    }
}
