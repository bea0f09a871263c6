//! Rigid placements (poses) of one frame in another.

use std::ops::Mul;

use nalgebra::{Matrix3, Matrix4, Vector3};

/// Pose of a child frame in a parent frame: `x_parent = rotation * x_child + translation`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Placement {
    /// Orientation of the child axes in parent coordinates.
    pub rotation: Matrix3<f64>,
    /// Origin of the child frame in parent coordinates, m.
    pub translation: Vector3<f64>,
}

impl Default for Placement {
    fn default() -> Self {
        Self::IDENTITY
    }
}

impl Placement {
    /// The identity placement.
    pub const IDENTITY: Placement = Placement {
        rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0),
        translation: Vector3::new(0.0, 0.0, 0.0),
    };

    /// Builds a placement from its rotation and translation.
    #[inline]
    pub fn new(rotation: Matrix3<f64>, translation: Vector3<f64>) -> Self {
        Self {
            rotation,
            translation,
        }
    }

    /// Maps a point given in child coordinates to parent coordinates.
    #[inline]
    pub fn transform_point(&self, point: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * point + self.translation
    }

    /// The 4x4 homogeneous matrix `[R p; 0 1]`.
    pub fn to_homogeneous(&self) -> Matrix4<f64> {
        let mut t = Matrix4::identity();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.rotation);
        t.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.translation);
        t
    }

    /// Standard Denavit-Hartenberg link transform without the joint rotation:
    /// `Tz(d) Tx(a) Rx(alpha)` (d, a in m; alpha in rad).
    pub fn dh_fixed_part(d: f64, a: f64, alpha: f64) -> Placement {
        let (s, c) = alpha.sin_cos();
        Placement {
            rotation: Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
            translation: Vector3::new(a, 0.0, d),
        }
    }

    /// Rotation about the z axis by `angle` rad.
    pub fn rot_z(angle: f64) -> Placement {
        Placement {
            rotation: rotation_about_axis(&Vector3::z(), angle),
            translation: Vector3::zeros(),
        }
    }

    /// URDF `<origin xyz rpy>`: `R = Rz(yaw) Ry(pitch) Rx(roll)`.
    pub fn from_xyz_rpy(xyz: [f64; 3], rpy: [f64; 3]) -> Placement {
        let rx = rotation_about_axis(&Vector3::x(), rpy[0]);
        let ry = rotation_about_axis(&Vector3::y(), rpy[1]);
        let rz = rotation_about_axis(&Vector3::z(), rpy[2]);
        Placement {
            rotation: rz * ry * rx,
            translation: Vector3::from(xyz),
        }
    }
}

/// `parent * child`: the pose of `child`'s frame in `parent`'s parent frame,
/// `R = R_p R_c`, `p = R_p p_c + p_p`.
impl Mul for Placement {
    type Output = Placement;
    #[inline]
    fn mul(self, child: Placement) -> Placement {
        Placement {
            rotation: self.rotation * child.rotation,
            translation: self.rotation * child.translation + self.translation,
        }
    }
}

/// Rodrigues' formula for a unit `axis`: `R = 1 + sin(θ) [k]x + (1 - cos(θ)) [k]x²`.
#[inline]
pub fn rotation_about_axis(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    rotation_about_axis_cos_sin(axis, c, s)
}

/// [`rotation_about_axis`] from the angle's `(cos, sin)`: `1 + s [a]x + (1 - c) [a]x²`.
#[inline]
pub fn rotation_about_axis_cos_sin(axis: &Vector3<f64>, c: f64, s: f64) -> Matrix3<f64> {
    let k = axis.cross_matrix();
    Matrix3::identity() + k * s + k * k * (1.0 - c)
}
