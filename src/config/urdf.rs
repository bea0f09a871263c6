//! URDF import of a serial chain of revolute joints.
//!
//! Links behind fixed joints are lumped into the moving body they hang from (their
//! inertias merged by the parallel-axis theorem). Body frames are the URDF joint frames (a
//! joint's frame is its child link's). The tip is the child link of the last moving joint,
//! or the link [`LoadOptions::tip`] names on the last body. Links before the first moving
//! joint are the fixed base. A URDF carries no gravity: [`URDF_DEFAULT_GRAVITY`] (9.81 m/s²
//! down) unless [`LoadOptions::gravity`] says otherwise. `<limit effort velocity>` become the
//! drive's limits; `<dynamics friction damping>` the Coulomb (and breakaway) torque and the
//! viscous coefficient of eq. 21, with a breakaway velocity of 0.1 rad/s (Simscape's default);
//! armature is 0. `<visual>` and `<collision>` (meshes) are never read.
//!
//! A joint in [`LoadOptions::lock_joints`] becomes fixed at its position (rotation about or
//! translation along its axis). Refused with an error that names the joint or link:
//! prismatic, floating, planar and spherical joints and mimic joints that are not locked (the
//! message says how to lock them), and branches (a link from which two chains with moving
//! joints leave).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::load_options::URDF_DEFAULT_GRAVITY;
use super::{validate, ConfigError, FieldError, LoadOptions, RobotDescription};
use crate::model::{rotation_about_axis, FrictionParams, JointModel, LinkInertia, Placement};

/// Breakaway velocity given to URDF `<dynamics friction>`, rad/s.
pub const URDF_BREAKAWAY_VELOCITY: f64 = 0.1;

struct Tree<'a> {
    robot: &'a urdf_rs::Robot,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
    /// Locked joints and their positions.
    locked: HashMap<&'a str, f64>,
}

impl<'a> Tree<'a> {
    fn has_moving_joint(&self, link: &str) -> bool {
        self.children.get(link).is_some_and(|joints| {
            joints
                .iter()
                .any(|j| self.is_moving(j) || self.has_moving_joint(&j.child.link))
        })
    }

    /// Not fixed and not locked.
    fn is_moving(&self, joint: &urdf_rs::Joint) -> bool {
        !matches!(joint.joint_type, urdf_rs::JointType::Fixed)
            && !self.locked.contains_key(joint.name.as_str())
    }

    /// The pose of the joint's child link in its parent: `<origin>`, and for a locked joint
    /// its motion at the locked position (`R(axis, q)` or a shift `q axis`).
    fn placement(&self, joint: &urdf_rs::Joint) -> Result<Placement, FieldError> {
        let origin = joint_placement(joint)?;
        let Some(&position) = self.locked.get(joint.name.as_str()) else {
            return Ok(origin);
        };
        let axis = Vector3::from(joint.axis.xyz.0);
        let unit = axis.try_normalize(1e-12).unwrap_or_else(Vector3::z);
        let motion = match joint.joint_type {
            urdf_rs::JointType::Prismatic => Placement::new(Matrix3::identity(), unit * position),
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                Placement::new(rotation_about_axis(&unit, position), Vector3::zeros())
            }
            _ => Placement::IDENTITY,
        };
        Ok(origin * motion)
    }
}

/// Every joint armhil cannot drive (prismatic, planar, floating, spherical, mimic) must be
/// locked; each locked name must exist.
fn check_joint_kinds(
    robot: &urdf_rs::Robot,
    locked: &HashMap<&str, f64>,
    file: &Path,
) -> Result<(), ConfigError> {
    for name in locked.keys() {
        if !robot.joints.iter().any(|j| j.name == *name) {
            let names: Vec<&str> = robot.joints.iter().map(|j| j.name.as_str()).collect();
            return Err(unsupported(
                file,
                format!("lock_joints names joint '{name}', which the URDF does not have (its joints: {names:?})"),
            ));
        }
    }
    for joint in &robot.joints {
        if locked.contains_key(joint.name.as_str()) {
            continue;
        }
        let kind = match joint.joint_type {
            urdf_rs::JointType::Fixed => continue,
            _ if joint.mimic.is_some() => "a mimic joint".to_string(),
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => continue,
            ref other => format!("{other:?}").to_lowercase(),
        };
        return Err(unsupported(
            file,
            format!(
                "joint '{0}' is {kind}; armhil drives revolute joints only: lock it, with lock_joints = [{{ name = \"{0}\", position = 0.0 }}] in the scenario, or armhil eval --lock {0}=0",
                joint.name
            ),
        ));
    }
    Ok(())
}

fn link_inertia(link: &urdf_rs::Link) -> LinkInertia {
    let i = &link.inertial.inertia;
    let frame = Placement::from_xyz_rpy(link.inertial.origin.xyz.0, link.inertial.origin.rpy.0);
    let local = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    LinkInertia {
        mass: link.inertial.mass.value,
        com: Vector3::zeros(),
        inertia_com: local,
    }
    .transformed(&frame)
}

