//! A verdict you can trust (docs/reliability.md, "Verdict"): a stalled plant brakes, a
//! diverged plant is never a pass, absurd inputs are refused at load, a lockstep run never
//! deadlocks on a wrong answer, early torques are invalid, the children of `armhil run` die
//! with it, and a closed console never stops a run.

mod common;

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use common::hil_process::{finish, stderr, Isolation, SERIAL};
use common::read_trajectory_csv;
use serde_json::Value;

const LIMIT: Duration = Duration::from_secs(90);

fn u(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

fn repo() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn armhil(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armhil"))
        .args(args)
        .output()
        .unwrap()
}

fn signal(pid: u32, sig: libc::c_int) {
    // SAFETY: kill(2) on a child of this test.
    assert_eq!(unsafe { libc::kill(pid as libc::pid_t, sig) }, 0);
}

/// A scratch folder with `files` written into it.
fn scratch(tag: &str, files: &[(&str, String)]) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("armhil-trust-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    for (name, text) in files {
        std::fs::write(dir.join(name), text).unwrap();
    }
    dir
}

#[test]
fn a_plant_stopped_for_half_a_second_brakes_at_once() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("sigstop");
    let plant = iso.plant(&["--require", "0", "--duration", "4"]);
    let controller = iso.controller(&["--duration", "4"]);
    std::thread::sleep(Duration::from_millis(1500));
    signal(plant.id(), libc::SIGSTOP);
    std::thread::sleep(Duration::from_millis(500));
    signal(plant.id(), libc::SIGCONT);
    let p = finish(plant, LIMIT);
    let _ = finish(controller, LIMIT);
    assert_eq!(p.status.code(), Some(1), "{}", stderr(&p));
    let r = iso.report();
    assert!(u(&r["overrun_ticks"]) >= 400, "{r}");
    // A row for each tick slept through too, in order (the loop writes a tick's row while
    // the next state is out, and the ticks slept through come back to back).
    assert_eq!(r["rows_written"], r["ticks"], "{r}");
    assert!(u(&r["faults_entered"]) >= 1, "{r}");
    assert!(r["failures"].to_string().contains("braked"), "{r}");
    // Every tick slept through was braked (no motion, no torque), not integrated with the
    // held torque: the arm never ran away. A braked period zeroes the velocity and holds the
    // position, so every braked row after the first of its run shows qd = 0 and the q of the
    // row before. (The tracking transient after the stall, from rest towards a trajectory
    // that moved on, depends on where in the trajectory the stall fell, so it is not bounded
    // here: 20 to 64 rad/s for stalls from 0.2 s to 2.6 s into the run.)
    let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    let column = |name: &str| csv.column(name).unwrap();
    let (t, missed, faulted) = (column("t"), column("missed"), column("faulted"));
    let q: Vec<usize> = (1..=6).map(|j| column(&format!("q{j}"))).collect();
    let qd: Vec<usize> = (1..=6).map(|j| column(&format!("qd{j}"))).collect();
    let braked = |row: &[f64]| row[missed] == 1.0 && row[faulted] == 1.0;
    let (mut run, mut longest_braked_run) = (0, 0);
    for (before, row) in csv.rows.iter().zip(&csv.rows[1..]) {
        assert!(row[t] > before[t], "rows out of order at t = {}", row[t]);
        run = if braked(row) { run + 1 } else { 0 };
        longest_braked_run = longest_braked_run.max(run);
        if braked(row) && braked(before) {
            let t = row[t];
            assert!(
                qd.iter().all(|&c| row[c] == 0.0),
                "moving while braked at t = {t}"
            );
            assert!(
                q.iter().all(|&c| row[c] == before[c]),
                "the arm moved while braked at t = {t}"
            );
        }
    }
    assert!(
        longest_braked_run >= 400,
        "{longest_braked_run} braked misses in a row"
    );
    iso.assert_clean();
}

/// A PD with equal joint-space gains: it diverges on the IRB 120's light wrist.
fn diverging_scenario() -> String {
    "name = \"pd_diverges\"\nduration_s = 1.0\n[controller]\nkind = \"pd_gravity\"\n\
     kp = [400.0, 400.0, 400.0, 400.0, 400.0, 400.0]\nkd = [40.0, 40.0, 40.0, 40.0, 40.0, 40.0]\n\
     trajectory = { kind = \"waypoints\", times_s = [0.0, 1.0], positions = [[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0]] }\n"
        .to_string()
}

