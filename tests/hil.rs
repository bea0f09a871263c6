//! Plant and controller as separate processes over iceoryx2. Every test runs in its own
//! iceoryx2 domain and prefix, one at a time (they share the machine's two cores), and checks
//! that it left nothing in /dev/shm or /tmp/iceoryx2.

mod common;

use std::process::Command;
use std::time::Duration;

use common::hil_process::{
    assert_bit_identical_to_sim, assert_bit_identical_to_sim_of, assert_completed, finish,
    signalled_run, stderr, Isolation, SERIAL,
};

use common::read_trajectory_csv;

const LIMIT: Duration = Duration::from_secs(60);

#[test]
fn lockstep_pair_is_bit_identical_to_the_offline_run() {
    lockstep_pair("lockstep", "futex");
}

/// Unpinned (`--no-rt`), the two sides are not placed on one core, so the plant prepares each
/// step's torque-free part while the controller computes: the run is still the offline one.
#[test]
fn a_lockstep_pair_that_prepares_its_steps_is_the_offline_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("prepared");
    run_placed_lockstep_pair(&iso, "futex", &["--no-rt"]);
    iso.assert_clean();
}

/// On two cores (`--controller-cpu 1`) each side spins up to `[hil] lockstep_spin_us` for
/// its answer before it sleeps (and the plant prepares its steps): still the offline run.
#[test]
fn a_lockstep_pair_on_two_cores_that_spins_for_its_answers_is_the_offline_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("spin");
    run_placed_lockstep_pair(&iso, "futex", &["--controller-cpu", "1"]);
    iso.assert_clean();
}

/// A controller that wakes and is woken through iceoryx2's stock ipc events (as a raw
/// iceoryx2 peer is) drives the plant exactly as an armhil one does.
#[test]
fn a_stock_wakeup_controller_in_lockstep_is_the_offline_run() {
    lockstep_pair("stock", "stock");
}

/// A process that holds a notifier on the stock `torque_ready` and never notifies (a raw
/// peer that opened the service, nothing more) does not make the plant wait on the stock
/// listener while an armhil controller wakes it through the futex: the lockstep run is the
/// offline one. (Were the plant deaf to the futex, each tick would wait out the 200 ms
/// lockstep check: 2001 ticks, far beyond the test's limit.)
#[test]
fn a_stray_stock_notifier_does_not_deafen_the_plant() {
    use iceoryx2::prelude::*;
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("stray");
    {
        let config = armhil::transport::domain_config(&iso.domain).unwrap();
        let node = NodeBuilder::new()
            .config(&config)
            .create::<ipc::Service>()
            .unwrap();
        let name = armhil::wire::ServiceNames::new(&iso.prefix).torque_ready;
        let service = node
            .service_builder(&ServiceName::new(&name).unwrap())
            .event()
            .max_notifiers(4)
            .max_listeners(4)
            .max_nodes(8)
            .event_id_max_value(2)
            .notifier_dead_event(EventId::new(2))
            .disable_notifier_created_event()
            .disable_notifier_dropped_event()
            .open_or_create()
            .unwrap();
        let _stray = service.notifier_builder().create().unwrap();
        run_lockstep_pair(&iso, "futex");
    }
    iso.assert_clean();
}

/// The default scenario in lockstep, armhil-controller with the given wake-ups: the recording
/// is `armhil sim`'s, bit for bit.
fn lockstep_pair(tag: &str, wakeup: &str) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new(tag);
    run_lockstep_pair(&iso, wakeup);
    iso.assert_clean();
}

fn run_lockstep_pair(iso: &Isolation, wakeup: &str) {
    run_placed_lockstep_pair(iso, wakeup, &[]);
}

/// [`run_lockstep_pair`] with `placement` (e.g. `--no-rt`) given to both sides.
fn run_placed_lockstep_pair(iso: &Isolation, wakeup: &str, placement: &[&str]) {
    let plant = iso.plant(&[&["--mode", "lockstep"], placement].concat());
    let controller =
        iso.controller(&[&["--mode", "lockstep", "--wakeup", wakeup], placement].concat());
    let c = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert!(p.status.success(), "plant: {}", stderr(&p));
    assert!(c.status.success(), "controller: {}", stderr(&c));

    assert_bit_identical_to_sim(
        &iso.out.join("trajectory.csv"),
        &iso.out.join("sim"),
        &format!("armhil-controller --wakeup {wakeup}"),
    );
    let report = iso.report();
    assert_eq!(report["missed"], 0);
    assert_eq!(report["mode"], "lockstep");
}