fn check_link(link: &urdf_rs::Link) -> Result<(), FieldError> {
    let field = |name: &str| format!("link '{}'.inertial.{name}", link.name);
    let i = &link.inertial.inertia;
    validate::mass(&field("mass"), link.inertial.mass.value, true)?;
    validate::all_finite(&field("origin.xyz"), &link.inertial.origin.xyz.0)?;
    validate::all_finite(&field("origin.rpy"), &link.inertial.origin.rpy.0)?;
    let inertia = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let all_zero = inertia.iter().all(|v| *v == 0.0) && link.inertial.mass.value == 0.0;
    if !all_zero {
        validate::inertia_tensor(&field("inertia"), &inertia)?;
    }
    Ok(())
}

fn joint_model(joint: &urdf_rs::Joint, placement: Placement) -> Result<JointModel, FieldError> {
    let field = |name: &str| format!("joint '{}'.{name}", joint.name);
    let axis = Vector3::from(joint.axis.xyz.0);
    validate::all_finite(&field("axis"), &joint.axis.xyz.0)?;
    if axis.norm() < 1e-12 {
        return Err(FieldError::new(
            field("axis"),
            joint.axis.xyz.0,
            "must be a non-zero vector",
        ));
    }
    let limit = &joint.limit;
    let position_limits = match joint.joint_type {
        urdf_rs::JointType::Continuous => [f64::NEG_INFINITY, f64::INFINITY],
        _ => {
            validate::all_finite(&field("limit"), &[limit.lower, limit.upper])?;
            validate::limits(&field("limit"), limit.lower, limit.upper)?;
            [limit.lower, limit.upper]
        }
    };
    validate::positive(&field("limit.velocity"), limit.velocity)?;
    validate::positive(&field("limit.effort"), limit.effort)?;
    let (coulomb, viscous) = joint
        .dynamics
        .as_ref()
        .map_or((0.0, 0.0), |d| (d.friction, d.damping));
    let friction = FrictionParams {
        breakaway_torque: coulomb,
        coulomb_torque: coulomb,
        viscous_coefficient: viscous,
        breakaway_velocity: URDF_BREAKAWAY_VELOCITY,
    };
    validate::friction(&field("dynamics"), &friction)?;
    Ok(JointModel {
        name: joint.name.clone(),
        placement,
        axis: axis.normalize(),
        position_limits,
        velocity_limit: limit.velocity,
        effort_limit: limit.effort,
        armature: 0.0,
        friction,
    })
}

fn joint_placement(joint: &urdf_rs::Joint) -> Result<Placement, FieldError> {
    let field = |name: &str| format!("joint '{}'.origin.{name}", joint.name);
    validate::all_finite(&field("xyz"), &joint.origin.xyz.0)?;
    validate::all_finite(&field("rpy"), &joint.origin.rpy.0)?;
    Ok(Placement::from_xyz_rpy(
        joint.origin.xyz.0,
        joint.origin.rpy.0,
    ))
}

/// Result of walking the tree.
#[derive(Default)]
struct Chain {
    joints: Vec<JointModel>,
    links: Vec<LinkInertia>,
    /// Each link on a moving body: the body's index and the link's pose in it.
    link_poses: HashMap<String, (usize, Placement)>,
    /// The child link of each moving joint (the body's own frame).
    body_links: Vec<String>,
}

impl Chain {
    /// Merges `link` (at pose `pose` in the current body) into the current body, if any.
    fn lump(&mut self, link: &urdf_rs::Link, pose: &Placement) {
        if let Some(body) = self.links.len().checked_sub(1) {
            self.link_poses.insert(link.name.clone(), (body, *pose));
        }
        let inertia = link_inertia(link).transformed(pose);
        if let Some(body) = self.links.last_mut() {
            if inertia.mass > 0.0 {
                *body = if body.mass > 0.0 {
                    body.combined(&inertia)
                } else {
                    inertia
                };
            }
        }
    }
}

fn unsupported(file: &Path, what: String) -> ConfigError {
    ConfigError::Unsupported {
        file: file.to_path_buf(),
        what,
    }
}

