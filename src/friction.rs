//! Joint friction of the paper's eq. 21 (Simscape rotational friction), with the erratum
//! `√(2e)` (not `√2·e`):
//!
//! `τ_F(ω) = √(2e) (τ_brk - τ_C) exp(-(ω/ω_St)²) ω/ω_St + τ_C tanh(ω/ω_CL) + k_v ω`,
//! `ω_St = √2 ω_brk`, `ω_CL = ω_brk / 10`.
//!
//! The Stribeck term peaks at `ω = ω_brk` with value `τ_brk - τ_C`. Every term has the sign
//! of `ω`, so `τ_F(ω) ω >= 0`: friction never does positive work.

use crate::model::FrictionParams;

/// `√(2e)`.
const SQRT_2E: f64 = 2.331_643_981_597_124;

/// Friction torque `τ_F(ω)` of eq. 21, N m, for joint velocity `omega` in rad/s.
#[inline]
pub fn friction_torque(p: &FrictionParams, omega: f64) -> f64 {
    friction_torque_and_slope(p, omega).0
}

/// `(τ_F(ω), dτ_F/dω)`: N m and N m s/rad. The slope at `ω = 0` is
/// `√e (τ_brk - τ_C)/ω_brk + 10 τ_C/ω_brk + k_v`, the stiffness of sticking.
#[inline]
pub fn friction_torque_and_slope(p: &FrictionParams, omega: f64) -> (f64, f64) {
    if p.breakaway_velocity <= 0.0 {
        return (p.viscous_coefficient * omega, p.viscous_coefficient);
    }
    let omega_st = std::f64::consts::SQRT_2 * p.breakaway_velocity;
    let omega_cl = p.breakaway_velocity / 10.0;
    let x = omega / omega_st;
    // exp(-746) and below round to 0: taken directly, since libm's underflow path (errno,
    // exception flags) cost 4 % of a plant step for joints far beyond the Stribeck zone.
    let gauss = if x * x < 746.0 { (-x * x).exp() } else { 0.0 };
    let stribeck_gain = SQRT_2E * (p.breakaway_torque - p.coulomb_torque);
    let th = (omega / omega_cl).tanh();
    let torque = stribeck_gain * gauss * x + p.coulomb_torque * th + p.viscous_coefficient * omega;
    let slope = stribeck_gain * (1.0 - 2.0 * x * x) * gauss / omega_st
        + p.coulomb_torque * (1.0 - th * th) / omega_cl
        + p.viscous_coefficient;
    (torque, slope)
}

