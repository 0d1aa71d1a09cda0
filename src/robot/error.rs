//! Errors of the native robot model: each names the arm (or object) and the joint, body or
//! argument concerned. Nothing in `robot` panics or returns NaN on bad input.

use thiserror::Error;

/// Why a native-model computation was refused or failed.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum RobotError {
    /// A model parameter is unusable (non-finite, negative mass, zero joint axis, ...).
    #[error("arm `{arm}`, {item}: {reason}")]
    InvalidModel { arm: String, item: String, reason: String },

    /// The held object's parameters are unusable.
    #[error("object `{object}`: {reason}")]
    InvalidObject { object: String, reason: String },

    /// An argument has the wrong length.
    #[error("arm `{arm}`: `{what}` has {got} entries, expected {expected}")]
    Dimension { arm: String, what: &'static str, expected: usize, got: usize },

    /// An argument holds NaN or an infinity; `what` names the entry (e.g. `q[a0_j3]`).
    #[error("arm `{arm}`: `{what}` is {value}; every input must be finite")]
    NonFinite { arm: String, what: String, value: f64 },

    /// The workspace was made by a different arm (its link count does not match).
    #[error("arm `{arm}`: the ArmState was made for another arm ({got} links, this arm has {expected})")]
    StateMismatch { arm: String, expected: usize, got: usize },

    /// A call needs an earlier stage (`forward_kinematics` or `update_velocity`) first.
    #[error("arm `{arm}`: call `{needed}` on this ArmState first")]
    StateNotReady { arm: String, needed: &'static str },

    /// A link index is out of range.
    #[error("arm `{arm}`: link index {index} is out of range (the arm has {links} links)")]
    LinkIndex { arm: String, index: usize, links: usize },

    /// Inverse kinematics stopped without reaching the tolerance: the target is unreachable
    /// (or beyond the joint limits) from this initial guess. `q` is the best configuration
    /// found; the residuals are those of `q` (m and rad, see [`crate::robot::math::pose_error`]).
    #[error(
        "arm `{arm}`: inverse kinematics did not converge after {iterations} iterations \
         (position residual {position_residual:.3e} m, orientation residual \
         {orientation_residual:.3e} rad): the target is unreachable from this guess"
    )]
    IkNotConverged { arm: String, iterations: usize, position_residual: f64, orientation_residual: f64, q: Vec<f64> },

    /// The grasp Jacobian is (numerically) rank deficient: no joint velocity realises every
    /// grasp-frame twist. `sigma_min`/`sigma_max` are its extreme singular values.
    #[error(
        "arm `{arm}`: the grasp Jacobian is singular (smallest singular value {sigma_min:.3e}, \
         largest {sigma_max:.3e}); the arm is at a kinematic singularity"
    )]
    Singular { arm: String, sigma_min: f64, sigma_max: f64 },

    /// An option is out of range.
    #[error("option `{field}` is {value}: {reason}")]
    BadOption { field: &'static str, value: f64, reason: &'static str },
}

/// Check that every entry of `values` is finite; the first bad one is reported as
/// `what[name]` with `name` from `names` (joint names) when available.
pub(crate) fn check_finite_named(
    arm: &str,
    what: &str,
    values: &[f64],
    names: &dyn Fn(usize) -> String,
) -> Result<(), RobotError> {
    // Fast path without a branch per entry: `v * 0` is (+-)0 for a finite `v` and NaN otherwise.
    if values.iter().map(|v| v * 0.0).sum::<f64>() == 0.0 {
        return Ok(());
    }
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => {
            Err(RobotError::NonFinite { arm: arm.to_owned(), what: format!("{what}[{}]", names(i)), value: values[i] })
        }
    }
}
