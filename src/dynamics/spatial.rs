//! Minimal spatial (6D) algebra in the Featherstone convention, angular part first.
//!
//! A motion vector `(ω, v)` holds the angular velocity and the linear velocity of the
//! body-fixed point at the frame origin; a force vector `(n, f)` holds the moment about the
//! origin and the force. All types are `Copy` and live on the stack.

use std::ops::{Add, Mul};

use nalgebra::{Matrix3, Matrix6, Vector3, Vector6};

pub use super::symmetric::Symmetric3;
use crate::model::Placement;

/// Spatial motion vector `(ω, v)`: rad/s and m/s (or their time derivatives).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Motion {
    pub ang: Vector3<f64>,
    pub lin: Vector3<f64>,
}

/// Spatial force vector `(n, f)`: N m about the frame origin and N.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Force {
    pub ang: Vector3<f64>,
    pub lin: Vector3<f64>,
}

impl Motion {
    pub const ZERO: Motion = Motion {
        ang: Vector3::new(0.0, 0.0, 0.0),
        lin: Vector3::new(0.0, 0.0, 0.0),
    };

    #[inline]
    pub fn new(ang: Vector3<f64>, lin: Vector3<f64>) -> Self {
        Self { ang, lin }
    }

    /// `self ×ₘ m = (ω × m_ω, ω × m_v + v × m_ω)`.
    #[inline]
    pub fn cross_motion(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.ang.cross(&m.ang),
            lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang),
        }
    }

    /// `self ×* f = (ω × n + v × f, ω × f)`.
    #[inline]
    pub fn cross_force(&self, f: &Force) -> Force {
        Force {
            ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin),
            lin: self.ang.cross(&f.lin),
        }
    }

    /// `self · f`: power, W.
    #[inline]
    pub fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }

    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z,
        )
    }

    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Motion {
        Motion {
            ang: Vector3::new(v[0], v[1], v[2]),
            lin: Vector3::new(v[3], v[4], v[5]),
        }
    }

    /// The 6x6 matrix of `self ×ₘ`: `[[ω]x 0; [v]x [ω]x]`.
    #[inline]
    pub fn cross_motion_matrix(&self) -> Matrix6<f64> {
        let w = self.ang.cross_matrix();
        let v = self.lin.cross_matrix();
        blocks(&w, &Matrix3::zeros(), &v, &w)
    }

    /// The 6x6 matrix of `self ×*`: `[[ω]x [v]x; 0 [ω]x]`.
    #[inline]
    pub fn cross_force_matrix(&self) -> Matrix6<f64> {
        let w = self.ang.cross_matrix();
        let v = self.lin.cross_matrix();
        blocks(&w, &v, &Matrix3::zeros(), &w)
    }
}

impl Force {
    pub const ZERO: Force = Force {
        ang: Vector3::new(0.0, 0.0, 0.0),
        lin: Vector3::new(0.0, 0.0, 0.0),
    };

    #[inline]
    pub fn to_vector(&self) -> Vector6<f64> {
        Vector6::new(
            self.ang.x, self.ang.y, self.ang.z, self.lin.x, self.lin.y, self.lin.z,
        )
    }

    #[inline]
    pub fn from_vector(v: &Vector6<f64>) -> Force {
        Force {
            ang: Vector3::new(v[0], v[1], v[2]),
            lin: Vector3::new(v[3], v[4], v[5]),
        }
    }

    /// The 6x6 matrix `(self ×̄*)` defined by `(f ×̄*) m = m ×* f`: `[[-[n]x -[f]x]; [-[f]x 0]]`.
    #[inline]
    pub fn cross_bar_matrix(&self) -> Matrix6<f64> {
        let n = -self.ang.cross_matrix();
        let f = -self.lin.cross_matrix();
        blocks(&n, &f, &f, &Matrix3::zeros())
    }
}

/// Builds `[[a b]; [c d]]` from 3x3 blocks.
#[inline]
pub fn blocks(
    a: &Matrix3<f64>,
    b: &Matrix3<f64>,
    c: &Matrix3<f64>,
    d: &Matrix3<f64>,
) -> Matrix6<f64> {
    let mut m = Matrix6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(a);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(b);
    m.fixed_view_mut::<3, 3>(3, 0).copy_from(c);
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(d);
    m
}

/// A pose ([`Placement`]: orientation `R` and origin `p` of frame `i` in frame `λ`) acting
/// as a spatial transform between the two frames' coordinates.
impl Placement {
    /// Motion from parent to child coordinates: `ω_i = Rᵀ ω`, `v_i = Rᵀ (v - p × ω)`.
    #[inline]
    pub fn motion_to_child(&self, m: &Motion) -> Motion {
        Motion {
            ang: self.rotation.tr_mul(&m.ang),
            lin: self
                .rotation
                .tr_mul(&(m.lin - self.translation.cross(&m.ang))),
        }
    }

    /// Motion from child to parent coordinates: `ω = R ω_i`, `v = R v_i + p × ω`.
    #[inline]
    pub fn motion_to_parent(&self, m: &Motion) -> Motion {
        let ang = self.rotation * m.ang;
        Motion {
            ang,
            lin: self.rotation * m.lin + self.translation.cross(&ang),
        }
    }

    /// Force from child to parent coordinates (`Xᵀ f`): `f = R f_i`, `n = R n_i + p × f`.
    #[inline]
    pub fn force_to_parent(&self, f: &Force) -> Force {
        let lin = self.rotation * f.lin;
        Force {
            ang: self.rotation * f.ang + self.translation.cross(&lin),
            lin,
        }
    }

