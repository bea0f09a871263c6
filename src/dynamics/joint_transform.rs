//! The transform across one joint, `X_i = (P_i R_z(q_i), p_i)`, kept in factored form when
//! the joint turns about its own z axis and its placement rotation `P_i` is a signed
//! permutation (the ±90° twists of D-H tables and URDF `rpy`, the common case): then
//! rotating a vector costs four products instead of nine (`P_i` only moves and negates
//! entries), a symmetric 3x3 block about fifteen instead of fifty-four, a child's world
//! pose twelve instead of twenty-seven, and the joint axis is `e_z`, so `s · f` and `I s`
//! pick entries instead of multiplying. Every recursive algorithm of this module (RNEA,
//! CRBA, ABA, gravity, forward kinematics) moves its vectors, inertias and articulated
//! inertias through it.

use nalgebra::{Matrix3, Vector3};

use super::articulated::ArticulatedInertia;
use super::spatial::{Force, Inertia, Motion};
use super::symmetric::Symmetric3;
use crate::model::{JointModel, Placement};

/// A placement rotation within this distance (per entry) of a signed permutation is taken
/// as that exact permutation: `cos(π/2)` is `6.1e-17` in double precision, not 0, so a
/// twist of 90° read from a table is never exact.
const PERMUTATION_TOLERANCE: f64 = 1e-12;

/// The six orders of three things: `pick([x₀, x₁, x₂])` is `[x_{k₀}, x_{k₁}, x_{k₂}]`.
/// A `match` on it moves registers; indexing by stored numbers would go through memory.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Order {
    K012,
    K021,
    K102,
    K120,
    K201,
    K210,
}

impl Order {
    fn of(k: [usize; 3]) -> Self {
        match k {
            [0, 1, 2] => Order::K012,
            [0, 2, 1] => Order::K021,
            [1, 0, 2] => Order::K102,
            [1, 2, 0] => Order::K120,
            [2, 0, 1] => Order::K201,
            _ => Order::K210,
        }
    }

    #[inline(always)]
    fn pick<T: Copy>(self, x: [T; 3]) -> [T; 3] {
        macro_rules! picked {
            ($k0:tt, $k1:tt, $k2:tt) => {
                [x[$k0], x[$k1], x[$k2]]
            };
        }
        with_order!(self, picked)
    }
}

/// `match $order`, each arm `$then!(k₀, k₁, k₂)` with that order's indices as literals: code
/// written inside `$then!` (a loop, say) has the order fixed, not chosen per element.
macro_rules! with_order {
    ($order:expr, $then:ident) => {
        match $order {
            Order::K012 => $then!(0, 1, 2),
            Order::K021 => $then!(0, 2, 1),
            Order::K102 => $then!(1, 0, 2),
            Order::K120 => $then!(1, 2, 0),
            Order::K201 => $then!(2, 0, 1),
            Order::K210 => $then!(2, 1, 0),
        }
    };
}
use with_order;

/// A signed permutation matrix: row `r` holds `sign[r]` in column `col[r]`, zeros elsewhere
/// (`col` kept as the [`Order`] `rows`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct SignedPermutation {
    sign: [f64; 3],
    /// `col` as an [`Order`]: `rows.pick(v)[r] = v[col[r]]`.
    rows: Order,
    /// The inverse order: column `k` holds its entry in row `inverse[k]`.
    columns: Order,
    /// `sign` in column order: column `k`'s entry.
    column_sign: [f64; 3],
    /// `sign[r] sign[k]` at `(r, k)`: the signs of `P M Pᵀ`.
    congruence_sign: Matrix3<f64>,
    /// The signs of `P S Pᵀ`'s off-diagonal entries for a symmetric `S`, in
    /// [`Symmetric3::off`]'s order: entry `t` is the product of the two other rows' signs.
    off_diagonal_sign: Vector3<f64>,
    /// The matrix itself.
    matrix: Matrix3<f64>,
}

