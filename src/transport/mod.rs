//! iceoryx2 setup for both sides, the wait strategies and peer liveness.
//!
//! After publishing, a side notifies the peer's event service, and the peer waits as its
//! [`Waiting`] says: it sleeps until woken or until its deadline (µs resolution), on a futex
//! (armhil's peers) or on the stock listener's socket (raw iceoryx2 peers; see [`wakeup`]);
//! or it first spins on its subscriber for a short window (lockstep across two cores, where
//! the answer comes within microseconds); or, busy-polling, it spins until the deadline (for
//! a dedicated core).

mod alarm;
mod block_pool;
mod domain;
mod futex_event;
mod liveness;
mod pooled_arc;
mod pooled_rc;
mod relay;
mod service_types;
mod wakeup;

pub use domain::{
    domain_config, domain_from_env, domain_owner_if_not_us, restrict_domain_files, DEFAULT_DOMAIN,
    DOMAIN_ENV,
};
pub use futex_event::futex;
pub use liveness::{cleanup_dead_nodes, peer_process, peer_state, prefix_holders, PeerState};
pub use relay::{
    hold_presence, inbound_states, inbound_torques, outbound_states, outbound_torques, Inbound,
    Outbound, Presence,
};
pub use service_types::{Futex, FutexThreadsafe, IpcPooled, IpcPooledThreadsafe};
pub use wakeup::{futex_domain_config, Wakeup};
use wakeup::{Bell, FutexBell, Ring, StockBell};

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::port::publisher::Publisher;
use iceoryx2::port::publisher::PublisherCreateError;
use iceoryx2::port::subscriber::Subscriber;
use iceoryx2::port::{LoanError, SendError};
use iceoryx2::prelude::*;
use iceoryx2::service::builder::event::{EventOpenError, EventOpenOrCreateError};
use iceoryx2::service::builder::publish_subscribe::{
    PublishSubscribeOpenError, PublishSubscribeOpenOrCreateError,
};

use crate::timing::monotonic_ns;
use crate::wire::{self, ServiceNames, StateSample, TorqueSample, ABI_VERSION, SETTINGS};

/// Why the transport could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum TransportSetupError {
    /// The prefix is not a valid service-name part.
    #[error("{0}")]
    BadPrefix(String),
    /// iceoryx2 could not create the node.
    #[error("cannot create iceoryx2 node {name}: {reason}")]
    Node { name: String, reason: String },
    /// The domain belongs to another user (see docs/security.md).
    #[error("permission denied: the iceoryx2 domain {domain:?} belongs to user {owner} (uid {uid}), whose plant and controllers it serves; run as {owner}, or use a domain of your own (--domain or ARMHIL_DOMAIN)")]
    NotOurDomain {
        domain: String,
        owner: String,
        uid: u32,
    },
    /// A service exists with another payload type or size: a peer of another armhil wire
    /// version (or a foreign program) uses this prefix.
    #[error("service {service} exists with an incompatible payload (expected {expected}, {size} bytes): is a peer of another armhil wire version using this prefix? ({reason})")]
    IncompatibleWire {
        service: String,
        expected: &'static str,
        size: usize,
        reason: String,
    },
    /// A service exists with settings other than the wire's (a peer created it with another
    /// buffer size, history, port or node count).
    #[error("service {service} exists with other settings than the armhil wire's: {setting} (armhil asks for {ours}); whoever creates a service fixes its settings, so every peer must use the table \"Services\" of docs/wire.md")]
    SettingMismatch {
        service: String,
        setting: &'static str,
        ours: String,
    },
    /// A service could not be opened or created.
    #[error("cannot open or create service {service}: {reason}")]
    Service { service: String, reason: String },
    /// Another plant already publishes on this prefix.
    #[error(
        "another armhil-plant is already running on prefix {prefix:?} (only one plant per prefix)"
    )]
    SecondPlant { prefix: String },
    /// Another controller already publishes on this prefix.
    #[error("another controller is already connected on prefix {prefix:?} (only one controller per prefix)")]
    SecondController { prefix: String },
    /// A port could not be created.
    #[error("cannot create a port on {service}: {reason}")]
    Port { service: String, reason: String },
}

