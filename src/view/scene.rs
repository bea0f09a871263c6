//! The arm as Foxglove's 3D panel draws it: a tf tree (`base`, then `link1..linkN`, then
//! `tool`), simple link geometry (a cylinder from each body's joint to the next joint, a
//! sphere per joint), and a URDF of the model with the same frame names.

use std::fmt::Write as _;

use foxglove::messages::{
    Color, CylinderPrimitive, FrameTransform, FrameTransforms, Pose, Quaternion, SceneEntity,
    SceneUpdate, SpherePrimitive, Timestamp, Vector3,
};
use nalgebra::{Rotation3, UnitQuaternion};

use crate::dynamics::kinematics::update_joint_transforms;
use crate::dynamics::{JointVector, Workspace};
use crate::model::{Placement, RobotModel};

/// The root frame of the tree.
pub const BASE_FRAME: &str = "base";
/// The tip frame (the model's flange) in the last body.
pub const TOOL_FRAME: &str = "tool";

/// Frame name of body `i` (0-based): `link{i+1}`.
pub fn link_frame(i: usize) -> String {
    format!("link{}", i + 1)
}

/// Link diameter drawn, m.
const LINK_DIAMETER_M: f64 = 0.05;
/// Joint sphere diameter drawn, m.
const JOINT_DIAMETER_M: f64 = 0.08;

/// Forward kinematics of the arm for the view: each body's pose in its parent body.
pub struct ArmFrames<const N: usize> {
    model: RobotModel<N>,
    ws: Workspace<N>,
    names: Vec<String>,
    /// The tf tree, its frame names set once; every tick rewrites its stamps and poses in
    /// place (no allocation per tick).
    tree: FrameTransforms,
}

fn vector(v: &nalgebra::Vector3<f64>) -> Vector3 {
    Vector3 {
        x: v.x,
        y: v.y,
        z: v.z,
    }
}

/// The quaternion of a rotation matrix by Shepperd's closed form. The poses here are
/// products of rotations, orthonormal to rounding, so no projection onto SO(3) is needed
/// (`Rotation3::from_matrix` iterates to one: it was the recorder's largest cost).
fn quaternion(r: &nalgebra::Matrix3<f64>) -> Quaternion {
    unit(&UnitQuaternion::from_rotation_matrix(
        &Rotation3::from_matrix_unchecked(*r),
    ))
}

fn unit(q: &UnitQuaternion<f64>) -> Quaternion {
    Quaternion {
        x: q.i,
        y: q.j,
        z: q.k,
        w: q.w,
    }
}

/// The rotation that takes the z axis onto `direction` (a cylinder's axis is its local z).
fn z_onto(direction: &nalgebra::Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::rotation_between(&nalgebra::Vector3::z(), direction).unwrap_or_else(|| {
        // Exactly opposite: half a turn about x.
        UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), std::f64::consts::PI)
    })
}

/// Sets a transform of the tree to `x` at `stamp`.
fn set_pose(transform: &mut FrameTransform, stamp: Timestamp, x: &Placement) {
    transform.timestamp = Some(stamp);
    transform.translation = Some(vector(&x.translation));
    transform.rotation = Some(quaternion(&x.rotation));
}

/// Timestamp of `t_ns` ns.
pub fn timestamp(t_ns: u64) -> Timestamp {
    Timestamp::new((t_ns / 1_000_000_000) as u32, (t_ns % 1_000_000_000) as u32)
}

impl<const N: usize> ArmFrames<N> {
    pub fn new(model: &RobotModel<N>) -> Self {
        let names: Vec<String> = (0..N).map(link_frame).collect();
        // base -> link1 -> ... -> linkN -> tool
        let parents = std::iter::once(BASE_FRAME).chain(names.iter().map(String::as_str));
        let children = names.iter().map(String::as_str).chain([TOOL_FRAME]);
        let transforms = parents
            .zip(children)
            .map(|(parent, child)| FrameTransform {
                parent_frame_id: parent.to_string(),
                child_frame_id: child.to_string(),
                ..Default::default()
            })
            .collect();
        ArmFrames {
            model: model.clone(),
            ws: Workspace::new(model),
            names,
            tree: FrameTransforms { transforms },
        }
    }

    /// The tree at joint positions `q` (rad): `base -> link1 -> ... -> linkN -> tool`, each
    /// the child's pose in its parent, `X_i = P_i R(axis_i, q_i)` (the tool's: the flange).
    pub fn transforms(&mut self, t_ns: u64, q: &JointVector<N>) -> &FrameTransforms {
        update_joint_transforms(&self.model, &mut self.ws, q);
        let stamp = timestamp(t_ns);
        let poses = self.ws.parent_to_body.iter().chain([&self.model.flange]);
        for (transform, x) in self.tree.transforms.iter_mut().zip(poses) {
            set_pose(transform, stamp, x);
        }
        &self.tree
    }

