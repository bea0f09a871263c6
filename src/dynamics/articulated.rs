//! Articulated-body inertias (ABA) as their three 3x3 blocks, `I^A = [[A B]; [Bᵀ C]]`
//! (angular part first, `A` and `C` symmetric, six entries each): 21 numbers where a 6x6
//! has 36, and the symmetric blocks turned through the factored joint transforms.

use std::ops::AddAssign;

use nalgebra::{Matrix3, Vector3};

use super::joint_transform::JointTransform;
use super::spatial::{Force, Inertia, Motion};
use super::symmetric::Symmetric3;

/// An articulated-body inertia in one body's coordinates (kg m², kg m, kg).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct ArticulatedInertia {
    /// `A`: moment of the force about the origin per unit angular acceleration.
    angular: Symmetric3,
    /// `B`: moment per unit linear acceleration; `Bᵀ` is force per unit angular acceleration.
    coupling: Matrix3<f64>,
    /// `C`: force per unit linear acceleration.
    linear: Symmetric3,
}

impl ArticulatedInertia {
    pub(crate) const ZERO: ArticulatedInertia = ArticulatedInertia {
        angular: Symmetric3::ZERO,
        coupling: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
        linear: Symmetric3::ZERO,
    };

    /// A single rigid body: `[[Ī [h]x]; [-[h]x m 1]]`.
    #[inline]
    pub(crate) fn rigid(inertia: &Inertia) -> Self {
        ArticulatedInertia {
            angular: inertia.i_origin,
            coupling: inertia.h.cross_matrix(),
            linear: Symmetric3::scalar(inertia.mass),
        }
    }

    /// `I^A m = (A ω + B v, Bᵀ ω + C v)`.
    #[inline(always)]
    pub(crate) fn times(&self, m: &Motion) -> Force {
        Force {
            ang: self.angular.mul_vector(&m.ang) + self.coupling * m.lin,
            lin: self.coupling.tr_mul(&m.ang) + self.linear.mul_vector(&m.lin),
        }
    }

    /// `I^A e_z` for the angular unit vector along z (a factored joint's axis): column 2 of
    /// `A` and row 2 of `B`.
    #[inline(always)]
    pub(crate) fn times_angular_z(&self) -> Force {
        Force {
            ang: self.angular.column_z(),
            lin: self.coupling.row(2).transpose(),
        }
    }

    /// `I^A - U Uᵀ d` (`d = 1/D`: the inertia a joint passes on once its own rate is free).
    #[inline(always)]
    pub(crate) fn minus_outer(&self, u: &Force, d: f64) -> Self {
        ArticulatedInertia {
            angular: self.angular.minus_outer(&u.ang, d),
            coupling: self.coupling - (u.ang * d) * u.lin.transpose(),
            linear: self.linear.minus_outer(&u.lin, d),
        }
    }

    /// From child to parent coordinates, `Xᵀ I^A X` with `Xᵀ = [[1 [p]x]; [0 1]] diag(R, R)`:
    /// first `A' = R A Rᵀ`, `B' = R B Rᵀ`, `C' = R C Rᵀ` ([`JointTransform::rotate_symmetric`]
    /// and [`JointTransform::rotate_matrix`]), then `B'' = B' + [p]C'`,
    /// `A'' = A' + [p]B'ᵀ + ([p]B'ᵀ)ᵀ - [p]C'[p]`, `C'' = C'`.
    #[inline(always)]
    pub(crate) fn moved_to_parent(&self, x: &JointTransform) -> Self {
        let a = x.rotate_symmetric(&self.angular);
        let b = x.rotate_matrix(&self.coupling);
        let c = x.rotate_symmetric(&self.linear);
        let p = x.translation();
        let pc = skew_times(p, &c.to_matrix());
        let pbt = skew_times(p, &b.transpose());
        // -[p]C'[p] = -(pc [p]): row r of pc [p] is -(p × pc_r)ᵀ, so -[p]C'[p] has
        // (p × pc_r)_k at (r, k); its upper triangle is enough.
        // Written out: `[T; 3]::map` is a call of its own where the compiler does not inline
        // it (it did not in the plant's step), with the rows passed through memory.
        let w = [
            p.cross(&pc.row(0).transpose()),
            p.cross(&pc.row(1).transpose()),
            p.cross(&pc.row(2).transpose()),
        ];
        ArticulatedInertia {
            angular: a
                + sum_with_transpose(&pbt)
                + Symmetric3 {
                    diagonal: Vector3::new(w[0].x, w[1].y, w[2].z),
                    off: Vector3::new(w[1].z, w[0].z, w[0].y),
                },
            coupling: b + pc,
            linear: c,
        }
    }
}

