//! Deliberate misbehaviour of the controller (`armhil-controller --inject`), for the
//! reliability tests: bad torques, wrong seqs, stalls, a crash, floods.

use std::time::Duration;

use crate::transport::ControllerEndpoint;
use crate::wire::TorqueSample;

use super::HilError;

/// Deliberate misbehaviour, for fault-injection tests (`armhil-controller --inject`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultInjection {
    /// From tick `from` on, joint 2's torque is NaN.
    Nan { from: u64 },
    /// From tick `from` on, joint 2's torque is +inf.
    Inf { from: u64 },
    /// From tick `from` on, joint 2's torque is 1e9 N m.
    Huge { from: u64 },
    /// From tick `from` on, answers carry the previous seq.
    OldSeq { from: u64 },
    /// At tick `at`, sleep `ms` milliseconds before answering.
    Stall { at: u64, ms: u64 },
    /// At tick `at`, die without cleaning up (as `kill -9` would).
    Abort { at: u64 },
    /// From tick `from` on, send 6 torques per state: 5 for the 5 previous seqs, then the
    /// answer. At least 3 of the 5 reach the plant's 4-deep queue with or before the answer,
    /// so the plant counts 3 to 5 stale torques per state.
    Flood { from: u64 },
    /// From tick `from` on, after each answer also send a torque for the next seq, a state
    /// the plant has not published yet (it must be counted as invalid, never applied).
    FutureSeq { from: u64 },
}

impl std::str::FromStr for FaultInjection {
    type Err = String;

    /// `nan:TICK`, `inf:TICK`, `huge:TICK`, `old-seq:TICK`, `stall:TICK:MS`, `abort:TICK`,
    /// `flood:TICK`, `future-seq:TICK`.
    fn from_str(s: &str) -> Result<Self, String> {
        let parts: Vec<&str> = s.split(':').collect();
        let number = |i: usize| -> Result<u64, String> {
            parts
                .get(i)
                .ok_or_else(|| format!("{s:?}: missing number"))?
                .parse()
                .map_err(|e| format!("{s:?}: {e}"))
        };
        Ok(match parts[0] {
            "nan" => FaultInjection::Nan { from: number(1)? },
            "inf" => FaultInjection::Inf { from: number(1)? },
            "huge" => FaultInjection::Huge { from: number(1)? },
            "old-seq" => FaultInjection::OldSeq { from: number(1)? },
            "stall" => FaultInjection::Stall {
                at: number(1)?,
                ms: number(2)?,
            },
            "abort" => FaultInjection::Abort { at: number(1)? },
            "flood" => FaultInjection::Flood { from: number(1)? },
            "future-seq" => FaultInjection::FutureSeq { from: number(1)? },
            other => {
                return Err(format!(
                    "unknown fault {other:?} (nan, inf, huge, old-seq, stall, abort, flood, future-seq)"
                ))
            }
        })
    }
}

/// The configured fault and whether a one-shot fault has fired.
#[derive(Clone, Copy, Debug)]
pub(super) struct Injector {
    fault: Option<FaultInjection>,
    fired: bool,
}

impl Injector {
    pub(super) fn new(fault: Option<FaultInjection>) -> Self {
        Injector {
            fault,
            fired: false,
        }
    }
}

/// Applies `fault` to the answer to state `tick`. One-shot faults (stall, abort) fire at the
/// first state at or after their tick (a controller that skips states to answer the newest
/// may never see the exact one); `fired` remembers that they did.
fn inject(fault: Option<FaultInjection>, tick: u64, sample: &mut TorqueSample, fired: &mut bool) {
    match fault {
        Some(FaultInjection::Nan { from }) if tick >= from => sample.tau[1] = f64::NAN,
        Some(FaultInjection::Inf { from }) if tick >= from => sample.tau[1] = f64::INFINITY,
        Some(FaultInjection::Huge { from }) if tick >= from => sample.tau[1] = 1e9,
        Some(FaultInjection::OldSeq { from }) if tick >= from => {
            sample.seq = sample.seq.saturating_sub(1)
        }
        Some(FaultInjection::Stall { at, ms }) if tick >= at && !*fired => {
            *fired = true;
            std::thread::sleep(Duration::from_millis(ms))
        }
        Some(FaultInjection::Abort { at }) if tick >= at => std::process::abort(),
        _ => {}
    }
}

/// Publishes the answer `sample`, with the configured fault applied: flooded by the 5
/// previous seqs before it, or followed by a torque for a state not published yet.
pub(super) fn publish_answer(
    endpoint: &ControllerEndpoint,
    injector: &mut Injector,
    mut sample: TorqueSample,
) -> Result<(), HilError> {
    let tick = sample.seq;
    inject(injector.fault, tick, &mut sample, &mut injector.fired);
    if matches!(injector.fault, Some(FaultInjection::Flood { from }) if tick >= from) {
        for back in (1..=5).rev() {
            let stale = TorqueSample {
                seq: sample.seq.saturating_sub(back),
                ..sample
            };
            endpoint.publish_torque(stale)?;
        }
    }
    endpoint.publish_torque(sample)?;
    if matches!(injector.fault, Some(FaultInjection::FutureSeq { from }) if tick >= from) {
        let early = TorqueSample {
            seq: sample.seq + 1,
            ..sample
        };
        endpoint.publish_torque(early)?;
    }
    Ok(())
}
