//! `armhil sim` end to end: files, columns, summary, plots, progress and errors.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use common::read_trajectory_csv;

fn out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("armhil-sim-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn armhil(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armhil"))
        .args(args)
        .output()
        .unwrap()
}

fn is_png(path: &Path) -> bool {
    std::fs::read(path).is_ok_and(|b| b.len() > 1000 && b.starts_with(b"\x89PNG\r\n\x1a\n"))
}

#[test]
fn default_scenario_writes_csv_summary_and_plots() {
    let dir = out_dir("default");
    let out = armhil(&["sim", "--out", dir.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("max|e| t>=0.5 s"),
        "summary table missing:\n{stdout}"
    );
    let table = read_trajectory_csv(&dir.join("trajectory.csv")).unwrap();
    assert_eq!(table.rows.len(), 2001);
    let reference =
        read_trajectory_csv(&common::reference_dir().join("traj_c_ctc_discrete_zoh.csv")).unwrap();
    assert_eq!(
        table.columns, reference.columns,
        "same columns as the reference CSVs"
    );
    // e = q_des - q in every row.
    let (q1, d1, e1) = (
        table.column("q1").unwrap(),
        table.column("q1_des").unwrap(),
        table.column("e1").unwrap(),
    );
    for r in &table.rows {
        assert!((r[d1] - r[q1] - r[e1]).abs() < 1e-12);
    }
    assert!(dir.join("trajectory_ideal.csv").is_file());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["scenario"], "ctc_friction");
    assert_eq!(
        summary["plant"]["max_abs_error_after_0p5s_rad"]
            .as_array()
            .unwrap()
            .len(),
        6
    );
    assert!(summary["plant"]["friction_energy_j"][0].as_f64().unwrap() > 0.0);
    assert_eq!(summary["plant"]["faults"]["non_finite_torque"], 0);
    for png in ["joints.png", "errors.png", "torques.png"] {
        assert!(is_png(&dir.join(png)), "{png} is not a PNG");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn open_loop_csv_has_the_reference_open_loop_columns() {
    let dir = out_dir("open-loop");
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/scenarios/open_loop_ideal.toml");
    let out = armhil(&[
        "sim",
        scenario.to_str().unwrap(),
        "--out",
        dir.to_str().unwrap(),
        "--no-plots",
    ]);
    assert!(out.status.success());
    let table = read_trajectory_csv(&dir.join("trajectory.csv")).unwrap();
    let reference =
        read_trajectory_csv(&common::reference_dir().join("traj_a_open_loop.csv")).unwrap();
    assert_eq!(table.columns, reference.columns);
    assert!(!dir.join("joints.png").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Simulates `path` for its robot's `N` joints and checks that nothing bad was counted.
fn assert_runs_clean<const N: usize>(path: &Path) {
    let scenario = armhil::scenario::Scenario::load(path).unwrap_or_else(|e| panic!("{e}"));
    let robot = scenario.load_robot().unwrap_or_else(|e| panic!("{e}"));
    let mut setup =
        armhil::scenario::build_for::<N>(&scenario, robot, path).unwrap_or_else(|e| panic!("{e}"));
    let record = armhil::sim::simulate(
        &mut setup.plant,
        &mut setup.controller,
        &setup.settings,
        &mut |_| {},
    );
    assert!(
        record.faults.is_clean(),
        "{}: {:?}",
        path.display(),
        record.faults
    );
    assert!(record
        .rows
        .iter()
        .all(|r| r.q.iter().all(|x| x.is_finite())));
}

#[test]
fn every_shipped_scenario_runs_clean() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/scenarios");
    let mut count = 0;
    for entry in std::fs::read_dir(&dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            let scenario = armhil::scenario::Scenario::load(&path).unwrap();
            match scenario.load_robot().unwrap().dof() {
                6 => assert_runs_clean::<6>(&path),
                7 => assert_runs_clean::<7>(&path),
                n => panic!(
                    "{}: a {n}-joint scenario is not covered here",
                    path.display()
                ),
            }
            count += 1;
        }
    }
    assert!(count >= 8);
}

fn bad_scenario(tag: &str, text: &str) -> (i32, String, PathBuf) {
    let dir = out_dir(tag);
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(&path, text).unwrap();
    let out_path = dir.join("out");
    let out = armhil(&[
        "sim",
        path.to_str().unwrap(),
        "--out",
        out_path.to_str().unwrap(),
    ]);
    let stderr = String::from_utf8_lossy(&out.stderr).to_string();
    assert!(
        !out_path.exists(),
        "nothing may be written on a config error"
    );
    std::fs::remove_dir_all(&dir).unwrap();
    (out.status.code().unwrap_or(-1), stderr, path)
}

fn ctc_text() -> String {
    std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/scenarios/ctc_friction.toml"),
    )
    .unwrap()
}

#[test]
fn bad_scenarios_exit_2_naming_field_and_value() {
    let cases = [
        (
            ctc_text().replace("duration_s = 2.0", "duration_s = -2.0"),
            vec!["duration_s", "-2.0", "positive"],
        ),
        (
            ctc_text().replace(
                "omega_n = [15.0, 15.0, 15.0, 25.0, 25.0, 30.0]",
                "omega_n = [15.0, 15.0]",
            ),
            vec!["controller.omega_n", "6 numbers"],
        ),
        (
            ctc_text().replace("friction = true", "friction = true\nfrction = 1"),
            vec!["unknown field", "frction"],
        ),
        (
            ctc_text().replace("friction = true", "friction = \"yes\""),
            vec!["friction", "invalid type"],
        ),
        (
            ctc_text().replace("kind = \"computed_torque\"", "kind = \"lqr\""),
            vec!["unknown variant", "lqr"],
        ),
        (
            ctc_text().replace("name = \"ctc_friction\"\n", ""),
            vec!["missing field", "name"],
        ),
        (
            ctc_text().replace(
                "omega_n = [15.0, 15.0, 15.0, 25.0, 25.0, 30.0]",
                "omega_n = [15.0, 15.0, 15.0, 25.0, 25.0, -30.0]",
            ),
            vec!["controller.omega_n[5]", "-30.0"],
        ),
        (
            ctc_text() + "\n[plant_model]\narmature = [0.1, 0.1, 0.1, 0.1, 0.1, nan]\n",
            vec!["plant_model.armature", "NaN"],
        ),
    ];
    for (text, expected) in cases {
        let (code, stderr, path) = bad_scenario("bad", &text);
        assert_eq!(code, 2, "{stderr}");
        assert!(
            stderr.contains(path.to_str().unwrap()),
            "file not named: {stderr}"
        );
        for e in expected {
            assert!(stderr.contains(e), "{stderr:?} lacks {e:?}");
        }
    }
    let out = armhil(&["sim", "/nonexistent/scenario.toml"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("/nonexistent/scenario.toml"));
}

#[test]
fn the_duration_option_replaces_the_scenarios_and_is_checked_as_it() {
    let dir = out_dir("duration");
    let out = armhil(&[
        "sim",
        "--duration",
        "0.25",
        "--no-plots",
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let table = read_trajectory_csv(&dir.join("trajectory.csv")).unwrap();
    assert_eq!(table.rows.len(), 251, "0.25 s at 1 kHz, both ends");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["duration_s"], 0.25);
    std::fs::remove_dir_all(&dir).unwrap();
    for bad in ["-1", "nan", "0"] {
        let dir = out_dir("bad-duration");
        let out = armhil(&["sim", "--duration", bad, "--out", dir.to_str().unwrap()]);
        let stderr = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "--duration {bad}: {stderr}");
        assert!(stderr.contains("--duration"), "{stderr}");
        assert!(!dir.exists(), "nothing may be written on a bad option");
    }
}

/// The files are written on a thread of their own beside the loop: a write that fails there
/// still stops the run with the file's path and the reason, and a failing exit.
#[test]
fn a_full_disk_stops_the_sim_with_a_clear_error() {
    let dir = out_dir("fulldisk");
    std::fs::create_dir_all(&dir).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=1m", "tmpfs"])
        .arg(&dir)
        .status()
        .unwrap();
    assert!(
        mounted.success(),
        "mounting a 1 MiB tmpfs needs root (CI runs as root)"
    );
    // 20 s write about 28 MB.
    let run = dir.join("run");
    let out = armhil(&[
        "sim",
        "--duration",
        "20",
        "--no-plots",
        "--out",
        run.to_str().unwrap(),
    ]);
    let _ = Command::new("umount").arg(&dir).status();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(
        stderr.contains("No space left on device") && stderr.contains(run.to_str().unwrap()),
        "{stderr}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Ctrl-C stops a long sim: every row simulated before it is in the files, whole, the
/// folder is complete, summary.json says where it stopped, and the exit says it failed (1).
#[test]
fn ctrl_c_stops_the_sim_and_keeps_every_row_it_made() {
    let dir = out_dir("ctrl-c");
    // 1000 simulated s take several seconds: the signal comes long before the end.
    let child = Command::new(env!("CARGO_BIN_EXE_armhil"))
        .args([
            "sim",
            "--duration",
            "1000",
            "--no-plots",
            "--out",
            dir.to_str().unwrap(),
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The folder and its files exist only once the handler is installed (the first thing
    // the command does); give the loop a moment beyond that.
    let csv = dir.join("trajectory.csv");
    let started = std::time::Instant::now();
    while !csv.exists() && started.elapsed() < std::time::Duration::from_secs(60) {
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    // SAFETY: kill(2) on our own child.
    unsafe { libc::kill(child.id() as libc::pid_t, libc::SIGINT) };
    let out = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert!(stderr.contains("interrupted by signal 2"), "{stderr}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    let stopped_at = summary["interrupted_at_s"].as_f64().unwrap();
    assert!(stopped_at > 0.0 && stopped_at < 1000.0, "{stopped_at}");
    for name in ["trajectory.csv", "trajectory_ideal.csv"] {
        let table = read_trajectory_csv(&dir.join(name)).unwrap();
        let last = table.rows.last().unwrap();
        assert_eq!(
            last.len(),
            table.columns.len(),
            "{name}: the last row is whole"
        );
        assert_eq!(last[0], stopped_at, "{name}: rows up to the stop");
        assert_eq!(table.rows.len(), (stopped_at * 1000.0).round() as usize + 1);
    }
    assert!(
        !dir.join(armhil::record::RUNNING_MARKER).exists(),
        "the folder is complete"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn help_is_available_for_every_subcommand() {
    for args in [
        vec!["--help"],
        vec!["sim", "--help"],
        vec!["eval", "--help"],
    ] {
        let out = armhil(&args);
        assert!(out.status.success());
        assert!(String::from_utf8_lossy(&out.stdout).contains("Usage"));
    }
}

/// A long run streams to disk: 200 simulated seconds (200001 rows for the plant and as many
/// for its ideal twin) in a few MB of memory, where holding the rows would take ~120 MB.
#[test]
#[allow(clippy::zombie_processes)] // reaped by wait4, which also gives its peak RSS
fn a_long_sim_streams_its_rows_to_disk() {
    let dir = out_dir("long");
    std::fs::create_dir_all(&dir).unwrap();
    let out = dir.join("out");
    let child = Command::new(env!("CARGO_BIN_EXE_armhil"))
        .args(["sim", "--duration", "200", "--out", out.to_str().unwrap()])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let mut status = 0;
    // SAFETY: zeroed rusage is a valid out-parameter; wait4 on our own child.
    let mut usage: libc::rusage = unsafe { std::mem::zeroed() };
    let waited = unsafe { libc::wait4(child.id() as libc::pid_t, &mut status, 0, &mut usage) };
    assert_eq!(waited, child.id() as libc::pid_t);
    assert!(
        libc::WIFEXITED(status) && libc::WEXITSTATUS(status) == 0,
        "status {status}"
    );
    let peak_mb = usage.ru_maxrss as f64 / 1024.0;
    eprintln!("200 s sim: peak RSS {peak_mb:.1} MB");
    assert!(
        peak_mb < 60.0,
        "peak RSS {peak_mb:.1} MB: the rows were held in memory"
    );
    for csv in ["trajectory.csv", "trajectory_ideal.csv"] {
        let rows = std::fs::read_to_string(out.join(csv))
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .count();
        assert_eq!(rows, 1 + 200_001, "{csv}: header + rows");
    }
    let _ = std::fs::remove_dir_all(dir);
}
