//! A validated robot description whose joint count is known only at run time.

use nalgebra::Vector3;

use super::FieldError;
use crate::model::{JointModel, LinkInertia, Placement, RobotModel};

/// What a loader produces: the model's parts as vectors, before the joint count is fixed.
#[derive(Clone, Debug, PartialEq)]
pub struct RobotDescription {
    pub name: String,
    pub joints: Vec<JointModel>,
    pub links: Vec<LinkInertia>,
    pub link_frames: Vec<Placement>,
    /// The tip's pose in the last body (the D-H flange, or the URDF tip link), reported by
    /// forward kinematics and used by the flange Jacobian.
    pub flange: Placement,
    pub gravity: Vector3<f64>,
    /// The URDF link the tip is (None: a D-H table, whose tip is D-H frame N, `T0N`).
    pub tip_link: Option<String>,
}

impl RobotDescription {
    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.joints.len()
    }

    /// Fixes the joint count: fails unless the description has exactly `N` joints.
    pub fn into_model<const N: usize>(self) -> Result<RobotModel<N>, FieldError> {
        let count = self.joints.len();
        let wrong = || FieldError::new("joints", count, format!("expected {N} revolute joints"));
        Ok(RobotModel {
            name: self.name,
            joints: self.joints.try_into().map_err(|_| wrong())?,
            links: self.links.try_into().map_err(|_| wrong())?,
            link_frames: self.link_frames.try_into().map_err(|_| wrong())?,
            flange: self.flange,
            gravity: self.gravity,
        })
    }
}
