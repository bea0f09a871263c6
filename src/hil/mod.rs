//! Hardware-in-the-loop: the plant and the controller as separate processes over the wire.
//!
//! The plant owns the clock. Each period k it publishes state k, waits for torque k (until
//! the deadline in realtime mode, indefinitely in lockstep), applies it over
//! `[t_k, t_k + period)` and records the tick. The controller answers every state it sees.

mod controller_loop;
mod fault_injection;
mod miss_tracker;
mod plant_loop;
mod report;
mod yield_backoff;

pub use controller_loop::{run_controller, ControllerExit, ControllerRunOptions};
pub use fault_injection::FaultInjection;
pub use miss_tracker::{MissEvent, MissTracker};
pub use plant_loop::{run_plant, PlantRunOptions};
pub use report::{HilReport, LatencySummary, StopReason, TickCounters, Verdict};

/// Why a HIL process stopped early.
#[derive(Debug, thiserror::Error)]
pub enum HilError {
    #[error(transparent)]
    Transport(#[from] crate::transport::TransportSetupError),
    #[error("{path}: {source}")]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error(
        "no controller answered on prefix {prefix:?} within {timeout_ms} ms of the plant starting"
    )]
    NoController { prefix: String, timeout_ms: u64 },
    #[error(transparent)]
    Wire(#[from] crate::transport::WireError),
    #[error(transparent)]
    Mismatch(#[from] crate::wire::WireMismatch),
    #[error(transparent)]
    Output(#[from] crate::record::RunFolderError),
    #[error(transparent)]
    View(#[from] crate::view::ViewError),
    #[error("{0}")]
    Live(String),
    #[error(
        "interrupted before a controller connected on prefix {prefix:?}: nothing was recorded"
    )]
    InterruptedBeforeStart { prefix: String },
}

/// The shortest way to bring your own Rust controller: connect `controller` to the plant on
/// `prefix` (in the domain of `$ARMHIL_DOMAIN`, else iceoryx2's default; no real-time
/// settings: apply your own) and answer every state until the plant ends the run, dies or
/// stalls, or SIGINT/SIGTERM arrives (call [`crate::timing::install_stop_handler`] first for
/// the latter).
///
/// Holding the arm at q = 0 by computed torque, `tau = M(q) (-100 q - 20 qd) + C qd + g`
/// (a PD with equal joint-space gains would diverge on the IRB 120's light wrist):
///
/// ```no_run
/// use armhil::control::{FnController, Formulation, MathematicalModel};
/// use armhil::dynamics::JointVector;
/// let model = armhil::config::irb120_description().into_model::<6>().unwrap();
/// let mut dynamics = MathematicalModel::new(model, Formulation::Recursive);
/// let mut hold_still = FnController(move |_t: f64, q: &JointVector<6>, qd: &JointVector<6>| {
///     dynamics.inverse_dynamics(q, qd, &-(q * 100.0 + qd * 20.0))
/// });
/// let outcome = armhil::hil::serve("default", &mut hold_still).unwrap();
/// println!("{outcome:?}");
/// ```
pub fn serve<const N: usize, C: crate::control::Controller<N>>(
    prefix: &str,
    controller: &mut C,
) -> Result<ControllerExit, HilError> {
    let hil = crate::scenario::HilConfig::default().without_rt();
    run_controller(
        controller,
        &ControllerRunOptions {
            domain: crate::transport::domain_from_env(),
            prefix: prefix.to_string(),
            hil,
            inject: None,
            run_token: 0,
            wakeup: crate::transport::Wakeup::Futex,
        },
    )
}
