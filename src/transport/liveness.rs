//! Is the peer's process alive? (iceoryx2's node list: 0.2-2.5 ms, never on the 1 kHz path.)

use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

/// What the node list says about a named node.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum PeerState {
    Alive,
    /// Its process died without cleaning up.
    Dead,
    /// No such node (never started, or exited cleanly).
    Absent,
}

/// The state of the node called `name` in `domain` (the best of several with that name).
pub fn peer_state(domain: &str, name: &str) -> PeerState {
    let Ok(config) = super::domain_config(domain) else {
        return PeerState::Absent;
    };
    let mut state = PeerState::Absent;
    let _ = Node::<ipc::Service>::list(&config, |node| {
        let (details, alive) = match &node {
            NodeState::Alive(view) => (view.details().clone(), true),
            NodeState::Dead(view) => (view.details().clone(), false),
            _ => (None, false),
        };
        if details.is_some_and(|d| d.name().as_str() == name) {
            if alive {
                state = PeerState::Alive;
                return CallbackProgression::Stop;
            }
            state = PeerState::Dead;
        }
        CallbackProgression::Continue
    });
    state
}

/// Cleans up every dead node's resources in `domain`; returns how many were removed.
pub fn cleanup_dead_nodes(domain: &str) -> u64 {
    let Ok(config) = super::domain_config(domain) else {
        return 0;
    };
    let mut removed = 0;
    let _ = Node::<ipc::Service>::list(&config, |node| {
        if let NodeState::Dead(view) = node {
            if view.try_remove_stale_resources().is_ok() {
                removed += 1;
            }
        }
        CallbackProgression::Continue
    });
    removed
}
