//! Size limits, checked before anything of the problem's size is allocated.
//!
//! | limit | value | why |
//! |---|---|---|
//! | [`MAX_ARMS`] | 65,536 arms | every method's memory is linear in N above it too, but a problem file past it is almost surely a mistake (or a YAML alias bomb); about 5 kB per arm of 64 joints |
//! | [`MAX_JOINTS`] | 64 joints per arm | no real arm has more; `n_k` enters the reduction as `O(n_k m^2)` |
//! | [`DENSE_MAX_ARMS`] | 2,048 arms for `dual` and `balanced` | their Newton solves an N x N system: `16 N^2` bytes (64 MB at the limit) and `O(N^3)` per step |
//! | [`crate::distributor::Settings::paper_max_arms`] | 12 by default | `paper` visits up to `2^N` subsets |
//!
//! `unconstrained` and `equal` are linear in N in time and memory, and so is `s*`
//! (`cap_scale.rs`), whatever the method. `socp` builds no dense N x N matrix (Clarabel's
//! sparse KKT system); past `DENSE_MAX_ARMS` an infeasible capped problem reports `s*`
//! without the balanced distribution (a dense solve).

use super::error::InputError;

/// Largest number of arms N of a problem ([`crate::distributor::Problem::new`]).
pub const MAX_ARMS: usize = 65_536;

/// Largest number of joints `n_k` (columns of `jacobian`) of one arm.
pub const MAX_JOINTS: usize = 64;

/// Largest N that `dual` and `balanced` accept (their Newton is dense in N).
pub const DENSE_MAX_ARMS: usize = 2048;

/// `Err` when `arms` exceeds [`MAX_ARMS`].
pub(crate) fn check_arms(arms: usize) -> Result<(), InputError> {
    if arms > MAX_ARMS {
        return Err(InputError::TooLarge {
            arm: None,
            field: "arms",
            got: arms,
            limit: MAX_ARMS,
            what: "arms",
        });
    }
    Ok(())
}

/// `Err` when arm `arm` has more than [`MAX_JOINTS`] joints.
pub(crate) fn check_joints(arm: &str, joints: usize) -> Result<(), InputError> {
    if joints > MAX_JOINTS {
        return Err(InputError::TooLarge {
            arm: Some(arm.to_owned()),
            field: "jacobian",
            got: joints,
            limit: MAX_JOINTS,
            what: "columns (joints)",
        });
    }
    Ok(())
}

/// Largest ratio between two arms' weights (the largest entry of each arm's `W_k`, 1 when
/// unweighted) that `socp` and `paper` accept. Measured: at 1e9 every method agrees with
/// `dual`; at 1e12 `socp` stops at its iteration limit and `paper` calls a feasible team
/// infeasible. `dual` is exact at any spread.
pub const MAX_WEIGHT_SPREAD: f64 = 1e9;

/// The arms with the largest and smallest weight scale and their ratio, when it exceeds
/// [`MAX_WEIGHT_SPREAD`].
pub fn weight_spread(problem: &super::Problem) -> Option<(usize, usize, f64)> {
    let scale = |a: &super::problem::Arm| a.weight.as_ref().map_or(1.0, |w| w.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    let arms = problem.arms();
    let (mut hi, mut lo) = (0, 0);
    for (k, a) in arms.iter().enumerate() {
        if scale(a) > scale(&arms[hi]) {
            hi = k;
        }
        if scale(a) < scale(&arms[lo]) {
            lo = k;
        }
    }
    let ratio = scale(&arms[hi]) / scale(&arms[lo]);
    (ratio > MAX_WEIGHT_SPREAD).then_some((hi, lo, ratio))
}
