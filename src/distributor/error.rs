//! Bad input to the distributor: an `Err` that names the arm and the field and says how to fix it.
//!
//! Solver outcomes (optimal, infeasible, singular, iteration limit) are *not* errors: they are
//! [`crate::distributor::Status`] values inside a [`crate::distributor::Distribution`].

use thiserror::Error;

/// Why a problem was rejected before any solver saw it.
///
/// Every variant carries the arm name (or `None` for object-level fields) and the field name
/// as it appears in the problem file (`jacobian`, `bias`, `power_cap`, ...).
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum InputError {
    /// The problem has no arms.
    #[error("the problem has no arms: give at least one entry in `arms`")]
    NoArms,

    /// The task dimension `m` (length of `object_wrench`) is outside 1..=6.
    #[error(
        "`object_wrench` has {got} entries; the task dimension m must be 1..=6 \
         (6 for a spatial wrench [force; moment], 3 for a planar one [fx, fy, mz])"
    )]
    TaskDimension { got: usize },

    /// A field has the wrong number of rows, columns or entries.
    #[error("arm `{arm}`: field `{field}` has {got}, expected {expected}")]
    Shape { arm: String, field: &'static str, expected: String, got: String },

    /// A number is NaN or infinite.
    #[error("{}`{field}` is {value}: every number must be finite", arm_prefix(arm))]
    NotFinite { arm: Option<String>, field: String, value: f64 },

    /// A number is finite but so large (or, for weights, so small) that the solvers' products
    /// would overflow: every input is in SI units, far inside [`MAX_MAGNITUDE`].
    #[error("{}`{field}` is {value:e}: out of range, |value| must be within {limit:e}{}", arm_prefix(arm), if *inverse { " and at least 1 / that (weights, a power_cap other than 0)" } else { "" })]
    OutOfRange { arm: Option<String>, field: String, value: f64, limit: f64, inverse: bool },

    /// A power cap is negative.
    #[error("arm `{arm}`: `power_cap` is {value}; a power cap must be 0 or within [1e-15, 1e15] (omit it for no cap)")]
    NegativeCap { arm: String, value: f64 },

    /// A weight or torque limit entry is zero or negative.
    #[error("arm `{arm}`: `{field}[{index}]` is {value}; it must be > 0")]
    NotPositive { arm: String, field: &'static str, index: usize, value: f64 },

    /// The arm has fewer joints than the task dimension: `J_k J_k^T` is singular for every pose.
    #[error(
        "arm `{arm}`: `jacobian` has {joints} columns (joints) but the task dimension is {m}; \
         each arm needs n_k >= m joints to hold a rigid grasp"
    )]
    Underactuated { arm: String, joints: usize, m: usize },

    /// Two arms share a name.
    #[error("two arms are named `{name}`: arm names must be unique")]
    DuplicateName { name: String },

    /// The chosen method cannot take a problem this large.
    #[error("method `{method}` refuses N = {arms} arms: {reason}")]
    TooManyArms { method: &'static str, arms: usize, reason: String },

    /// The problem is larger than a documented size limit (`limits.rs`).
    #[error(
        "{}`{field}` has {got} {what}; the limit is {limit} (see the size limits in README, \
         \"Problem files\"): split the team or reduce the model", arm_prefix(arm)
    )]
    TooLarge { arm: Option<String>, field: &'static str, got: usize, limit: usize, what: &'static str },

    /// A setting is out of range.
    /// The arms' weights differ by more than [`super::limits::MAX_WEIGHT_SPREAD`] and the
    /// method (`socp`, `paper`) is not reliable on such a team.
    #[error(
        "method `{method}` is not reliable when the arms' weights differ by more than {limit:e}: arm `{high}`'s are {ratio:.3e} times arm `{low}`'s; use `dual` (exact at any spread), or express the weights in units closer together"
    )]
    WeightSpread { method: &'static str, high: String, low: String, ratio: f64, limit: f64 },
    #[error("setting `{field}` is {value}: {reason}")]
    Setting { field: &'static str, value: f64, reason: &'static str },
}

fn arm_prefix(arm: &Option<String>) -> String {
    match arm {
        Some(a) => format!("arm `{a}`: "),
        None => String::new(),
    }
}

/// Check that every number in `values` is finite; `field` names the field, and the index of
/// the first bad entry is appended as `field[i]` when `values` has more than one entry.
pub(crate) fn check_finite(
    arm: Option<&str>,
    field: &str,
    values: &[f64],
) -> Result<(), InputError> {
    if all_finite(values) {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(InputError::NotFinite {
            arm: arm.map(str::to_owned),
            field: if values.len() > 1 { format!("{field}[{i}]") } else { field.to_owned() },
            value: values[i],
        }),
    }
}

/// Whether every value is finite: a branch-free pass (it vectorises; the control loop checks
/// every Jacobian and bias each step), the position being looked up only on failure.
#[inline]
pub(crate) fn all_finite(values: &[f64]) -> bool {
    values.iter().fold(true, |ok, v| ok & v.is_finite())
}

/// Largest magnitude accepted for a Jacobian entry, bias, object wrench, grasp point, power
/// cap or torque limit (and the bounds `[1 / MAX_MAGNITUDE, MAX_MAGNITUDE]` of a weight and of
/// a power cap other than 0): 1e15 in SI units, far beyond any robot, yet small enough that the
/// squares and fourth powers the solvers form stay finite.
///
/// What is solved at the bounds (`tests/distributor/conic/scaling.rs`,
/// `tests/distributor/magnitudes.rs`): a team scaled as a whole (wrench and torques by 1e14,
/// Jacobians by 1e14 with the wrench by 1e-14, weights and caps by 2e-15) is solved by `socp`,
/// `dual` and `paper` as its unit-scale original (wrenches to 1e-7, power and `sum F_k =
/// w_obj` to 1e-9 relative); a cap of 1e-15 gives the `s*` of a cap of 0 to 1e-8. Not
/// guaranteed (measured, README "Problem files"): arms whose Jacobians differ in scale by more
/// than about 1e9 (`paper` may call the team singular); weights that differ by more than
/// [`super::limits::MAX_WEIGHT_SPREAD`] are refused for `socp` and `paper`; `dual` solves both.
pub const MAX_MAGNITUDE: f64 = 1e15;

/// Check that every value is at most [`MAX_MAGNITUDE`] in magnitude (`inverse`: also at least
/// its inverse, for weights); names the entry as [`check_finite`] does. Values must be finite.
pub(crate) fn check_range(arm: Option<&str>, field: &str, values: &[f64], inverse: bool) -> Result<(), InputError> {
    let bad = |v: f64| v.abs() > MAX_MAGNITUDE || (inverse && v.abs() < 1.0 / MAX_MAGNITUDE);
    match values.iter().position(|&v| bad(v)) {
        None => Ok(()),
        Some(i) => Err(InputError::OutOfRange {
            arm: arm.map(str::to_owned),
            field: if values.len() > 1 { format!("{field}[{i}]") } else { field.to_owned() },
            value: values[i],
            limit: MAX_MAGNITUDE,
            inverse,
        }),
    }
}
