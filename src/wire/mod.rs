//! The wire: the only place that knows the ABI external controllers see.
//!
//! Two `#[repr(C)]` samples travel over iceoryx2 publish-subscribe services, each followed
//! by a wake-up on an event service:
//!
//! | service | payload | who publishes | who listens |
//! |---|---|---|---|
//! | `armhil/<prefix>/state` | [`StateSample`] | the plant (at most one) | controllers |
//! | `armhil/<prefix>/state_ready` | event id 1 | the plant | controllers |
//! | `armhil/<prefix>/torque` | [`TorqueSample`] | the controller (at most one) | the plant |
//! | `armhil/<prefix>/torque_ready` | event id 1 | the controller | the plant |
//!
//! The type names carry the ABI version (`armhil.StateSample.v1`): a peer built for another
//! version, or with another layout, fails to open the service with a type mismatch instead
//! of reading garbage. The joint count is fixed by the ABI: a 7-joint arm needs ABI v2 with
//! `[f64; 7]` arrays (or a `joints` count and arrays of the largest supported size) and new
//! type names; v1 peers would then be refused, not misread.

use iceoryx2::prelude::ZeroCopySend;

/// Version of this wire layout; part of every type name.
pub const ABI_VERSION: u32 = 1;
/// Joints carried by ABI v1.
pub const JOINTS: usize = 6;

/// iceoryx2 type name of [`StateSample`].
pub const STATE_TYPE_NAME: &str = "armhil.StateSample.v1";
/// iceoryx2 type name of [`TorqueSample`].
pub const TORQUE_TYPE_NAME: &str = "armhil.TorqueSample.v1";

/// Plant status bits in [`StateSample::flags`].
pub mod plant_flags {
    /// The plant is stepping (realtime or lockstep).
    pub const RUNNING: u32 = 1;
    /// Too many consecutive missed deadlines: the plant holds position and ignores torques.
    pub const FAULTED: u32 = 2;
    /// The last sample of the run: controllers should exit.
    pub const STOPPING: u32 = 4;
    /// Lockstep mode: the plant waits for every torque, there is no deadline.
    pub const LOCKSTEP: u32 = 8;
    /// Before the run: "is a controller there?". Answer with any torque of the same seq,
    /// [`super::HANDSHAKE_SEQ`] (it is not applied); the run then starts from seq 0.
    pub const HANDSHAKE: u32 = 16;
}

/// The seq of the plant's handshake states: no period has it, so a late answer to a
/// handshake can never be taken for the answer to a state of the run (the plant drops such
/// answers without counting them).
pub const HANDSHAKE_SEQ: u64 = u64::MAX;

/// One plant state, published at the start of each control period.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("armhil.StateSample.v1")]
pub struct StateSample {
    /// [`ABI_VERSION`].
    pub abi_version: u32,
    /// [`plant_flags`] bits.
    pub flags: u32,
    /// Period index k, from 0.
    pub seq: u64,
    /// Simulated time `k * period`, s.
    pub sim_time_s: f64,
    /// CLOCK_MONOTONIC at publication, ns.
    pub publish_time_ns: u64,
    /// Measured joint positions, rad.
    pub q: [f64; JOINTS],
    /// Measured joint velocities, rad/s.
    pub qd: [f64; JOINTS],
}

/// One torque command, the answer to the state with the same `seq`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("armhil.TorqueSample.v1")]
pub struct TorqueSample {
    /// [`ABI_VERSION`].
    pub abi_version: u32,
    /// The run token (0: none; see docs/wire.md): set by the sending endpoint.
    pub flags: u32,
    /// `seq` of the state this torque answers.
    pub seq: u64,
    /// CLOCK_MONOTONIC at publication, ns.
    pub publish_time_ns: u64,
    /// Time the controller spent computing, ns.
    pub compute_time_ns: u64,
    /// Joint torques to hold over the period, N m.
    pub tau: [f64; JOINTS],
}

impl StateSample {
    /// `Err` with a message naming both versions when the plant speaks another wire ABI
    /// (`side`: who is asking, e.g. "this controller").
    pub fn check_abi(&self, side: &'static str) -> Result<(), AbiMismatch> {
        if self.abi_version == ABI_VERSION {
            Ok(())
        } else {
            Err(AbiMismatch {
                plant: self.abi_version,
                side,
            })
        }
    }
}

