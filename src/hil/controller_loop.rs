//! The controller process's loop: answer every state the plant publishes.

use std::time::Duration;

use crate::config::HilConfig;
use crate::control::Controller;
use crate::dynamics::JointVector;
use crate::timing::{self, monotonic_ns, RtOptions};
use crate::transport::{self, ControllerEndpoint, PeerState};
use crate::wire::{self, plant_flags, TorqueSample, JOINTS};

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

/// What the controller process needs besides its controller.
#[derive(Clone, Debug)]
pub struct ControllerRunOptions {
    /// iceoryx2 domain ([`crate::transport::DEFAULT_DOMAIN`] unless isolated).
    pub domain: String,
    pub prefix: String,
    pub hil: HilConfig,
    pub inject: Option<FaultInjection>,
    /// Sent in every torque's `flags`: the token of the run that started this controller
    /// and its plant (0: none).
    pub run_token: u32,
}

/// Why the controller loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ControllerExit {
    /// The plant announced the end of the run.
    PlantStopped { answered: u64 },
    /// The plant's process died.
    PlantDead {
        answered: u64,
        last_seq: Option<u64>,
    },
    /// The plant is alive but published nothing for `plant_timeout_ms`.
    PlantStalled {
        answered: u64,
        last_seq: Option<u64>,
    },
    /// No plant appeared within `startup_timeout_ms`.
    NoPlant,
    /// SIGINT or SIGTERM.
    Interrupted { answered: u64 },
}

impl ControllerExit {
    /// A message for the user, and whether it is an error.
    pub fn describe(&self, prefix: &str, hil: &HilConfig) -> (String, bool) {
        match *self {
            ControllerExit::PlantStopped { answered } => (format!("plant finished the run; answered {answered} states"), false),
            ControllerExit::PlantDead { answered, last_seq } => (
                format!("the plant on prefix {prefix:?} died (last state seq {last_seq:?}, {answered} answered)"),
                true,
            ),
            ControllerExit::PlantStalled { answered, last_seq } => (
                format!(
                    "the plant on prefix {prefix:?} is alive but sent no state for {} ms (last seq {last_seq:?}, {answered} answered)",
                    hil.plant_timeout_ms
                ),
                true,
            ),
            ControllerExit::NoPlant => (
                format!("no plant published on prefix {prefix:?} within {} ms", hil.startup_timeout_ms),
                true,
            ),
            ControllerExit::Interrupted { answered } => (format!("interrupted; answered {answered} states"), false),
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

/// Connects to the plant on `options.prefix` and answers each state with `controller`'s
/// torque until the plant stops, dies or stalls, or a signal arrives.
pub fn run_controller<C: Controller<JOINTS>>(
    controller: &mut C,
    options: &ControllerRunOptions,
) -> Result<ControllerExit, HilError> {
    let hil = &options.hil;
    let endpoint = ControllerEndpoint::open(&options.domain, &options.prefix, options.run_token)?;
    let _rt = timing::apply_rt_or_warn(
        "armhil-controller",
        &RtOptions {
            cpu: hil.controller_cpu,
            fifo_priority: hil.controller_priority,
            lock_memory: hil.lock_memory,
            cpu_dma_latency_zero: hil.cpu_dma_latency,
        },
    );
    controller.reset();
    let mut last_seq: Option<u64> = None;
    let mut answered = 0u64;
    let mut fault_fired = false;
    loop {
        let timeout_ms = if last_seq.is_none() {
            hil.startup_timeout_ms
        } else {
            hil.plant_timeout_ms
        };
        let (state, _) = endpoint.wait_state(
            last_seq,
            monotonic_ns() + timeout_ms * 1_000_000,
            hil.busy_poll,
        );
        let Some(state) = state else {
            if timing::stop_requested() {
                return Ok(ControllerExit::Interrupted { answered });
            }
            if last_seq.is_none() {
                return Ok(ControllerExit::NoPlant);
            }
            return Ok(
                match transport::peer_state(
                    &options.domain,
                    &wire::plant_node_name(&options.prefix),
                ) {
                    PeerState::Alive => ControllerExit::PlantStalled { answered, last_seq },
                    PeerState::Dead | PeerState::Absent => {
                        endpoint.cleanup_dead_nodes();
                        ControllerExit::PlantDead { answered, last_seq }
                    }
                },
            );
        };
        state.check_abi("this controller").map_err(HilError::Wire)?;
        let started = monotonic_ns();
        let tau = controller.update(
            state.sim_time_s,
            &JointVector::from(state.q),
            &JointVector::from(state.qd),
        );
        let mut sample = TorqueSample::answer(state.seq, tau.into(), monotonic_ns() - started);
        inject(options.inject, state.seq, &mut sample, &mut fault_fired);
        if matches!(options.inject, Some(FaultInjection::Flood { from }) if state.seq >= from) {
            for back in (1..=5).rev() {
                let stale = TorqueSample {
                    seq: sample.seq.saturating_sub(back),
                    ..sample
                };
                endpoint.publish_torque(stale).map_err(HilError::Wire)?;
            }
        }
        endpoint.publish_torque(sample).map_err(HilError::Wire)?;
        if matches!(options.inject, Some(FaultInjection::FutureSeq { from }) if state.seq >= from) {
            let early = TorqueSample {
                seq: sample.seq + 1,
                ..sample
            };
            endpoint.publish_torque(early).map_err(HilError::Wire)?;
        }
        answered += 1;
        last_seq = Some(state.seq);
        if state.flags & plant_flags::STOPPING != 0 {
            return Ok(ControllerExit::PlantStopped { answered });
        }
    }
}