/// Friction potential `Ψ(ω) = ∫₀^ω τ_F(w) dw` (N m rad/s):
/// `Ψ = √(2e)(τ_brk - τ_C) ω_St/2 (1 - exp(-(ω/ω_St)²)) + τ_C ω_CL ln cosh(ω/ω_CL) + k_v ω²/2`.
/// `dΨ/dω = τ_F`, so the implicit friction update is a minimisation of a function built on it.
#[inline]
pub fn friction_potential(p: &FrictionParams, omega: f64) -> f64 {
    let viscous = 0.5 * p.viscous_coefficient * omega * omega;
    if p.breakaway_velocity <= 0.0 {
        return viscous;
    }
    let omega_st = std::f64::consts::SQRT_2 * p.breakaway_velocity;
    let omega_cl = p.breakaway_velocity / 10.0;
    let x = omega / omega_st;
    let stribeck =
        SQRT_2E * (p.breakaway_torque - p.coulomb_torque) * omega_st * 0.5 * -(-x * x).exp_m1();
    // ln cosh(y): ln(1 + 2 sinh²(y/2)) near zero (no cancellation), |y| + ln(1 + e^{-2|y|}) - ln 2
    // far out (no overflow).
    let y = (omega / omega_cl).abs();
    let log_cosh = if y < 20.0 {
        (2.0 * (0.5 * y).sinh().powi(2)).ln_1p()
    } else {
        y + (-2.0 * y).exp().ln_1p() - std::f64::consts::LN_2
    };
    stribeck + p.coulomb_torque * omega_cl * log_cosh + viscous
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> FrictionParams {
        FrictionParams {
            breakaway_torque: 2.0,
            coulomb_torque: 1.6,
            viscous_coefficient: 0.8,
            breakaway_velocity: 0.1,
        }
    }

    #[test]
    fn far_beyond_the_stribeck_zone_the_torque_is_the_unclamped_formula_to_the_bit() {
        let p = params();
        let omega_st = std::f64::consts::SQRT_2 * p.breakaway_velocity;
        // x² from just inside the subnormal range of exp(-x²) to far beyond its underflow.
        for x2 in [700.0, 745.0, 745.9, 746.0, 746.1, 1e4, 1e8] {
            for sign in [1.0, -1.0] {
                let omega = sign * omega_st * f64::sqrt(x2);
                let x = omega / omega_st;
                let gauss = (-x * x).exp();
                let gain = SQRT_2E * (p.breakaway_torque - p.coulomb_torque);
                let th = (omega / (p.breakaway_velocity / 10.0)).tanh();
                let torque =
                    gain * gauss * x + p.coulomb_torque * th + p.viscous_coefficient * omega;
                let slope = gain * (1.0 - 2.0 * x * x) * gauss / omega_st
                    + p.coulomb_torque * (1.0 - th * th) / (p.breakaway_velocity / 10.0)
                    + p.viscous_coefficient;
                let (t, s) = friction_torque_and_slope(&p, omega);
                assert_eq!(
                    (t.to_bits(), s.to_bits()),
                    (torque.to_bits(), slope.to_bits()),
                    "x² = {x2}"
                );
            }
        }
    }

    #[test]
    fn stribeck_peak_is_breakaway_minus_coulomb_at_breakaway_velocity() {
        let p = FrictionParams {
            viscous_coefficient: 0.0,
            coulomb_torque: 0.0,
            ..params()
        };
        let peak = friction_torque(&p, p.breakaway_velocity);
        assert!((peak - p.breakaway_torque).abs() < 1e-12, "{peak}");
        for w in [0.9, 0.95, 1.05, 1.1] {
            assert!(friction_torque(&p, w * p.breakaway_velocity) < peak);
        }
    }

    #[test]
    fn friction_opposes_motion_and_is_odd() {
        let p = params();
        for i in -200..=200 {
            let w = i as f64 * 0.013;
            let t = friction_torque(&p, w);
            assert!(t * w >= 0.0);
            assert!((t + friction_torque(&p, -w)).abs() < 1e-14);
        }
        // Far from zero: Coulomb plus viscous.
        assert!((friction_torque(&p, 5.0) - (1.6 + 0.8 * 5.0)).abs() < 1e-9);
    }

    #[test]
    fn potential_derivative_is_the_friction_torque() {
        let p = params();
        assert_eq!(friction_potential(&p, 0.0), 0.0);
        for i in -60..=60 {
            let w = i as f64 * 0.0173;
            let h = 1e-6;
            let numeric =
                (friction_potential(&p, w + h) - friction_potential(&p, w - h)) / (2.0 * h);
            assert!((numeric - friction_torque(&p, w)).abs() < 1e-6, "{w}");
        }
        assert!(friction_potential(&p, 1e6).is_finite());
    }

    #[test]
    fn slope_matches_finite_difference() {
        let p = params();
        for i in -50..=50 {
            let w = i as f64 * 0.0071;
            let h = 1e-7;
            let numeric = (friction_torque(&p, w + h) - friction_torque(&p, w - h)) / (2.0 * h);
            let (_, slope) = friction_torque_and_slope(&p, w);
            assert!(
                (numeric - slope).abs() < 1e-5 * slope.abs().max(1.0),
                "{w}: {numeric} vs {slope}"
            );
        }
        let (_, at_zero) = friction_torque_and_slope(&p, 0.0);
        let expected = std::f64::consts::E.sqrt() * 0.4 / 0.1 + 10.0 * 1.6 / 0.1 + 0.8;
        assert!((at_zero - expected).abs() < 1e-9);
    }
}
