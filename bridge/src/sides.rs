//! What each side of a bridge runs: Zenoh's callback publishes the far side's samples into the
//! local domain the moment they arrive, and a thread of its own sleeps on the local peer's
//! event and puts the local samples on Zenoh.
//!
//! The plant side stands in for the controller: states out, torques in (it stamps each torque
//! with the wait it measured, `bridge_wait_us`). The controller side stands in for the plant:
//! states in, torques out (it measures the local part of the round trip for its summary).

use std::sync::{mpsc, Arc, Mutex};
use std::thread::JoinHandle;

use armhil::transport::{self, TransportSetupError};
use armhil::wire::{StateSample, TorqueSample};
use hdrhistogram::Histogram;

use crate::link::{self, Keys};
use crate::pump::{self, Counters, StateTimes};

/// What both directions share: counters, when each state passed, the waits measured.
#[derive(Clone)]
pub struct Shared {
    pub out: Arc<Counters>,
    pub inbound: Arc<Counters>,
    pub times: Arc<StateTimes>,
    pub waits: Arc<Mutex<Histogram<u64>>>,
}

impl Shared {
    pub fn new() -> Self {
        Shared {
            out: Arc::default(),
            inbound: Arc::default(),
            times: Arc::default(),
            waits: Arc::new(Mutex::new(crate::summary::histogram())),
        }
    }

    /// The wait for the answer to state `seq`, ns, recorded; None when the state is no longer
    /// in the ring (or never passed here).
    fn record_wait(&self, seq: u64, now_ns: u64) -> Option<u64> {
        let wait_ns = self.times.since(seq, now_ns)?;
        if let Ok(mut h) = self.waits.lock() {
            let _ = h.record(wait_ns.max(1));
        }
        Some(wait_ns)
    }
}

/// The running pumps of a side (the callback lives as long as its subscriber).
pub struct Pumps {
    _incoming: zenoh::pubsub::Subscriber<()>,
    pub outgoing: JoinHandle<()>,
}

/// Where a side's ports live.
pub struct Place<'a> {
    pub session: &'a zenoh::Session,
    pub keys: &'a Keys,
    pub domain: &'a str,
    pub prefix: &'a str,
}

/// Node names of the bridge's own ports (not the peers' names: those are mirrored).
fn node_name(prefix: &str, direction: &str) -> String {
    format!("armhil-bridge.{prefix}.{direction}")
}

/// Raises the calling pump one SCHED_FIFO priority above the bridge's other threads (Zenoh's).
/// A pump is woken by its local peer (the plant's state, the controller's torque) on the
/// peer's core; at the bridge's own priority it would wait there behind Zenoh's receive
/// threads finishing the previous sample (their tails after the callback, a woken sibling
/// worker): 8 to 14 µs at the median on this project's machine, 2 to 4 µs above them
/// (docs/remote-controllers.md). Under SCHED_OTHER (`--no-rt`, or no permission) it stays.
fn run_above_zenoh() {
    if let Err(e) = armhil::timing::raise_fifo_by_one() {
        let name = std::thread::current().name().unwrap_or("pump").to_string();
        eprintln!(
            "armhil-bridge: warning: the {name} thread stays at the priority of Zenoh's threads: {e}"
        );
    }
}

/// Starts the thread that opens the inbound ports with `open` (iceoryx2's ipc ports stay on
/// the thread that made them) and runs `body`; returns once the ports are open.
fn spawn_outgoing<P: 'static>(
    name: &str,
    open: impl FnOnce() -> Result<P, TransportSetupError> + Send + 'static,
    body: impl FnOnce(P) + Send + 'static,
) -> Result<JoinHandle<()>, String> {
    let (ready_tx, ready_rx) = mpsc::channel();
    let thread = std::thread::Builder::new()
        .name(name.to_string())
        .spawn(move || match open() {
            Ok(ports) => {
                run_above_zenoh();
                let _ = ready_tx.send(Ok(()));
                body(ports);
            }
            Err(e) => {
                let _ = ready_tx.send(Err(e.to_string()));
            }
        })
        .map_err(|e| format!("cannot start the {name} thread: {e}"))?;
    match ready_rx.recv() {
        Ok(Ok(())) => Ok(thread),
        Ok(Err(e)) => Err(e),
        Err(_) => Err(format!("the {name} thread ended during setup")),
    }
}

/// The plant's host: states out to Zenoh, torques in from it.
pub fn plant_side(place: &Place, shared: &Shared) -> Result<Pumps, String> {
    let (domain, prefix) = (place.domain.to_string(), place.prefix.to_string());
    let outbound = transport::outbound_torques(&domain, &prefix, &node_name(&prefix, "in"))
        .map_err(|e| e.to_string())?;
    let mine = shared.clone();
    let incoming = pump::zenoh_to_local::<TorqueSample>(
        place.session,
        &place.keys.torque,
        outbound,
        shared.inbound.clone(),
        move |torque, now| {
            torque.publish_time_ns = now;
            // Ours to set: 0 when the state it answers did not pass here (none is taken from
            // the far side).
            torque.bridge_wait_us = mine.record_wait(torque.seq, now).map_or(0, |wait_ns| {
                (wait_ns / 1_000).clamp(1, u64::from(u32::MAX)) as u32
            });
        },
    )
    .map_err(|e| e.to_string())?;
    let publisher = link::sample_publisher(place.session, &place.keys.state).map_err(|e| e.0)?;
    let mine = shared.clone();
    let outgoing = spawn_outgoing(
        "states-out",
        move || transport::inbound_states(&domain, &prefix, &node_name(&prefix, "out")),
        move |inbound| {
            pump::local_to_zenoh::<StateSample>(&inbound, &publisher, &mine.out, |state, now| {
                mine.times.record(state.seq, now)
            })
        },
    )?;
    Ok(Pumps {
        _incoming: incoming,
        outgoing,
    })
}

/// The controller's host: states in from Zenoh, torques out to it.
pub fn controller_side(place: &Place, shared: &Shared) -> Result<Pumps, String> {
    let (domain, prefix) = (place.domain.to_string(), place.prefix.to_string());
    let outbound = transport::outbound_states(&domain, &prefix, &node_name(&prefix, "in"))
        .map_err(|e| e.to_string())?;
    let mine = shared.clone();
    let incoming = pump::zenoh_to_local::<StateSample>(
        place.session,
        &place.keys.state,
        outbound,
        shared.inbound.clone(),
        move |state, now| {
            state.publish_time_ns = now;
            mine.times.record(state.seq, now);
        },
    )
    .map_err(|e| e.to_string())?;
    let publisher = link::sample_publisher(place.session, &place.keys.torque).map_err(|e| e.0)?;
    let mine = shared.clone();
    let outgoing = spawn_outgoing(
        "torques-out",
        move || transport::inbound_torques(&domain, &prefix, &node_name(&prefix, "out")),
        move |inbound| {
            pump::local_to_zenoh::<TorqueSample>(&inbound, &publisher, &mine.out, |torque, now| {
                mine.record_wait(torque.seq, now);
            })
        },
    )?;
    Ok(Pumps {
        _incoming: incoming,
        outgoing,
    })
}