#[test]
fn a_diverged_plant_is_never_a_pass() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("diverge", &[("pd.toml", diverging_scenario())]);
    let scenario = dir.join("pd.toml");
    // Offline.
    let sim_out = dir.join("sim");
    let out = armhil(&[
        "sim",
        scenario.to_str().unwrap(),
        "--no-plots",
        "--out",
        sim_out.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(armhil::exit_code::DIVERGED as i32),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("DIVERGED"));
    let summary: Value =
        serde_json::from_str(&std::fs::read_to_string(sim_out.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["plant"]["diverged"], true);
    // Over the wire, in lockstep, with compliance 100 %: still not a pass.
    let iso = Isolation::new("diverge");
    let plant = iso.plant(&[scenario.to_str().unwrap(), "--mode", "lockstep"]);
    let controller = iso.controller(&[scenario.to_str().unwrap(), "--mode", "lockstep"]);
    let p = finish(plant, LIMIT);
    let _ = finish(controller, LIMIT);
    assert_eq!(
        p.status.code(),
        Some(armhil::exit_code::DIVERGED as i32),
        "{}",
        stderr(&p)
    );
    let r = iso.report();
    assert_eq!(r["compliance_percent"], 100.0);
    assert_eq!(r["verdict"], "DIVERGED");
    assert_eq!(r["passed"], false);
    let text = String::from_utf8_lossy(&p.stdout);
    assert!(
        text.contains("verdict: DIVERGED") && !text.contains("PASS"),
        "{text}"
    );
    assert!(text.contains("plant: state resets"), "{text}");
    iso.assert_clean();
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn physically_absurd_inputs_are_refused_at_load() {
    let robot = std::fs::read_to_string(repo().join("configs/irb120.toml")).unwrap();
    let ctc = std::fs::read_to_string(repo().join("configs/scenarios/ctc_friction.toml")).unwrap();
    let first_mass = robot
        .lines()
        .find(|l| l.trim_start().starts_with("mass"))
        .unwrap()
        .to_string();
    let cases: Vec<(&str, String, String, &str)> = vec![
        (
            "mass",
            robot.replacen(&first_mass, "mass = 1e30", 1),
            ctc.clone(),
            "mass",
        ),
        (
            "gravity",
            robot.replace(
                "gravity = [0.0, 0.0, -9.807]",
                "gravity = [0.0, 0.0, -1e300]",
            ),
            ctc.clone(),
            "gravity",
        ),
        (
            "period",
            robot.clone(),
            ctc.replace("duration_s = 2.0", "duration_s = 2.0\nperiod_s = 1.0"),
            "period_s",
        ),
        (
            "duration",
            robot.clone(),
            ctc.replace("duration_s = 2.0", "duration_s = 1e12"),
            "duration_s",
        ),
        (
            "name",
            robot.clone(),
            ctc.replace("name = \"ctc_friction\"", "name = \"../../x\""),
            "name",
        ),
    ];
    for (tag, robot_text, scenario_text, field) in cases {
        let scenario_text = format!("robot = \"robot.toml\"\n{scenario_text}");
        let dir = scratch(
            tag,
            &[("robot.toml", robot_text), ("s.toml", scenario_text)],
        );
        let out = armhil(&[
            "sim",
            dir.join("s.toml").to_str().unwrap(),
            "--out",
            dir.join("out").to_str().unwrap(),
        ]);
        let text = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{tag}: {text}");
        assert!(text.contains(field), "{tag}: {text}");
        assert!(!dir.join("out").exists(), "{tag}: something was written");
        let _ = std::fs::remove_dir_all(dir);
    }
    // A link inertia of 1e-300 kg m^2 in a URDF.
    let urdf = common::GENERAL_ARM_URDF.replace(
        "ixx=\"0.00005\" ixy=\"0\" ixz=\"0\" iyy=\"0.00005\" iyz=\"0\" izz=\"0.00008\"",
        "ixx=\"1e-300\" ixy=\"0\" ixz=\"0\" iyy=\"1e-300\" iyz=\"0\" izz=\"1e-300\"",
    );
    let err = armhil::config::parse_description(&urdf, Path::new("tiny.urdf")).unwrap_err();
    assert!(
        err.to_string().contains("inertia") && err.to_string().contains("absurd"),
        "{err}"
    );
}

#[test]
fn a_device_is_not_read_as_an_input_file() {
    let started = Instant::now();
    for args in [
        vec!["sim", "/dev/zero"],
        vec![
            "eval",
            "--model",
            "configs/irb120.toml",
            "--states",
            "/dev/zero",
        ],
    ] {
        let out = Command::new(env!("CARGO_BIN_EXE_armhil"))
            .args(&args)
            .current_dir(repo())
            .output()
            .unwrap();
        let text = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{args:?}: {text}");
        assert!(text.contains("not a regular file"), "{args:?}: {text}");
    }
    assert!(started.elapsed() < LIMIT);
}

#[test]
fn a_lockstep_answer_with_a_wrong_seq_ends_the_run_instead_of_deadlocking() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("lockwrong");
    let plant = iso.plant(&["--mode", "lockstep"]);
    let controller = iso.controller(&["--mode", "lockstep", "--inject", "old-seq:1000"]);
    let p = finish(plant, LIMIT);
    let _ = finish(controller, LIMIT);
    assert_eq!(p.status.code(), Some(1), "{}", stderr(&p));
    assert!(
        stderr(&p).contains("answered only with other seqs"),
        "{}",
        stderr(&p)
    );
    let r = iso.report();
    assert_eq!(r["stop_reason"], "lockstep_wrong_seq", "{r}");
    assert_eq!(
        u(&r["ticks"]),
        1001,
        "ticks 0..=1000, the last unanswered: {r}"
    );
    assert!(u(&r["stale_torques"]) >= 1, "{r}");
    iso.assert_clean();
}

#[test]
fn a_torque_for_a_state_not_yet_published_is_invalid() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("future");
    let plant = iso.plant(&["--require", "0"]);
    let controller = iso.controller(&["--inject", "future-seq:0"]);
    let p = finish(plant, LIMIT);
    let c = finish(controller, LIMIT);
    let r = iso.report();
    // The controller sent one early torque per state it answered; each is counted (the
    // last may come after the plant's last look) and none is applied as an answer.
    let said = stderr(&c);
    let sent: u64 = said
        .split("answered ")
        .nth(1)
        .and_then(|rest| rest.split_whitespace().next())
        .and_then(|n| n.parse().ok())
        .unwrap_or_else(|| panic!("controller did not say how many it answered: {said}"));
    // The plant's 4-deep queue loses early torques only while it does not drain it: at most
    // 2 per period it slept through (host stalls).
    let invalid = u(&r["invalid_torques"]);
    let lost_at_most = 1 + 2 * u(&r["overrun_ticks"]);
    assert!(
        invalid + lost_at_most >= sent && invalid <= sent,
        "invalid {invalid}, sent {sent}: {r}"
    );
    assert!(u(&r["answered"]) <= sent, "{r}");
    assert_eq!(
        p.status.code(),
        Some(1),
        "invalid torques fail the run: {}",
        stderr(&p)
    );
    assert!(r["failures"].to_string().contains("invalid torque"), "{r}");
    iso.assert_clean();
}

