//! Reliability: fault injection, bad input, load and recording, each case with its expected
//! outcome asserted (docs/reliability.md holds the table and the measured outcomes).

mod common;

use std::path::Path;
use std::process::Command;
use std::time::Duration;

use common::hil_process::{assert_completed, finish, signalled_run, stderr, Isolation, SERIAL};
use common::read_trajectory_csv;
use serde_json::Value;

const LIMIT: Duration = Duration::from_secs(90);

/// Runs plant + controller (controller args `extra`) and returns the plant's report.
fn pair(
    iso: &Isolation,
    plant_extra: &[&str],
    controller_extra: &[&str],
) -> (Value, std::process::Output) {
    let mut plant_args = vec!["--require", "0"];
    plant_args.extend_from_slice(plant_extra);
    let plant = iso.plant(&plant_args);
    let controller = iso.controller(controller_extra);
    let _ = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    // A completed run: PASS (0), FAIL (1) or DIVERGED (4), with its report.
    assert!(
        matches!(p.status.code(), Some(0 | 1 | 4)),
        "plant: {}",
        stderr(&p)
    );
    let report = iso.report();
    assert_eq!(
        p.status.code(),
        Some(match report["verdict"].as_str() {
            Some("PASS") => 0,
            Some("FAIL") => 1,
            _ => 4,
        }),
        "the exit code says what the verdict says: {report}"
    );
    (report, p)
}

/// The report's failures mention `what`.
fn fails_for(report: &Value, what: &str) -> bool {
    report["verdict"] != "PASS"
        && report["failures"]
            .as_array()
            .unwrap()
            .iter()
            .any(|f| f.as_str().unwrap().contains(what))
}

/// Every column of a plant's recording but the measured round trip (wall-clock time).
fn physics_columns(csv: &Path) -> Vec<Vec<u64>> {
    let table = read_trajectory_csv(csv).unwrap();
    let rtt = table.column("rtt_us").unwrap();
    table
        .rows
        .iter()
        .map(|row| {
            row.iter()
                .enumerate()
                .filter(|(i, _)| *i != rtt)
                .map(|(_, x)| x.to_bits())
                .collect()
        })
        .collect()
}

fn u(v: &Value) -> u64 {
    v.as_u64().unwrap_or_else(|| panic!("not a count: {v}"))
}

#[test]
fn controller_stalls_of_5_50_and_500_ms() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    for (ms, expect_fault) in [(5u64, false), (50, true), (500, true)] {
        let iso = Isolation::new(&format!("stall{ms}"));
        let (r, _) = pair(&iso, &[], &["--inject", &format!("stall:1000:{ms}")]);
        // A stall of `ms` from t = 1 s costs about `ms` ticks there (misses elsewhere are the
        // VM's, not the stall's).
        let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
        let (t, missed_col) = (csv.column("t").unwrap(), csv.column("missed").unwrap());
        let window_end = 1.0 + (ms as f64 + 20.0) / 1000.0;
        let missed = csv
            .rows
            .iter()
            .filter(|row| row[t] >= 1.0 - 1e-9 && row[t] < window_end && row[missed_col] == 1.0)
            .count() as u64;
        eprintln!(
            "{ms} ms stall: {missed} misses in the window, {} in the run, faults {}, resumed {}",
            u(&r["missed"]),
            r["faults_entered"],
            r["resumed"]
        );
        // The stall's own misses are certain; the host may add some (it stalls this VM for
        // up to ~25 ms now and then), so only the lower bound is the test's.
        assert!(
            missed >= ms.saturating_sub(2),
            "{ms} ms stall: {missed} misses in the window"
        );
        // A fault is entered in the stall's window exactly when the stall is longer than 20
        // periods (host stalls elsewhere may fault the plant too: not counted here).
        let faulted = csv.column("faulted").unwrap();
        let onset_in_window = csv.rows.windows(2).any(|w| {
            w[0][faulted] == 0.0
                && w[1][faulted] == 1.0
                && w[1][t] >= 1.0 - 1e-9
                && w[1][t] < window_end
        });
        assert_eq!(onset_in_window, expect_fault, "{ms} ms: {r}");
        if expect_fault {
            // ... and the plant resumes once the controller answers again.
            let resumed_after = csv
                .rows
                .windows(2)
                .any(|w| w[0][faulted] == 1.0 && w[1][faulted] == 0.0 && w[1][t] >= 1.0);
            assert!(resumed_after, "{ms} ms: no resume after the stall: {r}");
        }
        assert!(r["plant"]["final_q"]
            .as_array()
            .unwrap()
            .iter()
            .all(|x| x.as_f64().is_some()));
        iso.assert_clean();
    }
}