/// `configs/scenarios/<file>`.
fn shipped(file: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/scenarios")
        .join(file)
}

/// Plant and armhil-controller of `scenario` in lockstep over the wire; returns the plant's
/// stderr after checking that its recording is `armhil sim` of the scenario, bit for bit.
fn lockstep_equals_sim(iso: &Isolation, scenario: &std::path::Path, label: &str) -> String {
    let scenario_arg = scenario.to_str().unwrap();
    let plant = iso.plant(&[scenario_arg, "--mode", "lockstep"]);
    let controller = iso.controller(&[scenario_arg, "--mode", "lockstep"]);
    let c = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert!(p.status.success(), "plant: {}", stderr(&p));
    assert!(c.status.success(), "controller: {}", stderr(&c));
    assert_bit_identical_to_sim_of(
        Some(scenario),
        &iso.out.join("trajectory.csv"),
        &iso.out.join("sim"),
        label,
    );
    stderr(&p)
}

/// The scenario's command delay is the controller's (a `Delayed` wrapper in
/// armhil-controller), so a delayed scenario over the wire is the offline run of it.
#[test]
fn a_delayed_controller_over_the_wire_is_the_offline_delayed_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("delay1");
    let plant_stderr = lockstep_equals_sim(
        &iso,
        &shipped("ctc_ideal_delay1.toml"),
        "delayed armhil-controller",
    );
    assert!(
        !plant_stderr.contains("delay_samples"),
        "the plant no longer warns that the delay is ignored: {plant_stderr}"
    );
    iso.assert_clean();
}

/// Wire v2 carries any arm: the Panda (7 joints) in lockstep over the wire is its offline run.
#[test]
fn a_seven_joint_arm_over_the_wire_is_its_offline_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("panda");
    lockstep_equals_sim(
        &iso,
        &shipped("panda_ctc_friction.toml"),
        "panda over the wire",
    );
    let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    assert!(csv.column("q7").is_some() && csv.column("q8").is_none());
    iso.assert_clean();
}

/// A controller for another arm is refused at the handshake, with both joint counts, on
/// both sides; nothing is recorded as a run.
#[test]
fn a_controller_for_another_arm_is_refused_with_both_joint_counts() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("joints");
    let panda = shipped("panda_ctc_friction.toml");
    let plant = iso.plant(&[panda.to_str().unwrap(), "--mode", "lockstep"]);
    let controller = iso.controller(&["--mode", "lockstep"]); // the IRB 120's six joints
    let c = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert_eq!(p.status.code(), Some(2), "plant: {}", stderr(&p));
    let message = stderr(&p);
    assert!(
        message.contains("7 joints") && message.contains("6 joints"),
        "plant: {message}"
    );
    assert_eq!(c.status.code(), Some(2), "controller: {}", stderr(&c));
    let message = stderr(&c);
    assert!(
        message.contains("7 joints") && message.contains("6 joints"),
        "controller: {message}"
    );
    assert!(
        !iso.out.join("report.json").exists(),
        "a refused pairing is not a run"
    );
    iso.assert_clean();
}