impl SignedPermutation {
    /// The signed permutation that `r` is (to [`PERMUTATION_TOLERANCE`] per entry), if any.
    pub(crate) fn near(r: &Matrix3<f64>) -> Option<Self> {
        let mut col = [0; 3];
        let mut sign = [0.0; 3];
        let mut row_of = [usize::MAX; 3];
        for row in 0..3 {
            let mut unit = None;
            for c in 0..3 {
                let x = r[(row, c)];
                if (x.abs() - 1.0).abs() <= PERMUTATION_TOLERANCE {
                    if unit.is_some() {
                        return None;
                    }
                    unit = Some((c, x.signum()));
                } else if x.abs() > PERMUTATION_TOLERANCE {
                    return None;
                }
            }
            let (c, s) = unit?;
            if row_of[c] != usize::MAX {
                return None;
            }
            row_of[c] = row;
            col[row] = c;
            sign[row] = s;
        }
        Some(SignedPermutation {
            sign,
            rows: Order::of(col),
            columns: Order::of(row_of),
            column_sign: row_of.map(|r| sign[r]),
            congruence_sign: Matrix3::from_fn(|r, k| sign[r] * sign[k]),
            off_diagonal_sign: Vector3::new(
                sign[1] * sign[2],
                sign[0] * sign[2],
                sign[0] * sign[1],
            ),
            matrix: Matrix3::from_fn(|r, c| if col[r] == c { sign[r] } else { 0.0 }),
        })
    }

    /// The matrix itself.
    pub(crate) fn to_matrix(self) -> Matrix3<f64> {
        self.matrix
    }

    /// `P v`: entry `r` is `sign[r] v[col[r]]`.
    #[inline(always)]
    fn apply(&self, v: &Vector3<f64>) -> Vector3<f64> {
        let [a, b, c] = self.rows.pick([v.x, v.y, v.z]);
        Vector3::new(self.sign[0] * a, self.sign[1] * b, self.sign[2] * c)
    }

    /// `Pᵀ w`: entry `k` is `column_sign[k] w[inverse[k]]`.
    #[inline(always)]
    fn apply_transpose(&self, w: &Vector3<f64>) -> Vector3<f64> {
        let [a, b, c] = self.columns.pick([w.x, w.y, w.z]);
        let [s0, s1, s2] = self.column_sign;
        Vector3::new(s0 * a, s1 * b, s2 * c)
    }

    /// `P R_z(q) v` with `(c, s) = (cos q, sin q)`: a vector from the joint's body to its
    /// parent.
    #[inline(always)]
    fn turned(&self, c: f64, s: f64, v: &Vector3<f64>) -> Vector3<f64> {
        self.apply(&rotate_z(c, s, v))
    }

    /// `R_z(q)ᵀ Pᵀ v`: a vector from the parent to the joint's body.
    #[inline(always)]
    fn turned_back(&self, c: f64, s: f64, v: &Vector3<f64>) -> Vector3<f64> {
        rotate_z(c, -s, &self.apply_transpose(v))
    }

    /// `P M Pᵀ`: entry `(r, k)` is `sign[r] sign[k] M[col[r], col[k]]` (moves and signs).
    #[inline(always)]
    fn congruence(&self, m: &Matrix3<f64>) -> Matrix3<f64> {
        let entries = |v: Vector3<f64>| {
            let [a, b, c] = self.rows.pick([v.x, v.y, v.z]);
            Vector3::new(a, b, c)
        };
        let [c0, c1, c2] = self.rows.pick(columns(m));
        Matrix3::from_columns(&[entries(c0), entries(c1), entries(c2)])
            .component_mul(&self.congruence_sign)
    }

    /// `P S Pᵀ` for a symmetric `S`: the diagonal moves (`S[col r, col r]`, no sign), and the
    /// off-diagonal entry of the rows other than `t` is `S`'s of the rows other than
    /// `col[t]`, signed ([`SignedPermutation::off_diagonal_sign`]).
    #[inline(always)]
    fn congruence_symmetric(&self, m: &Symmetric3) -> Symmetric3 {
        let [a, b, c] = self.rows.pick([m.diagonal.x, m.diagonal.y, m.diagonal.z]);
        let [d, e, f] = self.rows.pick([m.off.x, m.off.y, m.off.z]);
        Symmetric3 {
            diagonal: Vector3::new(a, b, c),
            off: Vector3::new(d, e, f).component_mul(&self.off_diagonal_sign),
        }
    }

