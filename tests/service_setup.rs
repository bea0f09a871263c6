//! Who sets up a prefix's iceoryx2 services when plant and controller start at the same
//! moment (`armhil run` starts both at once): the plant creates them, and a controller waits
//! for the plant's to be complete before it opens them. iceoryx2 0.10 makes a side that finds
//! a service half created sleep a fixed 25 ms; before, that happened in about half the runs.

mod common;

use std::time::{Duration, Instant};

use iceoryx2::prelude::*;

use armhil::timing::monotonic_ns;
use armhil::transport::{domain_config, ControllerEndpoint, PlantEndpoint, Waiting};
use armhil::wire::{plant_flags, ServiceNames, StateSample, TorqueSample};

/// Whether the service `name` of `pattern` exists, whole or half created, in `domain`.
fn exists(domain: &str, name: &str, pattern: MessagingPattern) -> bool {
    let config = domain_config(domain).unwrap();
    let name = ServiceName::new(name).unwrap();
    matches!(ipc::Service::details(&name, &config, pattern), Ok(Some(_)))
}

/// Whether any of the prefix's four services of the domain exists.
fn any_service(domain: &str, prefix: &str) -> bool {
    let names = ServiceNames::new(prefix);
    exists(domain, &names.state, MessagingPattern::PublishSubscribe)
        || exists(domain, &names.torque, MessagingPattern::PublishSubscribe)
        || exists(domain, &names.state_ready, MessagingPattern::Event)
        || exists(domain, &names.torque_ready, MessagingPattern::Event)
}

/// The controller's half of a round trip: the first state it gets, answered.
fn answer_one_state(controller: &ControllerEndpoint) {
    let deadline = monotonic_ns() + 5_000_000_000;
    let (got, _) = controller
        .wait_state(None, deadline, Waiting::Sleep)
        .sample
        .expect("the controller gets a state of the plant's");
    controller
        .publish_torque(TorqueSample::answer(got.seq, &[1.0; 6], 0))
        .unwrap();
}

/// The plant's half: a state every 10 ms, as a plant waiting for its controller sends them,
/// until one is answered (a state sent before the controller subscribed is not its to see).
fn send_states_until_answered(plant: &PlantEndpoint) {
    for seq in 1..=500 {
        let state = StateSample::new(seq, 0.0, &[0.1; 6], &[0.0; 6], plant_flags::RUNNING);
        let published = plant.publish_state(state).unwrap();
        let answer = plant.wait_torque(seq, published + 10_000_000, Waiting::Sleep);
        if answer.sample.is_some_and(|(t, _)| t.seq == seq) {
            return;
        }
    }
    panic!("no state was answered in 5 s");
}

#[test]
fn a_controller_that_comes_first_leaves_the_services_to_the_plant() {
    // The controller waits 200 ms for a plant (JOIN_WAIT). The look at 50 ms says something
    // only if it came before the wait could have ended: a look that came later (a loaded
    // machine) is not counted, and the scenario runs again on a prefix of its own.
    for attempt in 0..5 {
        let domain = common::OwnedDomain(format!("join{}_{attempt}_", std::process::id()));
        let prefix = format!("join{attempt}");
        let started = Instant::now();
        // iceoryx2's ports stay on their thread: the controller opens and answers on its own.
        let controller = {
            let (domain, prefix) = (domain.0.clone(), prefix.clone());
            std::thread::spawn(move || {
                let controller = ControllerEndpoint::open(&domain, &prefix, 0, Some(6))
                    .expect("the controller opens the plant's services");
                answer_one_state(&controller);
            })
        };
        std::thread::sleep(Duration::from_millis(50));
        let created_by_controller = any_service(&domain.0, &prefix);
        let looked_in_time = started.elapsed() < Duration::from_millis(150);
        let plant = PlantEndpoint::open(&domain.0, &prefix, 0, 6).expect("the plant opens");
        send_states_until_answered(&plant);
        controller.join().expect("the controller answered");
        drop(plant);
        if looked_in_time {
            assert!(
                !created_by_controller,
                "50 ms after it started, the controller had created services of its own"
            );
            return;
        }
    }
    panic!("in five attempts the look at 50 ms never came within 150 ms of the start");
}

#[test]
fn a_controller_without_a_plant_creates_the_services_after_its_wait() {
    let domain = common::OwnedDomain(format!("joinalone{}_", std::process::id()));
    let controller = ControllerEndpoint::open(&domain.0, "alone", 0, Some(6))
        .expect("a controller alone opens after its wait");
    assert!(
        any_service(&domain.0, "alone"),
        "the controller created the services for the plant to come"
    );
    let plant = {
        let domain = domain.0.clone();
        std::thread::spawn(move || {
            let plant = PlantEndpoint::open(&domain, "alone", 0, 6).expect("the plant opens them");
            send_states_until_answered(&plant);
        })
    };
    answer_one_state(&controller);
    plant.join().expect("the plant got its torque");
}
