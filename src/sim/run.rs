//! The offline loop: plant and controller in one process, as fast as possible.

use crate::control::{BuiltinController, Controller, Delayed};
use crate::dynamics::JointVector;
use crate::plant::{FaultCounters, Plant, TorqueInput};
use crate::record::{Row, RunRecord};
use crate::scenario::LoopSettings;

/// The controller a scenario builds (its command delay included).
type ScenarioController<const N: usize> = Delayed<BuiltinController<N>, N>;

/// The offline loop, one period per [`SimLoop::next_row`]: `controller` against `plant` for
/// `settings.duration_s`, one row per period (`t = 0 ..= duration`). The controller sees the
/// plant's measured state (a delayed controller holds the arm over its first periods, see
/// [`Delayed`]); a `continuous` profile is a torque input evaluated inside the integrator on
/// the true state, and its row holds that torque at the row's time. Rows are handed out as
/// they are made, so a long run streams to disk instead of filling memory.
pub struct SimLoop<'a, const N: usize> {
    plant: &'a mut Plant<N>,
    controller: &'a mut ScenarioController<N>,
    settings: &'a LoopSettings,
    k: usize,
    steps: usize,
}

impl<'a, const N: usize> SimLoop<'a, N> {
    /// Resets the controller and starts at t = 0.
    pub fn new(
        plant: &'a mut Plant<N>,
        controller: &'a mut ScenarioController<N>,
        settings: &'a LoopSettings,
    ) -> Self {
        controller.reset();
        SimLoop {
            plant,
            controller,
            settings,
            k: 0,
            steps: settings.steps(),
        }
    }

    /// The row of the current period (then steps the plant over it), or None after the last.
    pub fn next_row(&mut self) -> Option<Row<N>> {
        if self.k > self.steps {
            return None;
        }
        let settings = self.settings;
        let t = self.k as f64 * settings.period_s;
        let state = *self.plant.state();
        let stepping = self.k < self.steps;
        let tau = if settings.continuous {
            // Evaluated inside the integrator on the true state: the row holds its value at t,
            // the one evaluation that is also the step's first stage.
            let input = self.controller.inner_mut();
            if stepping {
                self.plant.step_with(input);
                *self.plant.applied_command()
            } else {
                input.torque(t, &state.q, &state.qd)
            }
        } else {
            let (q_measured, qd_measured) = *self.plant.measured();
            let command = self.controller.update(t, &q_measured, &qd_measured);
            let applied = self.plant.actuate(&command);
            if stepping {
                self.plant.step_actuated();
            }
            applied
        };
        let row = Row {
            t,
            q: state.q,
            qd: state.qd,
            tau,
            desired: self.controller.desired(t),
        };
        self.k += 1;
        Some(row)
    }

    /// The run's simulated length, s.
    pub fn duration_s(&self) -> f64 {
        self.settings.duration_s
    }

    /// Simulated time reached, s.
    pub fn time(&self) -> f64 {
        self.plant.state().t
    }

    pub fn faults(&self) -> &FaultCounters {
        self.plant.faults()
    }

    /// Cumulative friction work per joint, J.
    pub fn friction_work(&self) -> &JointVector<N> {
        self.plant.friction_work()
    }
}

/// The whole run in memory ([`SimLoop`] row by row). `progress` is called with the
/// simulated time every 100 periods.
pub fn simulate<const N: usize>(
    plant: &mut Plant<N>,
    controller: &mut ScenarioController<N>,
    settings: &LoopSettings,
    progress: &mut dyn FnMut(f64),
) -> RunRecord<N> {
    let mut run = SimLoop::new(plant, controller, settings);
    let mut rows = Vec::with_capacity(settings.steps() + 1);
    while let Some(row) = run.next_row() {
        rows.push(row);
        if rows.len() % 100 == 0 {
            progress(run.time());
        }
    }
    RunRecord {
        rows,
        faults: *run.faults(),
        friction_work: *run.friction_work(),
    }
}
