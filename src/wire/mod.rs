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
//! The type names carry the ABI version (`armhil.StateSample.v2`): a peer built for another
//! version, or with another layout, fails to open the service with a type mismatch instead
//! of reading garbage. ABI v2 carries 1 to [`MAX_JOINTS`] joints: arrays of that size and a
//! `joints` count, fixed per run by the plant's arm. A controller for another count is
//! refused at the handshake, with both counts in the message.

use iceoryx2::prelude::ZeroCopySend;

/// Version of this wire layout; part of every type name.
pub const ABI_VERSION: u32 = 2;
/// The most joints a sample carries; `joints` says how many of the array's entries count.
pub const MAX_JOINTS: usize = 16;

/// iceoryx2 type name of [`StateSample`].
pub const STATE_TYPE_NAME: &str = "armhil.StateSample.v2";
/// iceoryx2 type name of [`TorqueSample`].
pub const TORQUE_TYPE_NAME: &str = "armhil.TorqueSample.v2";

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

/// One plant state, published at the start of each control period (296 bytes; offsets in
/// docs/wire.md).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("armhil.StateSample.v2")]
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
    /// Joints of the plant's arm, 1 to [`MAX_JOINTS`]: the entries of `q` and `qd` that count.
    pub joints: u32,
    /// Zero.
    pub reserved: u32,
    /// Measured joint positions, rad (entries past `joints` are zero).
    pub q: [f64; MAX_JOINTS],
    /// Measured joint velocities, rad/s (entries past `joints` are zero).
    pub qd: [f64; MAX_JOINTS],
}

/// One torque command, the answer to the state with the same `seq` (168 bytes).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("armhil.TorqueSample.v2")]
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
    /// Joints the torque is for: the plant's count, or it is not applied.
    pub joints: u32,
    /// 0 from a controller. A bridge that relays the torque to the plant's host (armhil-bridge)
    /// puts here the time from its forwarding the state to its receiving this torque, µs
    /// (saturated at `u32::MAX`): the network's and the remote side's part of the round trip.
    pub bridge_wait_us: u32,
    /// Joint torques to hold over the period, N m (entries past `joints` are zero).
    pub tau: [f64; MAX_JOINTS],
}

/// `values` in a zero-filled wire array (at most [`MAX_JOINTS`] are taken).
fn wire_array(values: &[f64]) -> [f64; MAX_JOINTS] {
    let mut out = [0.0; MAX_JOINTS];
    let n = values.len().min(MAX_JOINTS);
    out[..n].copy_from_slice(&values[..n]);
    out
}

impl StateSample {
    /// State `seq` at `sim_time_s` (s): positions `q` (rad) and velocities `qd` (rad/s) of
    /// `q.len()` joints. The endpoint sets the publish time.
    pub fn new(seq: u64, sim_time_s: f64, q: &[f64], qd: &[f64], flags: u32) -> Self {
        StateSample {
            abi_version: ABI_VERSION,
            flags,
            seq,
            sim_time_s,
            publish_time_ns: 0,
            joints: q.len().min(MAX_JOINTS) as u32,
            reserved: 0,
            q: wire_array(q),
            qd: wire_array(qd),
        }
    }

    /// The joint count, clamped to the array size (a bad sample never indexes past it).
    pub fn joint_count(&self) -> usize {
        (self.joints as usize).min(MAX_JOINTS)
    }

    /// The positions that count, rad.
    pub fn positions(&self) -> &[f64] {
        &self.q[..self.joint_count()]
    }

    /// The velocities that count, rad/s.
    pub fn velocities(&self) -> &[f64] {
        &self.qd[..self.joint_count()]
    }

    /// `Err` naming both sides' values when the plant speaks another wire ABI, or (with
    /// `joints`) has another joint count (`side`: who is asking, e.g. "this controller").
    pub fn check(&self, side: &'static str, joints: Option<usize>) -> Result<(), WireMismatch> {
        if self.abi_version != ABI_VERSION {
            return Err(WireMismatch::Abi {
                plant: self.abi_version,
                side,
            });
        }
        match joints {
            Some(n) if n != self.joints as usize => Err(WireMismatch::Joints {
                plant: self.joints,
                controller: n,
                side,
            }),
            _ => Ok(()),
        }
    }
}

/// A peer that does not fit this side: another wire ABI, or another joint count.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WireMismatch {
    #[error("the plant speaks wire ABI {plant} but {side} speaks {ABI_VERSION}")]
    Abi {
        /// The plant's `abi_version`.
        plant: u32,
        /// Who noticed ("this controller", "this library").
        side: &'static str,
    },
    #[error("the plant's arm has {plant} joints but {side} is for {controller} joints: run a scenario (or model) of the same arm on both sides")]
    Joints {
        plant: u32,
        controller: usize,
        side: &'static str,
    },
}

impl TorqueSample {
    /// The answer to state `seq`: `tau` (N m, one per joint) held over its period, computed
    /// in `compute_time_ns`. The endpoint sets the publish time and the run token.
    pub fn answer(seq: u64, tau: &[f64], compute_time_ns: u64) -> Self {
        TorqueSample {
            abi_version: ABI_VERSION,
            flags: 0,
            seq,
            publish_time_ns: 0,
            compute_time_ns,
            joints: tau.len().min(MAX_JOINTS) as u32,
            bridge_wait_us: 0,
            tau: wire_array(tau),
        }
    }

    /// The torques that count, N m.
    pub fn torques(&self) -> &[f64] {
        &self.tau[..(self.joints as usize).min(MAX_JOINTS)]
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
        use core::mem::{align_of, offset_of, size_of};
        assert_eq!(size_of::<StateSample>(), 296);
        assert_eq!(align_of::<StateSample>(), 8);
        assert_eq!(offset_of!(StateSample, publish_time_ns), 24);
        assert_eq!(offset_of!(StateSample, joints), 32);
        assert_eq!(offset_of!(StateSample, q), 40);
        assert_eq!(offset_of!(StateSample, qd), 168);
        assert_eq!(size_of::<TorqueSample>(), 168);
        assert_eq!(offset_of!(TorqueSample, compute_time_ns), 24);
        assert_eq!(offset_of!(TorqueSample, joints), 32);
        assert_eq!(offset_of!(TorqueSample, tau), 40);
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
    fn samples_carry_their_joint_count_and_a_mismatch_names_both() {
        let s = StateSample::new(3, 0.003, &[1.0; 7], &[2.0; 7], 0);
        assert_eq!(s.joints, 7);
        assert_eq!(s.positions(), &[1.0; 7]);
        assert_eq!(s.q[7], 0.0);
        assert!(s.check("this controller", Some(7)).is_ok());
        let e = s.check("this controller", Some(6)).unwrap_err().to_string();
        assert!(e.contains("7 joints") && e.contains("6 joints"), "{e}");
        let t = TorqueSample::answer(3, &[0.5; 6], 10);
        assert_eq!(t.torques(), &[0.5; 6]);
        let bad = TorqueSample { joints: 99, ..t };
        assert_eq!(
            bad.torques().len(),
            MAX_JOINTS,
            "a bad count never reads past the array"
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
