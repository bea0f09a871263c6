//! Controllers and reference trajectories.
//!
//! A controller holds parameters and its own mathematical model; whatever evolves during a
//! run lives apart and is cleared by [`Controller::reset`]. It is updated once per control
//! period with the measured state and returns the torque command.

mod builtin;
mod computed_torque;
mod delayed;
mod math_model;
mod open_loop;
mod pd;
mod trajectory;

pub use builtin::BuiltinController;
pub use computed_torque::{ComputedTorque, ComputedTorqueGains};
pub use delayed::Delayed;
pub use math_model::{Formulation, MathematicalModel};
pub use open_loop::{OpenLoopProfile, OpenLoopTorque};
pub use pd::{PdGains, PdGravity};
pub use trajectory::{Trajectory, TrajectorySample};

/// A controller from a closure `f(t, q, q̇) -> τ` (no evolving state of its own).
pub struct FnController<F>(pub F);

impl<const N: usize, F> Controller<N> for FnController<F>
where
    F: FnMut(f64, &JointVector<N>, &JointVector<N>) -> JointVector<N>,
{
    fn update(&mut self, t: f64, q: &JointVector<N>, qd: &JointVector<N>) -> JointVector<N> {
        (self.0)(t, q, qd)
    }
}

use crate::dynamics::JointVector;

/// A joint-space controller run once per control period.
pub trait Controller<const N: usize> {
    /// Clears any evolving state (a new run starts); nothing for a stateless controller.
    fn reset(&mut self) {}

    /// Torque command (N m) for the measured state `(q, q̇)` at time `t` (s).
    fn update(&mut self, t: f64, q: &JointVector<N>, qd: &JointVector<N>) -> JointVector<N>;

    /// The reference the controller tracks at `t`, if it has one.
    fn desired(&self, _t: f64) -> Option<TrajectorySample<N>> {
        None
    }
}
