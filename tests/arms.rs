//! Other arms than the IRB 120, offline: the shipped UR5 and Panda scenarios, joint locking
//! and joint limits from a scenario file.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn out_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("armhil-arms-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn scenario(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("configs/scenarios")
        .join(name)
}

/// `armhil sim SCENARIO --no-plots --out DIR`.
fn sim(scenario: &Path, dir: &Path) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armhil"))
        .arg("sim")
        .arg(scenario)
        .args(["--no-plots", "--out"])
        .arg(dir)
        .output()
        .unwrap()
}

fn per_joint(v: &Value) -> Vec<f64> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect()
}

/// The paper's point on other arms: computed torque tracks its ideal model to ~1e-4 rad and
/// the plant with friction at least 10 times worse on every joint.
#[test]
fn ur5_and_panda_scenarios_run_and_show_the_friction_gap() {
    for (file, dof) in [("ur5_ctc_friction.toml", 6), ("panda_ctc_friction.toml", 7)] {
        let dir = out_dir(file);
        let out = sim(&scenario(file), &dir);
        assert!(
            out.status.success(),
            "{file}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let csv = common::read_trajectory_csv(&dir.join("trajectory.csv")).unwrap();
        assert!(
            csv.column(&format!("q{dof}")).is_some(),
            "{file}: q{dof} column"
        );
        assert!(csv.column(&format!("q{}", dof + 1)).is_none());
        assert_eq!(csv.rows.len(), 4001);
        let summary: Value =
            serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap())
                .unwrap();
        let plant = per_joint(&summary["plant"]["max_abs_error_after_0p5s_rad"]);
        let ideal = per_joint(&summary["ideal_model"]["max_abs_error_after_0p5s_rad"]);
        assert_eq!(plant.len(), dof);
        for i in 0..dof {
            assert!(
                ideal[i] < 5e-4,
                "{file}: ideal joint {}: {}",
                i + 1,
                ideal[i]
            );
            assert!(
                plant[i] > 10.0 * ideal[i],
                "{file}: joint {}: {} vs {}",
                i + 1,
                plant[i],
                ideal[i]
            );
        }
        assert_eq!(summary["plant"]["diverged"], false);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}

/// A scenario on the unmodified Panda URDF with its fingers locked runs exactly the scenario
/// on panda.urdf; a reference that leaves a joint's limits is refused, naming the joint.
#[test]
fn scenario_locks_joints_and_checks_limits() {
    let base = std::fs::read_to_string(scenario("panda_ctc_friction.toml")).unwrap();
    let dir = out_dir("lock");
    std::fs::create_dir_all(&dir).unwrap();
    let fingers = common::robots_dir().join("panda/panda_with_fingers.urdf");
    let locked = base.replace(
        r#"robot = "../robots/panda/panda.urdf""#,
        &format!(
            "robot = {:?}\nlock_joints = [{{ name = \"panda_finger_joint1\" }}, {{ name = \"panda_finger_joint2\", position = 0.0 }}]",
            fingers.to_str().unwrap()
        ),
    );
    assert_ne!(locked, base);
    let locked_path = dir.join("locked.toml");
    std::fs::write(&locked_path, locked).unwrap();
    let out = sim(&locked_path, &dir.join("locked"));
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = sim(&scenario("panda_ctc_friction.toml"), &dir.join("arm"));
    assert!(out.status.success());
    let a = std::fs::read_to_string(dir.join("locked/trajectory.csv")).unwrap();
    let b = std::fs::read_to_string(dir.join("arm/trajectory.csv")).unwrap();
    let data = |s: &str| {
        s.lines()
            .filter(|l| !l.starts_with('#'))
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(data(&a), data(&b), "locked fingers = the 7-joint arm");

    let arm = common::robots_dir().join("panda/panda.urdf");
    let too_far = base
        .replace(
            "amplitude = [0.8, 0.5, 0.8, 0.6,",
            "amplitude = [0.8, 0.5, 0.8, 0.9,",
        )
        .replace("../robots/panda/panda.urdf", arm.to_str().unwrap());
    let far_path = dir.join("far.toml");
    std::fs::write(&far_path, too_far).unwrap();
    let out = sim(&far_path, &dir.join("far"));
    assert_eq!(out.status.code(), Some(2));
    let message = String::from_utf8_lossy(&out.stderr);
    assert!(
        message.contains("controller.trajectory.amplitude") && message.contains("'panda_joint4'"),
        "{message}"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
