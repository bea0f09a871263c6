//! Every quantity of tests/data/irb120_dynamics_reference.json (Pinocchio 4.1),
//! for the TOML model and the URDF model, with both formulations.

mod common;

use armhil::dynamics::{self, euler_lagrange, JointMatrix, JointVector, Workspace};
use armhil::model::RobotModel;
use nalgebra::Matrix4;
use serde_json::Value;

const TOLERANCE: f64 = 1e-9;

struct Sample {
    name: String,
    raw: Value,
}

fn samples() -> Vec<Sample> {
    let text =
        std::fs::read_to_string(common::reference_dir().join("irb120_dynamics_reference.json"))
            .expect("reference file readable");
    let root: Value = serde_json::from_str(&text).expect("reference is JSON");
    let mut out = Vec::new();
    for (i, s) in root["samples"].as_array().unwrap().iter().enumerate() {
        out.push(Sample {
            name: format!("samples[{i}]"),
            raw: s.clone(),
        });
    }
    for s in root["special_samples"].as_array().unwrap() {
        out.push(Sample {
            name: s["name"].as_str().unwrap_or("special").to_string(),
            raw: s.clone(),
        });
    }
    assert!(
        out.len() >= 204,
        "expected 200 random and 4 special samples"
    );
    out
}

fn vector(v: &Value) -> JointVector<6> {
    JointVector::<6>::from_iterator(v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()))
}

fn matrix6(v: &Value) -> JointMatrix<6> {
    JointMatrix::<6>::from_fn(|r, c| v[r][c].as_f64().unwrap())
}

fn matrix4(v: &Value) -> Matrix4<f64> {
    Matrix4::from_fn(|r, c| v[r][c].as_f64().unwrap())
}

fn check(name: &str, what: &str, error: f64, worst: &mut (f64, String)) {
    assert!(error <= TOLERANCE, "{name}: {what} differs by {error:e}");
    if error > worst.0 {
        *worst = (error, format!("{name} {what}"));
    }
}

fn check_model(model: &RobotModel<6>, label: &str) {
    let mut ws = Workspace::new(model);
    let mut worst = (0.0, String::new());
    for s in samples() {
        let r = &s.raw;
        let name = format!("{label} {}", s.name);
        let (q, qd, qdd, tau) = (
            vector(&r["q"]),
            vector(&r["qd"]),
            vector(&r["qdd"]),
            vector(&r["tau"]),
        );
        dynamics::forward_kinematics(model, &mut ws, &q);
        let t06 = dynamics::flange_pose(model, &ws);
        check(
            &name,
            "T06",
            common::max_abs_diff(&t06, &matrix4(&r["T06"])),
            &mut worst,
        );
        let m = *dynamics::crba(model, &mut ws, &q);
        check(
            &name,
            "M",
            common::max_abs_diff(&m, &matrix6(&r["M"])),
            &mut worst,
        );
        let g = dynamics::gravity(model, &mut ws, &q);
        check(
            &name,
            "g",
            common::max_abs_diff(&g, &vector(&r["g"])),
            &mut worst,
        );
        let nle = dynamics::nonlinear_effects(model, &mut ws, &q, &qd);
        check(
            &name,
            "nle",
            common::max_abs_diff(&nle, &vector(&r["nle"])),
            &mut worst,
        );
        check(
            &name,
            "c_qd",
            common::max_abs_diff(&(nle - g), &vector(&r["c_qd"])),
            &mut worst,
        );
        let c = dynamics::coriolis_matrix(model, &mut ws, &q, &qd);
        check(
            &name,
            "C",
            common::max_abs_diff(&c, &matrix6(&r["C"])),
            &mut worst,
        );
        check(
            &name,
            "C qd",
            common::max_abs_diff(&(c * qd), &vector(&r["c_qd"])),
            &mut worst,
        );
        check(
            &name,
            "Mdot = C + C^T",
            common::max_abs_diff(&(c + c.transpose()), &matrix6(&r["Mdot"])),
            &mut worst,
        );
        let tau_id = dynamics::rnea(model, &mut ws, &q, &qd, &qdd);
        check(
            &name,
            "rnea_tau",
            common::max_abs_diff(&tau_id, &vector(&r["rnea_tau"])),
            &mut worst,
        );
        let qdd_fd = dynamics::aba(model, &mut ws, &q, &qd, &tau);
        let reference_qdd = vector(&r["aba_qdd"]);
        let relative = (qdd_fd - reference_qdd)
            .abs()
            .component_div(&reference_qdd.abs().add_scalar(1.0))
            .max();
        check(&name, "aba_qdd (relative)", relative, &mut worst);
        let ke = dynamics::kinetic_energy(model, &mut ws, &q, &qd);
        check(
            &name,
            "kinetic_energy",
            (ke - r["kinetic_energy"].as_f64().unwrap()).abs(),
            &mut worst,
        );
        let pe = dynamics::potential_energy(model, &mut ws, &q);
        check(
            &name,
            "potential_energy",
            (pe - r["potential_energy"].as_f64().unwrap()).abs(),
            &mut worst,
        );

        // The paper's Euler-Lagrange path against the same reference.
        let m_el = euler_lagrange::mass_matrix(model, &mut ws, &q);
        check(
            &name,
            "EL M",
            common::max_abs_diff(&m_el, &matrix6(&r["M"])),
            &mut worst,
        );
        let g_el = euler_lagrange::gravity(model, &mut ws, &q);
        check(
            &name,
            "EL g",
            common::max_abs_diff(&g_el, &vector(&r["g"])),
            &mut worst,
        );
        let c_el = euler_lagrange::coriolis_matrix(model, &mut ws, &q, &qd);
        check(
            &name,
            "EL C",
            common::max_abs_diff(&c_el, &matrix6(&r["C"])),
            &mut worst,
        );
        let qdd_el = euler_lagrange::forward_dynamics(model, &mut ws, &q, &qd, &tau).unwrap();
        let relative = (qdd_el - reference_qdd)
            .abs()
            .component_div(&reference_qdd.abs().add_scalar(1.0))
            .max();
        check(
            &name,
            "EL forward dynamics (relative)",
            relative,
            &mut worst,
        );
    }
    eprintln!("{label}: largest error {:e} ({})", worst.0, worst.1);
}

#[test]
fn toml_model_matches_pinocchio_reference() {
    check_model(&common::irb120(), "irb120.toml");
}

#[test]
fn urdf_model_matches_pinocchio_reference() {
    check_model(&common::irb120_urdf(), "irb120_paper.urdf");
}

#[test]
fn flange_at_zero_matches_the_documented_pose() {
    let model = common::irb120();
    let mut ws = Workspace::new(&model);
    dynamics::forward_kinematics(&model, &mut ws, &JointVector::<6>::zeros());
    let t = dynamics::flange_pose(&model, &ws);
    let expected = Matrix4::new(
        0.0, 0.0, 1.0, 0.374, 0.0, -1.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.630, 0.0, 0.0, 0.0, 1.0,
    );
    assert!(common::max_abs_diff(&t, &expected) < 1e-12, "T06(0) = {t}");
    // Link frame 6 of the D-H model is the flange itself.
    let link6 = dynamics::link_frame_pose(&model, &ws, 5).to_homogeneous();
    assert!(common::max_abs_diff(&link6, &expected) < 1e-12);
}
