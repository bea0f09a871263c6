//! The TOML robot format: a standard D-H table with inertial and drive data per joint.
//!
//! Link frames are D-H frames: `ⁱ⁻¹T_i = Rz(q_i + offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i)`;
//! centroids and inertias are given in D-H frame `i`. In the model, body `i` is the joint
//! frame `ⁱ⁻¹T_i Rz(q_i + offset_i)` and D-H frame `i` is its fixed child.

use std::path::Path;

use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;

use super::{validate, ConfigError, FieldError, RobotDescription};
use crate::model::{FrictionParams, JointModel, LinkInertia, Placement};

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RobotToml {
    name: String,
    /// m/s², base frame.
    gravity: Vec<f64>,
    joints: Vec<JointToml>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct JointToml {
    name: String,
    /// D-H offset along z_{i-1}, m.
    d: f64,
    /// D-H length along x_i, m.
    a: f64,
    /// D-H twist about x_i, degrees.
    alpha_deg: f64,
    /// Joint angle offset `theta_i = q_i + offset_i`, degrees.
    #[serde(default)]
    offset_deg: f64,
    /// kg.
    mass: f64,
    /// Centroid in D-H frame i, m.
    com: Vec<f64>,
    /// Inertia about the centroid, axes parallel to D-H frame i, kg m².
    inertia: Vec<Vec<f64>>,
    /// [lower, upper], degrees.
    position_limits_deg: Vec<f64>,
    /// Symmetric, degrees/s.
    velocity_limit_deg_s: f64,
    /// Symmetric motor torque limit, N m.
    effort_limit: f64,
    /// Reflected rotor inertia, kg m².
    #[serde(default)]
    armature: f64,
    #[serde(default)]
    friction: FrictionToml,
}

#[derive(Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
struct FrictionToml {
    breakaway_torque: f64,
    coulomb_torque: f64,
    viscous_coefficient: f64,
    breakaway_velocity: f64,
}

fn vector3(field: String, values: &[f64]) -> Result<Vector3<f64>, FieldError> {
    match values {
        [x, y, z] => Ok(Vector3::new(*x, *y, *z)),
        _ => Err(FieldError::new(
            field,
            values,
            "expected an array of 3 numbers",
        )),
    }
}

fn matrix3(field: String, rows: &[Vec<f64>]) -> Result<Matrix3<f64>, FieldError> {
    let shape_error = || FieldError::new(&field, rows, "expected a 3x3 array of numbers");
    if rows.len() != 3 || rows.iter().any(|r| r.len() != 3) {
        return Err(shape_error());
    }
    Ok(Matrix3::from_fn(|r, c| rows[r][c]))
}

fn joint(index: usize, j: &JointToml) -> Result<(JointModel, LinkInertia, Placement), FieldError> {
    let field = |name: &str| format!("joints[{index}].{name}");
    validate::finite(&field("d"), j.d)?;
    validate::finite(&field("a"), j.a)?;
    validate::finite(&field("alpha_deg"), j.alpha_deg)?;
    validate::finite(&field("offset_deg"), j.offset_deg)?;
    validate::mass(&field("mass"), j.mass, false)?;
    let com = vector3(field("com"), &j.com)?;
    validate::all_finite(&field("com"), &j.com)?;
    let inertia = matrix3(field("inertia"), &j.inertia)?;
    validate::inertia_tensor(&field("inertia"), &inertia)?;
    let limits = match j.position_limits_deg.as_slice() {
        [lo, hi] => {
            validate::all_finite(&field("position_limits_deg"), &[*lo, *hi])?;
            validate::limits(&field("position_limits_deg"), *lo, *hi)?;
            [lo.to_radians(), hi.to_radians()]
        }
        other => {
            return Err(FieldError::new(
                field("position_limits_deg"),
                other,
                "expected [lower, upper]",
            ))
        }
    };
    validate::positive(&field("velocity_limit_deg_s"), j.velocity_limit_deg_s)?;
    validate::positive(&field("effort_limit"), j.effort_limit)?;
    validate::non_negative(&field("armature"), j.armature)?;
    let dh_frame = Placement::dh_fixed_part(j.d, j.a, j.alpha_deg.to_radians());
    let f = &j.friction;
    let friction = FrictionParams {
        breakaway_torque: f.breakaway_torque,
        coulomb_torque: f.coulomb_torque,
        viscous_coefficient: f.viscous_coefficient,
        breakaway_velocity: f.breakaway_velocity,
    };
    validate::friction(&field("friction"), &friction)?;
    let model = JointModel {
        name: j.name.clone(),
        placement: Placement::rot_z(j.offset_deg.to_radians()),
        axis: Vector3::z(),
        position_limits: limits,
        velocity_limit: j.velocity_limit_deg_s.to_radians(),
        effort_limit: j.effort_limit,
        armature: j.armature,
        friction,
    };
    let link = LinkInertia {
        mass: j.mass,
        com,
        inertia_com: inertia,
    }
    .transformed(&dh_frame);
    Ok((model, link, dh_frame))
}

/// Parses the TOML text into a validated description (every field range-checked; errors
/// name the field).
pub(super) fn parse(text: &str, file: &Path) -> Result<RobotDescription, ConfigError> {
    let raw: RobotToml = toml::from_str(text).map_err(|e| ConfigError::Parse {
        file: file.to_path_buf(),
        message: e.to_string(),
    })?;
    let gravity = vector3("gravity".into(), &raw.gravity)
        .and_then(|g| validate::gravity("gravity", &raw.gravity).map(|_| g))
        .map_err(|e| e.in_file(file))?;
    let mut joints = Vec::new();
    let mut links = Vec::new();
    let mut link_frames = Vec::new();
    // Body i's joint frame sits at D-H frame i-1 rotated by offset_i; D-H frame i-1 is the
    // fixed child of body i-1, so the placement of joint i in body i-1 is F_{i-1} Rz(offset_i).
    let mut previous_dh = Placement::IDENTITY;
    for (index, j) in raw.joints.iter().enumerate() {
        let (mut model, link, dh_frame) = joint(index, j).map_err(|e| e.in_file(file))?;
        model.placement = previous_dh * model.placement;
        previous_dh = dh_frame;
        joints.push(model);
        links.push(link);
        link_frames.push(dh_frame);
    }
    if joints.is_empty() {
        return Err(FieldError::new("joints", 0, "at least one joint is needed").in_file(file));
    }
    Ok(RobotDescription {
        name: raw.name,
        joints,
        links,
        link_frames,
        flange: previous_dh,
        gravity,
        tip_link: None,
    })
}
