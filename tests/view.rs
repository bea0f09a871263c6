//! run.mcap and the live Foxglove view (docs/visualize.md): every run writes an MCAP that
//! the Python `mcap` readers decode into exactly trajectory.csv's values, tick by tick; a
//! `--live` plant streams joint states to Foxglove WebSocket clients (joining and leaving
//! while it runs); a client that subscribes and never reads does not hold the plant back.

mod common;

use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, Stdio};
use std::time::Duration;

use common::hil_process::{finish, signalled_run, stderr, Isolation, SERIAL};
use serde_json::Value;

const LIMIT: Duration = Duration::from_secs(120);

fn script(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/python")
        .join(name)
}

/// tests/python/check_mcap.py on a run folder (and the layout file, if given): its summary
/// (it exits 1 on a mismatch).
fn check_mcap_with(dir: &Path, kind: &str, layout: Option<&Path>) -> Value {
    let out = Command::new(common::python::interpreter())
        .arg(script("check_mcap.py"))
        .arg(dir)
        .arg(kind)
        .args(layout)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}: {}", dir.display(), stderr(&out));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn check_mcap(dir: &Path, kind: &str) -> Value {
    check_mcap_with(dir, kind, None)
}

#[test]
fn sim_writes_an_mcap_that_matches_its_csv() {
    let dir = std::env::temp_dir().join(format!("armhil-view-sim-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for (scenario, joints, first) in [
        (None, 6, "joint1"),
        (
            Some("configs/scenarios/panda_ctc_friction.toml"),
            7,
            "panda_joint1",
        ),
    ] {
        let out_dir = dir.join(joints.to_string());
        let out = Command::new(env!("CARGO_BIN_EXE_armhil"))
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .arg("sim")
            .args(scenario)
            .args(["--no-plots", "--out"])
            .arg(&out_dir)
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", stderr(&out));
        let summary = check_mcap(&out_dir, "sim");
        assert_eq!(summary["dof"], joints);
        assert_eq!(summary["names"][0], first, "{summary}");
        assert!(summary["rows"].as_u64().unwrap() >= 2001, "{summary}");
    }
    let _ = std::fs::remove_dir_all(dir);
}

#[test]
fn hil_runs_write_an_mcap_that_matches_their_csv() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // Lockstep through `armhil run`.
    let iso = Isolation::new("viewlock");
    let run = finish(iso.run_at(&iso.out, &["--mode", "lockstep"]), LIMIT);
    assert!(run.status.success(), "{}", stderr(&run));
    let summary = check_mcap(&iso.out, "hil");
    assert_eq!(summary["missed"], 0);
    assert_eq!(summary["events"], serde_json::json!([]));
    iso.assert_clean();
    // Realtime, with a controller that stalls 100 ms at tick 500: the misses, the fault and
    // the resumption are in /armhil/events (check_mcap.py counts one event per missed row);
    // every topic and message path of the shipped Foxglove layout is in this recording.
    let iso = Isolation::new("viewstall");
    let plant = iso.plant(&["--require", "0"]);
    let controller = finish(iso.controller(&["--inject", "stall:500:100"]), LIMIT);
    let p = finish(plant, LIMIT);
    assert!(controller.status.success(), "{}", stderr(&controller));
    assert_eq!(
        p.status.code(),
        Some(1),
        "braked ticks fail the run: {}",
        stderr(&p)
    );
    let layout = Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/foxglove/armhil_layout.json");
    let summary = check_mcap_with(&iso.out, "hil", Some(&layout));
    assert!(summary["missed"].as_u64().unwrap() >= 20, "{summary}");
    let events: Vec<&str> = summary["events"]
        .as_array()
        .unwrap()
        .iter()
        .map(|e| e.as_str().unwrap())
        .collect();
    assert!(
        events.iter().any(|e| e.contains("braking"))
            && events.iter().any(|e| e.contains("resumed")),
        "{events:?}"
    );
    iso.assert_clean();
}

/// The port a `--live 127.0.0.1:0` plant printed on stderr (it goes on reading stderr into
/// the returned thread so the plant never blocks on a full pipe).
fn live_port(plant: &mut std::process::Child) -> (u16, std::thread::JoinHandle<String>) {
    let mut lines = BufReader::new(plant.stderr.take().unwrap()).lines();
    let mut seen = String::new();
    let port = loop {
        let line = lines
            .next()
            .unwrap_or_else(|| panic!("the plant exited: {seen}"))
            .unwrap();
        seen.push_str(&line);
        seen.push('\n');
        if let Some(rest) = line.split("ws://127.0.0.1:").nth(1) {
            break rest
                .split(|c: char| !c.is_ascii_digit())
                .next()
                .unwrap()
                .parse()
                .unwrap();
        }
    };
    let rest = std::thread::spawn(move || {
        for line in lines.map_while(Result::ok) {
            seen.push_str(&line);
            seen.push('\n');
        }
        seen
    });
    (port, rest)
}