/// Walks from `link` (pose `pose` in the current body), appending bodies to `chain`.
fn walk(
    tree: &Tree,
    file: &Path,
    link_name: &str,
    pose: Placement,
    chain: &mut Chain,
) -> Result<(), ConfigError> {
    let link = tree.links.get(link_name).ok_or_else(|| {
        unsupported(
            file,
            format!("a joint names link '{link_name}', which is not defined"),
        )
    })?;
    check_link(link).map_err(|e| e.in_file(file))?;
    chain.lump(link, &pose);
    let joints = tree.children.get(link_name).cloned().unwrap_or_default();
    let (onward, leaves): (Vec<_>, Vec<_>) = joints
        .into_iter()
        .partition(|j| tree.is_moving(j) || tree.has_moving_joint(&j.child.link));
    if onward.len() > 1 {
        let names: Vec<&str> = onward.iter().map(|j| j.name.as_str()).collect();
        return Err(unsupported(
            file,
            format!("branching chain: link '{link_name}' has moving chains through joints {names:?}; only serial chains are modelled"),
        ));
    }
    for leaf in leaves {
        let leaf_pose = pose * tree.placement(leaf).map_err(|e| e.in_file(file))?;
        walk(tree, file, &leaf.child.link, leaf_pose, chain)?;
    }
    let Some(next) = onward.first() else {
        return Ok(());
    };
    let placement = pose * tree.placement(next).map_err(|e| e.in_file(file))?;
    match next.joint_type {
        _ if !tree.is_moving(next) => walk(tree, file, &next.child.link, placement, chain),
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
            chain
                .joints
                .push(joint_model(next, placement).map_err(|e| e.in_file(file))?);
            chain.links.push(LinkInertia {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia_com: Matrix3::zeros(),
            });
            chain.body_links.push(next.child.link.clone());
            walk(tree, file, &next.child.link, Placement::IDENTITY, chain)
        }
        ref other => Err(unsupported(
            file,
            format!(
                "joint '{}' is {other:?}; only revolute and continuous joints are modelled",
                next.name
            ),
        )),
    }
}

/// The tip's pose in the last body: the named link (which must be on the last body), or
/// the body's own frame (the child link of the last moving joint).
fn tip_pose(
    chain: &Chain,
    tip: Option<&str>,
    file: &Path,
) -> Result<(String, Placement), ConfigError> {
    let last = chain.joints.len() - 1;
    let Some(name) = tip else {
        return Ok((chain.body_links[last].clone(), Placement::IDENTITY));
    };
    match chain.link_poses.get(name) {
        Some((body, pose)) if *body == last => Ok((name.to_string(), *pose)),
        found => {
            let mut on_last: Vec<&str> = chain
                .link_poses
                .iter()
                .filter(|(_, (b, _))| *b == last)
                .map(|(n, _)| n.as_str())
                .collect();
            on_last.sort_unstable();
            let why = if found.is_some() {
                "is not moved by the last joint"
            } else {
                "is not a link of the moving chain"
            };
            Err(unsupported(
                file,
                format!(
                    "tip '{name}' {why}; the tip is a link on the last body: one of {on_last:?}"
                ),
            ))
        }
    }
}

/// Parses URDF text into a validated description, with `options`' locked joints, gravity and
/// tip.
pub(super) fn parse(
    text: &str,
    file: &Path,
    options: &LoadOptions,
) -> Result<RobotDescription, ConfigError> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| ConfigError::Parse {
        file: file.to_path_buf(),
        message: format!("invalid URDF: {e}"),
    })?;
    let mut links = HashMap::new();
    for link in &robot.links {
        links.insert(link.name.as_str(), link);
    }
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for joint in &robot.joints {
        children
            .entry(joint.parent.link.as_str())
            .or_default()
            .push(joint);
    }
    let child_links: std::collections::HashSet<&str> =
        robot.joints.iter().map(|j| j.child.link.as_str()).collect();
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|l| !child_links.contains(l))
        .collect();
    let root = match roots.as_slice() {
        [root] => *root,
        _ => {
            return Err(unsupported(
                file,
                format!("expected exactly one root link, found {roots:?}"),
            ))
        }
    };
    let locked: HashMap<&str, f64> = options
        .lock_joints
        .iter()
        .map(|l| (l.name.as_str(), l.position))
        .collect();
    check_joint_kinds(&robot, &locked, file)?;
    let tree = Tree {
        robot: &robot,
        links,
        children,
        locked,
    };
    let mut chain = Chain::default();
    walk(&tree, file, root, Placement::IDENTITY, &mut chain)?;
    if chain.joints.is_empty() {
        return Err(unsupported(file, "the URDF has no revolute joint".into()));
    }
    for (joint, link) in chain.joints.iter().zip(&chain.links) {
        if link.mass <= 0.0 {
            return Err(FieldError::new(
                format!("link moved by joint '{}'.inertial.mass", joint.name),
                link.mass,
                "must be positive (a moving body needs mass)",
            )
            .in_file(file));
        }
    }
    let n = chain.joints.len();
    let (tip_link, flange) = tip_pose(&chain, options.tip.as_deref(), file)?;
    let gravity = options.gravity.unwrap_or(URDF_DEFAULT_GRAVITY);
    validate::gravity("gravity", &gravity).map_err(|e| e.in_file(file))?;
    Ok(RobotDescription {
        name: tree.robot.name.clone(),
        joints: chain.joints,
        links: chain.links,
        link_frames: vec![Placement::IDENTITY; n],
        flange,
        gravity: Vector3::from(gravity),
        tip_link: Some(tip_link),
    })
}
