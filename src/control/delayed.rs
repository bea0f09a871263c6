//! A controller whose commands reach the plant late: the paper's one-sample delay (Fig. 9).

use std::collections::VecDeque;

use super::{Controller, MathematicalModel, TrajectorySample};
use crate::dynamics::JointVector;

/// `inner` delayed by `d` periods: the command computed from the state at `t_k` is returned at
/// `t_{k+d}`. Over the first `d` periods of a run the arm is held by the gravity torque of the
/// controller's model at the first measured position, `τ = g(q_0)` (N m). With `d = 0` the
/// inner command passes unchanged. No heap after construction (the queue holds `d + 1`).
#[derive(Clone, Debug)]
pub struct Delayed<C, const N: usize> {
    inner: C,
    delay: usize,
    hold_model: MathematicalModel<N>,
    pending: VecDeque<JointVector<N>>,
}

impl<C: Controller<N>, const N: usize> Delayed<C, N> {
    /// `hold_model` is the controller's own model (it gives the holding torque).
    pub fn new(inner: C, delay: usize, hold_model: MathematicalModel<N>) -> Self {
        Delayed {
            inner,
            delay,
            hold_model,
            pending: VecDeque::with_capacity(delay + 1),
        }
    }

    /// Periods by which commands are delayed.
    pub fn delay(&self) -> usize {
        self.delay
    }

    pub fn inner(&self) -> &C {
        &self.inner
    }

    pub fn inner_mut(&mut self) -> &mut C {
        &mut self.inner
    }
}

impl<C: Controller<N>, const N: usize> Controller<N> for Delayed<C, N> {
    fn reset(&mut self) {
        self.inner.reset();
        self.pending.clear();
    }

    fn update(&mut self, t: f64, q: &JointVector<N>, qd: &JointVector<N>) -> JointVector<N> {
        let command = self.inner.update(t, q, qd);
        if self.delay == 0 {
            return command;
        }
        if self.pending.is_empty() {
            let hold = self.hold_model.gravity(q);
            self.pending.extend(std::iter::repeat_n(hold, self.delay));
        }
        self.pending.push_back(command);
        self.pending.pop_front().unwrap_or(command)
    }

    fn desired(&self, t: f64) -> Option<TrajectorySample<N>> {
        self.inner.desired(t)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::control::{FnController, Formulation};

    fn hold_model() -> MathematicalModel<6> {
        MathematicalModel::new(
            crate::config::irb120_description()
                .into_model::<6>()
                .unwrap(),
            Formulation::Recursive,
        )
    }

    /// A controller that returns the time it was asked at, on every joint.
    fn clock_controller(
    ) -> FnController<impl FnMut(f64, &JointVector<6>, &JointVector<6>) -> JointVector<6>> {
        FnController(|t: f64, _: &JointVector<6>, _: &JointVector<6>| JointVector::<6>::repeat(t))
    }

    #[test]
    fn commands_arrive_d_periods_late_after_a_gravity_hold() {
        let mut model = hold_model();
        let q0 = JointVector::<6>::new(0.1, -0.4, 0.3, 0.0, 0.5, 0.0);
        let hold = model.gravity(&q0);
        let mut c = Delayed::new(clock_controller(), 2, hold_model());
        let zero = JointVector::<6>::zeros();
        let out: Vec<_> = (0..5).map(|k| c.update(k as f64, &q0, &zero)).collect();
        assert_eq!(out[0], hold);
        assert_eq!(out[1], hold);
        assert_eq!(out[2], JointVector::<6>::repeat(0.0));
        assert_eq!(out[4], JointVector::<6>::repeat(2.0));
        c.reset();
        assert_eq!(
            c.update(9.0, &q0, &zero),
            hold,
            "a reset run starts with the hold again"
        );
    }

    #[test]
    fn no_delay_passes_the_command_through() {
        let mut c = Delayed::new(clock_controller(), 0, hold_model());
        let zero = JointVector::<6>::zeros();
        assert_eq!(c.update(3.0, &zero, &zero), JointVector::<6>::repeat(3.0));
    }
}
