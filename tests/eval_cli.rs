//! `armhil eval` reproduces the reference file when given the reference file itself.

mod common;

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
    let out = Command::new(env!("CARGO_BIN_EXE_armhil"))
        .args([
            "eval",
            "--model",
            model.to_str().unwrap(),
            "--states",
            states.to_str().unwrap(),
        ])
        .output()
        .unwrap();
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

#[test]
fn eval_of_the_reference_file_reproduces_it() {
    let reference_path = common::reference_dir().join("irb120_dynamics_reference.json");
    let reference: Value =
        serde_json::from_str(&std::fs::read_to_string(&reference_path).unwrap()).unwrap();
    let samples = reference["samples"].as_array().unwrap();
    for model in [
        armhil::config::irb120_config_path(),
        common::reference_dir().join("irb120_paper.urdf"),
    ] {
        let results = run_eval(&model, &reference_path);
        assert_eq!(results.len(), samples.len());
        for (r, s) in results.iter().zip(samples) {
            for key in [
                "T06",
                "M",
                "g",
                "c_qd",
                "nle",
                "C",
                "rnea_tau",
                "aba_qdd",
                "kinetic_energy",
                "potential_energy",
            ] {
                let (mut a, mut b) = (Vec::new(), Vec::new());
                flatten(&r[key], &mut a);
                flatten(&s[key], &mut b);
                assert_eq!(a.len(), b.len(), "{key} shape");
                for (x, y) in a.iter().zip(&b) {
                    let tol = if key == "aba_qdd" {
                        1e-9 * y.abs().max(1.0)
                    } else {
                        1e-9
                    };
                    assert!((x - y).abs() <= tol, "{key}: {x} vs {y}");
                }
            }
        }
    }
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
    // qdd = tau = 0 by default: rnea gives g.
    assert_eq!(results[0]["rnea_tau"], results[0]["g"]);
}