    /// `A P R_z(q)` with `(c, s) = (cos q, sin q)`: column `k` of `A P` is `column_sign[k]`
    /// times column `inverse[k]` of `A` (`w_k`); the signs go into the scalars:
    /// `(c σ₀ w₀ + s σ₁ w₁, c σ₁ w₁ - s σ₀ w₀, σ₂ w₂)`.
    #[inline(always)]
    fn right_of_rotated(&self, a: &Matrix3<f64>, c: f64, s: f64) -> Matrix3<f64> {
        let [w0, w1, w2] = self.columns.pick(columns(a));
        let [s0, s1, s2] = self.column_sign;
        let (c0, c1, s0, s1) = (c * s0, c * s1, s * s0, s * s1);
        Matrix3::from_columns(&[w0 * c0 + w1 * s1, w1 * c1 - w0 * s0, w2 * s2])
    }
}

/// `R_z(q) v = (c v_x - s v_y, s v_x + c v_y, v_z)` with `(c, s) = (cos q, sin q)`.
#[inline]
fn rotate_z(c: f64, s: f64, v: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(c * v.x - s * v.y, s * v.x + c * v.y, v.z)
}

/// `R_z(q) M R_z(q)ᵀ` for any 3x3 `M`: every column turns (`R_z M`), then columns 0 and 1
/// mix (`· R_zᵀ`: `(c l₀ - s l₁, s l₀ + c l₁, l₂)`).
#[inline(always)]
fn rotate_z_congruence(c: f64, s: f64, m: &Matrix3<f64>) -> Matrix3<f64> {
    let [m0, m1, m2] = columns(m);
    let [l0, l1, l2] = [
        rotate_z(c, s, &m0),
        rotate_z(c, s, &m1),
        rotate_z(c, s, &m2),
    ];
    Matrix3::from_columns(&[l0 * c - l1 * s, l0 * s + l1 * c, l2])
}

/// `A R_z(q)`: columns `(c a₀ + s a₁, c a₁ - s a₀, a₂)`.
#[inline(always)]
fn right_rotate_z(c: f64, s: f64, [a0, a1, a2]: [Vector3<f64>; 3]) -> Matrix3<f64> {
    Matrix3::from_columns(&[a0 * c + a1 * s, a1 * c - a0 * s, a2])
}

/// The columns of `a`.
#[inline(always)]
fn columns(a: &Matrix3<f64>) -> [Vector3<f64>; 3] {
    [
        a.column(0).into_owned(),
        a.column(1).into_owned(),
        a.column(2).into_owned(),
    ]
}

/// The constant part of a joint, chosen once per model: the factored form when it applies.
// The workspace holds one per joint and every operation matches on it: a boxed permutation
// would add a load to each of them for bytes nobody needs.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum JointFrame {
    /// Turns about its own z axis; placement `(P, p)` with `P` a signed permutation.
    Twist {
        permutation: SignedPermutation,
        translation: Vector3<f64>,
    },
    /// Any other joint: `X = P R(axis, q)` in full.
    General,
}

impl JointFrame {
    /// The factored form of `joint` if it has one.
    pub(crate) fn of(joint: &JointModel) -> Self {
        let turns_about_z = joint.axis == Vector3::z();
        match SignedPermutation::near(&joint.placement.rotation) {
            Some(permutation) if turns_about_z => JointFrame::Twist {
                permutation,
                translation: joint.placement.translation,
            },
            _ => JointFrame::General,
        }
    }

    /// Whether the joint's operations need its dense pose ([`JointFrame::dense_pose`]):
    /// only a joint without the factored form does.
    #[inline(always)]
    pub(crate) fn needs_dense_pose(&self) -> bool {
        matches!(self, JointFrame::General)
    }

