//! Work-precision of the plant's integrators beside MuJoCo's, on the reference's frictionless
//! open-loop scenario (configs/scenarios/open_loop_ideal.toml, tests/data/traj_a_open_loop.csv:
//! tau(t) = g(q(t)) + A sin(2 pi t), 2 s from rest, the reference integrated by RK4 at
//! 12.5 us). Harness, not criterion: each setting is a point (error, cost), not a time.
//!
//!   cargo bench --bench work_precision [-- --repeats R] [--mujoco-python PYTHON]
//!
//! - error: max over the 2001 samples (1 ms apart) and the six joints of
//!   `|q - q_ref| / max(1, |q_ref|)` (rad; relative on joint 6, which spins up to 1547 rad);
//! - cost: wall time of one 2 s run, as ms of wall time per simulated second: the fastest of
//!   R rounds (the median is listed too). Each round times every setting once, armhil's and
//!   MuJoCo's in turn, so a slow spell of the host lands on all of them alike. armhil:
//!   `sim::simulate` (plant + the open-loop controller, rows kept in memory, no files).
//!   MuJoCo: benches/mujoco/open_loop.c, built here against the `mujoco` wheel's own C
//!   library (`mj_step` only), one process per timed run (after one unmeasured run in it).
//!
//! MuJoCo runs when `PYTHON -c "import mujoco"` works (PYTHON: `--mujoco-python`, else
//! `$ARMHIL_MUJOCO_PYTHON`, else `python3`): `python3 -m venv /tmp/mj && /tmp/mj/bin/pip
//! install mujoco`, then `--mujoco-python /tmp/mj/bin/python`. Writes
//! target/bench-report/work-precision.{md,png}.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

#[allow(dead_code)]
#[path = "../tests/common/trajectory_csv.rs"]
mod trajectory_csv;

#[path = "common/help.rs"]
mod help;
#[path = "common/order.rs"]
mod order;
use armhil::plant::Integrator;
use armhil::plot::{plot_work_precision, WorkPrecisionSeries};
use armhil::scenario::Scenario;

/// The scenario's length, s (the reference's, and what benches/mujoco/open_loop.c runs).
const SCENARIO_DURATION_S: f64 = 2.0;

/// The reference's q at every 1 ms, `[t, q1..q6]`.
type Samples = Vec<[f64; 7]>;

/// One setting's result.
struct Point {
    family: &'static str,
    setting: String,
    /// Integration step, s.
    dt: f64,
    error: f64,
    /// Wall time per simulated second, ms: the fastest run (the figure compared: this host
    /// only ever adds time) and the median.
    cost_ms: f64,
    median_ms: f64,
}

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// What `--help` prints.
const USAGE: &str = "\
Work-precision of the plant's integrators beside MuJoCo's (when its Python package is
installed) on the frictionless open-loop reference scenario: error against cost per
simulated second. Writes target/bench-report/work-precision.{md,png}.

Usage: cargo bench --bench work_precision [-- OPTIONS]

Options:
  --repeats R              timed rounds per setting (default 11)
  --mujoco-python PYTHON   a Python with `mujoco` installed (default $ARMHIL_MUJOCO_PYTHON,
                           else python3)
  -h, --help               this text
";

fn main() {
    help::exit_if_asked(USAGE);
    let args: Vec<String> = std::env::args().skip(1).collect();
    let value = |flag: &str| {
        args.iter()
            .position(|a| a == flag)
            .and_then(|i| args.get(i + 1).cloned())
    };
    let repeats: usize = value("--repeats").map_or(11, |v| {
        v.parse()
            .unwrap_or_else(|_| fail(&format!("--repeats: '{v}' is not a count")))
    });
    let python = value("--mujoco-python")
        .or_else(|| std::env::var("ARMHIL_MUJOCO_PYTHON").ok())
        .unwrap_or_else(|| "python3".into());
    let reference = read_q_csv(&root().join("tests/data/traj_a_open_loop.csv"));
    let out_dir = root().join("target/bench-report");
    std::fs::create_dir_all(&out_dir).unwrap_or_else(|e| fail(&format!("{e}")));

    let mut settings = armhil_settings(&reference);
    let mujoco = match find_mujoco(&python) {
        Ok((dir, version)) => {
            eprintln!("MuJoCo {version} from {}", dir.display());
            let program = build_mujoco_program(&dir, &out_dir);
            settings.extend(mujoco_settings(&program, &reference, &out_dir));
            format!("MuJoCo {version} (C library of the `mujoco` wheel)")
        }
        Err(why) => {
            eprintln!("MuJoCo: not run ({why})");
            format!("MuJoCo: not run ({why})")
        }
    };
    let points = measure(settings, repeats, SCENARIO_DURATION_S);
    let report = report(&points, &mujoco, repeats);
    print!("{report}");
    let md = out_dir.join("work-precision.md");
    std::fs::write(&md, &report).unwrap_or_else(|e| fail(&format!("{}: {e}", md.display())));
    let png = out_dir.join("work-precision.png");
    plot(&points, &png);
    eprintln!("wrote {} and {}", md.display(), png.display());
}

