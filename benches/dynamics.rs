//! Rigid-body dynamics of the IRB 120 (6 joints, D-H table) and the Franka Emika Panda (7
//! joints, configs/robots/panda/panda.urdf), ns per call. Harness (not criterion): this
//! machine's host steals time in bursts, which moves a mean by 30 % from one run to the next
//! while the fastest batches stay put, so it reports order statistics of batch means.
//!
//!   cargo bench --bench dynamics [-- --batches B] [--calls K]
//!
//! Each batch is K calls (default 1000), each on the next of 64 random states built outside
//! the timed loop; the functions take turns batch by batch, so a stall of the host lands on
//! all of them alike. Per function: the minimum, p10 and median of B batch means (default
//! 1500). benches/pinocchio/bench.cpp measures Pinocchio the same way (benches/README.md has
//! both). Writes target/bench-report/dynamics.md.

use std::hint::black_box;
use std::time::Instant;

#[path = "common/help.rs"]
mod help;
use armhil::config;
use armhil::dynamics::{self, euler_lagrange, JointVector, Workspace};
use armhil::model::RobotModel;
use armhil::rng::Rng;

struct Fixture<const N: usize> {
    model: RobotModel<N>,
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

/// A function timed: its name and one call on the fixture's next state.
type Timed<const N: usize> = (&'static str, fn(&mut Fixture<N>));

/// The functions timed.
fn functions<const N: usize>() -> Vec<Timed<N>> {
    vec![
        ("rnea", |f| {
            let [q, qd, qdd] = f.state();
            black_box(dynamics::rnea(&f.model, &mut f.ws, &q, &qd, &qdd));
        }),
        ("crba", |f| {
            let [q, ..] = f.state();
            black_box(dynamics::crba(&f.model, &mut f.ws, &q));
        }),
        ("aba", |f| {
            let [q, qd, tau] = f.state();
            black_box(dynamics::aba(&f.model, &mut f.ws, &q, &qd, &tau));
        }),
        ("gravity", |f| {
            let [q, ..] = f.state();
            black_box(dynamics::gravity(&f.model, &mut f.ws, &q));
        }),
        // Every body's pose in the base frame: what Pinocchio's forwardKinematics computes.
        ("forward_kinematics", |f| {
            let [q, ..] = f.state();
            dynamics::forward_kinematics(&f.model, &mut f.ws, &q);
            black_box(f.ws.body_pose(N - 1));
        }),
        ("flange_pose", |f| {
            let [q, ..] = f.state();
            dynamics::forward_kinematics(&f.model, &mut f.ws, &q);
            black_box(dynamics::flange_pose(&f.model, &f.ws));
        }),
        ("jacobian", |f| {
            let [q, ..] = f.state();
            black_box(dynamics::flange_jacobian(&f.model, &mut f.ws, &q));
        }),
        ("coriolis_matrix", |f| {
            let [q, qd, _] = f.state();
            black_box(dynamics::coriolis_matrix(&f.model, &mut f.ws, &q, &qd));
        }),
        ("euler_lagrange_mass_matrix", |f| {
            let [q, ..] = f.state();
            black_box(euler_lagrange::mass_matrix(&f.model, &mut f.ws, &q));
        }),
        ("euler_lagrange_coriolis_matrix", |f| {
            let [q, qd, _] = f.state();
            black_box(euler_lagrange::coriolis_matrix(
                &f.model, &mut f.ws, &q, &qd,
            ));
        }),
    ]
}

/// `[min, p10, p50]` of the batch means, ns per call.
fn order_statistics(mut batch_means: Vec<f64>) -> [f64; 3] {
    batch_means.sort_by(f64::total_cmp);
    let at = |p: f64| batch_means[((batch_means.len() - 1) as f64 * p).round() as usize];
    [at(0.0), at(0.1), at(0.5)]
}

/// Times every function on one robot; returns `(name, [min, p10, p50])` rows.
fn robot<const N: usize>(
    path: &std::path::Path,
    batches: usize,
    calls: usize,
) -> Vec<(&'static str, [f64; 3])> {
    let mut fixture = Fixture::<N>::new(path);
    let functions = functions::<N>();
    let mut means = vec![Vec::with_capacity(batches); functions.len()];
    for (_, f) in &functions {
        for _ in 0..calls * 10 {
            f(&mut fixture); // warm-up
        }
    }
    for _ in 0..batches {
        for ((_, f), means) in functions.iter().zip(&mut means) {
            let start = Instant::now();
            for _ in 0..calls {
                f(&mut fixture);
            }
            means.push(start.elapsed().as_nanos() as f64 / calls as f64);
        }
    }
    functions
        .iter()
        .zip(means)
        .map(|((name, _), m)| (*name, order_statistics(m)))
        .collect()
}

/// What `--help` prints.
const USAGE: &str = "\
Rigid-body dynamics of the IRB 120 and the Panda, ns per call: the minimum, p10 and median
of batch means, the functions taking turns batch by batch. Writes
target/bench-report/dynamics.md.

Usage: cargo bench --bench dynamics [-- OPTIONS]

Options:
  --batches B   batches per function (default 1500)
  --calls K     calls per batch (default 1000)
  -h, --help    this text
";

fn main() {
    help::exit_if_asked(USAGE);
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str, default: usize| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1))
            .map_or(default, |v| {
                v.parse().unwrap_or_else(|_| {
                    eprintln!("dynamics: {flag}: '{v}' is not a count");
                    std::process::exit(2)
                })
            })
    };
    let batches = value("--batches", 1500).max(1);
    let calls = value("--calls", 1000).max(1);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let irb120 = robot::<6>(&config::irb120_config_path(), batches, calls);
    let panda = robot::<7>(
        &root.join("configs/robots/panda/panda.urdf"),
        batches,
        calls,
    );
    let mut out = format!(
        "# Rigid-body dynamics, ns per call ({batches} batches of {calls} calls; min / p10 / \
         median of the batch means)\n\n\
         | function | IRB 120 min | p10 | median | Panda min | p10 | median |\n\
         |---|---:|---:|---:|---:|---:|---:|\n"
    );
    for ((name, a), (_, b)) in irb120.iter().zip(&panda) {
        out.push_str(&format!(
            "| {name} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} |\n",
            a[0], a[1], a[2], b[0], b[1], b[2]
        ));
    }
    print!("{out}");
    let dir = root.join("target/bench-report");
    let written =
        std::fs::create_dir_all(&dir).and_then(|_| std::fs::write(dir.join("dynamics.md"), &out));
    if let Err(e) = written {
        eprintln!("dynamics: {}: {e}", dir.display());
    }
}