    /// Where the next joint (or the tool, after the last body) sits in body `i`, m.
    fn segment_end(&self, i: usize) -> nalgebra::Vector3<f64> {
        if i + 1 < N {
            self.model.joints[i + 1].placement.translation
        } else {
            self.model.flange.translation
        }
    }

    /// One entity per body, in the body's frame (so the tf tree moves it): a sphere at the
    /// joint and a cylinder to the next joint. Published once; entities never expire.
    pub fn scene(&self, t_ns: u64) -> SceneUpdate {
        let stamp = timestamp(t_ns);
        let link_color = Color {
            r: 0.95,
            g: 0.55,
            b: 0.1,
            a: 1.0,
        };
        let joint_color = Color {
            r: 0.35,
            g: 0.35,
            b: 0.4,
            a: 1.0,
        };
        let entities = (0..N)
            .map(|i| {
                let end = self.segment_end(i);
                let length = end.norm();
                let cylinders = if length > 1e-6 {
                    vec![CylinderPrimitive {
                        pose: Some(Pose {
                            position: Some(vector(&(end * 0.5))),
                            orientation: Some(unit(&z_onto(&(end / length)))),
                        }),
                        size: Some(Vector3 {
                            x: LINK_DIAMETER_M,
                            y: LINK_DIAMETER_M,
                            z: length,
                        }),
                        bottom_scale: 1.0,
                        top_scale: 1.0,
                        color: Some(link_color),
                    }]
                } else {
                    Vec::new()
                };
                SceneEntity {
                    timestamp: Some(stamp),
                    frame_id: self.names[i].clone(),
                    id: self.names[i].clone(),
                    frame_locked: true,
                    spheres: vec![SpherePrimitive {
                        pose: Some(Pose {
                            position: Some(Vector3::default()),
                            orientation: Some(unit(&UnitQuaternion::identity())),
                        }),
                        size: Some(Vector3 {
                            x: JOINT_DIAMETER_M,
                            y: JOINT_DIAMETER_M,
                            z: JOINT_DIAMETER_M,
                        }),
                        color: Some(joint_color),
                    }],
                    cylinders,
                    ..Default::default()
                }
            })
            .collect();
        SceneUpdate {
            deletions: Vec::new(),
            entities,
        }
    }

    /// A URDF of the model with the frame names of [`Self::transforms`]: revolute joints
    /// named as the model's, their placements and axes, limits, the links' inertias, and the
    /// geometry of [`Self::scene`] as visuals (for Foxglove's URDF layer).
    pub fn urdf(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(out, "<?xml version=\"1.0\"?>");
        let _ = writeln!(out, "<robot name=\"{}\">", xml_escape(&self.model.name));
        let _ = writeln!(out, "  <link name=\"{BASE_FRAME}\"/>");
        for i in 0..N {
            let link = &self.model.links[i];
            let end = self.segment_end(i);
            let c = link.com;
            let m = link.inertia_com;
            let _ = writeln!(out, "  <link name=\"{}\">", self.names[i]);
            let _ = writeln!(
                out,
                "    <inertial><origin xyz=\"{} {} {}\"/><mass value=\"{}\"/><inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/></inertial>",
                c.x, c.y, c.z, link.mass, m[(0, 0)], m[(0, 1)], m[(0, 2)], m[(1, 1)], m[(1, 2)], m[(2, 2)]
            );
            let _ = writeln!(
                out,
                "    <visual><geometry><sphere radius=\"{}\"/></geometry></visual>",
                JOINT_DIAMETER_M / 2.0
            );
            let length = end.norm();
            if length > 1e-6 {
                let (r, p, y) = z_onto(&(end / length)).euler_angles();
                let mid = end * 0.5;
                let _ = writeln!(
                    out,
                    "    <visual><origin xyz=\"{} {} {}\" rpy=\"{r} {p} {y}\"/><geometry><cylinder radius=\"{}\" length=\"{length}\"/></geometry></visual>",
                    mid.x, mid.y, mid.z, LINK_DIAMETER_M / 2.0
                );
            }
            let _ = writeln!(out, "  </link>");
        }
        let _ = writeln!(out, "  <link name=\"{TOOL_FRAME}\"/>");
        for i in 0..N {
            let joint = &self.model.joints[i];
            let parent = if i == 0 {
                BASE_FRAME
            } else {
                &self.names[i - 1]
            };
            let _ = writeln!(
                out,
                "  <joint name=\"{}\" type=\"revolute\">",
                xml_escape(&joint.name)
            );
            let _ = writeln!(
                out,
                "    <parent link=\"{parent}\"/><child link=\"{}\"/>",
                self.names[i]
            );
            origin(&mut out, &joint.placement);
            let a = joint.axis;
            let _ = writeln!(out, "    <axis xyz=\"{} {} {}\"/>", a.x, a.y, a.z);
            let [lower, upper] = joint.position_limits;
            let _ = writeln!(
                out,
                "    <limit lower=\"{lower}\" upper=\"{upper}\" effort=\"{}\" velocity=\"{}\"/>",
                joint.effort_limit, joint.velocity_limit
            );
            let _ = writeln!(out, "  </joint>");
        }
        let _ = writeln!(out, "  <joint name=\"tool_fixed\" type=\"fixed\">");
        let _ = writeln!(
            out,
            "    <parent link=\"{}\"/><child link=\"{TOOL_FRAME}\"/>",
            self.names[N - 1]
        );
        origin(&mut out, &self.model.flange);
        let _ = writeln!(out, "  </joint>");
        let _ = writeln!(out, "</robot>");
        out
    }
}