/// Processes whose command line mentions `needle`.
fn processes_with(needle: &str) -> Vec<u32> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(pid) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        if let Ok(cmd) = std::fs::read(entry.path().join("cmdline")) {
            if String::from_utf8_lossy(&cmd).contains(needle) {
                found.push(pid);
            }
        }
    }
    found
}

/// A 30 s realtime `armhil run` in `iso`, once its three processes are up.
fn a_30_s_run(iso: &Isolation) -> Child {
    let run = iso.run_at(&iso.out, &["--duration", "30"]);
    std::thread::sleep(Duration::from_millis(1500));
    assert_eq!(
        processes_with(&iso.domain).len(),
        3,
        "run, plant and controller"
    );
    run
}

/// No child outlived `armhil run`, and the plant stopped as on a signal: recording
/// flushed, report written. Returns the report.
fn assert_stopped_as_on_a_signal(iso: &Isolation) -> Value {
    assert!(
        processes_with(&iso.domain).is_empty(),
        "children outlived armhil run"
    );
    let r = iso.report();
    assert_eq!(r["stop_reason"], "signal", "{r}");
    assert_eq!(u(&r["rows_written"]), u(&r["ticks"]));
    r
}

#[test]
fn the_children_of_armhil_run_stop_when_it_is_killed() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("orphans");
    let mut run = a_30_s_run(&iso);
    run.kill().unwrap(); // SIGKILL: no chance to forward anything
    let _ = run.wait();
    let started = Instant::now();
    while !processes_with(&iso.domain).is_empty() && started.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert_stopped_as_on_a_signal(&iso);
    iso.assert_clean();
}