/// A node of service type `S` in `domain`: [`IpcPooled`] for the endpoints (one thread
/// each; `ipc` whose loans allocate nothing), [`IpcPooledThreadsafe`] where ports are
/// shared between threads (the bridge). Both use `ipc`'s shared memory and sockets: peers of
/// either type, and raw `ipc` peers, meet.
fn node<S: Service>(name: &str, domain: &str) -> Result<Node<S>, TransportSetupError> {
    let config = domain_config(domain).map_err(TransportSetupError::BadPrefix)?;
    node_with(name, domain, &config)
}

/// A node of a futex service type ([`Futex`], [`FutexThreadsafe`]) in `domain`'s futex twin.
fn futex_node<F: Service>(name: &str, domain: &str) -> Result<Node<F>, TransportSetupError> {
    let config = futex_domain_config(domain).map_err(TransportSetupError::BadPrefix)?;
    node_with(name, domain, &config)
}

fn node_with<S: Service>(
    name: &str,
    domain: &str,
    config: &Config,
) -> Result<Node<S>, TransportSetupError> {
    let err = |reason: String| TransportSetupError::Node {
        name: name.to_string(),
        reason,
    };
    set_log_level(LogLevel::Error);
    let node_name = NodeName::new(name).map_err(|e| err(format!("{e:?}")))?;
    let node = NodeBuilder::new()
        .name(&node_name)
        .config(config)
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<S>()
        .map_err(|e| match domain_owner_if_not_us(domain) {
            Some((owner, uid)) => TransportSetupError::NotOurDomain {
                domain: domain.to_string(),
                owner,
                uid,
            },
            None => err(format!("{e:?}")),
        })?;
    // No other local user may write the domain's node counter (docs/security.md).
    restrict_domain_files(domain);
    // Stale shared memory of a killed run goes first.
    let _ = node.try_cleanup_dead_nodes();
    Ok(node)
}

fn service_name(name: &str) -> Result<ServiceName, TransportSetupError> {
    ServiceName::new(name).map_err(|e| TransportSetupError::Service {
        service: name.to_string(),
        reason: format!("{e:?}"),
    })
}

fn pubsub_error<T>(
    service: &str,
    expected: &'static str,
    max_publishers: usize,
    e: PublishSubscribeOpenOrCreateError,
) -> TransportSetupError {
    use PublishSubscribeOpenError as Open;
    let mismatch = |setting: &'static str, ours: usize| TransportSetupError::SettingMismatch {
        service: service.to_string(),
        setting,
        ours: ours.to_string(),
    };
    match e {
        PublishSubscribeOpenOrCreateError::PublishSubscribeOpenError(open) => match open {
            Open::IncompatibleTypes => TransportSetupError::IncompatibleWire {
                service: service.to_string(),
                expected,
                size: std::mem::size_of::<T>(),
                reason: format!("{open:?}"),
            },
            Open::DoesNotSupportRequestedMinBufferSize => {
                mismatch("subscriber_max_buffer_size", SETTINGS.subscriber_buffer)
            }
            Open::DoesNotSupportRequestedMinHistorySize => {
                mismatch("history_size", SETTINGS.history)
            }
            Open::DoesNotSupportRequestedAmountOfPublishers => {
                mismatch("max_publishers", max_publishers)
            }
            Open::DoesNotSupportRequestedAmountOfSubscribers => {
                mismatch("max_subscribers", SETTINGS.max_subscribers)
            }
            Open::DoesNotSupportRequestedAmountOfNodes => mismatch("max_nodes", SETTINGS.max_nodes),
            other => TransportSetupError::Service {
                service: service.to_string(),
                reason: format!("PublishSubscribeOpenError::{other:?}"),
            },
        },
        other => TransportSetupError::Service {
            service: service.to_string(),
            reason: format!("{other:?}"),
        },
    }
}

