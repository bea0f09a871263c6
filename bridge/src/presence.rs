//! Liveness across the bridge (docs/wire.md, rule 8).
//!
//! Each bridge watches the node of its local peer (`armhil-plant.<prefix>` on the plant's
//! host, `armhil-controller.<prefix>` on the controller's) and tells the far bridge every
//! 100 ms; the far bridge holds a node of that name in its domain while the peer is alive and
//! drops it when the peer is dead or gone, so the local liveness checks see the far peer. When
//! the link is down, the last word stands: the far peer counts as alive (busy), the run
//! faults and brakes on missed deadlines as it would for a stalled local controller, and goes
//! on when the link comes back.

use std::time::{Duration, Instant};

use armhil::timing::stop_requested;
use armhil::transport::{hold_presence, peer_process, PeerState, Presence};
use armhil::wire::ABI_VERSION;
use zenoh::Wait;

use crate::link::{self, SampleQueue};

/// How often the local peer is looked up and told.
const PERIOD: Duration = Duration::from_millis(100);
/// How long a running process stands in for its node between two scans of the node list
/// (0.2 to 2.5 ms and thousands of allocations each: every node's details are read).
const SCAN_PERIOD: Duration = Duration::from_secs(1);

/// A presence message: the sender's wire ABI (u32, little-endian) and whether its peer is
/// alive (1) or not (0).
fn message(alive: bool) -> [u8; 5] {
    let abi = ABI_VERSION.to_le_bytes();
    [abi[0], abi[1], abi[2], abi[3], u8::from(alive)]
}

/// (the far bridge's ABI, whether its peer is alive), from a presence message.
fn parse(bytes: &[u8]) -> Option<(u32, bool)> {
    let abi = u32::from_le_bytes(bytes.get(..4)?.try_into().ok()?);
    Some((abi, *bytes.get(4)? == 1))
}

/// A process, told apart from a later one that reuses its id by its start time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct ProcessIdentity {
    pid: u32,
    /// Field 22 of `/proc/<pid>/stat`: clock ticks after boot.
    start_ticks: u64,
}

impl ProcessIdentity {
    /// The process `pid` as it is now, if it exists and has not exited (a zombie, `Z`, or a
    /// dead task, `X`, has).
    fn of(pid: u32) -> Option<Self> {
        let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).ok()?;
        // The command name, field 2, is in parentheses and may hold spaces or parentheses.
        let mut fields = stat.get(stat.rfind(')')? + 2..)?.split(' ');
        let state = fields.next()?;
        let start_ticks = fields.nth(18)?.parse().ok()?;
        (state != "Z" && state != "X").then_some(Self { pid, start_ticks })
    }

    /// Whether this process still runs.
    fn runs(&self) -> bool {
        Self::of(self.pid) == Some(*self)
    }
}

/// The local peer's liveness: a scan of the node list finds its node; while the node's
/// process runs, that stands for the node, with a scan again after [`SCAN_PERIOD`] (a peer
/// that dropped its node and lives on is seen gone then). Every check of a peer not alive
/// scans.
struct LocalPeer {
    process: Option<ProcessIdentity>,
    scanned: Instant,
}

impl LocalPeer {
    fn new() -> Self {
        Self {
            process: None,
            scanned: Instant::now(),
        }
    }

    fn alive(&mut self, domain: &str, name: &str) -> bool {
        if let Some(process) = self.process {
            if self.scanned.elapsed() < SCAN_PERIOD && process.runs() {
                return true;
            }
        }
        let (state, pid) = peer_process(domain, name);
        self.scanned = Instant::now();
        self.process = pid
            .filter(|_| state == PeerState::Alive)
            .and_then(ProcessIdentity::of);
        state == PeerState::Alive
    }
}

/// What one side watches and mirrors.
pub struct Roles {
    pub domain: String,
    /// The local peer's node name, watched.
    pub local_peer: String,
    /// The far peer's node name, held while it is alive.
    pub far_peer: String,
}

