//! `armhil eval` reproduces the reference file when given the reference file itself.

mod common;

use std::path::Path;
use std::process::Command;

use serde_json::Value;

fn flatten(v: &Value, out: &mut Vec<f64>) {
    match v {
        Value::Array(items) => items.iter().for_each(|x| flatten(x, out)),
        Value::Number(n) => out.push(n.as_f64().unwrap()),
        other => panic!("unexpected {other}"),
    }
}

fn run_eval(model: &std::path::Path, states: &std::path::Path) -> Vec<Value> {
    run_eval_with(model, states, &[])
}

/// `armhil eval --model MODEL --states STATES EXTRA...`, its JSON results.
fn run_eval_with(model: &Path, states: &Path, extra: &[&str]) -> Vec<Value> {
    let out = eval_command(model, states, extra);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice::<Value>(&out.stdout)
        .unwrap()
        .as_array()
        .unwrap()
        .clone()
}

fn eval_command(model: &Path, states: &Path, extra: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armhil"))
        .args(["eval", "--model"])
        .arg(model)
        .arg("--states")
        .arg(states)
        .args(extra)
        .output()
        .unwrap()
}

fn reference(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// Every field of every result equals the reference sample's to 1e-9 (aba_qdd relative to
/// max(|value|, 1): the distal inertias are small); `pose` is the results' name of the tip
/// pose, `reference_pose` the reference's.
fn assert_matches(results: &[Value], samples: &[Value], pose: &str, reference_pose: &str) {
    assert_eq!(results.len(), samples.len());
    for (k, (r, s)) in results.iter().zip(samples).enumerate() {
        for (ours, theirs) in [
            (pose, reference_pose),
            ("M", "M"),
            ("g", "g"),
            ("c_qd", "c_qd"),
            ("nle", "nle"),
            ("C", "C"),
            ("rnea_tau", "rnea_tau"),
            ("aba_qdd", "aba_qdd"),
            ("kinetic_energy", "kinetic_energy"),
            ("potential_energy", "potential_energy"),
        ] {
            let (mut a, mut b) = (Vec::new(), Vec::new());
            flatten(&r[ours], &mut a);
            flatten(&s[theirs], &mut b);
            assert_eq!(a.len(), b.len(), "sample {k}: {ours} shape");
            for (x, y) in a.iter().zip(&b) {
                let tol = if ours == "aba_qdd" {
                    1e-9 * y.abs().max(1.0)
                } else {
                    1e-9
                };
                assert!((x - y).abs() <= tol, "sample {k}: {ours}: {x} vs {y}");
            }
        }
    }
}

#[test]
fn eval_of_the_reference_file_reproduces_it() {
    let reference_path = common::reference_dir().join("irb120_dynamics_reference.json");
    let reference = reference(&reference_path);
    let samples = reference["samples"].as_array().unwrap();
    let toml = run_eval(&armhil::config::irb120_config_path(), &reference_path);
    assert_matches(&toml, samples, "T06", "T06");
    // The same robot as a URDF: the paper's gravity and the D-H flange link asked for.
    let urdf = run_eval_with(
        &common::reference_dir().join("irb120_paper.urdf"),
        &reference_path,
        &["--gravity", "0,0,-9.807", "--tip", "dh_frame_6"],
    );
    assert_matches(&urdf, samples, "T_tip", "T06");
}

/// The UR5, the Panda and the xArm 7 from their public URDFs, against Pinocchio.
#[test]
fn eval_of_real_urdfs_matches_pinocchio() {
    for (robot, urdf) in [
        ("ur5", "ur5/ur5.urdf"),
        ("panda", "panda/panda.urdf"),
        ("xarm7", "xarm7/xarm7.urdf"),
    ] {
        let reference_path =
            common::reference_dir().join(format!("arms/{robot}_dynamics_reference.json"));
        let reference = reference(&reference_path);
        let tip = reference["tip_frame"].as_str().unwrap();
        let model = common::robots_dir().join(urdf);
        let results = run_eval_with(
            &model,
            &reference_path,
            &["--gravity", "0,0,-9.81", "--tip", tip],
        );
        assert_matches(
            &results,
            reference["samples"].as_array().unwrap(),
            "T_tip",
            "T_tip",
        );
        // The defaults for a URDF are that gravity and that tip.
        assert_eq!(
            run_eval(&model, &reference_path),
            results,
            "{robot}: defaults"
        );
    }
}

/// The unmodified Panda (two prismatic fingers, one a mimic) is refused with a hint, and with
/// both fingers locked it is panda.urdf.
#[test]
fn locking_the_pandas_fingers_gives_the_seven_joint_arm() {
    let reference_path = common::reference_dir().join("arms/panda_dynamics_reference.json");
    let fingers = common::robots_dir().join("panda/panda_with_fingers.urdf");
    let refused = eval_command(&fingers, &reference_path, &[]);
    assert_eq!(refused.status.code(), Some(2));
    let message = String::from_utf8_lossy(&refused.stderr);
    assert!(
        message.contains("'panda_finger_joint1' is prismatic") && message.contains("lock_joints"),
        "{message}"
    );
    let locked = run_eval_with(
        &fingers,
        &reference_path,
        &[
            "--lock",
            "panda_finger_joint1",
            "--lock",
            "panda_finger_joint2=0",
        ],
    );
    let arm = run_eval(
        &common::robots_dir().join("panda/panda.urdf"),
        &reference_path,
    );
    assert_eq!(locked, arm);
    // Only the first finger locked: the second is named, as a mimic joint.
    let half = eval_command(
        &fingers,
        &reference_path,
        &["--lock", "panda_finger_joint1"],
    );
    let message = String::from_utf8_lossy(&half.stderr);
    assert!(
        message.contains("'panda_finger_joint2' is a mimic joint"),
        "{message}"
    );
    // A name the URDF does not have is refused, with the names it has.
    let typo = eval_command(
        &fingers,
        &reference_path,
        &["--lock", "panda_finger_joint9"],
    );
    let message = String::from_utf8_lossy(&typo.stderr);
    assert!(
        message.contains("'panda_finger_joint9'") && message.contains("panda_joint1"),
        "{message}"
    );
}

/// A tip that is not on the last body is refused with the links that are; gravity is what
/// --gravity says.
#[test]
fn tip_and_gravity_options_are_checked_and_applied() {
    let reference_path = common::reference_dir().join("arms/ur5_dynamics_reference.json");
    let model = common::robots_dir().join("ur5/ur5.urdf");
    let bad = eval_command(&model, &reference_path, &["--tip", "upper_arm_link"]);
    assert_eq!(bad.status.code(), Some(2));
    let message = String::from_utf8_lossy(&bad.stderr);
    assert!(
        message.contains("upper_arm_link") && message.contains("wrist_3_link"),
        "{message}"
    );
    let tool = run_eval_with(&model, &reference_path, &["--tip", "tool0"]);
    let flange = run_eval(&model, &reference_path);
    assert_ne!(
        tool[0]["T_tip"], flange[0]["T_tip"],
        "tool0 sits ahead of wrist_3_link"
    );
    let moon = run_eval_with(&model, &reference_path, &["--gravity", "0,0,-1.62"]);
    for (m, e) in moon.iter().zip(&flange) {
        let (mut gm, mut ge) = (Vec::new(), Vec::new());
        flatten(&m["g"], &mut gm);
        flatten(&e["g"], &mut ge);
        for (a, b) in gm.iter().zip(&ge) {
            assert!(
                (a - b * 1.62 / 9.81).abs() < 1e-12,
                "g scales with gravity: {a} vs {b}"
            );
        }
    }
    // A D-H table has one tip (T06) and no joints to lock.
    let irb = armhil::config::irb120_config_path();
    let dh = eval_command(&irb, &reference_path, &["--tip", "link_6"]);
    assert_eq!(dh.status.code(), Some(2));
    let bad_gravity = eval_command(&model, &reference_path, &["--gravity", "0,0"]);
    assert_eq!(bad_gravity.status.code(), Some(2));
}

#[test]
fn eval_accepts_a_plain_array_with_defaults() {
    let dir = std::env::temp_dir().join(format!("armhil-eval-array-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let states = dir.join("states.json");
    std::fs::write(
        &states,
        r#"[{"q": [0, 0, 0, 0, 0, 0], "qd": [0, 0, 0, 0, 0, 0]}]"#,
    )
    .unwrap();
    let results = run_eval(&armhil::config::irb120_config_path(), &states);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(results.len(), 1);
    // At q = 0 the flange is at (0.374, 0, 0.630).
    let t = &results[0]["T06"];
    assert!((t[0][3].as_f64().unwrap() - 0.374).abs() < 1e-12);
    assert!((t[2][3].as_f64().unwrap() - 0.630).abs() < 1e-12);
    // qdd = tau = 0 by default: rnea gives g (to rounding: g has an algorithm of its own).
    let numbers = |key: &str| -> Vec<f64> {
        let v = results[0][key]
            .as_array()
            .unwrap_or_else(|| panic!("{key} is an array"));
        v.iter().map(|x| x.as_f64().unwrap()).collect()
    };
    let (rnea_tau, g) = (numbers("rnea_tau"), numbers("g"));
    assert_eq!(rnea_tau.len(), 6);
    for (a, b) in rnea_tau.iter().zip(&g) {
        assert!(
            (a - b).abs() <= 1e-12 * (1.0 + b.abs()),
            "rnea {a} vs g {b}"
        );
    }
}