fn fail(message: &str) -> ! {
    eprintln!("work_precision: {message}");
    std::process::exit(2)
}

/// The `t,q1..q6` columns of a trajectory CSV (the tests' reader, `#` lines skipped).
fn read_q_csv(path: &Path) -> Samples {
    let table = trajectory_csv::read_trajectory_csv(path).unwrap_or_else(|e| fail(&e));
    let columns: Vec<usize> = ["t", "q1", "q2", "q3", "q4", "q5", "q6"]
        .iter()
        .map(|name| {
            table
                .column(name)
                .unwrap_or_else(|| fail(&format!("{}: no column '{name}'", path.display())))
        })
        .collect();
    table
        .rows
        .iter()
        .map(|row| std::array::from_fn(|k| row[columns[k]]))
        .collect()
}

/// `max |q - q_ref| / max(1, |q_ref|)` over samples and joints; infinite if the sample
/// times or counts differ or a value is not finite.
fn error_against(reference: &Samples, run: &Samples) -> f64 {
    if reference.len() != run.len() {
        return f64::INFINITY;
    }
    let mut worst = 0.0_f64;
    for (r, x) in reference.iter().zip(run) {
        if (r[0] - x[0]).abs() > 1e-9 {
            return f64::INFINITY;
        }
        for j in 1..7 {
            let e = (x[j] - r[j]).abs() / r[j].abs().max(1.0);
            if !e.is_finite() {
                return f64::INFINITY;
            }
            worst = worst.max(e);
        }
    }
    worst
}

/// A setting being measured: what it is, its error, and one timed run of it (seconds for
/// the 2 s scenario).
struct Setting {
    family: &'static str,
    setting: String,
    /// Integration step, s.
    dt: f64,
    error: f64,
    run: Box<dyn FnMut() -> f64>,
}

/// Times every setting `rounds` times, the settings taking turns round by round (a slow
/// spell of the host lands on all of them alike, not on whichever was being measured).
fn measure(mut settings: Vec<Setting>, rounds: usize, duration_s: f64) -> Vec<Point> {
    let mut times = vec![Vec::with_capacity(rounds); settings.len()];
    for round in 0..rounds {
        for (setting, times) in settings.iter_mut().zip(&mut times) {
            times.push((setting.run)());
        }
        eprintln!("round {}/{rounds} done", round + 1);
    }
    settings
        .into_iter()
        .zip(times)
        .map(|(s, times)| {
            let (median, fastest, _) = order::median_range(&times);
            Point {
                family: s.family,
                setting: s.setting,
                dt: s.dt,
                error: s.error,
                cost_ms: fastest * 1e3 / duration_s,
                median_ms: median * 1e3 / duration_s,
            }
        })
        .collect()
}

/// armhil's settings: RK4 and semi-implicit Euler, each with 1 ms / substeps; the error from
/// one unmeasured run.
fn armhil_settings(reference: &Samples) -> Vec<Setting> {
    let scenario_path = root().join("configs/scenarios/open_loop_ideal.toml");
    let base = Scenario::load(&scenario_path).unwrap_or_else(|e| fail(&format!("{e}")));
    if base.duration_s != SCENARIO_DURATION_S {
        fail(&format!(
            "{}: duration_s = {}, the reference has {SCENARIO_DURATION_S} s",
            scenario_path.display(),
            base.duration_s
        ));
    }
    let model = armhil::config::load_model::<6>(&armhil::config::irb120_config_path())
        .unwrap_or_else(|e| fail(&format!("{e}")));
    let families = [
        (Integrator::Rk4, "armhil RK4", [1, 2, 4, 8].as_slice()),
        (
            Integrator::SemiImplicitEuler,
            "armhil semi-implicit Euler",
            [1, 2, 4, 8, 16, 32].as_slice(),
        ),
    ];
    let mut settings = Vec::new();
    for (integrator, family, substeps) in families {
        for &n in substeps {
            let mut scenario = base.clone();
            scenario.plant.integrator = integrator;
            scenario.plant.substeps = n;
            let model = model.clone();
            let run = move || {
                let mut setup = armhil::scenario::build::<6>(&scenario, model.clone())
                    .unwrap_or_else(|e| fail(&format!("{e:?}")));
                let start = Instant::now();
                let record = armhil::sim::simulate(
                    &mut setup.plant,
                    &mut setup.controller,
                    &setup.settings,
                    &mut |_| {},
                );
                (start.elapsed().as_secs_f64(), record)
            };
            let (_, record) = run();
            let samples: Samples = record
                .rows
                .iter()
                .map(|row| std::array::from_fn(|k| if k == 0 { row.t } else { row.q[k - 1] }))
                .collect();
            settings.push(Setting {
                family,
                setting: format!("{n} substep{}", if n == 1 { "" } else { "s" }),
                dt: base.period_s / n as f64,
                error: error_against(reference, &samples),
                run: Box::new(move || run().0),
            });
        }
    }
    settings
}