    /// The pose of the joint's body in its parent, dense, from `(cos q, sin q)`:
    /// `(P R(axis, q), p)`.
    #[inline]
    pub(crate) fn dense_pose(&self, joint: &JointModel, (c, s): (f64, f64)) -> Placement {
        match self {
            JointFrame::Twist {
                permutation,
                translation,
            } => Placement::new(
                right_rotate_z(c, s, columns(&permutation.to_matrix())),
                *translation,
            ),
            JointFrame::General => {
                let rotation = if joint.axis == Vector3::z() {
                    right_rotate_z(c, s, columns(&joint.placement.rotation))
                } else {
                    joint.placement.rotation
                        * crate::model::rotation_about_axis_cos_sin(&joint.axis, c, s)
                };
                Placement::new(rotation, joint.placement.translation)
            }
        }
    }
}

/// The transform across one joint at one `q` (the pose of body `i` in body `i-1`), a view
/// of what the workspace holds for it.
#[derive(Clone, Copy, Debug)]
pub(crate) struct JointTransform<'a> {
    frame: &'a JointFrame,
    c: f64,
    s: f64,
    dense: &'a Placement,
}

impl<'a> JointTransform<'a> {
    /// From the joint's frame, its `(cos q, sin q)` and its dense pose
    /// ([`JointFrame::dense_pose`]).
    #[inline(always)]
    pub(crate) fn new(frame: &'a JointFrame, (c, s): (f64, f64), dense: &'a Placement) -> Self {
        JointTransform { frame, c, s, dense }
    }

    /// `s · f` for the joint's motion axis `s` (in its body's coordinates): the power of a
    /// unit joint rate against `f`; `n_z` when factored (`s = (z, 0)`).
    #[inline(always)]
    pub(crate) fn axis_dot(&self, axis: &Motion, f: &Force) -> f64 {
        match self.frame {
            JointFrame::Twist { .. } => f.ang.z,
            JointFrame::General => axis.dot(f),
        }
    }

    /// `s · f` for every force of `forces` into `dots` ([`JointTransform::axis_dot`]), the
    /// joint's case chosen once for all of them.
    #[inline(always)]
    pub(crate) fn axis_dots(&self, axis: &Motion, forces: &[Force], dots: &mut [f64]) {
        let pairs = dots.iter_mut().zip(forces);
        match self.frame {
            JointFrame::Twist { .. } => pairs.for_each(|(d, f)| *d = f.ang.z),
            JointFrame::General => pairs.for_each(|(d, f)| *d = axis.dot(f)),
        }
    }

    /// `m + s r` for the joint's motion axis `s` and a joint rate `r` (a velocity `q̇_i`,
    /// rad/s, or an acceleration `q̈_i`, rad/s²): `ω_z + r` when factored.
    #[inline(always)]
    pub(crate) fn plus_axis_times(&self, m: &Motion, axis: &Motion, r: f64) -> Motion {
        match self.frame {
            // A new motion, not `ω_z += r` on a copy: that store into one lane of a vector
            // just loaded made ABA 13 % slower on the IRB 120 (benches/README.md).
            JointFrame::Twist { .. } => Motion {
                ang: Vector3::new(m.ang.x, m.ang.y, m.ang.z + r),
                lin: m.lin,
            },
            JointFrame::General => *m + *axis * r,
        }
    }

    /// `v ×ₘ (s r)`, the velocity-product acceleration of a joint turning at `r` (rad/s) in a
    /// body moving at `v`, rad/s² and m/s²: `r (ω_y, -ω_x, 0, v_y, -v_x, 0)` when factored
    /// (`s = (e_z, 0)`).
    #[inline(always)]
    pub(crate) fn cross_axis_times(&self, v: &Motion, axis: &Motion, r: f64) -> Motion {
        match self.frame {
            JointFrame::Twist { .. } => Motion {
                ang: Vector3::new(v.ang.y * r, -(v.ang.x * r), 0.0),
                lin: Vector3::new(v.lin.y * r, -(v.lin.x * r), 0.0),
            },
            JointFrame::General => v.cross_motion(&(*axis * r)),
        }
    }

    /// `I^A s` for the joint's motion axis `s`: [`ArticulatedInertia::times_angular_z`]
    /// when factored.
    #[inline(always)]
    pub(crate) fn articulated_times_axis(&self, ia: &ArticulatedInertia, axis: &Motion) -> Force {
        match self.frame {
            JointFrame::Twist { .. } => ia.times_angular_z(),
            JointFrame::General => ia.times(axis),
        }
    }

