//! Ports for a relay (armhil-bridge): one direction of the wire, taken and given as is.
//!
//! A relay stands in for the far peer: on the plant's host it subscribes to states and
//! publishes torques (the controller's ports), on the controller's host the reverse. Samples
//! pass unchanged but for what the relay owns (the publish time in its domain, and on the
//! plant's host the wait it measured); the plant and controllers check them as they would a
//! local peer's. Each direction has a node of its own, so that each lives on the thread that
//! uses it (iceoryx2's ipc ports stay on one thread).

use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::prelude::*;

use super::wakeup::{Bell, Ring};
use super::{
    publisher, subscriber, Futex, FutexThreadsafe, IpcPooled, IpcPooledThreadsafe, Services, Setup,
    TransportSetupError, WireError,
};
use crate::wire::{StateSample, TorqueSample};

/// Samples from the local peer: a subscriber and the bell its wake-ups arrive on.
pub struct Inbound<T: std::fmt::Debug + ZeroCopySend + 'static> {
    _nodes: (Node<IpcPooled>, Node<Futex>),
    subscriber: Subscriber<IpcPooled, T, ()>,
    bell: Bell,
}

/// Samples to the local peer: a publisher and the notifier that wakes the peer. Thread-safe
/// ([`IpcPooledThreadsafe`]: its own state behind a mutex of this process's, never shared
/// with the peer), so that Zenoh's receive thread publishes a sample the moment it arrives.
pub struct Outbound<T: std::fmt::Debug + ZeroCopySend + 'static> {
    _nodes: (Node<IpcPooledThreadsafe>, Node<FutexThreadsafe>),
    publisher: Publisher<IpcPooledThreadsafe, T, ()>,
    ring: Ring<IpcPooledThreadsafe, FutexThreadsafe>,
}

/// The plant's states, on the plant's host (woken as armhil's controllers are: futex).
pub fn inbound_states(
    domain: &str,
    prefix: &str,
    node_name: &str,
) -> Result<Inbound<StateSample>, TransportSetupError> {
    let sv = Services::<IpcPooled, Futex>::open(domain, prefix, node_name, Setup::Joins)?;
    let name = &sv.names.state_ready;
    Ok(Inbound {
        subscriber: subscriber(&sv.state, &sv.names.state)?,
        bell: Services::bell(None, Some((sv.state_ready_futex, name)))?,
        _nodes: (sv.node, sv.futex_node),
    })
}

/// The controller's torques, on the controller's host (woken as the plant is: futex, or stock
/// while a raw iceoryx2 controller's notifier is attached).
pub fn inbound_torques(
    domain: &str,
    prefix: &str,
    node_name: &str,
) -> Result<Inbound<TorqueSample>, TransportSetupError> {
    let sv = Services::<IpcPooled, Futex>::open(domain, prefix, node_name, Setup::Creates)?;
    let name = &sv.names.torque_ready;
    Ok(Inbound {
        subscriber: subscriber(&sv.torque, &sv.names.torque)?,
        bell: Services::bell(
            Some((sv.torque_ready, name)),
            Some((sv.torque_ready_futex, name)),
        )?,
        _nodes: (sv.node, sv.futex_node),
    })
}

/// Torques to the plant, on the plant's host: the prefix's one torque publisher (refused
/// when a local controller already holds it).
pub fn outbound_torques(
    domain: &str,
    prefix: &str,
    node_name: &str,
) -> Result<Outbound<TorqueSample>, TransportSetupError> {
    let sv = Services::<IpcPooledThreadsafe, FutexThreadsafe>::open(
        domain,
        prefix,
        node_name,
        Setup::Joins,
    )?;
    let taken = TransportSetupError::SecondController {
        prefix: prefix.to_string(),
    };
    Ok(Outbound {
        publisher: publisher(&sv.torque, &sv.names.torque, taken)?,
        ring: Services::ring(None, Some((&sv.torque_ready_futex, &sv.names.torque_ready)))?,
        _nodes: (sv.node, sv.futex_node),
    })
}

/// States to the controllers, on the controller's host: the prefix's one state publisher
/// (refused when a local plant already holds it).
pub fn outbound_states(
    domain: &str,
    prefix: &str,
    node_name: &str,
) -> Result<Outbound<StateSample>, TransportSetupError> {
    let sv = Services::<IpcPooledThreadsafe, FutexThreadsafe>::open(
        domain,
        prefix,
        node_name,
        Setup::Creates,
    )?;
    let taken = TransportSetupError::SecondPlant {
        prefix: prefix.to_string(),
    };
    let name = &sv.names.state_ready;
    Ok(Outbound {
        publisher: publisher(&sv.state, &sv.names.state, taken)?,
        ring: Services::ring(
            Some((&sv.state_ready, name)),
            Some((&sv.state_ready_futex, name)),
        )?,
        _nodes: (sv.node, sv.futex_node),
    })
}

impl<T: std::fmt::Debug + ZeroCopySend + Copy + 'static> Inbound<T> {
    /// Blocks until the peer signals (or `timeout_ns` passes, or a stop is requested by a
    /// signal); returns whether a peer-dead event arrived. Samples are then taken with
    /// [`Inbound::receive`].
    pub fn wait(&self, timeout_ns: u64) -> bool {
        self.bell.wait(timeout_ns)
    }

    /// The oldest sample not taken yet.
    #[inline]
    pub fn receive(&self) -> Option<T> {
        match self.subscriber.receive() {
            Ok(Some(sample)) => Some(*sample),
            _ => None,
        }
    }
}

impl<T: std::fmt::Debug + ZeroCopySend + 'static> Outbound<T> {
    /// Publishes `sample` unchanged (zero copy into the loaned sample) and wakes the peer.
    #[inline]
    pub fn publish(&self, sample: T) -> Result<(), WireError> {
        super::publish(&self.publisher, &self.ring, sample)
    }
}

/// A node that only carries a name: a relay holds `armhil-plant.<prefix>` or
/// `armhil-controller.<prefix>` while the far peer of that name is alive, so that the
/// liveness checks of the local side (docs/wire.md, rule 8) see the far peer.
pub struct Presence {
    _node: Node<IpcPooled>,
}

/// Holds a node called `name` in `domain` until the [`Presence`] is dropped.
pub fn hold_presence(domain: &str, name: &str) -> Result<Presence, TransportSetupError> {
    Ok(Presence {
        _node: super::node::<IpcPooled>(name, domain)?,
    })
}
