//! The offline loop: plant and controller in one process, as fast as possible.

use std::collections::VecDeque;

use super::setup::{BuiltinController, LoopSettings};
use crate::control::{Controller, TrajectorySample};
use crate::dynamics::JointVector;
use crate::plant::{FaultCounters, Plant};

/// One recorded control period: the state at `t`, the torque held over `[t, t + period)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Row<const N: usize> {
    pub t: f64,
    pub q: JointVector<N>,
    pub qd: JointVector<N>,
    pub tau: JointVector<N>,
    pub desired: Option<TrajectorySample<N>>,
}

/// Everything one run produced.
#[derive(Clone, Debug)]
pub struct RunRecord<const N: usize> {
    pub rows: Vec<Row<N>>,
    pub faults: FaultCounters,
    /// Cumulative friction work per joint, J.
    pub friction_work: JointVector<N>,
}

/// The offline loop, one period per [`SimLoop::next_row`]: `controller` against `plant` for
/// `settings.duration_s`, one row per period (`t = 0 ..= duration`). The controller sees the
/// plant's measured state; with a delay of `d` periods the first `d` periods hold the
/// controller model's gravity torque at `q(0)`. Rows are handed out as they are made, so a
/// long run streams to disk instead of filling memory.
pub struct SimLoop<'a, const N: usize> {
    plant: &'a mut Plant<N>,
    controller: &'a mut BuiltinController<N>,
    settings: &'a LoopSettings,
    pending: VecDeque<JointVector<N>>,
    k: usize,
    steps: usize,
}

impl<'a, const N: usize> SimLoop<'a, N> {
    /// Resets the controller and starts at t = 0.
    pub fn new(
        plant: &'a mut Plant<N>,
        controller: &'a mut BuiltinController<N>,
        settings: &'a LoopSettings,
    ) -> Self {
        controller.reset();
        let mut pending = VecDeque::with_capacity(settings.delay_samples + 1);
        let hold = controller.gravity_hold(&plant.measured().0);
        pending.extend(std::iter::repeat_n(hold, settings.delay_samples));
        SimLoop {
            plant,
            controller,
            settings,
            pending,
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
        let (q_measured, qd_measured) = *self.plant.measured();
        let command = self.controller.update(t, &q_measured, &qd_measured);
        self.pending.push_back(command);
        let applied = self.pending.pop_front().unwrap_or(command);
        let state = *self.plant.state();
        let row = Row {
            t,
            q: state.q,
            qd: state.qd,
            tau: if settings.continuous {
                applied
            } else {
                self.plant.sanitized_preview(&applied)
            },
            desired: self.controller.desired(t),
        };
        if self.k < self.steps {
            if settings.continuous {
                self.plant.step_with(self.controller);
            } else {
                self.plant.step(&applied);
            }
        }
        self.k += 1;
        Some(row)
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
    controller: &mut BuiltinController<N>,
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