    /// `I s` for the joint's motion axis `s`: `(Ī s_ω, -h × s_ω)`; `(Ī e_z, (-h_y, h_x, 0))`
    /// when factored.
    #[inline(always)]
    pub(crate) fn inertia_times_axis(&self, inertia: &Inertia, axis: &Motion) -> Force {
        match self.frame {
            JointFrame::Twist { .. } => Force {
                ang: inertia.i_origin.column_z(),
                lin: Vector3::new(-inertia.h.y, inertia.h.x, 0.0),
            },
            JointFrame::General => *inertia * *axis,
        }
    }

    /// A free vector from child to parent coordinates: `R v`, `P R_z(q) v` when factored.
    #[inline(always)]
    pub(crate) fn vector_to_parent(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match self.frame {
            JointFrame::Twist { permutation, .. } => permutation.turned(self.c, self.s, v),
            JointFrame::General => self.dense.rotation * v,
        }
    }

    /// A free vector from parent to child coordinates: `Rᵀ v`, `R_z(q)ᵀ Pᵀ v` when factored.
    #[inline(always)]
    pub(crate) fn vector_to_child(&self, v: &Vector3<f64>) -> Vector3<f64> {
        match self.frame {
            JointFrame::Twist { permutation, .. } => permutation.turned_back(self.c, self.s, v),
            JointFrame::General => self.dense.rotation.tr_mul(v),
        }
    }

    /// The joint's origin in the parent's coordinates, `p` (m).
    #[inline(always)]
    pub(crate) fn translation(&self) -> &Vector3<f64> {
        match self.frame {
            JointFrame::Twist { translation, .. } => translation,
            JointFrame::General => &self.dense.translation,
        }
    }

    /// `R S Rᵀ` for a symmetric `S`: `P (R_z S R_zᵀ) Pᵀ` when factored
    /// ([`Symmetric3::rotate_z`], then moves and signs).
    #[inline(always)]
    pub(crate) fn rotate_symmetric(&self, m: &Symmetric3) -> Symmetric3 {
        match self.frame {
            JointFrame::Twist { permutation, .. } => {
                permutation.congruence_symmetric(&m.rotate_z(self.c, self.s))
            }
            JointFrame::General => m.rotated(&self.dense.rotation),
        }
    }

    /// `R M Rᵀ` for any 3x3 `M`: `P (R_z M R_zᵀ) Pᵀ` when factored.
    #[inline(always)]
    pub(crate) fn rotate_matrix(&self, m: &Matrix3<f64>) -> Matrix3<f64> {
        match self.frame {
            JointFrame::Twist { permutation, .. } => {
                permutation.congruence(&rotate_z_congruence(self.c, self.s, m))
            }
            JointFrame::General => self.dense.rotation * m * self.dense.rotation.transpose(),
        }
    }

    /// Motion from parent to child coordinates (`X m`): `ω_i = Rᵀ ω`, `v_i = Rᵀ (v - p × ω)`,
    /// with `Rᵀ v = R_zᵀ Pᵀ v` when factored.
    #[inline(always)]
    pub(crate) fn motion_to_child(&self, m: &Motion) -> Motion {
        match self.frame {
            JointFrame::Twist {
                permutation,
                translation,
            } => {
                let to_child = |v: &Vector3<f64>| permutation.turned_back(self.c, self.s, v);
                Motion {
                    ang: to_child(&m.ang),
                    lin: to_child(&(m.lin - translation.cross(&m.ang))),
                }
            }
            JointFrame::General => self.dense.motion_to_child(m),
        }
    }

    /// Force from child to parent coordinates (`Xᵀ f`): `f = R f_i`, `n = R n_i + p × f`,
    /// with `R v = P R_z(q) v` when factored.
    #[inline(always)]
    pub(crate) fn force_to_parent(&self, f: &Force) -> Force {
        match self.frame {
            JointFrame::Twist {
                permutation,
                translation,
            } => {
                let lin = permutation.turned(self.c, self.s, &f.lin);
                let ang = permutation.turned(self.c, self.s, &f.ang);
                Force {
                    ang: ang + translation.cross(&lin),
                    lin,
                }
            }
            JointFrame::General => self.dense.force_to_parent(f),
        }
    }