fn event_error(service: &str, e: EventOpenOrCreateError) -> TransportSetupError {
    use EventOpenError as Open;
    let mismatch = |setting: &'static str, ours: String| TransportSetupError::SettingMismatch {
        service: service.to_string(),
        setting,
        ours,
    };
    match e {
        EventOpenOrCreateError::EventOpenError(open) => match open {
            Open::DoesNotSupportRequestedAmountOfNotifiers => {
                mismatch("max_notifiers", SETTINGS.max_event_ports.to_string())
            }
            Open::DoesNotSupportRequestedAmountOfListeners => {
                mismatch("max_listeners", SETTINGS.max_event_ports.to_string())
            }
            Open::DoesNotSupportRequestedMaxEventId => {
                mismatch("event_id_max_value", wire::EVENT_PEER_DEAD.to_string())
            }
            Open::DoesNotSupportRequestedAmountOfNodes => {
                mismatch("max_nodes", SETTINGS.max_nodes.to_string())
            }
            Open::IncompatibleNotifierDeadEvent => {
                mismatch("notifier_dead_event", wire::EVENT_PEER_DEAD.to_string())
            }
            Open::IncompatibleNotifierCreatedEvent | Open::IncompatibleNotifierDroppedEvent => {
                mismatch("notifier created/dropped events", "disabled".to_string())
            }
            other => TransportSetupError::Service {
                service: service.to_string(),
                reason: format!("EventOpenError::{other:?}"),
            },
        },
        other => TransportSetupError::Service {
            service: service.to_string(),
            reason: format!("{other:?}"),
        },
    }
}

type PubSub<S, T> = iceoryx2::service::port_factory::publish_subscribe::PortFactory<S, T, ()>;
type EventService<S> = iceoryx2::service::port_factory::event::PortFactory<S>;

/// A publish-subscribe service of the wire with the one settings spec.
fn pubsub_service<S: Service, T: std::fmt::Debug + ZeroCopySend>(
    node: &Node<S>,
    name: &str,
    type_name: &'static str,
    max_publishers: usize,
) -> Result<PubSub<S, T>, TransportSetupError> {
    node.service_builder(&service_name(name)?)
        .publish_subscribe::<T>()
        .subscriber_max_buffer_size(SETTINGS.subscriber_buffer)
        .history_size(SETTINGS.history)
        .max_publishers(max_publishers)
        .max_subscribers(SETTINGS.max_subscribers)
        .max_nodes(SETTINGS.max_nodes)
        .open_or_create()
        .map_err(|e| pubsub_error::<T>(name, type_name, max_publishers, e))
}

fn event_service<S: Service>(
    node: &Node<S>,
    name: &str,
) -> Result<EventService<S>, TransportSetupError> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_notifiers(SETTINGS.max_event_ports)
        .max_listeners(SETTINGS.max_event_ports)
        .max_nodes(SETTINGS.max_nodes)
        .event_id_max_value(wire::EVENT_PEER_DEAD)
        .notifier_dead_event(EventId::new(wire::EVENT_PEER_DEAD))
        .disable_notifier_created_event()
        .disable_notifier_dropped_event()
        .open_or_create()
        .map_err(|e| event_error(name, e))
}

fn port_error(service: &str, e: impl std::fmt::Debug) -> TransportSetupError {
    TransportSetupError::Port {
        service: service.to_string(),
        reason: format!("{e:?}"),
    }
}

/// The listener's socket, for `ppoll` (see [`wakeup::Bell::wait`]).
fn listener_fd(listener: &Listener<IpcPooled>) -> i32 {
    use iceoryx2::prelude::FileDescriptorBased;
    // SAFETY: the descriptor lives as long as the listener, which its endpoint owns.
    unsafe { listener.file_descriptor().native_handle() }
}

/// How a side waits for its peer's next sample.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Waiting {
    /// Sleep on the peer's event at once.
    Sleep,
    /// Spin on the subscriber for up to `window_ns` nanoseconds, then sleep on the event: an
    /// answer within the window costs no wake-up (a cross-core wake-up is several µs here),
    /// a later one costs the window's CPU time and then the wake-up. For two sides on two
    /// cores only: on one core the spin would keep the peer off it.
    SpinThenSleep { window_ns: u64 },
    /// Yield the core (`sched_yield`) between looks at the subscriber for up to `window_ns`
    /// nanoseconds, then sleep on the event. For two sides on one core at one SCHED_FIFO
    /// priority: each yield hands the core to the peer, which is runnable because it yields
    /// too, so a turn costs one `sched_yield` and a context switch instead of a futex wake-up
    /// and a futex wait (the notifier's futex word says nobody sleeps). A peer of a lower
    /// priority on the same core would not run until the window ends.
    YieldThenSleep { window_ns: u64 },
    /// Spin until the sample or the deadline (busy-polling: a dedicated core).
    Spin,
}