#[test]
fn sigterm_to_armhil_run_alone_stops_its_children_as_a_signal() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("runterm");
    let run = a_30_s_run(&iso);
    // Only the parent gets it (not the process group, as a terminal's Ctrl-C would):
    // armhil run, asleep on its children's pidfds, must wake and pass it on.
    signal(run.id(), libc::SIGTERM);
    let out = finish(run, LIMIT);
    let r = assert_stopped_as_on_a_signal(&iso);
    assert!(u(&r["ticks"]) < 30_000, "the run went on to its end: {r}");
    // The plant's verdict on a stopped run is passed on as armhil run's own exit code.
    assert_eq!(
        out.status.code(),
        Some(armhil::exit_code::FAILED as i32),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    iso.assert_clean();
}

#[test]
fn run_refuses_an_output_folder_it_cannot_write_at_once() {
    let started = Instant::now();
    let out = armhil(&[
        "run",
        "--no-rt",
        "--prefix",
        "trust-out",
        "--domain",
        "atrustout_",
        "--out",
        "/proc/armhil",
    ]);
    let text = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(
        text.contains("/proc/armhil") && text.contains("cannot write"),
        "{text}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "it waited for a plant"
    );
}

#[test]
fn a_killed_plant_is_named_by_run_with_its_signal() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("killedplant");
    let mut run = a_30_s_run(&iso);
    let plant = processes_with(&iso.domain)
        .into_iter()
        .find(|pid| {
            std::fs::read(format!("/proc/{pid}/cmdline"))
                .is_ok_and(|c| String::from_utf8_lossy(&c).contains("armhil-plant"))
        })
        .expect("the plant runs");
    signal(plant, libc::SIGKILL);
    let deadline = Instant::now() + LIMIT;
    while run.try_wait().unwrap().is_none() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    let out = run.wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(armhil::exit_code::PEER as i32),
        "{text}"
    );
    assert!(
        text.contains("armhil-plant was killed by signal 9"),
        "{text}"
    );
    iso.assert_clean();
}

#[test]
fn a_closed_console_never_stops_a_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("closedout");
    let mut plant = iso.plant(&["--mode", "lockstep"]);
    drop(plant.stdout.take()); // as `armhil-plant | head -0` would
    drop(plant.stderr.take());
    let controller = iso.controller(&["--mode", "lockstep"]);
    let _ = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert_eq!(
        p.status.code(),
        Some(0),
        "the plant stopped on a closed console"
    );
    assert_eq!(u(&iso.report()["rows_written"]), 2001);
    iso.assert_clean();
}

