//! Implicit friction update at fixed configuration.
//!
//! Solves backward Euler for the friction-only flow `M(q) ω̇ = -τ_F(ω)` over a time `k`:
//! `M (ω⁺ - ω) + k τ_F(ω⁺) = 0`, by Newton with the Jacobian `M + k diag(τ_F')` (or, where the falling Stribeck branch
//! makes that indefinite, `M + k diag(max(τ_F', 0))`, which stays positive definite). A full
//! Newton step is taken when it halves the residual; otherwise an Armijo line search on the
//! minimised function `Φ(ω⁺) = ½|ω⁺ - ω|²_M + k Σ Ψ_i(ω⁺_i)` (Ψ the friction potential).
//! Because `τ_F(ω) ω >= 0`, the update never increases kinetic energy and its friction work
//! `k τ_F(ω⁺)·ω⁺` is never negative, whatever the stiffness of friction near zero velocity.

use crate::dynamics::{JointMatrix, JointVector};
use crate::friction::{friction_potential, friction_torque_and_slope};
use crate::model::RobotModel;

const MAX_ITERATIONS: usize = 50;
const MAX_HALVINGS: usize = 40;
/// Newton stops when no joint's step exceeds this, relative to `1 + |ω|` (rad/s).
const VELOCITY_TOLERANCE: f64 = 1e-12;

/// Result of one implicit friction update.
#[derive(Clone, Copy, Debug)]
pub struct FrictionUpdate<const N: usize> {
    /// `ω⁺`, rad/s.
    pub velocity: JointVector<N>,
    /// Friction torque at the solution, `τ_F(ω⁺)`, N m.
    pub torque: JointVector<N>,
    /// Friction work done over the update per joint, `k τ_F(ω⁺_i) ω⁺_i`, J (>= 0).
    pub work: JointVector<N>,
    /// Whether Newton reached tolerance.
    pub converged: bool,
    /// Newton iterations used.
    pub iterations: usize,
}

fn residual<const N: usize>(
    model: &RobotModel<N>,
    mass: &JointMatrix<N>,
    omega0: &JointVector<N>,
    omega: &JointVector<N>,
    k: f64,
) -> (JointVector<N>, JointVector<N>, JointVector<N>) {
    let mut r = mass * (omega - omega0);
    let mut torque = JointVector::<N>::zeros();
    let mut slope = JointVector::<N>::zeros();
    for i in 0..N {
        let (t, s) = friction_torque_and_slope(&model.joints[i].friction, omega[i]);
        torque[i] = t;
        slope[i] = s;
        r[i] += k * t;
    }
    (r, torque, slope)
}

/// A per-joint start for Newton from the joint's own 1-D problem `M_ii (ω⁺ - ω) + k τ_F(ω⁺) = 0`:
/// the sliding estimate `ω - k τ_F(ω) / (M_ii + k τ_F'(ω))` when it keeps the sign of `ω` and
/// stays clear of the stiff zone (`|ω⁺| > 3 ω_CL`), else the sticking estimate linearised about
/// rest, `M_ii ω / (M_ii + k τ_F'(0))`.
fn initial_guess<const N: usize>(
    model: &RobotModel<N>,
    mass: &JointMatrix<N>,
    omega0: &JointVector<N>,
    k: f64,
) -> JointVector<N> {
    JointVector::<N>::from_fn(|i, _| {
        let p = &model.joints[i].friction;
        let (m, w) = (mass[(i, i)], omega0[i]);
        let (torque, slope) = friction_torque_and_slope(p, w);
        let sliding = w - k * torque / (m + k * slope.max(0.0));
        let stiff_zone = 3.0 * p.breakaway_velocity / 10.0;
        if sliding * w > 0.0 && sliding.abs() > stiff_zone {
            sliding
        } else {
            m * w / (m + k * friction_torque_and_slope(p, 0.0).1)
        }
    })
}

/// The Newton step `δ = J⁻¹ r`: exact with `J = M + k diag(τ_F')` when that is positive
/// definite, else with the clipped slope `J = M + k diag(max(τ_F', 0))`; None if neither
/// factorises.
fn newton_step<const N: usize>(
    mass: &JointMatrix<N>,
    slope: &JointVector<N>,
    k: f64,
    r: &JointVector<N>,
) -> Option<JointVector<N>> {
    let mut jacobian = *mass;
    for i in 0..N {
        jacobian[(i, i)] += k * slope[i];
    }
    let cholesky = jacobian.cholesky().or_else(|| {
        let mut clipped = *mass;
        for i in 0..N {
            clipped[(i, i)] += k * slope[i].max(0.0);
        }
        clipped.cholesky()
    })?;
    Some(cholesky.solve(r))
}

/// `(ω, Φ(ω), r(ω), τ_F(ω), τ_F'(ω))` after an accepted step.
type Accepted<const N: usize> = (
    JointVector<N>,
    f64,
    JointVector<N>,
    JointVector<N>,
    JointVector<N>,
);

