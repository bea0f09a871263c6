//! URDF import of a serial chain of revolute joints.
//!
//! Links behind fixed joints are lumped into the moving body they hang from (their
//! inertias merged by the parallel-axis theorem). Body frames are the URDF joint frames; the
//! flange is the first leaf link hanging by fixed joints from the last moving body (identity
//! if there is none). Links before the first moving joint are the fixed base. URDF carries no
//! gravity: armhil uses `[0, 0, -9.807]` m/s² (the paper's value). `<dynamics friction
//! damping>` become the Coulomb (and breakaway) torque and the viscous coefficient, with a
//! breakaway velocity of 0.1 rad/s (Simscape's default); armature is 0.
//!
//! Refused with an error that names the joint or link: prismatic, floating, planar and
//! spherical joints, and branches (a link from which two chains with moving joints leave).

use std::collections::HashMap;
use std::path::Path;

use nalgebra::{Matrix3, Vector3};

use super::{validate, ConfigError, FieldError, RobotDescription};
use crate::model::{FrictionParams, JointModel, LinkInertia, Placement};

/// Gravity used for URDF models, m/s².
pub const URDF_GRAVITY: [f64; 3] = [0.0, 0.0, -9.807];
/// Breakaway velocity given to URDF `<dynamics friction>`, rad/s.
pub const URDF_BREAKAWAY_VELOCITY: f64 = 0.1;

struct Tree<'a> {
    robot: &'a urdf_rs::Robot,
    links: HashMap<&'a str, &'a urdf_rs::Link>,
    children: HashMap<&'a str, Vec<&'a urdf_rs::Joint>>,
}

impl<'a> Tree<'a> {
    fn has_moving_joint(&self, link: &str) -> bool {
        self.children.get(link).is_some_and(|joints| {
            joints
                .iter()
                .any(|j| is_moving(j) || self.has_moving_joint(&j.child.link))
        })
    }
}

fn is_moving(joint: &urdf_rs::Joint) -> bool {
    !matches!(joint.joint_type, urdf_rs::JointType::Fixed)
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
    flange: Option<Placement>,
}

impl Chain {
    /// Merges `link` (at pose `pose` in the current body) into the current body, if any.
    fn lump(&mut self, link: &urdf_rs::Link, pose: &Placement) {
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
        .partition(|j| is_moving(j) || tree.has_moving_joint(&j.child.link));
    if onward.len() > 1 {
        let names: Vec<&str> = onward.iter().map(|j| j.name.as_str()).collect();
        return Err(unsupported(
            file,
            format!("branching chain: link '{link_name}' has moving chains through joints {names:?}; only serial chains are modelled"),
        ));
    }
    for leaf in leaves {
        let leaf_pose = pose * joint_placement(leaf).map_err(|e| e.in_file(file))?;
        let before = chain.links.len();
        walk(tree, file, &leaf.child.link, leaf_pose, chain)?;
        if chain.flange.is_none() && before == chain.links.len() && before > 0 && onward.is_empty()
        {
            chain.flange = Some(deepest_leaf(tree, &leaf.child.link, leaf_pose));
        }
    }
    let Some(next) = onward.first() else {
        return Ok(());
    };
    let placement = pose * joint_placement(next).map_err(|e| e.in_file(file))?;
    match next.joint_type {
        urdf_rs::JointType::Fixed => walk(tree, file, &next.child.link, placement, chain),
        urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
            chain
                .joints
                .push(joint_model(next, placement).map_err(|e| e.in_file(file))?);
            chain.links.push(LinkInertia {
                mass: 0.0,
                com: Vector3::zeros(),
                inertia_com: Matrix3::zeros(),
            });
            chain.flange = None;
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

/// The end of the first chain of fixed joints below `link`.
fn deepest_leaf(tree: &Tree, link: &str, pose: Placement) -> Placement {
    match tree.children.get(link).and_then(|js| js.first()) {
        Some(j) => match joint_placement(j) {
            Ok(p) => deepest_leaf(tree, &j.child.link, pose * p),
            Err(_) => pose,
        },
        None => pose,
    }
}

/// Parses URDF text into a validated description.
pub(super) fn parse(text: &str, file: &Path) -> Result<RobotDescription, ConfigError> {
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
    let tree = Tree {
        robot: &robot,
        links,
        children,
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
    Ok(RobotDescription {
        name: tree.robot.name.clone(),
        joints: chain.joints,
        links: chain.links,
        link_frames: vec![Placement::IDENTITY; n],
        flange: chain.flange.unwrap_or(Placement::IDENTITY),
        gravity: Vector3::from(URDF_GRAVITY),
    })
}