/// Waits on `bell` (spinning or yielding first, as `waiting` says) until `done()` or the
/// absolute time `deadline_ns`; returns whether `done()` held and whether a peer-dead event
/// arrived.
fn wait_until<F: FnMut() -> bool>(
    bell: &Bell,
    deadline_ns: u64,
    waiting: Waiting,
    mut done: F,
) -> (bool, bool) {
    let mut peer_dead = false;
    let (poll_until, yields) = match waiting {
        Waiting::Sleep => (0, false),
        Waiting::SpinThenSleep { window_ns } => (monotonic_ns().saturating_add(window_ns), false),
        Waiting::YieldThenSleep { window_ns } => (monotonic_ns().saturating_add(window_ns), true),
        Waiting::Spin => (u64::MAX, false),
    };
    loop {
        if done() {
            return (true, peer_dead);
        }
        let now = monotonic_ns();
        if now >= deadline_ns || crate::timing::stop_requested() {
            return (false, peer_dead);
        }
        if now < poll_until {
            if yields {
                std::thread::yield_now();
            } else {
                std::hint::spin_loop();
            }
            continue;
        }
        peer_dead |= bell.wait(deadline_ns - now);
    }
}

/// Who sets up a prefix's services when plant and controller start at the same moment.
///
/// iceoryx2 0.10 makes a side that finds a service half created (by the other side, at the
/// same moment) sleep its fixed 25 ms tick (`IO_TICK_TIME`) before it looks again; when
/// `armhil run` starts both sides at once, that happened in about half the runs. So one side
/// creates and the other waits, polling every [`JOIN_POLL`], until the creator's services are
/// complete, and only then opens them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Setup {
    /// The plant, or the relay that stands in for it: opens or creates at once.
    Creates,
    /// A controller, or the relay that stands in for one: waits up to [`JOIN_WAIT`] for the
    /// services of a creator that is setting them up, then opens them (or creates them, if no
    /// creator came: the plant may start later).
    Joins,
}

/// How long a joining side waits for a creator's services before it creates them itself.
const JOIN_WAIT: std::time::Duration = std::time::Duration::from_millis(200);
/// How often a joining side looks whether the creator's services are complete.
const JOIN_POLL: std::time::Duration = std::time::Duration::from_micros(500);

/// Waits until the event service `name` (the last one a creator sets up, see
/// [`Services::open`]) is complete, its static and dynamic configs both there, for at most
/// `limit`, or until a stop is requested. A look never blocks: iceoryx2's `details` reports
/// a half-created service as absent. Whatever it finds, the caller then opens or creates.
fn wait_for_creator<S: Service>(node: &Node<S>, name: &str, limit: std::time::Duration) {
    let Ok(service) = ServiceName::new(name) else {
        return; // the caller's open names the bad name
    };
    let start = std::time::Instant::now();
    loop {
        let complete = matches!(
            S::details(&service, node.config(), MessagingPattern::Event),
            Ok(Some(details)) if details.dynamic_details.is_some()
        );
        if complete || start.elapsed() >= limit || crate::timing::stop_requested() {
            return;
        }
        std::thread::sleep(JOIN_POLL);
    }
}

/// The services of a prefix, opened (or created) with the one settings spec: samples and stock
/// wake-ups (service type `S`) in the domain, futex wake-ups (`F`) in its futex twin.
struct Services<S: Service = IpcPooled, F: Service = Futex> {
    node: Node<S>,
    futex_node: Node<F>,
    names: ServiceNames,
    state: PubSub<S, StateSample>,
    torque: PubSub<S, TorqueSample>,
    state_ready: EventService<S>,
    torque_ready: EventService<S>,
    state_ready_futex: EventService<F>,
    torque_ready_futex: EventService<F>,
}

