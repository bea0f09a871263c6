//! What the recorder thread spends per row (criterion), on the rows of 2 s of the paper's
//! scenario (`ctc_friction`, the IRB 120, with its reference) and a HIL tick's timing:
//! - `recorder_row/csv`: one trajectory.csv line (`format_row`);
//! - `recorder_row/mcap`: one tick of run.mcap (`RunView::tick`: joint state, reference,
//!   timing, tf tree, zstd level 1), its file recreated every batch;
//! - `message/*`: the per-tick messages encoded alone (`view::reference_message`,
//!   `view::timing_message`, as `RunView::tick` calls them). `reference_json` and
//!   `timing_json` are the same messages as JSON, the encoding of `/armhil/reference` and
//!   `/armhil/timing` until 2026-12-24 (serde_json of the same fields): the baseline of
//!   `reference_cdr` and `timing_cdr`.
//!
//! In lockstep and `armhil sim` a run is not over until its recorder is, and a lockstep run
//! longer than the recorder's channel (30 s) runs at most at the recorder's rate.

use std::hint::black_box;
use std::path::Path;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion};

use armhil::record::{format_row, Row};
use armhil::sim::SimLoop;
use armhil::view::{RunView, TickTiming, ViewSetup};

/// The rows of 2 s of the paper's scenario.
fn paper_rows() -> Vec<Row<6>> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/scenarios/ctc_friction.toml");
    let mut setup = armhil::scenario::load::<6>(&path).expect("the paper's scenario loads");
    let mut run = SimLoop::new(&mut setup.plant, &mut setup.controller, &setup.settings);
    std::iter::from_fn(|| run.next_row()).collect()
}

/// A lockstep HIL tick's timing (no wake-up lateness in lockstep).
const TIMING: TickTiming = TickTiming {
    round_trip_us: 3.6,
    wake_lateness_us: f64::NAN,
    controller_compute_us: 0.6,
    plant_step_us: 3.3,
    missed: false,
    faulted: false,
};

fn recorder_row(c: &mut Criterion) {
    let rows = paper_rows();
    let model = armhil::config::load_model::<6>(&armhil::config::irb120_config_path()).unwrap();
    let mut group = c.benchmark_group("recorder_row");
    group.bench_function("csv", |b| {
        let mut line = String::with_capacity(1024);
        let mut k = 0;
        b.iter(|| {
            line.clear();
            format_row(&rows[k % rows.len()], &mut line);
            k += 1;
            black_box(line.len())
        })
    });
    let file =
        std::env::temp_dir().join(format!("armhil-bench-recorder-{}.mcap", std::process::id()));
    group.bench_function("mcap", |b| {
        b.iter_custom(|iters| {
            let _ = std::fs::remove_file(&file);
            let setup = ViewSetup {
                model: &model,
                with_reference: true,
                with_timing: true,
                live: None,
            };
            let mut view = RunView::create(&file, 1e-3, setup).expect("run.mcap is created");
            let start = Instant::now();
            for k in 0..iters as usize {
                view.tick(&rows[k % rows.len()], Some(&TIMING));
            }
            let elapsed = start.elapsed();
            view.finish().expect("run.mcap is closed");
            elapsed
        })
    });
    let _ = std::fs::remove_file(&file);
    group.finish();
}

fn messages(c: &mut Criterion) {
    let rows = paper_rows();
    let row = &rows[rows.len() / 2];
    let desired = row.desired.expect("the paper's scenario has a reference");
    let error = desired.q - row.q; // the JSON baseline's; reference_message computes its own
    let mut group = c.benchmark_group("message");
    group.bench_function("reference_cdr", |b| {
        b.iter(|| armhil::view::reference_message(black_box(&desired), &row.q))
    });
    group.bench_function("reference_json", |b| {
        #[derive(serde::Serialize)]
        struct Reference<'a> {
            error: &'a [f64],
            q_des: &'a [f64],
            qd_des: &'a [f64],
            qdd_des: &'a [f64],
        }
        b.iter(|| {
            serde_json::to_vec(&Reference {
                error: error.as_slice(),
                q_des: black_box(desired.q.as_slice()),
                qd_des: desired.qd.as_slice(),
                qdd_des: desired.qdd.as_slice(),
            })
            .unwrap()
        })
    });
    let t = black_box(TIMING);
    group.bench_function("timing_cdr", |b| {
        b.iter(|| armhil::view::timing_message(black_box(&t)))
    });
    group.bench_function("timing_json", |b| {
        #[derive(serde::Serialize)]
        struct Timing {
            controller_compute_us: Option<f64>,
            faulted: bool,
            missed: bool,
            plant_step_us: Option<f64>,
            round_trip_us: Option<f64>,
            wake_lateness_us: Option<f64>,
        }
        let finite = |v: f64| v.is_finite().then_some(v);
        b.iter(|| {
            serde_json::to_vec(&Timing {
                controller_compute_us: finite(t.controller_compute_us),
                faulted: t.faulted,
                missed: t.missed,
                plant_step_us: finite(t.plant_step_us),
                round_trip_us: finite(black_box(t.round_trip_us)),
                wake_lateness_us: finite(t.wake_lateness_us),
            })
            .unwrap()
        })
    });
    group.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().measurement_time(Duration::from_secs(3));
    targets = recorder_row, messages
}
criterion_main!(benches);
