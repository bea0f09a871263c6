//! Range checks shared by the loaders. Each returns a [`FieldError`] naming the field.

use nalgebra::{Matrix3, SymmetricEigen};

use super::FieldError;
use crate::model::FrictionParams;

/// Finite (not NaN or ±inf).
pub(crate) fn finite(field: &str, value: f64) -> Result<(), FieldError> {
    if value.is_finite() {
        Ok(())
    } else {
        Err(FieldError::new(field, value, "must be a finite number"))
    }
}

/// Finite and > 0.
pub(crate) fn positive(field: &str, value: f64) -> Result<(), FieldError> {
    finite(field, value)?;
    if value > 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(field, value, "must be positive"))
    }
}

/// Finite and >= 0.
pub(crate) fn non_negative(field: &str, value: f64) -> Result<(), FieldError> {
    finite(field, value)?;
    if value >= 0.0 {
        Ok(())
    } else {
        Err(FieldError::new(field, value, "must not be negative"))
    }
}

/// Bounds on what a robot arm can physically be; beyond them an input is a typo, not a robot
/// (and its dynamics would overflow or divide by nothing).
pub mod physical {
    /// Heaviest link, kg.
    pub const MAX_LINK_MASS_KG: f64 = 1e4;
    /// Principal moments of a link's inertia, kg m².
    pub const MIN_PRINCIPAL_INERTIA: f64 = 1e-12;
    pub const MAX_PRINCIPAL_INERTIA: f64 = 1e4;
    /// |gravity|, m/s² (Jupiter's is 25).
    pub const MAX_GRAVITY: f64 = 100.0;
    /// Control period, s: 10 µs to 100 ms.
    pub const MIN_PERIOD_S: f64 = 1e-5;
    pub const MAX_PERIOD_S: f64 = 0.1;
    /// Periods in one run: a billion (11.6 days at 1 kHz).
    pub const MAX_PERIODS: f64 = 1e9;
}

/// Within `[low, high]` (finite).
pub(crate) fn within(
    field: &str,
    value: f64,
    low: f64,
    high: f64,
    unit: &str,
) -> Result<(), FieldError> {
    finite(field, value)?;
    if (low..=high).contains(&value) {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            value,
            format!("must be {low:e} to {high:e} {unit} (physically absurd otherwise)"),
        ))
    }
}

/// A link mass: 0 (massless frame; only where `allow_zero`) or up to
/// [`physical::MAX_LINK_MASS_KG`].
pub(crate) fn mass(field: &str, value: f64, allow_zero: bool) -> Result<(), FieldError> {
    if allow_zero {
        non_negative(field, value)?;
    } else {
        positive(field, value)?;
    }
    within(field, value, 0.0, physical::MAX_LINK_MASS_KG, "kg")
}

/// A gravity vector no stronger than [`physical::MAX_GRAVITY`].
pub(crate) fn gravity(field: &str, g: &[f64]) -> Result<(), FieldError> {
    all_finite(field, g)?;
    let norm = g.iter().map(|x| x * x).sum::<f64>().sqrt();
    if norm > physical::MAX_GRAVITY {
        return Err(FieldError::new(
            field,
            g,
            format!(
                "|g| = {norm:e} m/s^2 must be at most {} m/s^2",
                physical::MAX_GRAVITY
            ),
        ));
    }
    Ok(())
}

/// A name that becomes a folder name (`out/<name>`): 1 to 64 letters, digits, `_`, `-` or
/// `.`, not starting with `.` (no `/`, no `..`: output never escapes its folder).
pub(crate) fn file_name(field: &str, name: &str) -> Result<(), FieldError> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && !name.starts_with('.')
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '_' | '-' | '.'));
    if ok {
        Ok(())
    } else {
        Err(FieldError::new(
            field,
            name,
            "must be 1 to 64 letters, digits, '_', '-' or '.', not starting with '.' (it names the output folder)",
        ))
    }
}

/// Every element finite.
pub(crate) fn all_finite(field: &str, values: &[f64]) -> Result<(), FieldError> {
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
pub(crate) fn limits(field: &str, lower: f64, upper: f64) -> Result<(), FieldError> {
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
pub(crate) fn inertia_tensor(field: &str, inertia: &Matrix3<f64>) -> Result<(), FieldError> {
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
    if moments
        .iter()
        .any(|&m| !(physical::MIN_PRINCIPAL_INERTIA..=physical::MAX_PRINCIPAL_INERTIA).contains(&m))
    {
        return Err(FieldError::new(
            field,
            rows,
            format!(
                "principal moments {:?} must be {:e} to {:e} kg m^2 (physically absurd otherwise)",
                moments.as_slice(),
                physical::MIN_PRINCIPAL_INERTIA,
                physical::MAX_PRINCIPAL_INERTIA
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
pub(crate) fn friction(prefix: &str, f: &FrictionParams) -> Result<(), FieldError> {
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

/// Checks a per-joint array: `dof` finite numbers.
pub fn joint_array(field: &str, values: &[f64], dof: usize) -> Result<Vec<f64>, FieldError> {
    if values.len() != dof {
        return Err(FieldError::new(
            field,
            values,
            format!("expected an array of {dof} numbers (one per joint)"),
        ));
    }
    all_finite(field, values)?;
    Ok(values.to_vec())
}

/// Checks a per-joint array of positive numbers.
pub fn positive_joint_array(
    field: &str,
    values: &[f64],
    dof: usize,
) -> Result<Vec<f64>, FieldError> {
    joint_array_each(field, values, dof, positive)
}

/// Checks a per-joint array of non-negative numbers.
pub fn non_negative_joint_array(
    field: &str,
    values: &[f64],
    dof: usize,
) -> Result<Vec<f64>, FieldError> {
    joint_array_each(field, values, dof, non_negative)
}

/// A per-joint array whose every element `field[i]` passes `check`.
fn joint_array_each(
    field: &str,
    values: &[f64],
    dof: usize,
    check: fn(&str, f64) -> Result<(), FieldError>,
) -> Result<Vec<f64>, FieldError> {
    let v = joint_array(field, values, dof)?;
    for (i, x) in v.iter().enumerate() {
        check(&format!("{field}[{i}]"), *x)?;
    }
    Ok(v)
}
