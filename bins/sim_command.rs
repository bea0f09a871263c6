//! `armhil sim`: load a scenario, run it offline, write the outputs, print a summary.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use armhil::config::{ConfigError, RobotDescription, Scenario};
use armhil::sim::{self, RunSummary, SimSetup, SimSummary};

/// The most periods `armhil sim` runs: it keeps every row in memory (~0.3 kB each, twice with
/// the ideal twin), so 2e6 periods is ~1.2 GB.
const MAX_SIM_PERIODS: usize = 2_000_000;

pub fn run(scenario_path: Option<&Path>, out: Option<&Path>, plots: bool) -> ExitCode {
    let (scenario, origin) = match armhil::config::load_scenario(scenario_path) {
        Ok(x) => x,
        Err(e) => return super::bad_input(e),
    };
    let robot = match scenario.load_robot() {
        Ok(r) => r,
        Err(e) => return super::bad_input(e),
    };
    let dof = robot.dof();
    let out_parent = PathBuf::from("out").join(&scenario.name);
    armhil::with_dof!(dof, N => run_for::<N>(&scenario, robot, &origin, (out, &out_parent), plots),
    else super::bad_input(ConfigError::Unsupported {
        file: origin.clone(),
        what: format!("{dof} joints (armhil handles 1 to 8)"),
    }))
}

fn run_for<const N: usize>(
    scenario: &Scenario,
    robot: RobotDescription,
    origin: &Path,
    (out, out_parent): (Option<&Path>, &Path),
    plots: bool,
) -> ExitCode {
    let SimSetup {
        name,
        mut plant,
        ideal_plant,
        mut controller,
        settings,
    } = match sim::build_for::<N>(scenario, robot, origin) {
        Ok(s) => s,
        Err(e) => return super::bad_input(e),
    };
    if settings.steps() > MAX_SIM_PERIODS {
        return super::bad_input(format!(
            "{}: duration_s / period_s = {} periods: `armhil sim` keeps a run in memory and takes at most {MAX_SIM_PERIODS}; for longer runs use `armhil-plant --mode lockstep` (it streams the recording to disk)",
            origin.display(),
            settings.steps()
        ));
    }
    // A folder of its own (see armhil::record::RunFolder): no earlier run is overwritten.
    let folder = match armhil::record::RunFolder::create(out, out_parent) {
        Ok(f) => f,
        Err(e) => return super::bad_input(e),
    };
    let out_dir = &folder.path().to_path_buf();
    armhil::note!("armhil sim: {name}: {}", scenario.description);
    let duration = settings.duration_s;
    let mut last_print = Instant::now();
    let mut progress = |label: &str, t: f64| {
        if last_print.elapsed().as_secs_f64() >= 0.25 {
            armhil::note!("  {label}: t = {t:.2} / {duration:.2} s");
            last_print = Instant::now();
        }
    };
    let started = Instant::now();
    let record = sim::simulate(&mut plant, &mut controller, &settings, &mut |t| {
        progress("plant", t)
    });
    let wall_time_s = started.elapsed().as_secs_f64();
    let ideal = ideal_plant.map(|mut ideal| {
        sim::simulate(&mut ideal, &mut controller, &settings, &mut |t| {
            progress("ideal model", t)
        })
    });

    let comment = format!(
        "armhil sim {name}: {}; tau = torque held over [t, t + period); e = q_des - q",
        scenario.description
    );
    let mut written = vec![];
    let csv = out_dir.join("trajectory.csv");
    if let Err(e) = sim::write_trajectory_csv(&csv, &comment, &record.rows) {
        return io_failure(&csv, e);
    }
    written.push(csv);
    if let Some(ideal) = &ideal {
        let csv = out_dir.join("trajectory_ideal.csv");
        if let Err(e) =
            sim::write_trajectory_csv(&csv, &format!("{comment} (ideal model)"), &ideal.rows)
        {
            return io_failure(&csv, e);
        }
        written.push(csv);
    }
    let summary = SimSummary {
        scenario: name.clone(),
        duration_s: settings.duration_s,
        period_s: settings.period_s,
        plant: RunSummary::of(&record),
        ideal_model: ideal.as_ref().map(RunSummary::of),
        max_abs_plant_minus_ideal_q_rad: ideal.as_ref().map(|ideal| {
            (0..N)
                .map(|i| {
                    record
                        .rows
                        .iter()
                        .zip(&ideal.rows)
                        .fold(0.0_f64, |m, (a, b)| m.max((a.q[i] - b.q[i]).abs()))
                })
                .collect()
        }),
        wall_time_s,
        real_time_factor: settings.duration_s / wall_time_s.max(1e-12),
    };
    let summary_path = out_dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
    if let Err(e) = std::fs::write(&summary_path, json + "\n") {
        return io_failure(&summary_path, e);
    }
    written.push(summary_path);
    if plots {
        match sim::write_plots(out_dir, &record, ideal.as_ref()) {
            Ok(paths) => written.extend(paths),
            Err(e) => {
                armhil::note!("armhil sim: error: plots: {e}");
                return ExitCode::FAILURE;
            }
        }
    }
    armhil::say!("{}", summary.table());
    for path in &written {
        armhil::say!("wrote {}", path.display());
    }
    if let Err(e) = folder.complete(&[]) {
        return io_failure(out_dir, e);
    }
    for (label, run) in std::iter::once(("plant", &summary.plant))
        .chain(summary.ideal_model.iter().map(|i| ("ideal model", i)))
    {
        if run.diverged {
            armhil::note!(
                "armhil sim: DIVERGED: the {label}'s integration broke down ({} state resets, max |q| {:.3e} rad, max |qd| {:.3e} rad/s): these results are not physical",
                run.faults.state_resets,
                run.max_abs_q_rad.iter().fold(0.0_f64, |a, b| a.max(*b)),
                run.max_abs_qd_rad_s.iter().fold(0.0_f64, |a, b| a.max(*b)),
            );
            return ExitCode::from(armhil::exit_code::DIVERGED);
        }
    }
    ExitCode::SUCCESS
}

fn io_failure(path: &Path, e: std::io::Error) -> ExitCode {
    armhil::note!("armhil sim: error: {}: {e}", path.display());
    ExitCode::FAILURE
}