/// Runs until a stop is requested: watches the local peer and tells `publisher`, mirrors
/// what `queue` says of the far one. Prints each change. Runs under SCHED_OTHER: a scan of
/// the node list takes 0.2 to 2.5 ms, and under the bridge's SCHED_FIFO it would hold off
/// the sample pump on the same core (same priority, no time slices) for that long, ten
/// times a second: a late answer each time.
pub fn run(roles: &Roles, publisher: &zenoh::pubsub::Publisher<'static>, queue: &SampleQueue) {
    if let Err(e) = armhil::timing::leave_fifo() {
        eprintln!(
            "armhil-bridge: warning: the presence thread stays at the bridge's priority: {e}"
        );
    }
    let mut mirror: Option<Presence> = None;
    let mut local_peer = LocalPeer::new();
    let mut local_alive = None;
    let mut abi_warned = false;
    let mut last_sent = Instant::now() - PERIOD;
    while !stop_requested() {
        if last_sent.elapsed() >= PERIOD {
            let alive = local_peer.alive(&roles.domain, &roles.local_peer);
            if local_alive != Some(alive) {
                let word = if alive { "up" } else { "not running" };
                eprintln!("armhil-bridge: local {} is {word}", roles.local_peer);
                local_alive = Some(alive);
            }
            let _ = publisher.put(message(alive).as_slice()).wait();
            last_sent = Instant::now();
        }
        let Some(sample) = link::next(queue, PERIOD / 4) else {
            continue;
        };
        match parse(&sample.payload().to_bytes()) {
            Some((abi, _)) if abi != ABI_VERSION => {
                if !abi_warned {
                    eprintln!("armhil-bridge: the far bridge speaks armhil wire ABI {abi}, this one {ABI_VERSION}: no sample passes between them; run bridges of the same armhil version");
                    abi_warned = true;
                }
            }
            Some((_, true)) if mirror.is_none() => {
                match hold_presence(&roles.domain, &roles.far_peer) {
                    Ok(node) => {
                        eprintln!("armhil-bridge: far {} is up", roles.far_peer);
                        mirror = Some(node);
                    }
                    Err(e) => eprintln!("armhil-bridge: cannot mirror {}: {e}", roles.far_peer),
                }
            }
            Some((_, false)) if mirror.is_some() => {
                eprintln!("armhil-bridge: far {} has stopped", roles.far_peer);
                mirror = None;
            }
            Some(_) => {}
            None => eprintln!("armhil-bridge: a malformed presence message was ignored"),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presence_messages_carry_the_abi_and_the_state() {
        assert_eq!(parse(&message(true)), Some((ABI_VERSION, true)));
        assert_eq!(parse(&message(false)), Some((ABI_VERSION, false)));
        assert_eq!(parse(&[1, 0, 0, 0, 1]), Some((1, true)));
        assert_eq!(parse(&[2, 0, 0]), None);
    }

    #[test]
    fn a_process_runs_until_it_exits_even_unreaped() {
        let me = ProcessIdentity::of(std::process::id()).expect("this process");
        assert!(me.runs());
        let same_id_later = ProcessIdentity {
            start_ticks: me.start_ticks + 1,
            ..me
        };
        assert!(!same_id_later.runs(), "another process under the same id");
        let mut child = std::process::Command::new("sleep")
            .arg("30")
            .spawn()
            .unwrap();
        let identity = ProcessIdentity::of(child.id()).expect("the child");
        assert!(identity.runs());
        // SAFETY: signalling our own child.
        unsafe { libc::kill(child.id() as i32, libc::SIGKILL) };
        let gone = Instant::now();
        while identity.runs() {
            assert!(
                gone.elapsed() < Duration::from_secs(10),
                "a killed child still runs"
            );
            std::thread::sleep(Duration::from_millis(1));
        }
        assert!(
            ProcessIdentity::of(child.id()).is_none(),
            "a zombie counts as exited"
        );
        child.wait().unwrap();
        assert!(!identity.runs());
    }
}
