//! Hardware-in-the-loop: the plant and the controller as separate processes over the wire.
//!
//! The plant owns the clock. Each period k it publishes state k, waits for torque k (until
//! the deadline in realtime mode, indefinitely in lockstep), applies it over
//! `[t_k, t_k + period)` and records the tick. The controller answers every state it sees.

mod controller_loop;
mod plant_loop;
mod report;

pub use controller_loop::{run_controller, ControllerExit, ControllerRunOptions, FaultInjection};
pub use plant_loop::{run_plant, PlantRunOptions};
pub use report::{HilReport, LatencySummary};

/// Why a HIL process stopped early.
#[derive(Debug, thiserror::Error)]
pub enum HilError {
    #[error(transparent)]
    Transport(#[from] crate::transport::TransportSetupError),
    #[error("{0}")]
    Config(String),
    #[error("{path}: {source}")]
    Io {
        path: std::path::PathBuf,
        source: std::io::Error,
    },
    #[error(
        "no controller answered on prefix {prefix:?} within {timeout_ms} ms of the plant starting"
    )]
    NoController { prefix: String, timeout_ms: u64 },
    #[error("{0}")]
    Wire(String),
}
