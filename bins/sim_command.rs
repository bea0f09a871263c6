//! `armhil sim`: load a scenario, run it offline, write the outputs, print a summary.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use armhil::config::{ConfigError, RobotDescription};
use armhil::control::Controller;
use armhil::record::{
    Row, RunRecord, RunSummary, SimSummary, SummaryAccumulator, TrajectoryCsvWriter,
};
use armhil::scenario::{Scenario, SimSetup};
use armhil::sim;
use armhil::view::{RunView, ViewSetup, RUN_MCAP};

/// The plots show at most this many rows per run (every k-th of a longer one); the CSV has
/// them all, streamed as the run goes.
const MAX_PLOTTED_ROWS: usize = 20_000;

pub fn run(
    scenario_path: Option<&Path>,
    duration_s: Option<f64>,
    out: Option<&Path>,
    plots: bool,
) -> ExitCode {
    // Ctrl-C (or SIGTERM) stops the loop; the rows simulated so far are written and closed.
    armhil::timing::install_stop_handler();
    let (mut scenario, origin) = match armhil::scenario::load_scenario(scenario_path) {
        Ok(x) => x,
        Err(e) => return super::bad_input(e),
    };
    if let Some(d) = duration_s {
        scenario.duration_s = d;
        if let Err(e) = scenario.validate() {
            return super::bad_input(e.set_by("duration_s", "--duration").in_file(&origin));
        }
    }
    let robot = match scenario.load_robot() {
        Ok(r) => r,
        Err(e) => return super::bad_input(e),
    };
    let dof = robot.dof();
    let out_parent = PathBuf::from("out").join(&scenario.name);
    armhil::with_dof!(dof, N => run_for::<N>(&scenario, robot, &origin, (out, &out_parent), plots),
    else super::bad_input(ConfigError::Unsupported {
        file: origin.clone(),
        what: format!("{dof} joints (armhil handles 1 to {})", armhil::dispatch::MAX_DOF),
    }))
}

/// What one simulated model leaves behind: its CSV (and, for the plant, run.mcap), as it
/// goes, its summary, and a decimated copy of its rows for the plots.
struct Track<const N: usize> {
    path: PathBuf,
    csv: TrajectoryCsvWriter,
    view: Option<RunView<N>>,
    summary: SummaryAccumulator<N>,
    plotted: Vec<Row<N>>,
}

impl<const N: usize> Track<N> {
    fn create(
        path: &Path,
        comment: &str,
        with_reference: bool,
        view: Option<RunView<N>>,
    ) -> std::io::Result<Self> {
        Ok(Track {
            path: path.to_path_buf(),
            csv: TrajectoryCsvWriter::create::<N>(path, comment, with_reference)?,
            view,
            summary: SummaryAccumulator::new(),
            plotted: Vec::new(),
        })
    }

    /// Adds a row; a write error comes with the CSV's path.
    fn add(
        &mut self,
        k: usize,
        row: &Row<N>,
        plot_every: usize,
    ) -> Result<(), (PathBuf, std::io::Error)> {
        self.summary.add(row);
        if k.is_multiple_of(plot_every) {
            self.plotted.push(*row);
        }
        if let Some(view) = &mut self.view {
            view.tick(row, None);
        }
        self.csv.write(row).map_err(|e| (self.path.clone(), e))
    }