#[test]
fn realtime_run_completes_with_a_report() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("realtime");
    let plant = iso.plant(&["--require", "0"]);
    let controller = iso.controller(&[]);
    let c = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert_completed(&p, &iso.report());
    assert!(c.status.success(), "controller: {}", stderr(&c));
    let text = String::from_utf8_lossy(&p.stdout);
    for part in [
        "compliance",
        "round_trip",
        "plant_wake_lateness",
        "plant_step_compute",
        "controller_compute",
        "p99.99",
    ] {
        assert!(text.contains(part), "report lacks {part}:\n{text}");
    }
    let report = iso.report();
    assert_eq!(report["ticks"], 2001);
    assert_eq!(report["rows_written"], 2001);
    assert_eq!(report["rows_dropped"], 0);
    let answered = report["answered"].as_u64().unwrap();
    let compliance = report["compliance_percent"].as_f64().unwrap();
    assert!((compliance - 100.0 * answered as f64 / 2001.0).abs() < 1e-9);
    assert!(
        answered > 1500,
        "only {answered} of 2001 ticks answered in time"
    );
    let rtt = &report["latency"][0];
    assert_eq!(rtt["name"], "round_trip");
    assert!(rtt["p50_us"].as_f64().unwrap() > 0.0);
    assert!(rtt["p50_us"].as_f64().unwrap() <= rtt["p99_us"].as_f64().unwrap());
    for f in [
        "round_trip.hgrm",
        "plant_wake_lateness.hgrm",
        "plant_step_compute.hgrm",
        "controller_compute.hgrm",
    ] {
        let text = std::fs::read_to_string(iso.out.join(f)).unwrap();
        assert!(
            text.starts_with("       Value     Percentile TotalCount 1/(1-Percentile)"),
            "{f}"
        );
        assert!(text.contains("#[Max"), "{f}");
    }
    let png = std::fs::read(iso.out.join("latency.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    // The CSV: sim columns + rtt_us, missed, faulted.
    let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    assert_eq!(csv.columns.last().unwrap(), "faulted");
    // The arm tracks: joint 1's error is the offline figure (0.144 rad) when every torque
    // arrives in time, and grows a little when misses hold torques on a loaded machine (the
    // lockstep test checks the exact match). The one thing the test does not control is the
    // host: a VM stall of 20 ms or more is 20 misses in a row, and the plant brakes (as it
    // must); then the report has to say so, and the tracking figure means nothing.
    let e1 = report["plant"]["max_abs_error_after_0p5s_rad"][0]
        .as_f64()
        .unwrap();
    if report["faults_entered"] == 0 {
        assert!(e1 > 0.134 && e1 < 0.5, "joint 1 max |e| {e1}: {report}");
    } else {
        let max_misses = 20;
        assert!(
            report["missed"].as_u64().unwrap() >= max_misses,
            "a fault needs {max_misses} misses in a row: {report}"
        );
        assert_eq!(report["verdict"], "FAIL", "{report}");
        assert!(
            report["failures"].to_string().contains("braked"),
            "{report}"
        );
    }
    iso.assert_clean();
}

#[test]
fn killed_controller_faults_the_plant_safely_and_a_restarted_one_reconnects() {
    kill_and_restart("kill", "futex");
}

/// The plant waits on the stock wake-up while a raw iceoryx2 peer's notifier is attached and
/// on its futex one otherwise: a stock controller that dies, then an armhil one, is the same
/// fault and resume.
#[test]
fn a_stock_wakeup_controller_that_dies_is_followed_by_a_futex_one() {
    kill_and_restart("killstock", "stock");
}

/// The states a controller says it answered ("... answered N states"), 0 if it did not say.
fn answered_states(controller_stderr: &str) -> u64 {
    controller_stderr
        .split("answered ")
        .nth(1)
        .and_then(|rest| rest.split(' ').next())
        .and_then(|n| n.parse().ok())
        .unwrap_or(0)
}

/// A first controller (wake-ups `first_wakeup`) dies at tick 800, a second one (futex)
/// takes over: the plant brakes in between and tracks again after.
fn kill_and_restart(tag: &str, first_wakeup: &str) {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new(tag);
    let plant = iso.plant(&["--require", "0", "--duration", "3"]);
    // The first controller dies without cleaning up at tick 800 (as kill -9 would).
    let first = iso.controller(&[
        "--duration",
        "3",
        "--inject",
        "abort:800",
        "--wakeup",
        first_wakeup,
    ]);
    let f = finish(first, LIMIT);
    assert!(!f.status.success());
    std::thread::sleep(Duration::from_millis(300));
    let second = iso.controller(&["--duration", "3"]);
    let s = finish(second, LIMIT);
    let p = finish(plant, LIMIT);
    // The plant completed the run, braked for a while: a FAIL (exit 1) that says why.
    assert_eq!(p.status.code(), Some(1), "plant: {}", stderr(&p));
    assert!(s.status.success(), "second controller: {}", stderr(&s));
    let report = iso.report();
    assert_eq!(report["verdict"], "FAIL");
    assert!(
        report["failures"].to_string().contains("braked"),
        "{report}"
    );
    assert!(String::from_utf8_lossy(&p.stdout).contains("verdict: FAIL"));
    assert!(report["faults_entered"].as_u64().unwrap() >= 1, "{report}");
    assert!(report["resumed"].as_u64().unwrap() >= 1, "{report}");
    assert!(stderr(&p).contains("braking"), "{}", stderr(&p));
    // While faulted the arm is braked: no motion, no torque.
    let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    let faulted = csv.column("faulted").unwrap();
    let braked: Vec<&Vec<f64>> = csv.rows.iter().filter(|r| r[faulted] == 1.0).collect();
    assert!(braked.len() > 100, "{} braked ticks", braked.len());
    // The period after a braked tick starts at rest (a second fault, after a host stall,
    // starts from a moving arm: only rows that follow a braked row are at rest).
    let qd1 = csv.column("qd1").unwrap();
    for (k, pair) in csv.rows.windows(2).enumerate() {
        if pair[0][faulted] == 1.0 {
            assert_eq!(pair[1][qd1], 0.0, "braked joint moved (row {})", k + 1);
        }
    }
    // After the restart it tracks again: from the second controller's first answer on, the
    // plant is controlled (a host stall of the VM may brake a few ticks there too). When that
    // controller comes up is the host's business (a loaded machine starts a process slowly):
    // the plant must follow its answers, for as many ticks as it gave them.
    let answered = answered_states(&stderr(&s));
    let resumed_at = (1..csv.rows.len())
        .find(|&k| csv.rows[k - 1][faulted] == 1.0 && csv.rows[k][faulted] == 0.0);
    let controlled = resumed_at.map_or(0, |r| {
        csv.rows[r..]
            .iter()
            .filter(|row| row[faulted] == 0.0)
            .count()
    });
    // On failure: where the braked stretches began and ended, and what the plant said.
    let changes: Vec<usize> = (1..csv.rows.len())
        .filter(|&k| csv.rows[k][faulted] != csv.rows[k - 1][faulted])
        .collect();
    let context = format!(
        "the second controller answered {answered} states; {controlled} ticks controlled from the first resume at row {resumed_at:?}; braked from/to rows {changes:?}; plant: {}",
        stderr(&p)
    );
    assert!(
        answered >= 500,
        "the second controller came up too late to judge: {context}"
    );
    assert!(controlled + 100 >= answered as usize, "{context}");
    iso.assert_clean();
}

#[test]
fn nan_torques_are_rejected_and_counted() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("nan");
    let plant = iso.plant(&["--require", "0"]);
    let controller = iso.controller(&["--inject", "nan:1000"]);
    let c = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    assert_eq!(
        p.status.code(),
        Some(1),
        "bad torques fail the run: {}",
        stderr(&p)
    );
    assert!(c.status.success());
    let report = iso.report();
    assert!(
        report["failures"].to_string().contains("bad torque values"),
        "{report}"
    );
    let rejected = report["plant"]["faults"]["non_finite_torque"]
        .as_u64()
        .unwrap();
    // One NaN per answered tick from t = 1 s: each answer that arrived in time is counted
    // (how many did depends on the machine's load); none reaches the recording or the state.
    let answered_late = report["answered"].as_u64().unwrap();
    assert!(
        rejected >= 1 && rejected <= 1001.min(answered_late),
        "{rejected} NaN samples counted"
    );
    let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    let tau2 = csv.column("tau2").unwrap();
    assert!(
        csv.rows.iter().all(|row| row[tau2].is_finite()),
        "a NaN torque was applied"
    );
    let final_q = report["plant"]["final_q"].as_array().unwrap();
    assert!(final_q
        .iter()
        .all(|x| x.as_f64().is_some_and(f64::is_finite)));
    iso.assert_clean();
}