#[test]
fn live_view_streams_the_recorded_joint_states() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("viewlive");
    let mut plant = iso.plant(&["--require", "0", "--duration", "6", "--live", "127.0.0.1:0"]);
    let (port, plant_stderr) = live_port(&mut plant);
    // The client connects while the plant waits for its controller; the run then streams.
    let mut client = Command::new(common::python::interpreter())
        .arg(script("live_client.py"))
        .args(["read", &port.to_string(), "150"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // The controller starts once the client has subscribed; then the client's output
    // (~100 kB) is read as it comes: a full pipe would stall it.
    let mut out = BufReader::new(client.stdout.take().unwrap());
    let mut line = String::new();
    out.read_line(&mut line).unwrap();
    assert_eq!(line.trim(), "subscribed", "client: {line}");
    let reader = std::thread::spawn(move || {
        let mut rest = String::new();
        let _ = std::io::Read::read_to_string(&mut out, &mut rest);
        rest
    });
    let client =
        std::thread::spawn(move || (client.wait_with_output().unwrap(), reader.join().unwrap()));
    let controller = iso.controller(&[]);
    // A second client joins mid-run, takes 20 states and leaves; the first one goes on.
    let visitor = Command::new(common::python::interpreter())
        .arg(script("live_client.py"))
        .args(["read", &port.to_string(), "20"])
        .output()
        .unwrap();
    assert!(
        visitor.status.success(),
        "second client: {}",
        stderr(&visitor)
    );
    assert!(String::from_utf8_lossy(&visitor.stdout).lines().count() >= 22);
    let (client, text) = client.join().unwrap(); // the client gives up by itself after 60 s
    let _ = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    let plant_text = plant_stderr.join().unwrap();
    assert!(p.status.code().is_some(), "{plant_text}");
    assert!(client.status.success(), "client: {}", stderr(&client));
    let lines: Vec<Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let (topics, states) = lines.split_last().unwrap();
    for topic in [
        "/joint_states",
        "/tf",
        "/armhil/timing",
        "/armhil/reference",
        "/armhil/scene",
    ] {
        assert!(
            topics["topics"]
                .as_array()
                .unwrap()
                .contains(&Value::from(topic)),
            "{topics}"
        );
    }
    assert!(states.len() >= 150, "{} states", states.len());
    // Each streamed state is the recorded row at its log time, to the last bit; the stream
    // is decimated to 100 Hz (10 ticks apart).
    let csv = common::read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    let column = |name: &str| csv.columns.iter().position(|c| c == name).unwrap();
    let mut previous = None;
    for s in states {
        let t_ns = s["log_time"].as_u64().unwrap();
        let k = (t_ns / 1_000_000) as usize;
        let row = &csv.rows[k];
        assert_eq!((row[column("t")] * 1e9).round() as u64, t_ns);
        for i in 0..6 {
            for (field, prefix) in [("position", "q"), ("velocity", "qd"), ("effort", "tau")] {
                let streamed = s[field][i].as_f64().unwrap();
                let recorded = row[column(&format!("{prefix}{}", i + 1))];
                assert_eq!(
                    streamed.to_bits(),
                    recorded.to_bits(),
                    "t {t_ns} ns {field}[{i}]"
                );
            }
        }
        if let Some(p) = previous {
            assert_eq!(k - p, 10, "100 Hz of a 1 kHz run");
        }
        previous = Some(k);
    }
    iso.assert_clean();
}

#[test]
fn a_client_that_never_reads_does_not_hold_the_plant_back() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("viewstalled");
    // Every tick of every topic goes to the client (no decimation), which never reads.
    let mut plant = iso.plant(&[
        "--require",
        "0",
        "--duration",
        "8",
        "--live",
        "127.0.0.1:0",
        "--live-state-hz",
        "1000",
        "--live-tf-hz",
        "1000",
    ]);
    let (port, plant_stderr) = live_port(&mut plant);
    let mut client = Command::new(common::python::interpreter())
        .arg(script("live_client.py"))
        .args(["stall", &port.to_string(), "30"])
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    let mut line = String::new();
    BufReader::new(client.stdout.as_mut().unwrap())
        .read_line(&mut line)
        .unwrap();
    assert_eq!(line.trim(), "stalled");
    let controller = finish(iso.controller(&[]), LIMIT);
    let p = finish(plant, LIMIT);
    let _ = client.kill();
    let _ = client.wait();
    let plant_text = plant_stderr.join().unwrap();
    assert!(controller.status.success(), "{}", stderr(&controller));
    assert!(p.status.code().is_some(), "{plant_text}");
    let report = iso.report();
    // The recorder (which feeds the server) kept up with every tick, and the plant met its
    // deadlines as a loaded 2-core machine lets it (host stalls cost up to ~1 %).
    assert_eq!(report["ticks"], 8001, "{plant_text}");
    assert_eq!(report["rows_dropped"], 0, "{report}");
    assert_eq!(report["rows_written"], 8001, "{report}");
    let missed = report["missed"].as_u64().unwrap();
    assert!(missed <= 8001 / 20, "{missed} misses: {plant_text}");
    iso.assert_clean();
}

#[test]
fn ctrl_c_leaves_a_complete_mcap() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("viewsigint");
    let (p, _c) = signalled_run(&iso, libc::SIGINT, Duration::from_millis(2000));
    assert_eq!(p.status.code(), Some(1), "{}", stderr(&p));
    // Indexed and readable, one message per recorded row, up to the interrupted tick.
    let summary = check_mcap(&iso.out, "hil");
    let rows = summary["rows"].as_u64().unwrap();
    assert!(rows > 500 && rows < 30_000, "{summary}");
    assert_eq!(iso.report()["rows_written"], rows);
    iso.assert_clean();
}
