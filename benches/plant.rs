//! Plant step and offline simulation throughput (criterion).
//!
//! `plant_step/*`: one 1 ms plant step of the IRB 120 under a held torque, with and without
//! joint friction, RK4, one substep (the setting the acceptance tests use). The state is
//! reset every 2000 steps so that the arm stays on the paper's operating range.
//! `sim/*`: a whole 2 s scenario (plant + computed-torque controller), i.e. the wall time of
//! `armhil sim` without file output; throughput = 2 s / time.
//! MuJoCo 4.0 (C, same model, same machine kind): 11.7 us per 1 ms RK4 step with joint
//! friction, 6.2 us without.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};

use armhil::config;
use armhil::control::{Controller, Trajectory};
use armhil::dynamics::JointVector;
use armhil::plant::{Plant, PlantOptions};
use armhil::scenario::Scenario;
use armhil::sim;

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/scenarios")
        .join(format!("{name}.toml"));
    Scenario::load(&path).expect("scenario loads")
}

fn plant_step(c: &mut Criterion) {
    let model = config::load_model::<6>(&config::irb120_config_path()).unwrap();
    let mut group = c.benchmark_group("plant_step");
    for (label, friction) in [("rk4_friction", true), ("rk4_no_friction", false)] {
        let options = PlantOptions {
            friction,
            ..PlantOptions::default()
        };
        let mut plant = Plant::new(
            model.clone(),
            options,
            1e-3,
            JointVector::zeros(),
            JointVector::zeros(),
        );
        // Torques of the paper's CTC run, recorded once: realistic velocities and stick/slip.
        let setup = armhil::scenario::build::<6>(&scenario("ctc_friction"), model.clone()).unwrap();
        let mut controller = setup.controller;
        let trajectory = Trajectory::<6>::paper_eq24();
        let mut torques = Vec::new();
        let mut recorder = Plant::new(
            model.clone(),
            options,
            1e-3,
            JointVector::zeros(),
            JointVector::zeros(),
        );
        for k in 0..2000 {
            let (q, qd) = *recorder.measured();
            let tau = controller.update(k as f64 * 1e-3, &q, &qd);
            torques.push(tau);
            recorder.step(&tau);
        }
        let _ = trajectory;
        let mut k = 0;
        group.bench_function(label, |b| {
            b.iter(|| {
                if k == torques.len() {
                    plant.reset();
                    k = 0;
                }
                plant.step(&torques[k]);
                k += 1;
                black_box(plant.state().q[0])
            })
        });
    }
    group.finish();
}

fn sim_throughput(c: &mut Criterion) {
    let mut group = c.benchmark_group("sim_2s");
    group.sample_size(20);
    for name in [
        "ctc_friction",
        "ctc_ideal",
        "open_loop_friction",
        "open_loop_ideal",
    ] {
        let sc = scenario(name);
        let model = config::load_model::<6>(&config::irb120_config_path()).unwrap();
        group.bench_function(name, |b| {
            b.iter_batched(
                || armhil::scenario::build::<6>(&sc, model.clone()).unwrap(),
                |mut setup| {
                    black_box(
                        sim::simulate(
                            &mut setup.plant,
                            &mut setup.controller,
                            &setup.settings,
                            &mut |_| {},
                        )
                        .rows
                        .len(),
                    )
                },
                criterion::BatchSize::LargeInput,
            )
        });
    }
    group.finish();
}

criterion_group! {
    name = plant_benches;
    config = Criterion::default().sample_size(30).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(3));
    targets = plant_step, sim_throughput
}
criterion_main!(plant_benches);
