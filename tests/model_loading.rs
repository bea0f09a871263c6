//! Validation at load: every error names the file, the field and the bad value; the CLI exits
//! with code 2 on bad input.

mod common;

use std::path::{Path, PathBuf};
use std::process::Command;

use armhil::config::{self, ConfigError};

fn irb120_text() -> String {
    std::fs::read_to_string(config::irb120_config_path()).unwrap()
}

/// Replaces the first occurrence of `from` (which must exist) in the IRB 120 config.
fn mutated(from: &str, to: &str) -> String {
    let text = irb120_text();
    assert!(
        text.contains(from),
        "fixture text {from:?} not in irb120.toml"
    );
    text.replacen(from, to, 1)
}

fn toml_error(text: &str) -> String {
    let err =
        config::parse_description(text, Path::new("robot.toml")).expect_err("must be refused");
    let message = err.to_string();
    assert!(
        message.starts_with("robot.toml: "),
        "error does not name the file: {message}"
    );
    message
}

fn assert_mentions(message: &str, parts: &[&str]) {
    for p in parts {
        assert!(
            message.contains(p),
            "error {message:?} does not mention {p:?}"
        );
    }
}

#[test]
fn negative_mass_is_refused_with_field_and_value() {
    let m = toml_error(&mutated("mass = 5.412", "mass = -5.412"));
    assert_mentions(&m, &["joints[1].mass", "-5.412", "positive"]);
}

#[test]
fn nan_is_refused() {
    let m = toml_error(&mutated("d = 0.302", "d = nan"));
    assert_mentions(&m, &["joints[3].d", "NaN", "finite"]);
}

#[test]
fn non_positive_definite_inertia_is_refused() {
    let m = toml_error(&mutated("[0.0, 0.0, 0.019952]", "[0.0, 0.0, -0.019952]"));
    assert_mentions(&m, &["joints[0].inertia", "positive definite"]);
}

#[test]
fn asymmetric_inertia_is_refused() {
    let m = toml_error(&mutated(
        "[[0.017562, 0.0, -0.001993]",
        "[[0.017562, 0.0, 0.001993]",
    ));
    assert_mentions(&m, &["joints[2].inertia", "symmetric"]);
}

#[test]
fn triangle_inequality_of_principal_moments_is_checked() {
    // Moments 0.001, 0.001, 0.01: positive definite but not a rigid body.
    let m = toml_error(&mutated(
        "[[0.00112, 0.0, 0.0], [0.0, 0.001227, 0.0], [0.0, 0.0, 0.000559]]",
        "[[0.001, 0.0, 0.0], [0.0, 0.001, 0.0], [0.0, 0.0, 0.01]]",
    ));
    assert_mentions(&m, &["joints[4].inertia", "triangle inequality"]);
}

#[test]
fn wrong_array_length_is_refused() {
    let m = toml_error(&mutated("com = [0.0, 0.054, 0.0]", "com = [0.0, 0.054]"));
    assert_mentions(&m, &["joints[0].com", "3 numbers"]);
    let m = toml_error(&mutated(
        "gravity = [0.0, 0.0, -9.807]",
        "gravity = [-9.807]",
    ));
    assert_mentions(&m, &["gravity", "3 numbers"]);
    let m = toml_error(&mutated(
        "position_limits_deg = [-165.0, 165.0]",
        "position_limits_deg = [165.0]",
    ));
    assert_mentions(&m, &["joints[0].position_limits_deg", "[lower, upper]"]);
}

#[test]
fn unknown_key_is_refused() {
    let m = toml_error(&mutated("armature = 0.0", "armature = 0.0\nmas = 1.0"));
    assert_mentions(&m, &["unknown field", "mas"]);
}

#[test]
fn missing_key_and_wrong_type_are_refused() {
    let m = toml_error(&mutated("effort_limit = 160.0\n", ""));
    assert_mentions(&m, &["missing field", "effort_limit"]);
    let m = toml_error(&mutated("mass = 4.248", "mass = \"heavy\""));
    assert_mentions(&m, &["mass", "invalid type"]);
}

#[test]
fn inverted_limits_and_bad_friction_are_refused() {
    let m = toml_error(&mutated(
        "position_limits_deg = [-110.0, 70.0]",
        "position_limits_deg = [70.0, -110.0]",
    ));
    assert_mentions(&m, &["joints[2].position_limits_deg", "lower < upper"]);
    let m = toml_error(&mutated("coulomb_torque = 1.5", "coulomb_torque = 3.0"));
    assert_mentions(
        &m,
        &["joints[0].friction.coulomb_torque", "breakaway_torque"],
    );
    let m = toml_error(&mutated(
        "velocity_limit_deg_s = 420.0",
        "velocity_limit_deg_s = 0.0",
    ));
    assert_mentions(&m, &["joints[5].velocity_limit_deg_s", "positive"]);
}

fn urdf_error(text: &str) -> String {
    let err = config::parse_description(text, Path::new("arm.urdf")).expect_err("must be refused");
    err.to_string()
}