/// The `mujoco` package's directory and version, from `python`.
fn find_mujoco(python: &str) -> Result<(PathBuf, String), String> {
    let output = Command::new(python)
        .args([
            "-c",
            "import mujoco, os; print(os.path.dirname(mujoco.__file__)); print(mujoco.__version__)",
        ])
        .output()
        .map_err(|e| format!("{python}: {e}"))?;
    if !output.status.success() {
        return Err(format!(
            "{python} cannot import mujoco; pass --mujoco-python PYTHON of a venv with `pip install mujoco`"
        ));
    }
    let text = String::from_utf8_lossy(&output.stdout);
    let mut lines = text.lines();
    let dir = PathBuf::from(lines.next().unwrap_or_default());
    let version = lines.next().unwrap_or_default().to_string();
    if !dir.join("include/mujoco/mujoco.h").is_file() {
        return Err(format!("{}: no include/mujoco/mujoco.h", dir.display()));
    }
    Ok((dir, version))
}

/// Compiles benches/mujoco/open_loop.c against the wheel's library; returns the program.
fn build_mujoco_program(mujoco_dir: &Path, out_dir: &Path) -> PathBuf {
    let library = std::fs::read_dir(mujoco_dir)
        .unwrap_or_else(|e| fail(&format!("{}: {e}", mujoco_dir.display())))
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .find(|name| name.starts_with("libmujoco.so"))
        .unwrap_or_else(|| fail(&format!("{}: no libmujoco.so*", mujoco_dir.display())));
    let program = out_dir.join("mujoco-open-loop");
    let status = Command::new("cc")
        .arg("-O2")
        .arg(root().join("benches/mujoco/open_loop.c"))
        .arg("-I")
        .arg(mujoco_dir.join("include"))
        .arg("-L")
        .arg(mujoco_dir)
        .arg(format!("-l:{library}"))
        .arg(format!("-Wl,-rpath,{}", mujoco_dir.display()))
        .arg("-lm")
        .arg("-o")
        .arg(&program)
        .status()
        .unwrap_or_else(|e| fail(&format!("cc: {e}")));
    if !status.success() {
        fail("cc could not build benches/mujoco/open_loop.c");
    }
    program
}

/// One run of `program` for a setting: `runs` runs of the scenario (the first writes `csv`
/// and is not timed when there are more), the fastest timed run's seconds.
fn mujoco_run(program: &Path, integrator: &str, dt: f64, runs: usize, csv: &Path) -> f64 {
    let output = Command::new(program)
        .arg(root().join("tests/data/irb120_paper.urdf"))
        .arg(integrator)
        .arg(dt.to_string())
        .arg(runs.to_string())
        .arg(csv)
        .output()
        .unwrap_or_else(|e| fail(&format!("{}: {e}", program.display())));
    let text = String::from_utf8_lossy(&output.stdout);
    let ns: Vec<f64> = text
        .split_whitespace()
        .skip(1)
        .filter_map(|v| v.parse().ok())
        .collect();
    let &[_median_ns, min_ns] = ns.as_slice() else {
        fail(&format!(
            "{} {integrator} {dt}: {}{}",
            program.display(),
            text,
            String::from_utf8_lossy(&output.stderr)
        ))
    };
    min_ns / 1e9
}