#[test]
fn a_second_plant_on_the_same_prefix_is_refused() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("second");
    let first = iso.plant(&["--require", "0"]);
    std::thread::sleep(Duration::from_millis(500));
    let second_out = iso.out.join("second");
    let second = finish(iso.plant_at(&second_out, &["--require", "0"]), LIMIT);
    assert!(!second_out.exists(), "the refused plant left a folder");
    assert_eq!(second.status.code(), Some(2));
    assert!(
        stderr(&second).contains("another armhil-plant is already running"),
        "{}",
        stderr(&second)
    );
    let controller = iso.controller(&[]);
    let c = finish(controller, LIMIT);
    let p = finish(first, LIMIT);
    assert_completed(&p, &iso.report());
    assert!(c.status.success());
    // The refused plant touched nothing of the first one's output.
    let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    assert_eq!(csv.rows.len(), 2001);
    iso.assert_clean();
}

#[test]
fn controller_reports_a_dead_plant() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("deadplant");
    let mut plant = iso.plant(&["--require", "0", "--duration", "30"]);
    let controller = iso.controller(&["--duration", "30"]);
    std::thread::sleep(Duration::from_millis(1500));
    plant.kill().unwrap(); // SIGKILL
    let _ = plant.wait();
    let c = finish(controller, LIMIT);
    assert_eq!(c.status.code(), Some(3), "{}", stderr(&c));
    assert!(stderr(&c).contains("died"), "{}", stderr(&c));
    iso.assert_clean();
}