impl<S: Service, F: Service> Services<S, F> {
    /// Opens or creates the six services in one order, the stock `torque_ready` last; a
    /// [`Setup::Joins`] side first waits for that one to be complete (see [`Setup`]).
    fn open(
        domain: &str,
        prefix: &str,
        node_name: &str,
        setup: Setup,
    ) -> Result<Self, TransportSetupError> {
        wire::validate_prefix(prefix).map_err(TransportSetupError::BadPrefix)?;
        let names = ServiceNames::new(prefix);
        let node = node(node_name, domain)?;
        let futex_node = futex_node(node_name, domain)?;
        if setup == Setup::Joins {
            wait_for_creator(&node, &names.torque_ready, JOIN_WAIT);
        }
        Ok(Services {
            state_ready_futex: event_service(&futex_node, &names.state_ready)?,
            torque_ready_futex: event_service(&futex_node, &names.torque_ready)?,
            futex_node,
            state: pubsub_service(
                &node,
                &names.state,
                wire::STATE_TYPE_NAME,
                SETTINGS.max_state_publishers,
            )?,
            torque: pubsub_service(
                &node,
                &names.torque,
                wire::TORQUE_TYPE_NAME,
                SETTINGS.max_torque_publishers,
            )?,
            state_ready: event_service(&node, &names.state_ready)?,
            torque_ready: event_service(&node, &names.torque_ready)?,
            node,
            names,
        })
    }
}

/// A publisher; a full service (its one publisher taken) becomes `taken`.
fn publisher<S: Service, T: std::fmt::Debug + ZeroCopySend>(
    service: &PubSub<S, T>,
    name: &str,
    taken: TransportSetupError,
) -> Result<Publisher<S, T, ()>, TransportSetupError> {
    service.publisher_builder().create().map_err(|e| match e {
        PublisherCreateError::ExceedsMaxSupportedPublishers => taken,
        other => port_error(name, other),
    })
}

fn subscriber<S: Service, T: std::fmt::Debug + ZeroCopySend>(
    service: &PubSub<S, T>,
    name: &str,
) -> Result<Subscriber<S, T, ()>, TransportSetupError> {
    service
        .subscriber_builder()
        .create()
        .map_err(|e| port_error(name, e))
}

fn notifier<S: Service>(
    service: &EventService<S>,
    name: &str,
) -> Result<Notifier<S>, TransportSetupError> {
    service
        .notifier_builder()
        .default_event_id(EventId::new(wire::EVENT_SAMPLE_READY))
        .create()
        .map_err(|e| port_error(name, e))
}

fn listener<S: Service>(
    service: &EventService<S>,
    name: &str,
) -> Result<Listener<S>, TransportSetupError> {
    service
        .listener_builder()
        .create()
        .map_err(|e| port_error(name, e))
}

impl<S: Service, F: Service> Services<S, F> {
    /// The ring of a side that notifies `stock` and/or `futex`.
    fn ring(
        stock: Option<(&EventService<S>, &str)>,
        futex: Option<(&EventService<F>, &str)>,
    ) -> Result<Ring<S, F>, TransportSetupError> {
        Ok(Ring {
            stock: stock.map(|(s, name)| notifier(s, name)).transpose()?,
            futex: futex.map(|(s, name)| notifier(s, name)).transpose()?,
        })
    }
}

impl Services<IpcPooled, Futex> {
    /// The bell of a side that waits on `stock` and/or `futex`.
    fn bell(
        stock: Option<(EventService<IpcPooled>, &str)>,
        futex: Option<(EventService<Futex>, &str)>,
    ) -> Result<Bell, TransportSetupError> {
        let stock = match stock {
            Some((service, name)) => {
                let listener = listener(&service, name)?;
                Some(StockBell {
                    fd: listener_fd(&listener),
                    listener,
                    service,
                })
            }
            None => None,
        };
        let futex = match futex {
            Some((service, name)) => Some(FutexBell {
                listener: listener(&service, name)?,
                service,
            }),
            None => None,
        };
        Ok(Bell {
            stock,
            futex,
            on_stock: std::cell::Cell::new(false),
        })
    }
}

/// Why a sample could not be published.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum WireError {
    /// No shared-memory sample was free to write into.
    #[error("cannot loan a shared-memory sample ({0}): the segment is exhausted or the peer holds every sample")]
    Loan(LoanError),
    /// The sample was written but could not be delivered.
    #[error("cannot deliver the sample ({0})")]
    Send(SendError),
}

