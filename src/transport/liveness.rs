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
    peer_process(domain, name).0
}

/// The state of the node called `name` in `domain` (the best of several with that name)
/// and, when it is alive, the id of its process.
pub fn peer_process(domain: &str, name: &str) -> (PeerState, Option<u32>) {
    let Ok(config) = super::domain_config(domain) else {
        return (PeerState::Absent, None);
    };
    let mut found = (PeerState::Absent, None);
    let _ = Node::<ipc::Service>::list(&config, |node| {
        let (view, alive): (&dyn NodeView, bool) = match &node {
            NodeState::Alive(view) => (view, true),
            NodeState::Dead(view) => (view, false),
            _ => return CallbackProgression::Continue,
        };
        if view
            .details()
            .as_ref()
            .is_some_and(|d| d.name().as_str() == name)
        {
            if alive {
                let pid = view.id().pid::<ipc::Service>().ok();
                found = (
                    PeerState::Alive,
                    pid.and_then(|p| u32::try_from(p.value()).ok()),
                );
                return CallbackProgression::Stop;
            }
            found.0 = PeerState::Dead;
        }
        CallbackProgression::Continue
    });
    found
}

/// Who holds `prefix` in `domain`: the alive armhil nodes of the prefix, as
/// `name (pid N)`, and, when a service of the prefix exists without one, a line saying so
/// (a peer under another node name). Empty when the prefix is free.
pub fn prefix_holders(domain: &str, prefix: &str) -> Vec<String> {
    let Ok(config) = super::domain_config(domain) else {
        return Vec::new();
    };
    let names = [
        crate::wire::plant_node_name(prefix),
        crate::wire::controller_node_name(prefix),
    ];
    let mut holders = Vec::new();
    let _ = Node::<ipc::Service>::list(&config, |node| {
        if let NodeState::Alive(view) = &node {
            if let Some(d) = view.details() {
                if names.iter().any(|n| n == d.name().as_str()) {
                    let pid = view
                        .id()
                        .pid::<ipc::Service>()
                        .map_or_else(|_| "?".to_string(), |p| p.value().to_string());
                    holders.push(format!("{} (pid {pid})", d.name().as_str()));
                }
            }
        }
        CallbackProgression::Continue
    });
    if holders.is_empty() {
        let names = crate::wire::ServiceNames::new(prefix);
        for service in [&names.state, &names.torque] {
            let exists = ServiceName::new(service).is_ok_and(|name| {
                ipc::Service::does_exist(&name, &config, MessagingPattern::PublishSubscribe)
                    .unwrap_or(false)
            });
            if exists {
                holders.push(format!(
                    "service {service} (opened by a peer with another node name)"
                ));
                break;
            }
        }
    }
    holders
}

/// Cleans up every dead node's resources in `domain` and in its futex twin (each with its
/// own service type); returns how many were removed.
pub fn cleanup_dead_nodes(domain: &str) -> u64 {
    let (Ok(stock), Ok(futex)) = (
        super::domain_config(domain),
        super::futex_domain_config(domain),
    ) else {
        return 0;
    };
    cleanup_in::<ipc::Service>(&stock) + cleanup_in::<super::Futex>(&futex)
}

fn cleanup_in<S: Service>(config: &Config) -> u64 {
    let mut removed = 0;
    let _ = Node::<S>::list(config, |node| {
        if let NodeState::Dead(view) = node {
            if view.try_remove_stale_resources().is_ok() {
                removed += 1;
            }
        }
        CallbackProgression::Continue
    });
    removed
}
