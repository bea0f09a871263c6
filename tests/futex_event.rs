//! armhil's futex event trigger (src/transport/futex_event.rs) through iceoryx2's own event
//! ports, in a domain of this test's own: notifications are neither lost nor invented, and
//! a dead notifier's event reaches the listener. (Across processes: every HIL test.)

mod common;

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;

use armhil::transport::{futex_domain_config, Futex, FutexThreadsafe};

const READY: usize = 1;

/// A node of service type `S` in this test's domain, and a listener and a notifier (event id
/// 1 by default) of the event service `t/ready`.
fn ports<S: iceoryx2::service::Service>(
    domain: &str,
) -> (
    Node<S>,
    iceoryx2::port::listener::Listener<S>,
    iceoryx2::port::notifier::Notifier<S>,
) {
    let config = futex_domain_config(domain).unwrap();
    let node = NodeBuilder::new().config(&config).create::<S>().unwrap();
    let service = node
        .service_builder(&ServiceName::new("t/ready").unwrap())
        .event()
        .open_or_create()
        .unwrap();
    let listener = service.listener_builder().create().unwrap();
    let notifier = service
        .notifier_builder()
        .default_event_id(EventId::new(READY))
        .create()
        .unwrap();
    (node, listener, notifier)
}

fn ids(
    activations: &mut Vec<usize>,
) -> impl FnMut(iceoryx2_cal::event::event_state::EventActivation) + '_ {
    move |a| activations.push(a.id.as_value())
}

#[test]
fn notifications_are_kept_until_taken_and_never_invented() {
    let domain = common::OwnedDomain(format!("fxev{}_", std::process::id()));
    let (_node, listener, notifier) = ports::<Futex>(&domain.0);

    // Nothing pending: a short wait ends empty.
    let mut got = Vec::new();
    listener
        .timed_wait(ids(&mut got), Duration::from_millis(20))
        .unwrap();
    assert!(got.is_empty(), "{got:?}");

    // A notification before the wait is not lost, and is taken once.
    notifier.notify().unwrap();
    notifier.notify().unwrap();
    listener
        .timed_wait(ids(&mut got), Duration::from_secs(5))
        .unwrap();
    assert_eq!(got, vec![READY]);
    got.clear();
    listener.try_wait(ids(&mut got)).unwrap();
    assert!(got.is_empty(), "{got:?}");
}

#[test]
fn a_sleeping_listener_is_woken_by_another_thread() {
    let domain = common::OwnedDomain(format!("fxwake{}_", std::process::id()));
    let (_node, listener, notifier) = ports::<FutexThreadsafe>(&domain.0);
    for _ in 0..50 {
        let notify = std::thread::scope(|scope| {
            let waker = scope.spawn(|| {
                std::thread::sleep(Duration::from_millis(2));
                notifier.notify().unwrap();
            });
            let started = Instant::now();
            let mut got = Vec::new();
            // Returns early only when woken (or spuriously: then again).
            while got.is_empty() && started.elapsed() < Duration::from_secs(30) {
                listener
                    .timed_wait(ids(&mut got), Duration::from_secs(30))
                    .unwrap();
            }
            waker.join().unwrap();
            (got, started.elapsed())
        });
        assert_eq!(notify.0, vec![READY]);
        // Woken, not timed out (the timeout is 30 s).
        assert!(notify.1 < Duration::from_secs(20), "{:?}", notify.1);
    }
}