/// Writes `sample` into a loaned shared-memory sample, sends it and wakes the peer.
#[inline]
fn publish<S: Service, F: Service, T: std::fmt::Debug + ZeroCopySend>(
    publisher: &Publisher<S, T, ()>,
    ring: &Ring<S, F>,
    sample: T,
) -> Result<(), WireError> {
    let loan = publisher.loan_uninit().map_err(WireError::Loan)?;
    loan.write_payload(sample).send().map_err(WireError::Send)?;
    ring.ring();
    Ok(())
}

/// The plant's ports.
pub struct PlantEndpoint {
    node: Node<IpcPooled>,
    futex_node: Node<Futex>,
    state_publisher: Publisher<IpcPooled, StateSample, ()>,
    /// Both: stock peers and armhil's own.
    state_ring: Ring<IpcPooled, Futex>,
    torque_subscriber: Subscriber<IpcPooled, TorqueSample, ()>,
    /// Both: the stock listener while a stock peer's notifier is attached.
    torque_bell: Bell,
    prefix: String,
    /// Torques must carry this in `flags` (0: any).
    run_token: u32,
    /// The plant's joint count: a torque for another count is invalid.
    joints: u32,
    /// The joint count of the last torque refused for its count (this run's ABI and token).
    mismatched_joints: std::cell::Cell<Option<u32>>,
}

/// What waiting for the peer's sample produced; the same shape on both sides.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Wait<T> {
    /// The awaited sample, with its receive time (ns).
    pub sample: Option<(T, u64)>,
    /// Samples passed over: torques answering an older state; states older than the newest
    /// one queued.
    pub stale: u64,
    /// Torques discarded for a wrong ABI version, a seq from the future or another run's
    /// token (always 0 for states: their ABI is checked by the caller).
    pub invalid: u64,
    /// The peer's process died (iceoryx2 dead-notifier event, after a cleanup).
    pub peer_dead: bool,
}

impl<T> Default for Wait<T> {
    fn default() -> Self {
        Wait {
            sample: None,
            stale: 0,
            invalid: 0,
            peer_dead: false,
        }
    }
}

/// The plant's wait for a torque.
pub type TorqueWait = Wait<TorqueSample>;
/// The controller's wait for a state.
pub type StateWait = Wait<StateSample>;

impl PlantEndpoint {
    /// Opens (or creates) the services on `prefix` in the iceoryx2 `domain`; refuses a
    /// second plant. With a nonzero `run_token` only torques whose `flags` carry it count
    /// (`armhil run` pairs its plant with its own controller so); others are invalid, as are
    /// torques for another count than the arm's `joints`.
    pub fn open(
        domain: &str,
        prefix: &str,
        run_token: u32,
        joints: usize,
    ) -> Result<Self, TransportSetupError> {
        let sv = Services::open(
            domain,
            prefix,
            &wire::plant_node_name(prefix),
            Setup::Creates,
        )?;
        let second = TransportSetupError::SecondPlant {
            prefix: prefix.to_string(),
        };
        let (state_ready, torque_ready) = (&sv.names.state_ready, &sv.names.torque_ready);
        Ok(PlantEndpoint {
            state_publisher: publisher(&sv.state, &sv.names.state, second)?,
            state_ring: Services::ring(
                Some((&sv.state_ready, state_ready)),
                Some((&sv.state_ready_futex, state_ready)),
            )?,
            torque_subscriber: subscriber(&sv.torque, &sv.names.torque)?,
            torque_bell: Services::bell(
                Some((sv.torque_ready, torque_ready)),
                Some((sv.torque_ready_futex, torque_ready)),
            )?,
            node: sv.node,
            futex_node: sv.futex_node,
            prefix: prefix.to_string(),
            run_token,
            joints: joints as u32,
            mismatched_joints: std::cell::Cell::new(None),
        })
    }

    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The joint count of the last torque of this run's ABI and token that was refused for
    /// its count (a controller for another arm), if any.
    pub fn mismatched_joints(&self) -> Option<u32> {
        self.mismatched_joints.get()
    }

    /// Not this run's: another wire version, another run's token, or another arm's joint
    /// count (remembered for the message).
    #[inline]
    fn foreign(&self, t: &TorqueSample) -> bool {
        if t.abi_version != ABI_VERSION || (self.run_token != 0 && t.flags != self.run_token) {
            return true;
        }
        if t.joints != self.joints {
            self.mismatched_joints.set(Some(t.joints));
            return true;
        }
        false
    }