/// The built-in scenario with a short handshake timeout.
fn quick_giving_up_scenario(dir: &Path) -> PathBuf {
    let text = std::fs::read_to_string(repo().join("configs/scenarios/ctc_friction.toml")).unwrap()
        + "\n[hil]\nstartup_timeout_ms = 500\n";
    let path = dir.join("quick.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn a_run_never_touches_another_runs_folder() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("keep");
    // A good run in iso.out.
    let plant = iso.plant(&["--mode", "lockstep"]);
    let _ = finish(iso.controller(&["--mode", "lockstep"]), LIMIT);
    assert_eq!(finish(plant, LIMIT).status.code(), Some(0));
    let before = std::fs::read(iso.out.join("trajectory.csv")).unwrap();
    let report_before = std::fs::read(iso.out.join("report.json")).unwrap();
    // A plant pointed at the same folder, with no controller coming: refused at once.
    let dir = scratch("keep", &[]);
    let quick = quick_giving_up_scenario(&dir);
    let p = finish(iso.plant(&[quick.to_str().unwrap()]), LIMIT);
    assert_eq!(p.status.code(), Some(2), "{}", stderr(&p));
    assert!(stderr(&p).contains("already holds files"), "{}", stderr(&p));
    assert_eq!(
        std::fs::read(iso.out.join("trajectory.csv")).unwrap(),
        before
    );
    assert_eq!(
        std::fs::read(iso.out.join("report.json")).unwrap(),
        report_before
    );
    // Without --out, a plant that gets no controller leaves nothing behind.
    let cwd = dir.join("cwd");
    std::fs::create_dir_all(&cwd).unwrap();
    let p = Command::new(env!("CARGO_BIN_EXE_armhil-plant"))
        .arg(&quick)
        .args(iso.common_args(&[]))
        .current_dir(&cwd)
        .output()
        .unwrap();
    assert_eq!(
        p.status.code(),
        Some(3),
        "{}",
        String::from_utf8_lossy(&p.stderr)
    );
    let left: Vec<_> = std::fs::read_dir(cwd.join("out/ctc_friction-hil"))
        .map(|d| d.flatten().map(|e| e.path()).collect())
        .unwrap_or_default();
    assert!(left.is_empty(), "left behind: {left:?}");
    iso.assert_clean();
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn sigint_before_a_controller_connects_records_nothing() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("earlyint");
    let plant = iso.plant(&[]);
    std::thread::sleep(Duration::from_millis(700));
    signal(plant.id(), libc::SIGINT);
    let p = finish(plant, LIMIT);
    assert_eq!(p.status.code(), Some(1), "{}", stderr(&p));
    assert!(
        stderr(&p).contains("nothing was recorded"),
        "{}",
        stderr(&p)
    );
    assert!(!iso.out.exists(), "a folder was left");
    iso.assert_clean();
}

#[test]
fn concurrent_runs_with_the_default_output_write_their_own_folders() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let (a, b) = (Isolation::new("concura"), Isolation::new("concurb"));
    let cwd = scratch("concurrent", &[]);
    let start = |iso: &Isolation| {
        Command::new(env!("CARGO_BIN_EXE_armhil"))
            .args(["run", "--mode", "lockstep"])
            .args(iso.common_args(&[]))
            .current_dir(&cwd)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap()
    };
    let (ra, rb) = (start(&a), start(&b));
    for out in [finish(ra, LIMIT), finish(rb, LIMIT)] {
        assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    }
    let parent = cwd.join("out/ctc_friction-hil");
    let runs: Vec<PathBuf> = std::fs::read_dir(&parent)
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.file_name().unwrap() != "latest")
        .collect();
    assert_eq!(runs.len(), 2, "{runs:?}");
    let mut prefixes = Vec::new();
    for run in &runs {
        let csv = read_trajectory_csv(&run.join("trajectory.csv")).unwrap();
        assert_eq!(csv.rows.len(), 2001, "{}", run.display());
        let report: Value =
            serde_json::from_str(&std::fs::read_to_string(run.join("report.json")).unwrap())
                .unwrap();
        assert_eq!(report["verdict"], "PASS");
        prefixes.push(report["prefix"].as_str().unwrap().to_string());
    }
    prefixes.sort();
    assert_eq!(prefixes, vec![a.prefix.clone(), b.prefix.clone()]);
    assert!(parent.join("latest").join("report.json").is_file());
    a.assert_clean();
    b.assert_clean();
    let _ = std::fs::remove_dir_all(cwd);
}

#[test]
fn a_prefix_in_use_is_refused_naming_the_process() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("squat");
    // A controller squatting on the prefix before the run starts.
    let mut squatter = iso.controller(&[]);
    std::thread::sleep(Duration::from_millis(500));
    let started = Instant::now();
    let out = iso.run_at(&iso.out, &[]).wait_with_output().unwrap();
    let text = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{text}");
    assert!(
        text.contains(&format!(
            "in use by armhil-controller.{} (pid {})",
            iso.prefix,
            squatter.id()
        )),
        "{text}"
    );
    assert!(
        started.elapsed() < Duration::from_secs(5),
        "refused only after starting"
    );
    assert!(!iso.out.join("report.json").exists());
    let _ = squatter.kill();
    let _ = squatter.wait();
    iso.assert_clean();
}

