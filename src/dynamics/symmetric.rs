//! Symmetric 3x3 matrices (inertias about a point, the symmetric blocks of articulated
//! inertias) as their six distinct entries: sums, outer products and turns about z cost a
//! third less than on nine.

use std::ops::{Add, AddAssign, Sub};

use nalgebra::{Matrix3, Vector3};

/// `[[xx xy xz]; [xy yy yz]; [xz yz zz]]`, the diagonal and the off-diagonal entries each
/// kept as a vector: `diagonal = (xx, yy, zz)`, `off = (yz, xz, xy)` (entry `t` of `off`
/// is the pair of rows without `t`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Symmetric3 {
    pub diagonal: Vector3<f64>,
    pub off: Vector3<f64>,
}

impl Symmetric3 {
    pub const ZERO: Symmetric3 = Symmetric3 {
        diagonal: Vector3::new(0.0, 0.0, 0.0),
        off: Vector3::new(0.0, 0.0, 0.0),
    };

    /// `k 1`.
    #[inline]
    pub fn scalar(k: f64) -> Self {
        Symmetric3 {
            diagonal: Vector3::new(k, k, k),
            off: Vector3::zeros(),
        }
    }

    /// The upper triangle of `m` (taken as symmetric).
    #[inline(always)]
    pub fn from_upper(m: &Matrix3<f64>) -> Self {
        Symmetric3 {
            diagonal: Vector3::new(m[(0, 0)], m[(1, 1)], m[(2, 2)]),
            off: Vector3::new(m[(1, 2)], m[(0, 2)], m[(0, 1)]),
        }
    }

    /// The full matrix.
    #[inline(always)]
    pub fn to_matrix(self) -> Matrix3<f64> {
        let (d, o) = (self.diagonal, self.off);
        Matrix3::new(d.x, o.z, o.y, o.z, d.y, o.x, o.y, o.x, d.z)
    }

    /// Column (and row) 2: `(xz, yz, zz)`.
    #[inline(always)]
    pub fn column_z(&self) -> Vector3<f64> {
        Vector3::new(self.off.y, self.off.x, self.diagonal.z)
    }

    /// `S v`.
    #[inline(always)]
    pub fn mul_vector(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let (d, o) = (self.diagonal, self.off);
        Vector3::new(
            d.x * v.x + o.z * v.y + o.y * v.z,
            o.z * v.x + d.y * v.y + o.x * v.z,
            o.y * v.x + o.x * v.y + d.z * v.z,
        )
    }

    /// `S - k u uᵀ`.
    #[inline(always)]
    pub fn minus_outer(&self, u: &Vector3<f64>, k: f64) -> Self {
        let ku = u * k;
        Symmetric3 {
            diagonal: self.diagonal - ku.component_mul(u),
            off: self.off - Vector3::new(ku.y * u.z, ku.x * u.z, ku.x * u.y),
        }
    }

    /// `R S Rᵀ` for any rotation `R` (dense products; [`Symmetric3::rotate_z`] for a turn
    /// about z).
    #[inline]
    pub fn rotated(&self, r: &Matrix3<f64>) -> Self {
        Symmetric3::from_upper(&(r * self.to_matrix() * r.transpose()))
    }

    /// `R_z(q) S R_z(q)ᵀ` with `(c, s) = (cos q, sin q)`: the `z` row and column turn like a
    /// vector, `zz` stays, and the `xy` block `[[a d]; [d b]]` becomes
    /// `a' = c²a - 2cs d + s²b`, `b' = a + b - a'` (the trace stays),
    /// `d' = cs (a - b) + (c² - s²) d`.
    #[inline(always)]
    pub fn rotate_z(&self, c: f64, s: f64) -> Self {
        let (a, b, d) = (self.diagonal.x, self.diagonal.y, self.off.z);
        let (e, f) = (self.off.y, self.off.x);
        let (cc, ss, cs) = (c * c, s * s, c * s);
        let xx = cc * a - 2.0 * cs * d + ss * b;
        Symmetric3 {
            diagonal: Vector3::new(xx, (a + b) - xx, self.diagonal.z),
            off: Vector3::new(s * e + c * f, c * e - s * f, cs * (a - b) + (cc - ss) * d),
        }
    }
}

impl Add for Symmetric3 {
    type Output = Symmetric3;
    #[inline(always)]
    fn add(self, o: Symmetric3) -> Symmetric3 {
        Symmetric3 {
            diagonal: self.diagonal + o.diagonal,
            off: self.off + o.off,
        }
    }
}

impl AddAssign for Symmetric3 {
    #[inline(always)]
    fn add_assign(&mut self, o: Symmetric3) {
        *self = *self + o;
    }
}

impl Sub for Symmetric3 {
    type Output = Symmetric3;
    #[inline(always)]
    fn sub(self, o: Symmetric3) -> Symmetric3 {
        Symmetric3 {
            diagonal: self.diagonal - o.diagonal,
            off: self.off - o.off,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Matrix3<f64> {
        Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.1)
    }

    #[test]
    fn the_six_entries_act_as_the_matrix() {
        let m = sample();
        let s = Symmetric3::from_upper(&m);
        assert_eq!(s.to_matrix(), m);
        assert_eq!(s.column_z(), m.column(2).into_owned());
        let v = Vector3::new(1.0, -2.0, 0.5);
        assert!((s.mul_vector(&v) - m * v).amax() < 1e-16);
        let outer = s.minus_outer(&v, 0.7).to_matrix();
        assert!((outer - (m - v * v.transpose() * 0.7)).amax() < 1e-16);
        let (c, sn) = (0.7f64.cos(), 0.7f64.sin());
        let r = Matrix3::new(c, -sn, 0.0, sn, c, 0.0, 0.0, 0.0, 1.0);
        let turned = s.rotate_z(c, sn).to_matrix();
        assert!((turned - r * m * r.transpose()).amax() < 1e-16);
        assert!((s.rotated(&r).to_matrix() - r * m * r.transpose()).amax() < 1e-16);
        assert_eq!((s + s - s).to_matrix(), m);
        assert_eq!(
            Symmetric3::scalar(2.0).to_matrix(),
            Matrix3::identity() * 2.0
        );
    }
}
