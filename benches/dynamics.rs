//! Rigid-body dynamics of the IRB 120 (6 joints, D-H table) and the Franka Emika Panda (7
//! joints, configs/robots/panda/panda.urdf), criterion. The fixture builds the model, the
//! workspace and 64 random states outside the timed loop; each iteration is one call on the
//! next state. Pinocchio's figures for the same models are in benches/README.md.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};

use armhil::config;
use armhil::dynamics::{self, euler_lagrange, JointVector, Workspace};
use armhil::rng::Rng;

struct Fixture<const N: usize> {
    model: armhil::model::RobotModel<N>,
    ws: Workspace<N>,
    states: Vec<[JointVector<N>; 3]>,
    next: usize,
}

impl<const N: usize> Fixture<N> {
    fn new(path: &std::path::Path) -> Self {
        let model = config::load_model::<N>(path).expect("robot loads");
        let ws = Workspace::new(&model);
        let mut rng = Rng::new(120);
        let mut v = |s: f64| JointVector::<N>::from_fn(|_, _| rng.uniform(-s, s));
        let states = (0..64)
            .map(|_| [v(std::f64::consts::PI), v(3.0), v(10.0)])
            .collect();
        Fixture {
            model,
            ws,
            states,
            next: 0,
        }
    }

    fn state(&mut self) -> [JointVector<N>; 3] {
        self.next = (self.next + 1) % self.states.len();
        self.states[self.next]
    }
}

fn benches(c: &mut Criterion) {
    robot::<6>(c, "irb120", &config::irb120_config_path());
    let panda =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/robots/panda/panda.urdf");
    robot::<7>(c, "panda", &panda);
}

/// Every algorithm on one robot.
fn robot<const N: usize>(c: &mut Criterion, name: &str, path: &std::path::Path) {
    let mut group = c.benchmark_group(name);
    let mut f = Fixture::<N>::new(path);
    group.bench_function("rnea", |b| {
        b.iter(|| {
            let [q, qd, qdd] = f.state();
            black_box(dynamics::rnea(&f.model, &mut f.ws, &q, &qd, &qdd))
        })
    });
    group.bench_function("crba", |b| {
        b.iter(|| {
            let [q, ..] = f.state();
            black_box(dynamics::crba(&f.model, &mut f.ws, &q))
        })
    });
    group.bench_function("aba", |b| {
        b.iter(|| {
            let [q, qd, tau] = f.state();
            black_box(dynamics::aba(&f.model, &mut f.ws, &q, &qd, &tau))
        })
    });
    group.bench_function("gravity", |b| {
        b.iter(|| {
            let [q, ..] = f.state();
            black_box(dynamics::gravity(&f.model, &mut f.ws, &q))
        })
    });
    group.bench_function("coriolis_matrix", |b| {
        b.iter(|| {
            let [q, qd, _] = f.state();
            black_box(dynamics::coriolis_matrix(&f.model, &mut f.ws, &q, &qd))
        })
    });
    group.bench_function("forward_kinematics", |b| {
        b.iter(|| {
            let [q, ..] = f.state();
            dynamics::forward_kinematics(&f.model, &mut f.ws, &q);
            black_box(dynamics::flange_pose(&f.model, &f.ws))
        })
    });
    group.bench_function("jacobian", |b| {
        b.iter(|| {
            let [q, ..] = f.state();
            black_box(dynamics::flange_jacobian(&f.model, &mut f.ws, &q))
        })
    });
    group.bench_function("euler_lagrange_mass_matrix", |b| {
        b.iter(|| {
            let [q, ..] = f.state();
            black_box(euler_lagrange::mass_matrix(&f.model, &mut f.ws, &q))
        })
    });
    group.bench_function("euler_lagrange_coriolis_matrix", |b| {
        b.iter(|| {
            let [q, qd, _] = f.state();
            black_box(euler_lagrange::coriolis_matrix(
                &f.model, &mut f.ws, &q, &qd,
            ))
        })
    });
    group.finish();
}

criterion_group! {
    name = dynamics_benches;
    config = Criterion::default().sample_size(50).warm_up_time(std::time::Duration::from_millis(500)).measurement_time(std::time::Duration::from_secs(2));
    targets = benches
}
criterion_main!(dynamics_benches);