#[test]
fn a_plant_with_a_run_token_ignores_controllers_without_it() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let dir = scratch("token", &[]);
    let quick = quick_giving_up_scenario(&dir);
    let quick = quick.to_str().unwrap();
    // A controller without the token is never taken for the plant's own.
    let iso = Isolation::new("tokenbad");
    let plant = iso.plant(&[quick, "--run-token", "7", "--mode", "lockstep"]);
    let stranger = iso.controller(&[quick, "--mode", "lockstep"]);
    let p = finish(plant, LIMIT);
    assert_eq!(p.status.code(), Some(3), "{}", stderr(&p));
    assert!(
        stderr(&p).contains("no controller answered"),
        "{}",
        stderr(&p)
    );
    let _ = finish(stranger, LIMIT);
    iso.assert_clean();
    // With the token, it is.
    let iso = Isolation::new("tokengood");
    let plant = iso.plant(&[quick, "--run-token", "7", "--mode", "lockstep"]);
    let own = iso.controller(&[quick, "--run-token", "7", "--mode", "lockstep"]);
    let p = finish(plant, LIMIT);
    let _ = finish(own, LIMIT);
    assert_eq!(p.status.code(), Some(0), "{}", stderr(&p));
    assert_eq!(u(&iso.report()["invalid_torques"]), 0);
    iso.assert_clean();
    let _ = std::fs::remove_dir_all(dir);
}

/// Waits for both runs (at most `LIMIT` each), looking every millisecond whether both plants
/// held the prefix at once; returns their outputs and whether they did. The witness is each
/// folder's `trajectory.csv.partial`: a plant's recorder creates it only once the plant's
/// endpoint is open, and the folder's completion renames it before the endpoint closes. (The
/// `RUNNING` marker would not do: a plant writes it before it opens the endpoint, so a run
/// that starts late shows its marker beside the other's and may still have the prefix to
/// itself once the other has left.)
fn finish_both_watching_plants(
    (mut a, mut b): (Child, Child),
    (out_a, out_b): (&Path, &Path),
) -> ([std::process::Output; 2], bool) {
    let holding = |out: &Path| out.join("trajectory.csv.partial").exists();
    let started = Instant::now();
    let mut seen_together = false;
    while (a.try_wait().unwrap().is_none() || b.try_wait().unwrap().is_none())
        && started.elapsed() < LIMIT
    {
        seen_together |= holding(out_a) && holding(out_b);
        std::thread::sleep(Duration::from_millis(1));
    }
    ([finish(a, LIMIT), finish(b, LIMIT)], seen_together)
}

#[test]
fn two_runs_started_at_once_on_one_prefix_never_cross_pair() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // An attempt where both pass raced nothing: on a loaded machine one run can start only
    // after the other has ended (a 2 s lockstep run takes well under a second), and then both
    // passing is right. Such an attempt must show that the two plants never held the prefix at
    // the same time, and does not count.
    let (mut raced, mut attempts) = (0, 0);
    while raced < 3 && attempts < 10 {
        attempts += 1;
        let iso = Isolation::new(&format!("race{attempts}"));
        let start = |out: &Path| iso.run_at(out, &["--mode", "lockstep"]);
        let (out_a, out_b) = (iso.out.join("a"), iso.out.join("b"));
        let (outputs, seen_together) =
            finish_both_watching_plants((start(&out_a), start(&out_b)), (&out_a, &out_b));
        let results = [(&outputs[0], &out_a), (&outputs[1], &out_b)];
        let passed: Vec<&PathBuf> = results
            .iter()
            .filter(|(o, _)| o.status.code() == Some(0))
            .map(|(_, dir)| *dir)
            .collect();
        if passed.len() == 2 {
            assert!(
                !seen_together,
                "attempt {attempts}: both passed on one prefix while both plants held it"
            );
        } else {
            raced += 1;
        }
        for dir in passed {
            let r: Value =
                serde_json::from_str(&std::fs::read_to_string(dir.join("report.json")).unwrap())
                    .unwrap();
            assert_eq!(u(&r["invalid_torques"]), 0, "{r}");
            assert_eq!(u(&r["answered"]), 2001, "{r}");
        }
        for (o, _) in &results {
            assert!(
                matches!(o.status.code(), Some(0 | 2 | 3)),
                "attempt {attempts}: {}",
                stderr(o)
            );
        }
        iso.assert_clean();
    }
    assert!(
        raced >= 1,
        "no attempt of {attempts} started the two runs together"
    );
}
