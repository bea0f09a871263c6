//! How a side waits for its peer's sample (`armhil::transport::Waiting`): a spin or yield
//! window ends in sleep, so a slow peer costs the window's CPU time and no more. (That an answer inside
//! the window is taken by the spin is timing, shown by the lockstep rows of the timing
//! harness, not asserted here.)

mod common;

use std::time::Duration;

use armhil::timing::monotonic_ns;
use armhil::transport::{ControllerEndpoint, PlantEndpoint, Waiting};
use armhil::wire::{plant_flags, StateSample, TorqueSample};

/// CPU time of the calling thread, ns.
fn thread_cpu_ns() -> u64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: a valid timespec to fill; the clock id is a constant the kernel knows.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut t) };
    assert_eq!(rc, 0);
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

#[test]
fn a_spin_window_ends_in_sleep_when_the_answer_is_slow() {
    waits_past_its_window(Waiting::SpinThenSleep { window_ns: 50_000 }, "spinwin");
}

#[test]
fn a_yield_window_ends_in_sleep_when_the_answer_is_slow() {
    waits_past_its_window(Waiting::YieldThenSleep { window_ns: 50_000 }, "yieldwin");
}

/// The plant waits as `waiting` says for an answer sent 40 ms late.
fn waits_past_its_window(waiting: Waiting, prefix: &'static str) {
    const ANSWER_AFTER: Duration = Duration::from_millis(40);
    let domain = common::OwnedDomain(format!("{prefix}{}_", std::process::id()));
    let plant = PlantEndpoint::open(&domain.0, prefix, 0, 6).expect("the plant opens");
    let (opened, opened_rx) = std::sync::mpsc::channel();
    // iceoryx2's ports stay on their thread: the controller opens and answers on its own.
    let controller = {
        let domain = domain.0.clone();
        std::thread::spawn(move || {
            let controller = ControllerEndpoint::open(&domain, prefix, 0, Some(6))
                .expect("the controller opens the plant's services");
            opened.send(()).unwrap();
            let (state, _) = controller
                .wait_state(None, monotonic_ns() + 10_000_000_000, Waiting::Sleep)
                .sample
                .expect("the controller gets the plant's state");
            std::thread::sleep(ANSWER_AFTER);
            controller
                .publish_torque(TorqueSample::answer(state.seq, &[1.0; 6], 0))
                .unwrap();
        })
    };
    opened_rx.recv().unwrap();
    let state = StateSample::new(7, 0.0, &[0.1; 6], &[0.0; 6], plant_flags::RUNNING);
    let published = plant.publish_state(state).unwrap();
    let cpu_before = thread_cpu_ns();
    let answer = plant.wait_torque(7, published + 10_000_000_000, waiting);
    let (cpu, waited) = (thread_cpu_ns() - cpu_before, monotonic_ns() - published);
    controller.join().expect("the controller answered");
    let (torque, _) = answer
        .sample
        .expect("the slow answer arrives after the window");
    assert_eq!(torque.seq, 7);
    assert!(
        waited >= ANSWER_AFTER.as_nanos() as u64,
        "waited {waited} ns"
    );
    // A spin (or yield) through the whole wait would use about 40 ms of CPU: the window and
    // the syscalls around the sleep use well under a millisecond, even on a loaded machine.
    assert!(
        cpu < 10_000_000,
        "{waiting:?}: the waiting thread used {cpu} ns of CPU in a wait of {waited} ns: it polled past its window"
    );
}
