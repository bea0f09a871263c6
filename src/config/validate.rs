//! Range checks shared by the loaders. Each returns a [`FieldError`] naming the field.

use nalgebra::{Matrix3, SymmetricEigen};

use super::FieldError;
use crate::model::FrictionParams;

/// Finite (not NaN or ±inf).
pub(super) fn finite(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(field, value, "must be a finite number"))
    }
}

/// Finite and > 0.
pub(super) fn positive(field: &str, value: f64) -> Result<(), FieldError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(field, value, "must be positive"))
    }
}

/// Finite and >= 0.
pub(super) fn non_negative(field: &str, value: f64) -> Result<(), FieldError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(field, value, "must not be negative"))
    }
}

/// Every element finite.
pub(super) fn all_finite(field: &str, values: &[f64]) -> Result<(), FieldError> {
    if values.iter().all(|v| v.is_finite()) {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            values,
            "every element must be a finite number",
        ))
    }
}

/// `[lower, upper]` with `lower < upper`; infinite bounds allowed (a continuous joint).
pub(super) fn limits(field: &str, lower: f64, upper: f64) -> Result<(), FieldError> {
    if lower.is_nan() || upper.is_nan() || lower >= upper {
        Err(FieldError::new(
            field,
            [lower, upper],
            "must be [lower, upper] with lower < upper",
        ))
    } else {
        Ok(())
    }
}

/// A physical inertia tensor about the centroid: finite, symmetric, positive definite, and
/// its principal moments satisfy the triangle inequality `I_a + I_b >= I_c`.
pub(super) fn inertia_tensor(field: &str, inertia: &Matrix3<f64>) -> Result<(), FieldError> {
    let rows: Vec<Vec<f64>> = (0..3)
        .map(|r| (0..3).map(|c| inertia[(r, c)]).collect())
        .collect();
    if inertia.iter().any(|v| !v.is_finite()) {
        return Err(FieldError::new(
            field,
            rows,
            "every element must be a finite number",
        ));
    }
    let scale = inertia.abs().max().max(f64::MIN_POSITIVE);
    if (inertia - inertia.transpose()).abs().max() > 1e-9 * scale {
        return Err(FieldError::new(field, rows, "must be symmetric"));
    }
    let moments = SymmetricEigen::new(*inertia).eigenvalues;
    if moments.iter().any(|&m| m <= 0.0) {
        return Err(FieldError::new(
            field,
            rows,
            format!(
                "must be positive definite (principal moments {:?})",
                moments.as_slice()
            ),
        ));
    }
    let tolerance = 1e-9 * moments.sum();
    for k in 0..3 {
        let (a, b, c) = (moments[(k + 1) % 3], moments[(k + 2) % 3], moments[k]);
        if a + b + tolerance < c {
            return Err(FieldError::new(
                field,
                rows,
                format!(
                    "principal moments {:?} violate the triangle inequality ({a} + {b} < {c})",
                    moments.as_slice()
                ),
            ));
        }
    }
    Ok(())
}

/// Eq. 21 parameters: all >= 0, `τ_C <= τ_brk`, `ω_brk > 0` whenever any friction is set.
pub(super) fn friction(prefix: &str, f: &FrictionParams) -> Result<(), FieldError> {
    let field = |name: &str| format!("{prefix}.{name}");
    non_negative(&field("breakaway_torque"), f.breakaway_torque)?;
    non_negative(&field("coulomb_torque"), f.coulomb_torque)?;
    non_negative(&field("viscous_coefficient"), f.viscous_coefficient)?;
    non_negative(&field("breakaway_velocity"), f.breakaway_velocity)?;
    if f.coulomb_torque > f.breakaway_torque {
        return Err(FieldError::new(
            field("coulomb_torque"),
            f.coulomb_torque,
            format!("must not exceed breakaway_torque ({})", f.breakaway_torque),
        ));
    }
    let any = f.breakaway_torque > 0.0 || f.coulomb_torque > 0.0;
    if any && f.breakaway_velocity <= 0.0 {
        return Err(FieldError::new(
            field("breakaway_velocity"),
            f.breakaway_velocity,
            "must be positive when a friction torque is set",
        ));
    }
    Ok(())
}