    /// The 6x6 motion transform parent -> child: `X = [[Rᵀ 0]; [-Rᵀ[p]x Rᵀ]]`.
    #[inline]
    pub fn motion_matrix_to_child(&self) -> Matrix6<f64> {
        let rt = self.rotation.transpose();
        blocks(
            &rt,
            &Matrix3::zeros(),
            &(-rt * self.translation.cross_matrix()),
            &rt,
        )
    }
}

/// Rigid-body spatial inertia about a frame origin: mass `m` (kg), first moment `h = m c`
/// (kg m) and rotational inertia about the origin `Ī = I_c - m [c]x²` (kg m², symmetric).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inertia {
    pub mass: f64,
    pub h: Vector3<f64>,
    pub i_origin: Symmetric3,
}

impl Default for Inertia {
    fn default() -> Self {
        Inertia::ZERO
    }
}

impl Inertia {
    pub const ZERO: Inertia = Inertia {
        mass: 0.0,
        h: Vector3::new(0.0, 0.0, 0.0),
        i_origin: Symmetric3::ZERO,
    };

    /// From mass (kg), centroid `c` (m) and the inertia about the centroid (kg m²).
    #[inline]
    pub fn from_com(mass: f64, com: &Vector3<f64>, inertia_com: &Matrix3<f64>) -> Inertia {
        let cx = com.cross_matrix();
        Inertia {
            mass,
            h: com * mass,
            i_origin: Symmetric3::from_upper(&(inertia_com - cx * cx * mass)),
        }
    }

    /// The same inertia expressed in the parent frame of `x` (`Xᵀ I X`): rotated by `R`
    /// (`Rh`, `R Ī Rᵀ`), then [`shifted`](Inertia::shifted) by `p`.
    #[inline]
    pub fn to_parent(&self, x: &Placement) -> Inertia {
        Inertia {
            mass: self.mass,
            h: x.rotation * self.h,
            i_origin: self.i_origin.rotated(&x.rotation),
        }
        .shifted(&x.translation)
    }

    /// The same inertia about the point `-p` (m) of its frame, i.e. in a frame with the same
    /// axes whose origin sees this one's at `p`: `h' = h + m p`,
    /// `Ī' = Ī - [p]x[h]x - [h + m p]x [p]x`
    /// `   = Ī + (2 p·h + m |p|²) 1 - h pᵀ - p hᵀ - m p pᵀ`.
    #[inline]
    pub fn shifted(&self, p: &Vector3<f64>) -> Inertia {
        let mp = p * self.mass;
        let k = self.h + mp * 0.5;
        // -(h pᵀ + p hᵀ + m p pᵀ) = -(k pᵀ + p kᵀ) with k = h + m p / 2.
        let on_diagonal = 2.0 * p.dot(&self.h) + self.mass * p.norm_squared();
        let i_origin = Symmetric3 {
            diagonal: (self.i_origin.diagonal - k.component_mul(p) * 2.0).add_scalar(on_diagonal),
            off: self.i_origin.off
                - Vector3::new(
                    k.y * p.z + p.y * k.z,
                    k.x * p.z + p.x * k.z,
                    k.x * p.y + p.x * k.y,
                ),
        };
        Inertia {
            mass: self.mass,
            h: self.h + mp,
            i_origin,
        }
    }

    /// The 6x6 matrix `[[Ī [h]x]; [-[h]x m 1]]`.
    #[inline]
    pub fn to_matrix(&self) -> Matrix6<f64> {
        let hx = self.h.cross_matrix();
        blocks(
            &self.i_origin.to_matrix(),
            &hx,
            &(-hx),
            &(Matrix3::identity() * self.mass),
        )
    }
}

/// `m1 + m2`, component-wise.
impl Add for Motion {
    type Output = Motion;
    #[inline]
    fn add(self, m: Motion) -> Motion {
        Motion {
            ang: self.ang + m.ang,
            lin: self.lin + m.lin,
        }
    }
}

/// `k m`: a motion scaled (a joint axis times its rate).
impl Mul<f64> for Motion {
    type Output = Motion;
    #[inline]
    fn mul(self, k: f64) -> Motion {
        Motion {
            ang: self.ang * k,
            lin: self.lin * k,
        }
    }
}

/// `f1 + f2`, component-wise.
impl Mul<f64> for Force {
    type Output = Force;
    #[inline]
    fn mul(self, k: f64) -> Force {
        Force {
            ang: self.ang * k,
            lin: self.lin * k,
        }
    }
}

impl Add for Force {
    type Output = Force;
    #[inline]
    fn add(self, f: Force) -> Force {
        Force {
            ang: self.ang + f.ang,
            lin: self.lin + f.lin,
        }
    }
}

/// `I1 + I2`: two bodies' inertias about the same origin (a composite body).
impl Add for Inertia {
    type Output = Inertia;
    #[inline]
    fn add(self, o: Inertia) -> Inertia {
        Inertia {
            mass: self.mass + o.mass,
            h: self.h + o.h,
            i_origin: self.i_origin + o.i_origin,
        }
    }
}

/// Momentum `I v = (Ī ω + h × v, m v - h × ω)`.
impl Mul<Motion> for Inertia {
    type Output = Force;
    #[inline]
    fn mul(self, v: Motion) -> Force {
        Force {
            ang: self.i_origin.mul_vector(&v.ang) + self.h.cross(&v.lin),
            lin: v.lin * self.mass - self.h.cross(&v.ang),
        }
    }
}
