//! Counters of everything abnormal the plant met, with the last offending value.

use serde::Serialize;

/// A bad value and where it was seen.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BadValue {
    /// Zero-based joint index.
    pub joint: usize,
    /// The offending value (NaN serialises as null).
    pub value: f64,
    /// Simulated time, s.
    pub t: f64,
}

/// Fault and limit counters; all start at zero.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct FaultCounters {
    /// Commanded torques that were NaN or ±inf (per joint sample).
    pub non_finite_torque: u64,
    /// Commanded torques above `max_command_torque` (per joint sample).
    pub out_of_range_torque: u64,
    /// Periods in which at least one joint's torque was clamped to its effort limit.
    pub saturated_periods: u64,
    /// Periods in which a velocity limit cut a joint's torque.
    pub velocity_limited_periods: u64,
    /// Periods in which a joint was beyond a position limit.
    pub end_stop_periods: u64,
    /// Implicit friction solves that did not reach tolerance (the best iterate is used).
    pub friction_solver_unconverged: u64,
    /// Steps whose result was not finite; the state was restored and stopped.
    pub state_resets: u64,
    /// The last rejected or clamped command.
    pub last_bad_torque: Option<BadValue>,
}

impl FaultCounters {
    /// True when no input fault or state reset happened (limits being reached is not a fault).
    pub fn is_clean(&self) -> bool {
        self.non_finite_torque == 0
            && self.out_of_range_torque == 0
            && self.friction_solver_unconverged == 0
            && self.state_resets == 0
    }
}