fn origin(out: &mut String, x: &Placement) {
    let (r, p, y) = Rotation3::from_matrix(&x.rotation).euler_angles();
    let t = x.translation;
    let _ = writeln!(
        out,
        "    <origin xyz=\"{} {} {}\" rpy=\"{r} {p} {y}\"/>",
        t.x, t.y, t.z
    );
}

fn xml_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::{irb120_description, parse_description_with, LoadOptions};
    use crate::dynamics::{crba, flange_pose, gravity};

    fn irb120() -> RobotModel<6> {
        irb120_description().into_model::<6>().unwrap()
    }

    fn q() -> JointVector<6> {
        JointVector::from_column_slice(&[0.3, -0.7, 1.1, -2.0, 0.4, 2.5])
    }

    #[test]
    fn the_tf_tree_composes_to_the_flange_pose() {
        let model = irb120();
        let mut frames = ArmFrames::new(&model);
        // The tree is rewritten in place every tick: an earlier tick leaves nothing behind.
        frames.transforms(1_000_000, &(q() * -0.5));
        let tree = frames.transforms(2_500_000_000, &q()).clone();
        assert_eq!(
            tree,
            *ArmFrames::new(&model).transforms(2_500_000_000, &q())
        );
        assert_eq!(tree.transforms.len(), 7);
        assert!(tree
            .transforms
            .iter()
            .all(|x| x.timestamp == Some(Timestamp::new(2, 500_000_000))));
        let mut pose = Placement::new(nalgebra::Matrix3::identity(), nalgebra::Vector3::zeros());
        for x in &tree.transforms {
            let r = x.rotation.as_ref().unwrap();
            let t = x.translation.as_ref().unwrap();
            let rotation =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(r.w, r.x, r.y, r.z));
            pose = pose
                * Placement::new(
                    *rotation.to_rotation_matrix().matrix(),
                    nalgebra::Vector3::new(t.x, t.y, t.z),
                );
        }
        let mut ws = Workspace::new(&model);
        crate::dynamics::forward_kinematics(&model, &mut ws, &q());
        let expected = flange_pose(&model, &ws);
        assert!(
            (pose.to_homogeneous() - expected).abs().max() < 1e-12,
            "{pose:?} vs {expected}"
        );
    }

    #[test]
    fn the_urdf_of_the_model_loads_back_as_the_same_dynamics() {
        let model = irb120();
        let urdf = ArmFrames::new(&model).urdf();
        let options = LoadOptions {
            gravity: Some(model.gravity.into()),
            ..Default::default()
        };
        let back =
            parse_description_with(&urdf, std::path::Path::new("armhil_model.urdf"), &options)
                .unwrap()
                .into_model::<6>()
                .unwrap();
        let (mut a, mut b) = (Workspace::new(&model), Workspace::new(&back));
        let (ga, gb) = (gravity(&model, &mut a, &q()), gravity(&back, &mut b, &q()));
        assert!((ga - gb).abs().max() < 1e-9, "{ga} vs {gb}");
        let (ma, mb) = (*crba(&model, &mut a, &q()), *crba(&back, &mut b, &q()));
        assert!((ma - mb).abs().max() < 1e-9, "{ma} vs {mb}");
        let names: Vec<_> = back.joints.iter().map(|j| j.name.clone()).collect();
        assert_eq!(
            names,
            model
                .joints
                .iter()
                .map(|j| j.name.clone())
                .collect::<Vec<_>>()
        );
    }
}