    /// Closes the CSV; the summary and the plotted rows of the run.
    fn finish(self, run: &sim::SimLoop<N>) -> std::io::Result<(RunSummary, RunRecord<N>)> {
        self.csv.finish()?;
        if let Some(view) = self.view {
            view.finish().map_err(std::io::Error::other)?;
        }
        let record = RunRecord {
            rows: self.plotted,
            faults: *run.faults(),
            friction_work: *run.friction_work(),
        };
        Ok((
            self.summary.finish(&record.faults, &record.friction_work),
            record,
        ))
    }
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
    } = match armhil::scenario::build_for::<N>(scenario, robot, origin) {
        Ok(s) => s,
        Err(e) => return super::bad_input(e),
    };
    // A folder of its own (see armhil::record::RunFolder): no earlier run is overwritten.
    let folder = match armhil::record::RunFolder::create(out, out_parent) {
        Ok(f) => f,
        Err(e) => return super::bad_input(e),
    };
    let out_dir = &folder.path().to_path_buf();
    armhil::note!("armhil sim: {name}: {}", scenario.description);
    let comment = format!(
        "armhil sim {name}: {}; tau = torque held over [t, t + period); e = q_des - q",
        scenario.description
    );
    let with_reference = controller.desired(0.0).is_some();
    let plot_every = (settings.steps() + 1).div_ceil(MAX_PLOTTED_ROWS).max(1);
    let csv = out_dir.join("trajectory.csv");
    let ideal_csv = out_dir.join("trajectory_ideal.csv");
    let mcap = out_dir.join(RUN_MCAP);
    let view = RunView::create(
        &mcap,
        settings.period_s,
        ViewSetup {
            model: plant.model(),
            with_reference,
            with_timing: false,
            live: None,
        },
    );
    let view = match view {
        Ok(v) => v,
        Err(e) => return io_failure(&mcap, std::io::Error::other(e)),
    };
    let mut track = match Track::<N>::create(&csv, &comment, with_reference, Some(view)) {
        Ok(t) => t,
        Err(e) => return io_failure(&csv, e),
    };
    // The ideal twin runs beside the plant, period by period, with its own copy of the
    // controller (reset at the start, as the plant's).
    let mut ideal_controller = controller.clone();
    let mut ideal_plant = ideal_plant;
    let ideal = match ideal_plant.as_mut() {
        Some(p) => match Track::<N>::create(
            &ideal_csv,
            &format!("{comment} (ideal model)"),
            with_reference,
            None,
        ) {
            Ok(t) => Some((t, sim::SimLoop::new(p, &mut ideal_controller, &settings))),
            Err(e) => return io_failure(&ideal_csv, e),
        },
        None => None,
    };
    let mut plant_run = sim::SimLoop::new(&mut plant, &mut controller, &settings);
    let (mut ideal_track, mut ideal_run) = ideal.unzip();
    let streamed = match stream(
        &mut plant_run,
        ideal_run.as_mut(),
        (&mut track, ideal_track.as_mut()),
        plot_every,
    ) {
        Ok(s) => s,
        Err((path, e)) => return io_failure(&path, e),
    };
    let (plant_summary, record) = match track.finish(&plant_run) {
        Ok(x) => x,
        Err(e) => return io_failure(&csv, e),
    };
    let mut written = vec![csv.clone(), mcap.clone()];
    let ideal = match ideal_track.zip(ideal_run) {
        Some((t, run)) => match t.finish(&run) {
            Ok(x) => {
                written.push(ideal_csv.clone());
                Some(x)
            }
            Err(e) => return io_failure(&ideal_csv, e),
        },
        None => None,
    };
    let Streamed {
        max_abs_diff,
        wall_time_s,
        interrupted_at_s,
    } = streamed;
    let simulated_s = interrupted_at_s.unwrap_or(settings.duration_s);
    let summary = SimSummary {
        scenario: name.clone(),
        duration_s: settings.duration_s,
        period_s: settings.period_s,
        plant: plant_summary,
        ideal_model: ideal.as_ref().map(|(s, _)| s.clone()),
        max_abs_plant_minus_ideal_q_rad: ideal.as_ref().map(|_| max_abs_diff.to_vec()),
        wall_time_s,
        real_time_factor: simulated_s / wall_time_s.max(1e-12),
        interrupted_at_s,
    };
    let summary_path = out_dir.join("summary.json");
    let json = serde_json::to_string_pretty(&summary).expect("summary serialises");
    if let Err(e) = std::fs::write(&summary_path, json + "\n") {
        return io_failure(&summary_path, e);
    }
    written.push(summary_path);
    if plots {
        match armhil::plot::write_plots(out_dir, &record, ideal.as_ref().map(|(_, r)| r)) {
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
    if let Some(t) = interrupted_at_s {
        armhil::note!(
            "armhil sim: interrupted by signal {} at t = {t:.3} s: the files hold the rows up to it",
            armhil::timing::stop_signal()
        );
        return ExitCode::from(armhil::exit_code::FAILED);
    }
    diverged_exit(&summary).unwrap_or(ExitCode::SUCCESS)
}

/// Rows in flight between the loop and the thread that writes them (about 0.7 kB each with
/// the ideal twin's): the loop runs ahead of the files by up to this many periods.
const ROWS_IN_FLIGHT: usize = 4096;

/// What [`stream`] measured.
struct Streamed<const N: usize> {
    /// The largest |q_plant - q_ideal| per joint, rad.
    max_abs_diff: [f64; N],
    /// The plant's loop alone, s.
    wall_time_s: f64,
    /// The last row's time when a signal stopped the run, s.
    interrupted_at_s: Option<f64>,
}

/// Runs the plant (and its ideal twin, period by period beside it) to the end or to a
/// SIGINT/SIGTERM, with a progress line every 0.25 s, while a thread of its own writes the
/// tracks (both CSVs and run.mcap): the files take about twice the loop's time, and on a
/// second core they no longer add to it. A write error stops the run and comes with its
/// file's path.
fn stream<const N: usize>(
    plant_run: &mut sim::SimLoop<N>,
    mut ideal_run: Option<&mut sim::SimLoop<N>>,
    (track, mut ideal_track): (&mut Track<N>, Option<&mut Track<N>>),
    plot_every: usize,
) -> Result<Streamed<N>, (PathBuf, std::io::Error)> {
    let (rows, written) = crossbeam_channel::bounded::<(Row<N>, Option<Row<N>>)>(ROWS_IN_FLIGHT);
    std::thread::scope(|scope| {
        let writer = scope.spawn(move || {
            for (k, (row, ideal_row)) in written.into_iter().enumerate() {
                track.add(k, &row, plot_every)?;
                if let (Some(t), Some(r)) = (ideal_track.as_deref_mut(), ideal_row) {
                    t.add(k, &r, plot_every)?;
                }
            }
            Ok(())
        });
        let mut max_abs_diff = [0.0_f64; N];
        let mut last_print = Instant::now();
        let mut plant_wall = std::time::Duration::ZERO;
        let duration = plant_run.duration_s();
        let (mut interrupted_at_s, mut last_t) = (None, 0.0);
        for k in 0.. {
            if armhil::timing::stop_requested() {
                interrupted_at_s = Some(last_t);
                break;
            }
            let started = Instant::now();
            let Some(row) = plant_run.next_row() else {
                break;
            };
            plant_wall += started.elapsed();
            last_t = row.t;
            let ideal_row = ideal_run.as_deref_mut().map(|run| {
                let ideal_row = run.next_row().expect("the twin has as many periods");
                for i in 0..N {
                    max_abs_diff[i] = max_abs_diff[i].max((row.q[i] - ideal_row.q[i]).abs());
                }
                ideal_row
            });
            if k % 100 == 99 && last_print.elapsed().as_secs_f64() >= 0.25 {
                armhil::note!("  t = {:.2} / {duration:.2} s", row.t);
                last_print = Instant::now();
            }
            if rows.send((row, ideal_row)).is_err() {
                break; // the writer stopped on an error, which its join gives
            }
        }
        drop(rows);
        let wrote = writer.join().expect("the track writer does not panic");
        wrote.map(|()| Streamed {
            max_abs_diff,
            wall_time_s: plant_wall.as_secs_f64(),
            interrupted_at_s,
        })
    })
}

/// Exit code 4 with a message naming the run whose integration broke down, if one did.
fn diverged_exit(summary: &SimSummary) -> Option<ExitCode> {
    let largest = |v: &[f64]| v.iter().fold(0.0_f64, |a, b| a.max(*b));
    for (label, run) in std::iter::once(("plant", &summary.plant))
        .chain(summary.ideal_model.iter().map(|i| ("ideal model", i)))
    {
        if run.diverged {
            armhil::note!(
                "armhil sim: DIVERGED: the {label}'s integration broke down ({} state resets, max |q| {:.3e} rad, max |qd| {:.3e} rad/s): these results are not physical",
                run.faults.state_resets,
                largest(&run.max_abs_q_rad),
                largest(&run.max_abs_qd_rad_s),
            );
            return Some(ExitCode::from(armhil::exit_code::DIVERGED));
        }
    }
    None
}

fn io_failure(path: &Path, e: std::io::Error) -> ExitCode {
    armhil::note!("armhil sim: error: {}: {e}", path.display());
    ExitCode::FAILURE
}