#[test]
fn sigint_flushes_a_complete_csv_and_prints_the_report() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("sigint");
    let (p, c) = signalled_run(&iso, libc::SIGINT, Duration::from_millis(2000));
    assert_eq!(
        p.status.code(),
        Some(1),
        "an interrupted run is not a pass: {}",
        stderr(&p)
    );
    assert!(String::from_utf8_lossy(&p.stdout).contains("run interrupted"));
    assert!(
        c.status.success(),
        "controller exits cleanly on the plant's stop: {}",
        stderr(&c)
    );
    let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    let report = iso.report();
    assert_eq!(
        csv.rows.len() as u64,
        report["rows_written"].as_u64().unwrap()
    );
    // A row for every tick up to the interrupted one, the last included.
    assert_eq!(report["rows_written"], report["ticks"], "{report}");
    assert!(csv.rows.len() > 500, "{} rows", csv.rows.len());
    assert_eq!(report["rows_dropped"], 0);
    iso.assert_clean();
}

#[test]
fn a_peer_with_an_incompatible_payload_gets_a_clear_error() {
    use iceoryx2::prelude::*;
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("wrongtype");
    {
        /// A peer of wire v1: six joints, no count, 128 bytes.
        #[repr(C)]
        #[derive(Debug, Clone, Copy, ZeroCopySend)]
        #[type_name("armhil.StateSample.v1")]
        struct OldState {
            abi_version: u32,
            flags: u32,
            seq: u64,
            sim_time_s: f64,
            publish_time_ns: u64,
            q: [f64; 6],
            qd: [f64; 6],
        }
        let config = armhil::transport::domain_config(&iso.domain).unwrap();
        let node = NodeBuilder::new()
            .config(&config)
            .create::<ipc::Service>()
            .unwrap();
        let name = armhil::wire::ServiceNames::new(&iso.prefix).state;
        let _service = node
            .service_builder(&ServiceName::new(&name).unwrap())
            .publish_subscribe::<OldState>()
            .create()
            .unwrap();
        let p = finish(iso.plant(&["--require", "0"]), LIMIT);
        assert_eq!(p.status.code(), Some(2));
        let err = stderr(&p);
        assert!(
            err.contains("incompatible payload") && err.contains("armhil.StateSample.v2"),
            "{err}"
        );
    }
    iso.assert_clean();
}

#[test]
fn hil_binaries_have_help_and_refuse_bad_input() {
    for bin in [
        env!("CARGO_BIN_EXE_armhil-plant"),
        env!("CARGO_BIN_EXE_armhil-controller"),
    ] {
        let help = Command::new(bin).arg("--help").output().unwrap();
        assert!(help.status.success());
        assert!(String::from_utf8_lossy(&help.stdout).contains("--prefix"));
        let bad = Command::new(bin)
            .args(["--prefix", "a/b"])
            .output()
            .unwrap();
        assert_eq!(bad.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&bad.stderr).contains("--prefix"));
        let bad = Command::new(bin)
            .args(["--deadline-us", "5000"])
            .output()
            .unwrap();
        assert_eq!(bad.status.code(), Some(2));
        assert!(String::from_utf8_lossy(&bad.stderr).contains("--deadline-us"));
        let bad = Command::new(bin)
            .args(["--lockstep-spin-us", "5000"])
            .output()
            .unwrap();
        assert_eq!(bad.status.code(), Some(2));
        let said = String::from_utf8_lossy(&bad.stderr);
        assert!(
            said.contains("--lockstep-spin-us") && said.contains("5000"),
            "{said}"
        );
    }
    // The plant's own options and its exit codes are in its help.
    let help = Command::new(env!("CARGO_BIN_EXE_armhil-plant"))
        .arg("--help")
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&help.stdout);
    for part in [
        "--out",
        "--mode",
        "--duration",
        "lockstep",
        "Exit codes",
        "4 the plant diverged",
    ] {
        assert!(
            text.contains(part),
            "armhil-plant --help lacks {part:?}:\n{text}"
        );
    }
    let help = Command::new(env!("CARGO_BIN_EXE_armhil"))
        .args(["run", "--help"])
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&help.stdout).contains("--prefix"));
}