#[test]
fn prismatic_and_floating_joints_are_refused_by_name() {
    let text = common::GENERAL_ARM_URDF.replace(
        r#"name="j3" type="continuous""#,
        r#"name="j3" type="prismatic""#,
    );
    assert_mentions(
        &urdf_error(&text),
        &["arm.urdf", "j3", "prismatic", "revolute", "lock_joints"],
    );
    let text = common::GENERAL_ARM_URDF.replace(
        r#"name="j1" type="revolute""#,
        r#"name="j1" type="floating""#,
    );
    assert_mentions(&urdf_error(&text), &["j1", "floating", "lock"]);
}

#[test]
fn branches_are_refused() {
    let text = common::GENERAL_ARM_URDF.replace(
        "</robot>",
        r#"<joint name="extra" type="revolute"><parent link="l2"/><child link="x1"/>
           <origin xyz="0 0 0" rpy="0 0 0"/><axis xyz="0 0 1"/>
           <limit lower="-1" upper="1" effort="1" velocity="1"/></joint>
         <link name="x1"><inertial><mass value="1"/>
           <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
         </robot>"#,
    );
    assert_mentions(&urdf_error(&text), &["branching", "l2", "extra"]);
}

#[test]
fn truncated_urdf_is_refused() {
    let text = &common::GENERAL_ARM_URDF[..common::GENERAL_ARM_URDF.len() / 2];
    assert_mentions(&urdf_error(text), &["arm.urdf", "invalid URDF"]);
}

#[test]
fn urdf_with_bad_inertia_names_the_link() {
    let text =
        common::GENERAL_ARM_URDF.replace(r#"<mass value="2.5"/>"#, r#"<mass value="-2.5"/>"#);
    assert_mentions(&urdf_error(&text), &["link 'l2'.inertial.mass", "-2.5"]);
}

#[test]
fn urdf_fixed_links_are_lumped_and_flange_found() {
    let model = common::general_arm();
    assert_eq!(model.joints.len(), 7);
    assert_eq!(
        model.joints[2].position_limits,
        [f64::NEG_INFINITY, f64::INFINITY]
    );
    assert_eq!(model.joints[0].friction.coulomb_torque, 1.0);
    assert_eq!(model.joints[0].friction.viscous_coefficient, 0.5);
    // l4 (1.0 kg) and its fixed sensor (0.2 kg) form one body.
    assert!((model.links[3].mass - 1.2).abs() < 1e-12);
    // The tip is the last joint's child link (l7) unless a link on that body is named.
    assert_eq!(model.flange, armhil::model::Placement::IDENTITY);
    let options = config::LoadOptions {
        tip: Some("tool0".into()),
        ..Default::default()
    };
    let tool = config::parse_description_with(
        common::GENERAL_ARM_URDF,
        Path::new("general7.urdf"),
        &options,
    )
    .unwrap();
    assert!((tool.flange.translation.z - 0.05).abs() < 1e-12);
    assert_eq!(tool.tip_link.as_deref(), Some("tool0"));
    // A URDF carries no gravity: 9.81 m/s^2 down unless told otherwise.
    assert_eq!(model.gravity, nalgebra::Vector3::new(0.0, 0.0, -9.81));
}

#[test]
fn wrong_joint_count_is_refused() {
    let err = config::load_model::<7>(&config::irb120_config_path()).unwrap_err();
    assert!(matches!(err, ConfigError::Invalid { .. }));
    assert_mentions(&err.to_string(), &["irb120.toml", "joints", "expected 7"]);
}

fn armhil(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_armhil"))
        .args(args)
        .output()
        .unwrap()
}

fn scratch_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("armhil-{tag}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

#[test]
fn cli_exits_2_naming_the_file_and_field() {
    let dir = scratch_dir("cli-bad-model");
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, mutated("mass = 4.077", "mass = -1.0")).unwrap();
    let states = common::reference_dir().join("irb120_dynamics_reference.json");
    let out = armhil(&[
        "eval",
        "--model",
        bad.to_str().unwrap(),
        "--states",
        states.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_mentions(&stderr, &["bad.toml", "joints[2].mass", "-1.0"]);
    assert!(out.stdout.is_empty(), "nothing may be written on error");

    let out = armhil(&[
        "eval",
        "--model",
        "/nonexistent/robot.toml",
        "--states",
        states.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_mentions(
        &String::from_utf8_lossy(&out.stderr),
        &["/nonexistent/robot.toml", "cannot read"],
    );

    let bad_states = dir.join("states.json");
    std::fs::write(
        &bad_states,
        r#"[{"q": [0, 0, 0, 0, 0, 0], "qd": [0, 0, 0]}]"#,
    )
    .unwrap();
    let model = config::irb120_config_path();
    let out = armhil(&[
        "eval",
        "--model",
        model.to_str().unwrap(),
        "--states",
        bad_states.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    assert_mentions(
        &String::from_utf8_lossy(&out.stderr),
        &["states.json", "[0].qd", "6 numbers"],
    );

    let out = armhil(&["eval", "--model"]);
    assert_eq!(
        out.status.code(),
        Some(2),
        "clap usage errors exit 2 as well"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}