    /// Publishes a state (zero copy: written into the loaned sample) and wakes controllers.
    /// Returns the publish time, ns.
    #[inline]
    pub fn publish_state(&self, mut sample: StateSample) -> Result<u64, WireError> {
        sample.publish_time_ns = monotonic_ns();
        publish(&self.state_publisher, &self.state_ring, sample)?;
        Ok(sample.publish_time_ns)
    }

    /// Waits until the torque answering `seq` arrives or until `deadline_ns`; older answers
    /// are discarded and counted.
    #[inline]
    pub fn wait_torque(&self, seq: u64, deadline_ns: u64, waiting: Waiting) -> TorqueWait {
        let mut result = TorqueWait::default();
        let subscriber = &self.torque_subscriber;
        let (_, peer_dead) = wait_until(&self.torque_bell, deadline_ns, waiting, || {
            while let Ok(Some(sample)) = subscriber.receive() {
                let t = *sample;
                if t.seq == wire::HANDSHAKE_SEQ && seq != wire::HANDSHAKE_SEQ {
                    continue; // a late answer to a handshake
                }
                if self.foreign(&t) || t.seq > seq {
                    result.invalid += 1;
                } else if t.seq < seq {
                    result.stale += 1;
                } else {
                    result.sample = Some((t, monotonic_ns()));
                }
            }
            result.sample.is_some()
        });
        result.peer_dead = peer_dead;
        result
    }

    /// Takes every torque already queued before state `next_seq` is published: none of
    /// them can answer it. Returns (stale: seq below `next_seq`, invalid: a wrong ABI
    /// version, or a seq of a state that does not exist yet).
    #[inline]
    pub fn discard_queued_torques(&self, next_seq: u64) -> (u64, u64) {
        let (mut stale, mut invalid) = (0, 0);
        while let Ok(Some(sample)) = self.torque_subscriber.receive() {
            if sample.seq == wire::HANDSHAKE_SEQ {
                continue; // a late answer to a handshake
            }
            if self.foreign(&sample) || sample.seq >= next_seq {
                invalid += 1;
            } else {
                stale += 1;
            }
        }
        (stale, invalid)
    }

    /// Removes what dead peers left behind (slow: keep off the 1 kHz path).
    pub fn cleanup_dead_nodes(&self) -> u64 {
        self.node.try_cleanup_dead_nodes().cleanups
            + self.futex_node.try_cleanup_dead_nodes().cleanups
    }
}

/// A controller's ports.
pub struct ControllerEndpoint {
    node: Node<IpcPooled>,
    futex_node: Node<Futex>,
    state_subscriber: Subscriber<IpcPooled, StateSample, ()>,
    /// One of the two, as chosen at `open`.
    state_bell: Bell,
    torque_publisher: Publisher<IpcPooled, TorqueSample, ()>,
    /// One of the two, as chosen at `open`.
    torque_ring: Ring<IpcPooled, Futex>,
    prefix: String,
    /// Whether any state (a handshake included) has arrived from a plant.
    plant_seen: std::cell::Cell<bool>,
    /// Carried in every torque's `flags` (0: none).
    run_token: u32,
    /// The controller's joint count (None: the plant's, whatever it is).
    joints: Option<usize>,
    /// The joint count of a plant whose handshake did not match `joints`.
    mismatched_plant_joints: std::cell::Cell<Option<u32>>,
}

impl ControllerEndpoint {
    /// Opens the services on `prefix` in the iceoryx2 `domain`, once the plant has created
    /// them (it waits up to 200 ms for a plant that is setting them up, then creates them
    /// itself: the plant may come later; see [`Setup`]); refuses a second controller. Every torque it sends carries
    /// `run_token` in its `flags` (0 for a plant started without one). Handshakes are
    /// answered for `joints` (None: the plant's count), so that a plant of another arm refuses
    /// this controller at once.
    pub fn open(
        domain: &str,
        prefix: &str,
        run_token: u32,
        joints: Option<usize>,
    ) -> Result<Self, TransportSetupError> {
        Self::open_with(domain, prefix, run_token, joints, Wakeup::Futex)
    }