    /// A CRBA level's move to the parent, the joint's case and permutation order chosen
    /// once for all of it: every column force of `forces` from child to parent coordinates
    /// ([`JointTransform::force_to_parent`]), and the returned composite inertia in the
    /// parent's coordinates (`Xᵀ I X`): `(R h, R Ī Rᵀ)` shifted by `p`
    /// ([`Inertia::shifted`]), with `R Ī Rᵀ = P (R_z Ī R_zᵀ) Pᵀ` when factored (moves and
    /// signs, no 3x3 product).
    #[inline(always)]
    pub(crate) fn subtree_to_parent(&self, composite: &Inertia, forces: &mut [Force]) -> Inertia {
        match self.frame {
            JointFrame::Twist {
                permutation,
                translation,
            } => {
                let (c, s) = (self.c, self.s);
                let sign = Vector3::from(permutation.sign);
                let rotated = composite.i_origin.rotate_z(c, s);
                macro_rules! level {
                    ($k0:tt, $k1:tt, $k2:tt) => {{
                        let pick = |u: Vector3<f64>| Vector3::new(u[$k0], u[$k1], u[$k2]);
                        let turn = |v: &Vector3<f64>| pick(rotate_z(c, s, v)).component_mul(&sign);
                        for f in forces.iter_mut() {
                            let lin = turn(&f.lin);
                            *f = Force {
                                ang: turn(&f.ang) + translation.cross(&lin),
                                lin,
                            };
                        }
                        Inertia {
                            mass: composite.mass,
                            h: turn(&composite.h),
                            i_origin: Symmetric3 {
                                diagonal: pick(rotated.diagonal),
                                off: pick(rotated.off)
                                    .component_mul(&permutation.off_diagonal_sign),
                            },
                        }
                    }};
                }
                with_order!(permutation.rows, level).shifted(translation)
            }
            JointFrame::General => {
                for f in forces.iter_mut() {
                    *f = self.dense.force_to_parent(f);
                }
                composite.to_parent(self.dense)
            }
        }
    }

