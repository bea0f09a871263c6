//! Wake-ups: which event services a side notifies and waits on.
//!
//! Every prefix has its wake-up services twice, with the same names and settings:
//! - stock: iceoryx2's `ipc` service type in the domain itself (a Unix datagram socket per
//!   listener), what raw iceoryx2 peers (docs/wire.md) use;
//! - futex: armhil's [`Futex`] service type in the domain's futex twin `<domain>fx.` (a futex
//!   word in shared memory per listener, [`super::futex_event`]), what armhil's own peers use
//!   (`armhil-controller`, libarmhil and so the C and Python clients, the bridge).
//!
//! The twin domain keeps the two service types apart: iceoryx2 cleans up a dead node with the
//! building blocks of the cleaning node's service type, so nodes of both types must never meet
//! in one domain. The plant serves both kinds of peer: it notifies both `state_ready`
//! services (a service without listeners costs no syscall) and waits on the futex
//! `torque_ready` unless only stock notifiers are attached.

use iceoryx2::port::listener::Listener;
use iceoryx2::port::notifier::Notifier;
use iceoryx2::prelude::*;

use super::{EventService, Futex, IpcPooled};
use crate::wire;

/// Which wake-up services a peer uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Wakeup {
    /// armhil's futex services (the default of every armhil peer).
    Futex,
    /// iceoryx2's stock `ipc` services, as a raw iceoryx2 peer uses them (for comparison and
    /// for tests of the plant's side).
    Stock,
}

/// The iceoryx2 configuration of `domain`'s futex twin: the prefix `<domain>fx.`, which no
/// domain a user can name (letters, digits, '_') begins with.
pub fn futex_domain_config(domain: &str) -> Result<Config, String> {
    let mut config = super::domain_config(domain)?;
    config.global.prefix = FileName::new(format!("{domain}fx.").as_bytes())
        .map_err(|e| format!("iceoryx2 domain {domain:?}: {e:?}"))?;
    Ok(config)
}

/// The notifying side of a wake-up: the futex notifier, the stock one, or both.
pub(super) struct Ring<S: Service, F: Service> {
    pub(super) futex: Option<Notifier<F>>,
    pub(super) stock: Option<Notifier<S>>,
}

impl<S: Service, F: Service> Ring<S, F> {
    /// Wakes every listener of the services this ring notifies.
    #[inline]
    pub(super) fn ring(&self) {
        if let Some(futex) = &self.futex {
            let _ = futex.notify();
        }
        if let Some(stock) = &self.stock {
            let _ = stock.notify();
        }
    }
}

/// A stock listener, its socket (for `ppoll`) and its service (for the notifier count).
pub(super) struct StockBell {
    pub(super) listener: Listener<IpcPooled>,
    pub(super) fd: i32,
    pub(super) service: EventService<IpcPooled>,
}

/// A futex listener and its service (for the notifier count).
pub(super) struct FutexBell {
    pub(super) listener: Listener<Futex>,
    pub(super) service: EventService<Futex>,
}

/// The waiting side of a wake-up: the futex listener, the stock one, or both (then the stock
/// one is waited on while only stock notifiers are attached).
pub(super) struct Bell {
    pub(super) futex: Option<FutexBell>,
    pub(super) stock: Option<StockBell>,
    /// Whether the last wait was on the stock listener.
    pub(super) on_stock: std::cell::Cell<bool>,
}

/// Whether an activation is the peer-dead event.
fn dead(activation: iceoryx2_cal::event::event_state::EventActivation) -> bool {
    activation.id.as_value() == wire::EVENT_PEER_DEAD
}

impl Bell {
    /// Which listener to wait on now: the stock one if there is no futex listener, or if stock
    /// notifiers are attached and no futex one is (a cheap read of the services' shared
    /// counters). An armhil peer's futex notifier wins over a stray stock one (a raw peer
    /// that opened the service but does not drive the plant).
    #[inline]
    fn stock_in_use(&self) -> Option<&StockBell> {
        let stock = self.stock.as_ref()?;
        let Some(futex) = &self.futex else {
            return Some(stock);
        };
        let futex_peers = futex.service.dynamic_config().number_of_notifiers();
        let stock_peers = stock.service.dynamic_config().number_of_notifiers();
        (futex_peers == 0 && stock_peers > 0).then_some(stock)
    }

    /// One wait of at most `timeout_ns` for a wake-up (a signal or a spurious wake-up ends it
    /// early: callers wait in a loop); returns whether a peer-dead event arrived.
    #[inline]
    pub(super) fn wait(&self, timeout_ns: u64) -> bool {
        let mut peer_dead = false;
        match self.stock_in_use() {
            Some(stock) => {
                self.on_stock.set(true);
                if poll_readable(stock.fd, timeout_ns) {
                    let _ = stock.listener.try_wait(|a| peer_dead |= dead(a));
                }
            }
            None => {
                if self.on_stock.replace(false) {
                    // The stock peer left: its dead event may still be queued there.
                    if let Some(stock) = &self.stock {
                        let _ = stock.listener.try_wait(|a| peer_dead |= dead(a));
                    }
                }
                if let Some(futex) = &self.futex {
                    let timeout = std::time::Duration::from_nanos(timeout_ns);
                    let _ = futex.listener.timed_wait(|a| peer_dead |= dead(a), timeout);
                }
            }
        }
        peer_dead
    }
}

/// `ppoll` on one descriptor for at most `timeout_ns` (hrtimer, µs resolution: iceoryx2's own
/// socket timeout uses SO_RCVTIMEO, whose resolution here is the kernel tick).
fn poll_readable(fd: i32, timeout_ns: u64) -> bool {
    let timeout = libc::timespec {
        tv_sec: (timeout_ns / 1_000_000_000) as libc::time_t,
        tv_nsec: (timeout_ns % 1_000_000_000) as libc::c_long,
    };
    let mut poll = libc::pollfd {
        fd,
        events: libc::POLLIN,
        revents: 0,
    };
    // SAFETY: one valid pollfd and timespec; no signal mask change.
    unsafe { libc::ppoll(&mut poll, 1, &timeout, std::ptr::null()) > 0 }
}