    /// [`ControllerEndpoint::open`] with the wake-up services of `wakeup` (stock: as a raw
    /// iceoryx2 peer wakes and is woken).
    pub fn open_with(
        domain: &str,
        prefix: &str,
        run_token: u32,
        joints: Option<usize>,
        wakeup: Wakeup,
    ) -> Result<Self, TransportSetupError> {
        let sv = Services::open(
            domain,
            prefix,
            &wire::controller_node_name(prefix),
            Setup::Joins,
        )?;
        let second = TransportSetupError::SecondController {
            prefix: prefix.to_string(),
        };
        let (state_ready, torque_ready) = (&sv.names.state_ready, &sv.names.torque_ready);
        let stock = wakeup == Wakeup::Stock;
        Ok(ControllerEndpoint {
            torque_publisher: publisher(&sv.torque, &sv.names.torque, second)?,
            torque_ring: Services::ring(
                stock.then_some((&sv.torque_ready, torque_ready)),
                (!stock).then_some((&sv.torque_ready_futex, torque_ready)),
            )?,
            state_subscriber: subscriber(&sv.state, &sv.names.state)?,
            state_bell: Services::bell(
                stock.then_some((sv.state_ready, state_ready)),
                (!stock).then_some((sv.state_ready_futex, state_ready)),
            )?,
            node: sv.node,
            futex_node: sv.futex_node,
            prefix: prefix.to_string(),
            plant_seen: std::cell::Cell::new(false),
            run_token,
            joints,
            mismatched_plant_joints: std::cell::Cell::new(None),
        })
    }

    /// The joint count of a plant whose handshake state was for another count than this
    /// controller's (`wait_state` then returns at once, with no state).
    pub fn mismatched_plant_joints(&self) -> Option<u32> {
        self.mismatched_plant_joints.get()
    }

    /// Whether a plant has published on this prefix since the endpoint opened (a handshake
    /// counts): until then a silent prefix means "not started yet", afterwards "stalled or
    /// gone".
    pub fn plant_seen(&self) -> bool {
        self.plant_seen.get()
    }

    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// Waits for the newest state with a seq above `after` (None: any) until `deadline_ns`.
    /// Older states still queued are skipped: a controller always answers the newest. The
    /// plant's handshake states are answered here (a zero torque with their seq) and never
    /// returned.
    #[inline]
    pub fn wait_state(&self, after: Option<u64>, deadline_ns: u64, waiting: Waiting) -> StateWait {
        let mut result = StateWait::default();
        let mut handshake: Option<(u64, usize)> = None;
        let subscriber = &self.state_subscriber;
        let (_, peer_dead) = wait_until(&self.state_bell, deadline_ns, waiting, || {
            while let Ok(Some(sample)) = subscriber.receive() {
                let s = *sample;
                self.plant_seen.set(true);
                if s.flags & wire::plant_flags::HANDSHAKE != 0 {
                    if self.joints.is_some_and(|n| n != s.joints as usize) {
                        self.mismatched_plant_joints.set(Some(s.joints));
                    }
                    handshake = Some((s.seq, self.joints.unwrap_or(s.joint_count())));
                } else if after.is_none_or(|a| s.seq > a)
                    && result.sample.is_none_or(|(n, _)| s.seq > n.seq)
                {
                    result.stale += u64::from(result.sample.is_some());
                    result.sample = Some((s, monotonic_ns()));
                } else {
                    result.stale += 1;
                }
            }
            if let Some((seq, joints)) = handshake.take() {
                let zero = [0.0; wire::MAX_JOINTS];
                let _ = self.publish_torque(TorqueSample::answer(seq, &zero[..joints], 0));
            }
            result.sample.is_some() || self.mismatched_plant_joints.get().is_some()
        });
        result.peer_dead = peer_dead;
        result
    }

    /// Publishes a torque and wakes the plant.
    #[inline]
    pub fn publish_torque(&self, mut sample: TorqueSample) -> Result<(), WireError> {
        sample.publish_time_ns = monotonic_ns();
        sample.flags = self.run_token;
        publish(&self.torque_publisher, &self.torque_ring, sample)
    }

    /// Removes what dead peers left behind.
    pub fn cleanup_dead_nodes(&self) -> u64 {
        self.node.try_cleanup_dead_nodes().cleanups
            + self.futex_node.try_cleanup_dead_nodes().cleanups
    }
}