    /// The child's pose in the world from its parent's: `⁰T_i = ⁰T_{i-1} X_i`, with
    /// `⁰R_i = (⁰R_{i-1} P) R_z(q)` when factored.
    #[inline(always)]
    pub(crate) fn child_pose(&self, parent: &Placement) -> Placement {
        match self.frame {
            JointFrame::Twist {
                permutation,
                translation,
            } => Placement::new(
                permutation.right_of_rotated(&parent.rotation, self.c, self.s),
                parent.rotation * translation + parent.translation,
            ),
            JointFrame::General => *parent * *self.dense,
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::model::rotation_about_axis;

    /// A joint about its own z at `(0.1, -0.2, 0.3)`, turned by `rpy`.
    pub(crate) fn twisted_joint(rpy: [f64; 3]) -> JointModel {
        JointModel {
            name: "j".into(),
            placement: Placement::from_xyz_rpy([0.1, -0.2, 0.3], rpy),
            axis: Vector3::z(),
            position_limits: [-3.0, 3.0],
            velocity_limit: 1.0,
            effort_limit: 1.0,
            armature: 0.0,
            friction: Default::default(),
        }
    }

    /// A body of 2.5 kg, its centre of mass off every axis, its inertia with products.
    pub(crate) fn body_inertia() -> Inertia {
        Inertia::from_com(
            2.5,
            &Vector3::new(0.05, -0.02, 0.1),
            &Matrix3::new(0.3, 0.01, -0.02, 0.01, 0.2, 0.03, -0.02, 0.03, 0.1),
        )
    }

    #[test]
    fn permutations_are_recognised_only_near_exact() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let r = Placement::from_xyz_rpy([0.0; 3], [-half_pi, 0.0, half_pi]).rotation;
        let p = SignedPermutation::near(&r).expect("a 90° twist is a signed permutation");
        assert!((p.to_matrix() - r).amax() < 1e-15);
        let tilted = Placement::from_xyz_rpy([0.0; 3], [half_pi + 1e-9, 0.0, 0.0]).rotation;
        assert_eq!(SignedPermutation::near(&tilted), None);
        assert_eq!(SignedPermutation::near(&Matrix3::from_element(1.0)), None);
    }

    #[test]
    fn the_factored_transform_matches_the_dense_one() {
        let half_pi = std::f64::consts::FRAC_PI_2;
        let joint = twisted_joint([half_pi, 0.0, -half_pi]);
        let frame = JointFrame::of(&joint);
        assert!(matches!(frame, JointFrame::Twist { .. }));
        let q: f64 = 0.7;
        let cos_sin = (q.cos(), q.sin());
        let placement = frame.dense_pose(&joint, cos_sin);
        let x = JointTransform::new(&frame, cos_sin, &placement);
        let dense = Placement::new(
            joint.placement.rotation * rotation_about_axis(&Vector3::z(), q),
            joint.placement.translation,
        );
        assert!((placement.rotation - dense.rotation).amax() < 1e-15);
        let f = Force {
            ang: Vector3::new(0.3, -1.2, 2.0),
            lin: Vector3::new(-4.0, 0.5, 1.5),
        };
        let (fa, fb) = (x.force_to_parent(&f), dense.force_to_parent(&f));
        assert!((fa.ang - fb.ang).amax() < 1e-14 && (fa.lin - fb.lin).amax() < 1e-14);
        let inertia = body_inertia();
        let axis = Motion::new(Vector3::z(), Vector3::zeros());
        let (ja, jb) = (
            x.subtree_to_parent(&inertia, &mut []),
            inertia.to_parent(&dense),
        );
        assert!((ja.i_origin - jb.i_origin).to_matrix().amax() < 1e-15);
        assert!((ja.h - jb.h).amax() < 1e-15);
        assert_eq!(ja.mass, jb.mass);
        let (ia, ib) = (x.inertia_times_axis(&inertia, &axis), inertia * axis);
        assert_eq!((ia.ang, ia.lin), (ib.ang, ib.lin));
        assert_eq!(x.axis_dot(&axis, &f), axis.dot(&f));
        let m = Motion::new(Vector3::new(0.3, -1.2, 2.0), Vector3::new(-4.0, 0.5, 1.5));
        let (sa, sb) = (x.plus_axis_times(&m, &axis, 1.7), m + axis * 1.7);
        assert_eq!((sa.ang, sa.lin), (sb.ang, sb.lin));
        let (ca, cb) = (
            x.cross_axis_times(&m, &axis, 1.7),
            m.cross_motion(&(axis * 1.7)),
        );
        assert_eq!((ca.ang, ca.lin), (cb.ang, cb.lin));
        let v = Vector3::new(0.7, -2.1, 0.4);
        assert!((x.vector_to_parent(&v) - dense.rotation * v).amax() < 1e-15);
        assert!((x.vector_to_child(&v) - dense.rotation.transpose() * v).amax() < 1e-15);
        let articulated = ArticulatedInertia::rigid(&inertia);
        let (ua, ub) = (
            x.articulated_times_axis(&articulated, &axis),
            articulated.times(&axis),
        );
        assert_eq!((ua.ang, ua.lin), (ub.ang, ub.lin));
        let parent = Placement::from_xyz_rpy([0.4, 0.1, -0.3], [0.2, -0.5, 1.1]);
        let (pa, pb) = (x.child_pose(&parent), parent * dense);
        assert!((pa.rotation - pb.rotation).amax() < 1e-15);
        assert!((pa.translation - pb.translation).amax() < 1e-15);
    }

    #[test]
    fn a_level_moves_its_forces_and_inertia_as_the_dense_transform_for_every_twist() {
        let quarter = [0.0, 1.0, 2.0, -1.0].map(|k| k * std::f64::consts::FRAC_PI_2);
        let mut orders = Vec::new();
        for r in quarter {
            for p in quarter {
                for y in quarter {
                    let joint = twisted_joint([r, p, y]);
                    let frame = JointFrame::of(&joint);
                    let JointFrame::Twist { permutation, .. } = frame else {
                        panic!("{r} {p} {y}: a quarter turn is a signed permutation");
                    };
                    orders.push(permutation.rows);
                    let cos_sin = (0.7f64.cos(), 0.7f64.sin());
                    let pose = frame.dense_pose(&joint, cos_sin);
                    let x = JointTransform::new(&frame, cos_sin, &pose);
                    let mut forces = [0.3, -1.1, 2.0].map(|k| Force {
                        ang: Vector3::new(k, 0.5 - k, 1.5 * k),
                        lin: Vector3::new(-k, 2.0 * k, 0.25),
                    });
                    let one_by_one = forces.map(|f| pose.force_to_parent(&f));
                    let inertia = x.subtree_to_parent(&body_inertia(), &mut forces);
                    let dense = body_inertia().to_parent(&pose);
                    assert!((inertia.i_origin - dense.i_origin).to_matrix().amax() < 1e-14);
                    assert!((inertia.h - dense.h).amax() < 1e-15);
                    for (a, b) in forces.iter().zip(&one_by_one) {
                        assert!((a.ang - b.ang).amax() < 1e-14 && (a.lin - b.lin).amax() < 1e-14);
                    }
                }
            }
        }
        for order in [
            Order::K012,
            Order::K021,
            Order::K102,
            Order::K120,
            Order::K201,
            Order::K210,
        ] {
            assert!(orders.contains(&order), "{order:?} not covered");
        }
    }

    #[test]
    fn the_algorithms_agree_with_and_without_the_factored_form() {
        let model = crate::config::load_model::<7>(
            &std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("configs/robots/panda/panda.urdf"),
        )
        .unwrap();
        let mut factored = crate::dynamics::Workspace::new(&model);
        assert!(factored
            .joint_frame
            .iter()
            .all(|f| matches!(f, JointFrame::Twist { .. })));
        let mut dense = factored.clone();
        dense.joint_frame = [JointFrame::General; 7];
        let q = crate::dynamics::JointVector::<7>::from_fn(|i, _| 0.3 * i as f64 - 0.8);
        let qd = crate::dynamics::JointVector::<7>::from_fn(|i, _| 1.0 - 0.25 * i as f64);
        let m = *crate::dynamics::crba(&model, &mut factored, &q);
        let m_dense = *crate::dynamics::crba(&model, &mut dense, &q);
        assert!((m - m_dense).amax() < 1e-14, "{}", (m - m_dense).amax());
        let a = crate::dynamics::aba(&model, &mut factored, &q, &qd, &qd);
        let a_dense = crate::dynamics::aba(&model, &mut dense, &q, &qd, &qd);
        assert!((a - a_dense).amax() < 1e-12 * a_dense.amax());
        let tau = crate::dynamics::rnea(&model, &mut factored, &q, &qd, &qd);
        let tau_dense = crate::dynamics::rnea(&model, &mut dense, &q, &qd, &qd);
        assert!((tau - tau_dense).amax() < 1e-12 * tau_dense.amax());
        let g = crate::dynamics::gravity(&model, &mut factored, &q);
        let g_dense = crate::dynamics::gravity(&model, &mut dense, &q);
        assert!((g - g_dense).amax() < 1e-12 * g_dense.amax());
        crate::dynamics::forward_kinematics(&model, &mut factored, &q);
        crate::dynamics::forward_kinematics(&model, &mut dense, &q);
        let (t, t_dense) = (
            crate::dynamics::flange_pose(&model, &factored),
            crate::dynamics::flange_pose(&model, &dense),
        );
        assert!((t - t_dense).amax() < 1e-15);
    }

    #[test]
    fn other_joints_stay_dense() {
        let mut joint = twisted_joint([0.3, 0.0, 0.0]);
        assert_eq!(JointFrame::of(&joint), JointFrame::General);
        joint.placement = Placement::IDENTITY;
        joint.axis = Vector3::y();
        assert_eq!(JointFrame::of(&joint), JointFrame::General);
    }
}