/// `M + Mᵀ` as a symmetric matrix.
#[inline(always)]
fn sum_with_transpose(m: &Matrix3<f64>) -> Symmetric3 {
    Symmetric3 {
        diagonal: Vector3::new(m[(0, 0)], m[(1, 1)], m[(2, 2)]) * 2.0,
        off: Vector3::new(
            m[(1, 2)] + m[(2, 1)],
            m[(0, 2)] + m[(2, 0)],
            m[(0, 1)] + m[(1, 0)],
        ),
    }
}

/// `[p]x M`: column `k` is `p × M_k`.
#[inline(always)]
fn skew_times(p: &Vector3<f64>, m: &Matrix3<f64>) -> Matrix3<f64> {
    Matrix3::from_columns(&[
        p.cross(&m.column(0).into_owned()),
        p.cross(&m.column(1).into_owned()),
        p.cross(&m.column(2).into_owned()),
    ])
}

impl AddAssign for ArticulatedInertia {
    #[inline(always)]
    fn add_assign(&mut self, other: Self) {
        self.angular += other.angular;
        self.coupling += other.coupling;
        self.linear += other.linear;
    }
}

#[cfg(test)]
mod tests {
    use super::super::joint_transform::tests::body_inertia as body;
    use super::*;
    use nalgebra::{Matrix6, Vector6};

    fn to_matrix(ia: &ArticulatedInertia) -> Matrix6<f64> {
        super::super::spatial::blocks(
            &ia.angular.to_matrix(),
            &ia.coupling,
            &ia.coupling.transpose(),
            &ia.linear.to_matrix(),
        )
    }

    #[test]
    fn the_blocks_act_as_the_six_by_six_matrix() {
        let rigid = ArticulatedInertia::rigid(&body());
        assert_eq!(to_matrix(&rigid), body().to_matrix());
        let u = Force {
            ang: Vector3::new(0.4, -0.1, 0.2),
            lin: Vector3::new(-0.3, 0.6, 0.05),
        };
        let reduced = rigid.minus_outer(&u, 0.7);
        let u6 = u.to_vector();
        let expected = body().to_matrix() - u6 * u6.transpose() * 0.7;
        assert!((to_matrix(&reduced) - expected).amax() < 1e-15);
        let m = Motion::new(Vector3::new(1.0, -2.0, 0.5), Vector3::new(0.3, 0.2, -1.1));
        let f = reduced.times(&m).to_vector();
        assert!((f - expected * m.to_vector()).amax() < 1e-14);
        let z = reduced.times_angular_z().to_vector();
        assert!((z - expected * Vector6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0)).amax() < 1e-15);
    }

    #[test]
    fn moving_to_the_parent_is_the_congruence_by_the_motion_transform() {
        use super::super::joint_transform::{tests::twisted_joint, JointFrame};
        let half_pi = std::f64::consts::FRAC_PI_2;
        for rpy in [[half_pi, 0.0, -half_pi], [0.3, -0.2, 0.1]] {
            let joint = twisted_joint(rpy);
            let frame = JointFrame::of(&joint);
            let cos_sin = (0.7f64.cos(), 0.7f64.sin());
            let pose = frame.dense_pose(&joint, cos_sin);
            let x = JointTransform::new(&frame, cos_sin, &pose);
            let u = Force {
                ang: Vector3::new(0.4, -0.1, 0.2),
                lin: Vector3::new(-0.3, 0.6, 0.05),
            };
            let ia = ArticulatedInertia::rigid(&body()).minus_outer(&u, 0.7);
            let motion = pose.motion_matrix_to_child();
            let expected = motion.transpose() * to_matrix(&ia) * motion;
            let moved = to_matrix(&ia.moved_to_parent(&x));
            assert!((moved - expected).amax() < 1e-14, "{rpy:?}");
        }
    }
}