#[test]
fn inf_and_huge_torques_are_counted_not_applied() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("inf");
    let (r, _) = pair(&iso, &[], &["--inject", "inf:1500"]);
    assert!(u(&r["plant"]["faults"]["non_finite_torque"]) >= 1);
    assert!(fails_for(&r, "bad torque values"), "{r}");
    iso.assert_clean();
    let iso = Isolation::new("huge");
    let (r, _) = pair(&iso, &[], &["--inject", "huge:1500"]);
    assert!(u(&r["plant"]["faults"]["out_of_range_torque"]) >= 1);
    assert!(fails_for(&r, "bad torque values"), "{r}");
    let peak = r["plant"]["peak_abs_torque_nm"][1].as_f64().unwrap();
    assert!(peak < 1e6, "a 1e9 N m command reached the plant: {peak}");
    iso.assert_clean();
}

#[test]
fn answers_for_old_seqs_are_discarded_and_fault_the_plant() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("oldseq");
    let (r, _) = pair(&iso, &[], &["--inject", "old-seq:1000"]);
    // From t = 1 s every answer carries the previous seq: every tick there is a miss, whatever
    // the scheduling, so the plant faults once and never resumes.
    let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    let (t, missed) = (csv.column("t").unwrap(), csv.column("missed").unwrap());
    let late: Vec<&Vec<f64>> = csv.rows.iter().filter(|row| row[t] >= 1.0 - 1e-9).collect();
    assert_eq!(late.len(), 1001);
    assert!(
        late.iter().all(|row| row[missed] == 1.0),
        "an old-seq torque was applied"
    );
    assert!(u(&r["missed"]) >= 1001, "{r}");
    assert!(u(&r["answered"]) <= 1000, "{r}");
    // 20 periods after t = 1 s the plant is braked, and stays so to the end.
    let faulted = csv.column("faulted").unwrap();
    assert!(
        late.iter().skip(20).all(|row| row[faulted] == 1.0),
        "the plant was not braked from t = 1.02 s on: {r}"
    );
    assert!(
        u(&r["stale_torques"]) >= 1,
        "the old-seq answers are counted: {r}"
    );
    iso.assert_clean();
}

#[test]
fn a_flooding_controller_does_not_disturb_the_plant() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    // Lockstep: what the plant applies does not depend on scheduling, so the flooded run must
    // be the undisturbed one, row for row.
    let calm = Isolation::new("calm");
    let _ = pair(&calm, &["--mode", "lockstep"], &[]);
    let expected = physics_columns(&calm.out.join("trajectory.csv"));
    calm.assert_clean();
    let iso = Isolation::new("flood");
    let (r, _) = pair(&iso, &["--mode", "lockstep"], &["--inject", "flood:0"]);
    // The controller sends 5 torques for older seqs before each answer (none before the
    // answer to state 0); at least 3 of them reach the plant's 4-deep queue with the answer.
    let stale = u(&r["stale_torques"]);
    assert!((3 * 2000..=5 * 2001).contains(&stale), "stale {stale}: {r}");
    assert_eq!(u(&r["invalid_torques"]), 0, "{r}");
    assert_eq!(u(&r["answered"]), 2001, "{r}");
    assert_eq!(u(&r["missed"]), 0, "{r}");
    let got = physics_columns(&iso.out.join("trajectory.csv"));
    assert!(got == expected, "the flood changed what the plant applied");
    iso.assert_clean();
}

#[test]
fn controller_started_before_the_plant() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("early");
    let controller = iso.controller(&[]);
    std::thread::sleep(Duration::from_millis(1500));
    let plant = iso.plant(&["--require", "0"]);
    let p = finish(plant, LIMIT);
    let c = finish(controller, LIMIT);
    assert_completed(&p, &iso.report());
    assert!(c.status.success(), "{}", stderr(&c));
    assert!(u(&iso.report()["answered"]) > 1500, "{}", iso.report());
    iso.assert_clean();
}

#[test]
fn controller_restarted_ten_times_in_a_row() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("restart10");
    let plant = iso.plant(&["--require", "0", "--duration", "8"]);
    for _ in 0..10 {
        let mut c = iso.controller(&["--duration", "8"]);
        std::thread::sleep(Duration::from_millis(400));
        c.kill().unwrap(); // SIGKILL: no cleanup
        let _ = c.wait();
        std::thread::sleep(Duration::from_millis(150));
    }
    let last = finish(iso.controller(&["--duration", "8"]), LIMIT);
    let p = finish(plant, LIMIT);
    assert_eq!(
        p.status.code(),
        Some(1),
        "braked ticks fail the run: {}",
        stderr(&p)
    );
    assert!(last.status.success(), "{}", stderr(&last));
    let r = iso.report();
    assert!(fails_for(&r, "braked"), "{r}");
    assert!(
        u(&r["faults_entered"]) >= 10,
        "every kill faults the plant: {r}"
    );
    assert!(
        u(&r["resumed"]) >= 10,
        "every kill is followed by a resume: {r}"
    );
    iso.assert_clean();
}

