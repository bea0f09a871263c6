//! The controller process's loop: answer every state the plant publishes.

use crate::control::Controller;
use crate::dynamics::JointVector;
use crate::scenario::HilConfig;
use crate::timing::{self, monotonic_ns, RtOptions};
use crate::transport::{self, ControllerEndpoint, PeerState, Wakeup};
use crate::wire::{self, plant_flags, TorqueSample};

use super::fault_injection::{publish_answer, FaultInjection, Injector};
use super::yield_backoff::YieldBackoff;
use super::HilError;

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
    /// The wake-up services (futex unless comparing with a raw iceoryx2 peer's).
    pub wakeup: Wakeup,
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

/// Connects to the plant on `options.prefix` and answers each state with `controller`'s
/// torque until the plant stops, dies or stalls, or a signal arrives.
pub fn run_controller<const N: usize, C: Controller<N>>(
    controller: &mut C,
    options: &ControllerRunOptions,
) -> Result<ControllerExit, HilError> {
    let hil = &options.hil;
    let endpoint = ControllerEndpoint::open_with(
        &options.domain,
        &options.prefix,
        options.run_token,
        Some(N),
        options.wakeup,
    )?;
    let _rt = timing::apply_rt_or_warn(
        "armhil-controller",
        &RtOptions {
            cpu: hil.effective_controller_cpu(),
            fifo_priority: hil.effective_controller_priority(),
            lock_memory: hil.lock_memory,
            cpu_dma_latency_zero: hil.cpu_dma_latency,
        },
    );
    controller.reset();
    let mut last_seq: Option<u64> = None;
    let mut answered = 0u64;
    let mut injector = Injector::new(options.inject);
    let mut yield_backoff = YieldBackoff::new(hil.waiting());
    loop {
        let timeout_ms = if last_seq.is_none() {
            hil.startup_timeout_ms
        } else {
            hil.plant_timeout_ms
        };
        let waiting = yield_backoff.next();
        let began = monotonic_ns();
        let wait = endpoint.wait_state(last_seq, began + timeout_ms * 1_000_000, waiting);
        // The first state comes whenever the plant starts: only answers to the loop's own
        // states tell whether the plant yields back.
        if wait.sample.is_some() && last_seq.is_some() {
            yield_backoff.answered_since(waiting, began);
        }
        let Some((state, _)) = wait.sample else {
            if let Some(plant) = endpoint.mismatched_plant_joints() {
                return Err(HilError::Mismatch(wire::WireMismatch::Joints {
                    plant,
                    controller: N,
                    side: "this controller",
                }));
            }
            return Ok(no_state_exit(&endpoint, options, answered, last_seq));
        };
        state.check("this controller", Some(N))?;
        let started = monotonic_ns();
        let tau = controller.update(
            state.sim_time_s,
            &JointVector::from_column_slice(state.positions()),
            &JointVector::from_column_slice(state.velocities()),
        );
        let sample = TorqueSample::answer(state.seq, tau.as_slice(), monotonic_ns() - started);
        publish_answer(&endpoint, &mut injector, sample)?;
        answered += 1;
        last_seq = Some(state.seq);
        if state.flags & plant_flags::STOPPING != 0 {
            return Ok(ControllerExit::PlantStopped { answered });
        }
    }
}

/// Why no state came within the timeout: a signal, no plant yet, or a plant that stalled
/// (alive) or is gone (asked of iceoryx2's node list, off the answering path).
fn no_state_exit(
    endpoint: &ControllerEndpoint,
    options: &ControllerRunOptions,
    answered: u64,
    last_seq: Option<u64>,
) -> ControllerExit {
    if timing::stop_requested() {
        return ControllerExit::Interrupted { answered };
    }
    if last_seq.is_none() {
        return ControllerExit::NoPlant;
    }
    match transport::peer_state(&options.domain, &wire::plant_node_name(&options.prefix)) {
        PeerState::Alive => ControllerExit::PlantStalled { answered, last_seq },
        PeerState::Dead | PeerState::Absent => {
            endpoint.cleanup_dead_nodes();
            ControllerExit::PlantDead { answered, last_seq }
        }
    }
}