/// MuJoCo's Euler, implicitfast and RK4 at 1, 0.5 and 0.1 ms; the error from the samples of
/// a first run, each timed run one run after an unmeasured one in a fresh process.
fn mujoco_settings(program: &Path, reference: &Samples, out: &Path) -> Vec<Setting> {
    let mut settings = Vec::new();
    for (integrator, family) in [
        ("euler", "MuJoCo Euler"),
        ("implicitfast", "MuJoCo implicitfast"),
        ("rk4", "MuJoCo RK4"),
    ] {
        for dt in [1e-3, 5e-4, 1e-4] {
            let csv = out.join(format!("mujoco-{integrator}-{dt}.csv"));
            mujoco_run(program, integrator, dt, 1, &csv);
            let program = program.to_path_buf();
            settings.push(Setting {
                family,
                setting: format!("{} ms", dt * 1e3),
                dt,
                error: error_against(reference, &read_q_csv(&csv)),
                run: Box::new(move || mujoco_run(&program, integrator, dt, 2, &csv)),
            });
        }
    }
    settings
}

/// Errors within this factor of a level count as reaching it: the same method (semi-implicit
/// Euler, RK4) at the same step gives the same error to two or three digits, not to the bit.
const SAME_LEVEL: f64 = 1.01;

/// The cheapest point of the families starting with `prefix` whose error is at most `level`
/// (within [`SAME_LEVEL`]).
fn cheapest<'a>(points: &'a [Point], prefix: &str, level: f64) -> Option<&'a Point> {
    points
        .iter()
        .filter(|p| p.family.starts_with(prefix) && p.error <= level * SAME_LEVEL)
        .min_by(|a, b| a.cost_ms.total_cmp(&b.cost_ms))
}

fn report(points: &[Point], mujoco: &str, repeats: usize) -> String {
    let mut out = String::new();
    out.push_str(&format!(
        "# Work-precision: open loop, frictionless IRB 120, 2 s\n\n{mujoco}; cost = wall time \
         per simulated second, fastest and median of {repeats} rounds (each round times every \
         setting once, in turn, after one unmeasured run of each); the comparison uses the \
         fastest.\n\n\
         | integrator | setting | step | error (max rel.) | ms per simulated s, fastest | median |\n\
         |---|---|---:|---:|---:|---:|\n"
    ));
    for p in points {
        out.push_str(&format!(
            "| {} | {} | {:.1} us | {:.2e} | {:.3} | {:.3} |\n",
            p.family,
            p.setting,
            p.dt * 1e6,
            p.error,
            p.cost_ms,
            p.median_ms
        ));
    }
    let mut levels: Vec<f64> = points
        .iter()
        .filter(|p| p.family.starts_with("MuJoCo"))
        .map(|p| p.error)
        .collect();
    if levels.is_empty() {
        return out;
    }
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    out.push_str(
        "\nAt each accuracy level MuJoCo reaches: its fastest setting that reaches it, armhil's \
         fastest (an error within 1 % counts as reaching it), and how many times faster armhil \
         is (goal: at least 2).\n\n\
         | error at most | MuJoCo's fastest | ms/s | armhil's fastest | ms/s | armhil faster by |\n\
         |---:|---|---:|---|---:|---:|\n",
    );
    for level in levels {
        let m = cheapest(points, "MuJoCo", level).expect("the level is MuJoCo's own");
        match cheapest(points, "armhil", level) {
            Some(a) => out.push_str(&format!(
                "| {level:.2e} | {} {} | {:.3} | {} {} | {:.3} | {:.2}x |\n",
                m.family,
                m.setting,
                m.cost_ms,
                a.family,
                a.setting,
                a.cost_ms,
                m.cost_ms / a.cost_ms
            )),
            None => out.push_str(&format!(
                "| {level:.2e} | {} {} | {:.3} | none reaches it | | |\n",
                m.family, m.setting, m.cost_ms
            )),
        }
    }
    out
}

fn plot(points: &[Point], png: &Path) {
    let mut families: Vec<&str> = points.iter().map(|p| p.family).collect();
    families.dedup();
    let series: Vec<WorkPrecisionSeries> = families
        .iter()
        .map(|family| WorkPrecisionSeries {
            name: family,
            points: points
                .iter()
                .filter(|p| p.family == *family)
                .map(|p| (p.cost_ms, p.error, p.setting.clone()))
                .collect(),
        })
        .collect();
    if let Err(e) = plot_work_precision(
        png,
        "Work-precision: open loop, frictionless IRB 120 (2 s)",
        "wall time per simulated second [ms]",
        "max error |q - q_ref| / max(1, |q_ref|)",
        &series,
    ) {
        eprintln!("plot: {e}");
    }
}