#[test]
fn plant_restarted_over_the_stale_memory_of_a_killed_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("replant");
    let mut plant = iso.plant(&["--require", "0", "--duration", "30"]);
    let controller = iso.controller(&["--duration", "30"]);
    std::thread::sleep(Duration::from_millis(1000));
    plant.kill().unwrap();
    let _ = plant.wait();
    let c = finish(controller, LIMIT);
    assert_eq!(c.status.code(), Some(3), "{}", stderr(&c));
    // What the killed run left is marked incomplete, never mistaken for a finished run, and
    // no later run writes into it.
    assert!(iso.out.join("RUNNING").is_file());
    assert!(iso.out.join("trajectory.csv.partial").is_file());
    assert!(!iso.out.join("trajectory.csv").exists() && !iso.out.join("report.json").exists());
    let refused = finish(iso.plant(&["--require", "0"]), LIMIT);
    assert_eq!(refused.status.code(), Some(2));
    assert!(
        stderr(&refused).contains("incomplete run"),
        "{}",
        stderr(&refused)
    );
    let killed = iso.out.with_extension("killed");
    let _ = std::fs::remove_dir_all(&killed);
    std::fs::rename(&iso.out, &killed).unwrap();
    // Same domain, same prefix, the killed plant's shared memory still there.
    let (r, _) = pair(&iso, &[], &[]);
    assert_eq!(u(&r["ticks"]), 2001);
    let _ = std::fs::remove_dir_all(killed);
    iso.assert_clean();
}

#[test]
fn sigterm_leaves_a_complete_csv_and_a_report() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("sigterm");
    let (p, c) = signalled_run(&iso, libc::SIGTERM, Duration::from_millis(1500));
    assert!(c.status.success());
    assert!(String::from_utf8_lossy(&p.stdout).contains("compliance"));
    let csv = read_trajectory_csv(&iso.out.join("trajectory.csv")).unwrap();
    assert_eq!(csv.rows.len() as u64, u(&iso.report()["rows_written"]));
    iso.assert_clean();
}

#[test]
fn a_full_disk_is_a_clear_error_not_a_silent_truncation() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("fulldisk");
    std::fs::create_dir_all(&iso.out).unwrap();
    let mounted = Command::new("mount")
        .args(["-t", "tmpfs", "-o", "size=256k", "tmpfs"])
        .arg(&iso.out)
        .status()
        .unwrap();
    assert!(
        mounted.success(),
        "mounting a 256 KiB tmpfs needs root (CI runs as root)"
    );
    let plant = iso.plant(&["--require", "0"]);
    let controller = iso.controller(&[]);
    let _ = finish(controller, LIMIT);
    let p = finish(plant, LIMIT);
    let stdout = String::from_utf8_lossy(&p.stdout).to_string();
    let _ = Command::new("umount").arg(&iso.out).status();
    assert_eq!(p.status.code(), Some(1), "a run that lost data must fail");
    assert!(
        stdout.contains("recording FAILED") && stdout.contains("No space left on device"),
        "{stdout}"
    );
    assert!(stdout.contains("were not recorded"), "{stdout}");
    iso.assert_clean();
}

#[test]
fn a_cpu_hog_on_both_cores_slows_but_does_not_break_the_run() {
    let _serial = SERIAL.lock().unwrap_or_else(|e| e.into_inner());
    let iso = Isolation::new("hog");
    let hogs: Vec<_> = (0..2)
        .map(|cpu| {
            Command::new("taskset")
                .args(["-c", &cpu.to_string(), "sh", "-c", "while :; do :; done"])
                .spawn()
                .unwrap()
        })
        .collect();
    let (r, _) = pair(&iso, &[], &[]);
    for mut h in hogs {
        let _ = h.kill();
        let _ = h.wait();
    }
    // Completed with a report whose verdict the exit code repeats (pair checks it); how many
    // deadlines the hog cost is measured, not asserted.
    assert_eq!(u(&r["ticks"]), 2001);
    assert_eq!(u(&r["rows_written"]), 2001);
    eprintln!(
        "with hogs: compliance {} %, verdict {}",
        r["compliance_percent"], r["verdict"]
    );
    iso.assert_clean();
}

/// Every leaf of a TOML file, with its dotted path.
fn leaves(value: &toml::Value, path: String, out: &mut Vec<(String, toml::Value)>) {
    match value {
        toml::Value::Table(t) => {
            for (k, v) in t {
                leaves(
                    v,
                    if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    },
                    out,
                );
            }
        }
        toml::Value::Array(a) if a.iter().any(|v| v.is_table()) => {
            for (i, v) in a.iter().enumerate() {
                leaves(v, format!("{path}[{i}]"), out);
            }
        }
        other => out.push((path, other.clone())),
    }
}