/// A state sample of another wire ABI than this side's ([`ABI_VERSION`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
#[error("the plant speaks wire ABI {plant} but {side} speaks {ABI_VERSION}")]
pub struct AbiMismatch {
    /// The plant's `abi_version`.
    pub plant: u32,
    /// Who noticed ("this controller", "this library").
    pub side: &'static str,
}

impl TorqueSample {
    /// The answer to state `seq`: `tau` (N m) held over its period, computed in
    /// `compute_time_ns`. The endpoint sets the publish time and the run token.
    pub fn answer(seq: u64, tau: [f64; JOINTS], compute_time_ns: u64) -> Self {
        TorqueSample {
            abi_version: ABI_VERSION,
            flags: 0,
            seq,
            publish_time_ns: 0,
            compute_time_ns,
            tau,
        }
    }
}

/// The settings every peer must use when it opens or creates the services (whoever creates a
/// service fixes them; a peer asking for more is refused by iceoryx2).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ServiceSettings {
    /// Samples a subscriber keeps before the oldest is overwritten.
    pub subscriber_buffer: usize,
    /// Late joiners get no old samples.
    pub history: usize,
    /// State publishers: one plant per prefix.
    pub max_state_publishers: usize,
    /// Torque publishers: one controller per prefix.
    pub max_torque_publishers: usize,
    /// Subscribers per sample service (controller, monitors, tools).
    pub max_subscribers: usize,
    /// Notifiers and listeners per event service.
    pub max_event_ports: usize,
    /// Nodes per service.
    pub max_nodes: usize,
}

/// The one settings spec (docs/wire.md and include/armhil.h mirror it).
pub const SETTINGS: ServiceSettings = ServiceSettings {
    subscriber_buffer: 4,
    history: 0,
    max_state_publishers: 1,
    max_torque_publishers: 1,
    max_subscribers: 4,
    max_event_ports: 4,
    max_nodes: 8,
};

/// Event id of "a new sample is there".
pub const EVENT_SAMPLE_READY: usize = 1;
/// Event id a listener receives when a notifier's process died (after cleanup).
pub const EVENT_PEER_DEAD: usize = 2;

/// Service names under a prefix.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct ServiceNames {
    pub state: String,
    pub state_ready: String,
    pub torque: String,
    pub torque_ready: String,
}

/// Characters allowed in a prefix (it becomes part of file names under /dev/shm).
pub fn validate_prefix(prefix: &str) -> Result<(), String> {
    if prefix.is_empty() || prefix.len() > 64 {
        return Err(format!(
            "service prefix {prefix:?} must have 1 to 64 characters"
        ));
    }
    if !prefix
        .chars()
        .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    {
        return Err(format!(
            "service prefix {prefix:?} may contain only letters, digits, '_' and '-'"
        ));
    }
    Ok(())
}

impl ServiceNames {
    pub fn new(prefix: &str) -> Self {
        ServiceNames {
            state: format!("armhil/{prefix}/state"),
            state_ready: format!("armhil/{prefix}/state_ready"),
            torque: format!("armhil/{prefix}/torque"),
            torque_ready: format!("armhil/{prefix}/torque_ready"),
        }
    }
}

/// Node names, so that liveness checks can tell plant and controller apart.
pub fn plant_node_name(prefix: &str) -> String {
    format!("armhil-plant.{prefix}")
}

pub fn controller_node_name(prefix: &str) -> String {
    format!("armhil-controller.{prefix}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn layout_is_the_documented_abi() {
        assert_eq!(core::mem::size_of::<StateSample>(), 128);
        assert_eq!(core::mem::align_of::<StateSample>(), 8);
        assert_eq!(core::mem::size_of::<TorqueSample>(), 80);
        assert_eq!(core::mem::offset_of!(StateSample, q), 32);
        assert_eq!(core::mem::offset_of!(StateSample, qd), 80);
        assert_eq!(core::mem::offset_of!(TorqueSample, tau), 32);
        assert_eq!(
            unsafe { <StateSample as iceoryx2::prelude::ZeroCopySend>::type_name() },
            STATE_TYPE_NAME
        );
        assert_eq!(
            unsafe { <TorqueSample as iceoryx2::prelude::ZeroCopySend>::type_name() },
            TORQUE_TYPE_NAME
        );
    }

    #[test]
    fn prefixes_are_checked() {
        assert!(validate_prefix("test_1-a").is_ok());
        assert!(validate_prefix("").is_err());
        assert!(validate_prefix("a/b").is_err());
        assert!(validate_prefix(&"x".repeat(65)).is_err());
    }
}
