//! The hot dynamics functions, the plant step, the controller update, a round trip over the
//! wire and a relay's publish (armhil-bridge) never touch the heap once set up (a counting global allocator; counts are per
//! thread, so parallel tests do not mix).

mod common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use armhil::control::{
    ComputedTorque, ComputedTorqueGains, Controller, Formulation, MathematicalModel, Trajectory,
};
use armhil::dynamics::{self, euler_lagrange, JointVector, Workspace};
use armhil::plant::{EndStops, Plant, PlantOptions, SensorOptions};
use armhil::rng::Rng;
use armhil::timing::monotonic_ns;
use armhil::transport::{self, ControllerEndpoint, PlantEndpoint, Waiting};
use armhil::wire::{plant_flags, StateSample, TorqueSample};

struct CountingAllocator;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn allocations() -> usize {
    ALLOCATIONS.with(Cell::get)
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

unsafe impl GlobalAlloc for CountingAllocator {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn hot_dynamics_functions_do_not_allocate() {
    let model = common::irb120();
    let mut ws = Workspace::new(&model);
    let mut rng = Rng::new(9);
    let states: Vec<_> = (0..20)
        .map(|_| {
            (
                common::random_vector::<6>(&mut rng, 3.0),
                common::random_vector::<6>(&mut rng, 3.0),
                common::random_vector::<6>(&mut rng, 10.0),
            )
        })
        .collect();
    let before = allocations();
    let mut sink = 0.0;
    for (q, qd, x) in &states {
        dynamics::forward_kinematics(&model, &mut ws, q);
        sink += dynamics::flange_pose(&model, &ws)[(0, 3)];
        sink += dynamics::flange_jacobian(&model, &mut ws, q)[(0, 0)];
        sink += dynamics::rnea(&model, &mut ws, q, qd, x)[0];
        sink += dynamics::nonlinear_effects(&model, &mut ws, q, qd)[0];
        sink += dynamics::crba(&model, &mut ws, q)[(0, 0)];
        sink += dynamics::gravity(&model, &mut ws, q)[1];
        sink += dynamics::coriolis_matrix(&model, &mut ws, q, qd)[(0, 1)];
        sink += dynamics::aba(&model, &mut ws, q, qd, x)[2];
        sink += dynamics::kinetic_energy(&model, &mut ws, q, qd);
        sink += dynamics::potential_energy(&model, &mut ws, q);
        sink += euler_lagrange::mass_matrix(&model, &mut ws, q)[(0, 0)];
        sink += euler_lagrange::coriolis_matrix(&model, &mut ws, q, qd)[(0, 0)];
        sink += euler_lagrange::forward_dynamics(&model, &mut ws, q, qd, x).unwrap()[0];
    }
    let after = allocations();
    assert!(sink.is_finite());
    assert_eq!(
        after - before,
        0,
        "hot path allocated {} times",
        after - before
    );
}

#[test]
fn plant_step_and_controller_update_do_not_allocate() {
    let model = common::irb120();
    let options = PlantOptions {
        saturation: true,
        velocity_limits: true,
        end_stops: Some(EndStops::default()),
        sensor: SensorOptions {
            counts_per_rev: 1 << 17,
            position_noise_std: 1e-5,
            velocity_noise_std: 1e-3,
            seed: 3,
        },
        ..PlantOptions::default()
    };
    let mut plant = Plant::new(
        model.clone(),
        options,
        1e-3,
        JointVector::zeros(),
        JointVector::zeros(),
    );
    let omega_n = JointVector::<6>::from([15.0, 15.0, 15.0, 25.0, 25.0, 30.0]);
    let mut controllers = [Formulation::Recursive, Formulation::EulerLagrange].map(|f| {
        ComputedTorque::new(
            ComputedTorqueGains::from_natural_frequencies(&omega_n),
            Trajectory::paper_eq24(),
            MathematicalModel::new(model.clone(), f),
        )
    });
    let before = allocations();
    for k in 0..500 {
        let (q, qd) = *plant.measured();
        let controller = &mut controllers[k % 2];
        let mut tau = controller.update(k as f64 * 1e-3, &q, &qd);
        if k % 50 == 7 {
            tau[2] = f64::NAN;
        }
        if k % 2 == 0 {
            plant.prepare(); // as the HIL plant does while it waits for the torque
        }
        plant.step(&tau);
    }
    let after = allocations();
    assert!(plant.faults().non_finite_torque > 0);
    assert_eq!(
        after - before,
        0,
        "plant loop allocated {} times",
        after - before
    );
}

/// Allocations made by 2000 calls of `step` (seq 51 to 2050) on this thread, after 50 calls
/// that warm it up (the first loans take their blocks).
fn steady_state_allocations(mut step: impl FnMut(u64)) -> usize {
    for seq in 1..=50 {
        step(seq);
    }
    let before = allocations();
    for seq in 51..=2050 {
        step(seq);
    }
    allocations() - before
}

/// The plant takes torque `seq` before `deadline_ns` (asserted) and drops any queued after
/// it, as its tick does.
fn plant_takes_torque(plant: &PlantEndpoint, seq: u64, deadline_ns: u64) {
    let answer = plant.wait_torque(seq, deadline_ns, Waiting::Sleep);
    assert_eq!(answer.sample.map(|(t, _)| t.seq), Some(seq));
    plant.discard_queued_torques(seq + 1);
}

/// The 1 kHz exchange of both sides, as the plant and a controller make it (iceoryx2 0.10's
/// stock `ipc` service allocates an `Rc` per loaned sample; the endpoints' service type
/// reuses it).
#[test]
fn a_round_trip_over_the_wire_does_not_allocate() {
    let domain = common::OwnedDomain(format!("noalloc{}_", std::process::id()));
    let plant = PlantEndpoint::open(&domain.0, "noalloc", 0, 6).unwrap();
    let controller = ControllerEndpoint::open(&domain.0, "noalloc", 0, Some(6)).unwrap();
    let round_trip = |seq: u64| {
        let q = [0.1 * seq as f64; 6];
        let state = StateSample::new(seq, seq as f64 * 1e-3, &q, &[0.0; 6], plant_flags::RUNNING);
        let deadline = plant.publish_state(state).unwrap() + 1_000_000_000;
        let (got, _) = controller
            .wait_state(Some(seq - 1), deadline, Waiting::Sleep)
            .sample
            .expect("the state arrives");
        controller
            .publish_torque(TorqueSample::answer(got.seq, &[1.0; 6], 0))
            .unwrap();
        plant_takes_torque(&plant, seq, deadline);
    };
    let allocated = steady_state_allocations(round_trip);
    assert_eq!(allocated, 0, "2000 round trips allocated {allocated} times");
}

#[test]
fn a_relay_publishes_into_the_local_domain_without_allocating() {
    let domain = common::OwnedDomain(format!("noallocrelay{}_", std::process::id()));
    let plant = PlantEndpoint::open(&domain.0, "relay", 0, 6).unwrap();
    // The plant-side bridge's torque publisher, shared by Zenoh's receive threads.
    let outbound = transport::outbound_torques(&domain.0, "relay", "armhil-bridge.relay.in")
        .expect("the relay's publisher opens");
    let torque = |seq: u64| TorqueSample::answer(seq, &[1.0; 6], 0);
    let on_this_thread = steady_state_allocations(|seq| {
        outbound.publish(torque(seq)).unwrap();
        plant_takes_torque(&plant, seq, monotonic_ns() + 1_000_000_000);
    });
    // Another thread (Zenoh's receive threads take turns) reuses the blocks freed here from
    // its first publish on.
    let on_another_thread = std::thread::scope(|s| {
        s.spawn(|| {
            let before = allocations();
            for seq in 2051..=3050 {
                outbound.publish(torque(seq)).unwrap();
            }
            allocations() - before
        })
        .join()
        .unwrap()
    });
    assert_eq!(
        (on_this_thread, on_another_thread),
        (0, 0),
        "2000 relayed samples on one thread, then 1000 on another, allocated that often"
    );
    let got = plant.wait_torque(3050, monotonic_ns() + 1_000_000_000, Waiting::Sleep);
    assert_eq!(
        got.sample.map(|(t, _)| t.seq),
        Some(3050),
        "the last one arrives"
    );
}
