//! What a run records per control period, and what a whole run produced.

use crate::control::TrajectorySample;
use crate::dynamics::JointVector;
use crate::plant::FaultCounters;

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
