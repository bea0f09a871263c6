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

/// Runs `controller` against `plant` for `settings.duration_s`, one row per period
/// (`t = 0 ..= duration`). The controller sees the plant's measured state; with a delay of
/// `d` periods the first `d` periods hold the controller model's gravity torque at `q(0)`.
/// `progress` is called with the simulated time every 100 periods.
pub fn simulate<const N: usize>(
    plant: &mut Plant<N>,
    controller: &mut BuiltinController<N>,
    settings: &LoopSettings,
    progress: &mut dyn FnMut(f64),
) -> RunRecord<N> {
    controller.reset();
    let steps = settings.steps();
    let mut rows = Vec::with_capacity(steps + 1);
    let mut pending: VecDeque<JointVector<N>> = VecDeque::with_capacity(settings.delay_samples + 1);
    let hold = controller.gravity_hold(&plant.measured().0);
    pending.extend(std::iter::repeat_n(hold, settings.delay_samples));
    for k in 0..=steps {
        let t = k as f64 * settings.period_s;
        let (q_measured, qd_measured) = *plant.measured();
        let command = controller.update(t, &q_measured, &qd_measured);
        pending.push_back(command);
        let applied = pending.pop_front().unwrap_or(command);
        let state = *plant.state();
        rows.push(Row {
            t,
            q: state.q,
            qd: state.qd,
            tau: if settings.continuous {
                applied
            } else {
                plant.sanitized_preview(&applied)
            },
            desired: controller.desired(t),
        });
        if k == steps {
            break;
        }
        if settings.continuous {
            plant.step_with(controller);
        } else {
            plant.step(&applied);
        }
        if k % 100 == 99 {
            progress(plant.state().t);
        }
    }
    RunRecord {
        rows,
        faults: *plant.faults(),
        friction_work: *plant.friction_work(),
    }
}