fn set(root: &mut toml::Value, path: &str, new: Option<toml::Value>) {
    let mut node = root;
    let parts: Vec<&str> = path.split('.').collect();
    for part in &parts[..parts.len() - 1] {
        node = match part.split_once('[') {
            Some((name, index)) => {
                &mut node[name][index.trim_end_matches(']').parse::<usize>().unwrap()]
            }
            None => &mut node[*part],
        };
    }
    let last = parts[parts.len() - 1];
    let table = node.as_table_mut().unwrap();
    match new {
        Some(v) => {
            table.insert(last.to_string(), v);
        }
        None => {
            table.remove(last);
        }
    }
}

/// For every field: a wrong type, and (for fields without a default) its absence, must give
/// exit code 2 with the file and the field named, and write nothing.
fn sweep(file: &Path, run: &dyn Fn(&Path, &Path) -> std::process::Output, optional: &[&str]) {
    let text = std::fs::read_to_string(file).unwrap();
    let root: toml::Value = toml::from_str(&text).unwrap();
    let mut fields = Vec::new();
    leaves(&root, String::new(), &mut fields);
    assert!(fields.len() > 10);
    let dir = std::env::temp_dir().join(format!("armhil-sweep-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let bad = dir.join(file.file_name().unwrap());
    let out = dir.join("out");
    let mut cases = 0;
    for (path, value) in &fields {
        let key = path.rsplit('.').next().unwrap();
        let wrong = match value {
            toml::Value::String(_) => toml::Value::Integer(7),
            _ => toml::Value::String("seven".into()),
        };
        let mut variants = vec![("wrong type", Some(wrong))];
        if !optional.iter().any(|o| key.starts_with(o)) {
            variants.push(("missing", None));
        }
        for (what, replacement) in variants {
            let mut mutated = root.clone();
            set(&mut mutated, path, replacement);
            std::fs::write(&bad, toml::to_string(&mutated).unwrap()).unwrap();
            let o = run(&bad, &out);
            let err = String::from_utf8_lossy(&o.stderr);
            assert_eq!(o.status.code(), Some(2), "{path} {what}: {err}");
            assert!(
                err.contains(bad.to_str().unwrap()),
                "{path} {what}: file not named: {err}"
            );
            assert!(err.contains(key), "{path} {what}: field not named: {err}");
            assert!(!out.exists(), "{path} {what}: something was written");
            cases += 1;
        }
    }
    // An unknown key at the top level and in a nested table.
    for path in ["colour", "joints[0].colour"] {
        if path.starts_with("joints") && root.get("joints").is_none() {
            continue;
        }
        let mut mutated = root.clone();
        set(&mut mutated, path, Some(toml::Value::Integer(1)));
        std::fs::write(&bad, toml::to_string(&mutated).unwrap()).unwrap();
        let o = run(&bad, &out);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{path}: {err}");
        assert!(
            err.contains("unknown field") && err.contains("colour"),
            "{err}"
        );
        cases += 1;
    }
    eprintln!("{}: {cases} bad variants refused", file.display());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn every_field_of_the_robot_config_is_checked() {
    let states = common::reference_dir().join("irb120_dynamics_reference.json");
    sweep(
        &armhil::config::irb120_config_path(),
        &|bad, out| {
            Command::new(env!("CARGO_BIN_EXE_armhil"))
                .args([
                    "eval",
                    "--model",
                    bad.to_str().unwrap(),
                    "--states",
                    states.to_str().unwrap(),
                ])
                .stdout(
                    std::fs::File::create(out.with_extension("never"))
                        .map(|_| std::process::Stdio::null())
                        .unwrap(),
                )
                .output()
                .unwrap()
        },
        &["offset_deg", "armature", "friction"],
    );
}

#[test]
fn every_field_of_a_scenario_is_checked() {
    let scenario =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("configs/scenarios/quasi_physical.toml");
    sweep(
        &scenario,
        &|bad, out| {
            Command::new(env!("CARGO_BIN_EXE_armhil"))
                .args([
                    "sim",
                    bad.to_str().unwrap(),
                    "--no-plots",
                    "--out",
                    out.to_str().unwrap(),
                ])
                .output()
                .unwrap()
        },
        // Fields with defaults may be absent.
        &[
            "description",
            "compare_with_ideal",
            "friction",
            "saturation",
            "velocity_limits",
            "end_stops",
            "natural_frequency",
            "damping_ratio",
            "substeps",
            "counts_per_rev",
            "position_noise_std",
            "velocity_noise_std",
            "seed",
            "armature",
            "friction_scale",
            "delay_samples",
            "mismatch",
            "mass",
            "com",
            "inertia",
            "plant",
            "sensor",
            "plant_model",
        ],
    );
}