/// Armijo backtracking on `Φ` along a Newton step, when the full step did not halve the
/// residual.
struct LineSearch<'a, const N: usize> {
    objective: &'a dyn Fn(&JointVector<N>) -> f64,
    /// `(r, τ_F, τ_F')` at a velocity.
    residual: &'a dyn Fn(&JointVector<N>) -> (JointVector<N>, JointVector<N>, JointVector<N>),
    scaled_norm: &'a dyn Fn(&JointVector<N>) -> f64,
}

impl<const N: usize> LineSearch<'_, N> {
    /// `Φ(ω - α δ) <= Φ(ω) - 1e-4 α rᵀδ` (rᵀδ > 0: δ solves a positive-definite system),
    /// halving α from 1. Near the solution Φ stops changing at floating-point resolution;
    /// there a step is also taken if Φ stays within rounding and the residual shrinks.
    /// None: no descent left (a stationary point).
    fn run(
        &self,
        omega: &JointVector<N>,
        phi: f64,
        r: &JointVector<N>,
        delta: &JointVector<N>,
    ) -> Option<Accepted<N>> {
        let r_scaled = (self.scaled_norm)(r);
        let decrease = r.dot(delta);
        let mut alpha = 1.0;
        for _ in 0..MAX_HALVINGS {
            let trial = omega - delta * alpha;
            let phi_trial = (self.objective)(&trial);
            let sufficient = phi_trial <= phi - 1e-4 * alpha * decrease;
            let within_rounding = phi_trial <= phi + 8.0 * f64::EPSILON * phi.abs();
            if sufficient || within_rounding {
                let (r_new, t_new, s_new) = (self.residual)(&trial);
                if sufficient || (self.scaled_norm)(&r_new) < r_scaled {
                    return Some((trial, phi_trial, r_new, t_new, s_new));
                }
            }
            alpha *= 0.5;
        }
        None
    }
}

/// Backward-Euler friction update of joint velocities `omega0` over `k` seconds at the
/// configuration whose mass matrix (with armature) is `mass`.
pub fn implicit_friction_update<const N: usize>(
    model: &RobotModel<N>,
    mass: &JointMatrix<N>,
    omega0: &JointVector<N>,
    k: f64,
) -> FrictionUpdate<N> {
    let objective = |omega: &JointVector<N>| {
        let d = omega - omega0;
        let mut phi = 0.5 * d.dot(&(mass * d));
        for i in 0..N {
            phi += k * friction_potential(&model.joints[i].friction, omega[i]);
        }
        phi
    };
    let mut omega = initial_guess(model, mass, omega0, k);
    let mut phi = f64::NAN; // Φ(ω), evaluated only when a line search needs it
    let (mut r, mut torque, mut slope) = residual(model, mass, omega0, &omega, k);
    let mut converged = false;
    let mut iterations = 0;
    for _ in 0..MAX_ITERATIONS {
        let jacobian_diagonal =
            JointVector::<N>::from_fn(|i, _| mass[(i, i)] + k * slope[i].max(0.0));
        let scaled_norm = |r: &JointVector<N>| {
            (0..N)
                .map(|i| (r[i] / jacobian_diagonal[i]).abs())
                .fold(0.0, f64::max)
        };
        // Converged when the residual in velocity units (`r_i / J_ii`, about the next step)
        // is below the tolerance: no factorisation needed to find that out.
        if (0..N).all(|i| {
            (r[i] / jacobian_diagonal[i]).abs() <= 0.1 * VELOCITY_TOLERANCE * (1.0 + omega[i].abs())
        }) {
            converged = true;
            break;
        }
        iterations += 1;
        let Some(delta) = newton_step(mass, &slope, k, &r) else {
            break;
        };
        let small_step =
            (0..N).all(|i| delta[i].abs() <= VELOCITY_TOLERANCE * (1.0 + omega[i].abs()));
        if small_step {
            omega -= delta;
            torque = JointVector::<N>::from_fn(|i, _| {
                friction_torque_and_slope(&model.joints[i].friction, omega[i]).0
            });
            converged = true;
            break;
        }
        let r_scaled = scaled_norm(&r);
        // A full Newton step that at least halves the residual (in velocity units, `r_i / J_ii`)
        // is taken as is: the common case, and it needs no evaluation of Φ.
        let full = omega - delta;
        let (r_full, t_full, s_full) = residual(model, mass, omega0, &full, k);
        if scaled_norm(&r_full) <= 0.5 * r_scaled {
            omega = full;
            phi = f64::NAN;
            r = r_full;
            torque = t_full;
            slope = s_full;
            continue;
        }
        if phi.is_nan() {
            phi = objective(&omega);
        }
        let search = LineSearch {
            objective: &objective,
            residual: &|w: &JointVector<N>| residual(model, mass, omega0, w, k),
            scaled_norm: &scaled_norm,
        };
        match search.run(&omega, phi, &r, &delta) {
            Some(step) => (omega, phi, r, torque, slope) = step,
            None => {
                // No descent left at floating-point resolution: a stationary point.
                converged = (0..N)
                    .all(|i| delta[i].abs() <= 1e3 * VELOCITY_TOLERANCE * (1.0 + omega[i].abs()));
                break;
            }
        }
    }
    FrictionUpdate {
        velocity: omega,
        torque,
        work: torque.component_mul(&omega) * k,
        converged,
        iterations,
    }
}
