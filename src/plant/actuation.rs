//! The actuate stage: sanitising commands and the drive's limits.

use super::faults::{BadValue, FaultCounters};
use super::options::{NonFiniteTorque, OutOfRangeTorque, PlantOptions};
use crate::dynamics::JointVector;
use crate::model::RobotModel;

/// Replaces NaN/±inf and out-of-range commands per the options, counting each; returns the
/// command the drive will try to apply. `last_valid` is updated with the accepted values.
pub fn sanitize_command<const N: usize>(
    options: &PlantOptions,
    command: &JointVector<N>,
    last_valid: &mut JointVector<N>,
    faults: &mut FaultCounters,
    t: f64,
) -> JointVector<N> {
    let mut out = *command;
    for i in 0..N {
        let value = command[i];
        if !value.is_finite() {
            faults.non_finite_torque += 1;
            faults.last_bad_torque = Some(BadValue { joint: i, value, t });
            out[i] = match options.non_finite_torque {
                NonFiniteTorque::HoldLast => last_valid[i],
                NonFiniteTorque::Zero => 0.0,
            };
        } else if value.abs() > options.max_command_torque {
            faults.out_of_range_torque += 1;
            faults.last_bad_torque = Some(BadValue { joint: i, value, t });
            out[i] = match options.out_of_range_torque {
                OutOfRangeTorque::Clamp => {
                    value.clamp(-options.max_command_torque, options.max_command_torque)
                }
                OutOfRangeTorque::Reject => last_valid[i],
            };
        }
        last_valid[i] = out[i];
    }
    out
}

/// Which drive limits acted on one torque evaluation.
#[derive(Clone, Copy, Debug, Default)]
pub struct LimitsHit {
    pub saturated: bool,
    pub velocity_limited: bool,
}

/// The drive: clamps to the effort limit (if `saturation`) and cuts torque that would push a
/// joint further past its velocity limit (if `velocity_limits`).
#[inline]
pub fn drive_torque<const N: usize>(
    model: &RobotModel<N>,
    options: &PlantOptions,
    command: &JointVector<N>,
    qd: &JointVector<N>,
    hit: &mut LimitsHit,
) -> JointVector<N> {
    let mut tau = *command;
    for i in 0..N {
        let joint = &model.joints[i];
        if options.saturation && tau[i].abs() > joint.effort_limit {
            tau[i] = tau[i].clamp(-joint.effort_limit, joint.effort_limit);
            hit.saturated = true;
        }
        if options.velocity_limits && qd[i].abs() > joint.velocity_limit && tau[i] * qd[i] > 0.0 {
            tau[i] = 0.0;
            hit.velocity_limited = true;
        }
    }
    tau
}

/// One-sided spring-damper torque of the end stops (see [`super::options::EndStops`]);
/// returns whether any joint is beyond a limit.
#[inline]
pub fn end_stop_torque<const N: usize>(
    model: &RobotModel<N>,
    stiffness: &JointVector<N>,
    damping: &JointVector<N>,
    q: &JointVector<N>,
    qd: &JointVector<N>,
    tau: &mut JointVector<N>,
) -> bool {
    let mut touching = false;
    for i in 0..N {
        let [lower, upper] = model.joints[i].position_limits;
        if q[i] > upper {
            tau[i] += (-stiffness[i] * (q[i] - upper) - damping[i] * qd[i]).min(0.0);
            touching = true;
        } else if q[i] < lower {
            tau[i] += (-stiffness[i] * (q[i] - lower) - damping[i] * qd[i]).max(0.0);
            touching = true;
        }
    }
    touching
}
