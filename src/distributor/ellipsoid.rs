//! Manipulability and force ellipsoids of each arm and of the team, (1)-(20) and (28) of
//! THEORY.md. Pure nalgebra on dynamic matrices (not performance critical).
//!
//! # Conventions
//! Twists `[linear (m/s); angular (rad/s)]` and wrenches `[force (N); moment (N m)]` at the
//! object reference point `O`, world frame, as everywhere in the crate (see [`Problem`]).
//! An [`Ellipsoid`] is the set `{x : x^T Q x <= 1}` of an m x m symmetric positive definite
//! quadratic-form matrix `Q`; its semi-axes are `1/sqrt(eig(Q))` along the eigenvectors of `Q`.
//!
//! With arm k's weights `W_k` (identity by default) `A_k = J_k W_k J_k^T` (27); for `W_k = I`
//! this is the paper's `A = J J^T`.
//!
//! | ellipsoid | quadratic form `Q` | semi-axes | measure | volume | eq. |
//! |---|---|---|---|---|---|
//! | arm manipulability | `A_k^-1` | `sqrt(eig A_k)` | `W_s = sqrt(det A_k)` | `D W_s` | (1)(2)(4) |
//! | arm force | `A_k` | `1/sqrt(eig A_k)` | | `D / W_s` | (5)(6) |
//! | team manipulability | `M = sum_k A_k^-1` | `1/sqrt(eig M)` | `W_m = det(M)^-1/2` | `D W_m` | (8)-(12) |
//! | team force | `M^-1` | `sqrt(eig M)` | | `D / W_m` | (19)(20) |
//!
//! `D = D(m)` is the volume of the unit m-ball (3), [`unit_ball_volume`].
//!
//! **Erratum** (THEORY.md): the paper prints `W_m = det(M)^{1/2}`; the volume of
//! `x^T M x = 1` is `D / sqrt(det M)`, so `W_m = det(M)^{-1/2}`, which for N = 1 is `W_s`.
//!
//! # Units
//! - Manipulability semi-axes: twist units (m/s, rad/s; mixed along a general axis) per unit
//!   weighted joint-velocity norm `(qd^T W_k^-1 qd)^{1/2}` (rad/s with unit weights): the arm
//!   ellipsoid is `{J_k qd : qd^T W_k^-1 qd <= 1}`; the team one is the common twist reachable
//!   with a total budget `sum_k qd_k^T W_k^-1 qd_k <= 1`.
//! - Force semi-axes: force-like units (N, N m) per unit power^1/2, where "power" is the
//!   paper's `tau^T W tau` ((N m)^2 with unit weights, W with copper-loss weights), so with
//!   unit weights N (or N m) of equivalent force per N m of joint-torque norm.
//! - Volumes: products of the semi-axes' units times `D(m)`.
//!
//! # Power-scaled force ellipsoids
//! - Arm k at its cap: `{f : f^T A_k f <= P_k,max - r_k}` ([`ArmEllipsoids::force_at_cap`]),
//!   semi-axes `sqrt((P_k,max - r_k) / eig A_k)`, in the equivalent-force variable
//!   `f_k = F_k + o_k` of `reduced.rs` (`r_k = 0`, `o_k = J_k^-T C_k` for `n_k = m`,
//!   `W_k = I`). The Minkowski sum of these sets is the set of feasible `alpha` (THEORY.md,
//!   case 2, feasibility).
//! - Team at total power `P`: `{zeta : zeta^T M^-1 zeta <= P}` (28)
//!   ([`TeamEllipsoids::force_at_power`]): the total equivalent forces the team produces with
//!   total power at most `P` under the optimal distribution (36). It contains the Minkowski sum
//!   of the arms' capped sets when `P = sum_k (P_k,max - r_k)`
//!   ([`TeamEllipsoids::force_at_total_cap`]), an outer bound of the feasible set.
//!
//! # Singular arms
//! An arm whose exact condition number `cond(J_k W_k^{1/2}) = sigma_max / sigma_min` (the
//! ratio of its largest to smallest manipulability semi-axis) exceeds the limit, or whose `A_k`
//! is singular, makes [`ellipsoids`] return [`EllipsoidError::SingularArm`] with the arm's
//! name, index and condition number (infinite when `A_k` is singular): its manipulability
//! ellipsoid is flat, its force ellipsoid unbounded and `M` does not exist. No panic, no NaN.
//! The limit is [`Settings::max_condition`] (default 1e6) as for the solvers; note the solvers
//! use the Frobenius estimate `sqrt(||A_k||_F ||A_k^-1||_F)`, which is never smaller than the
//! exact value used here, so near the limit an arm may pass here and be `singular` there.
//!
//! # Files
//! | file | what |
//! |---|---|
//! | `ellipsoid/form.rs` | the [`Ellipsoid`] type (semi-axes, axes, volume) and `D(m)` (3) |
//! | `ellipsoid/arm.rs` | one arm's ellipsoids (1)-(6) and its force ellipsoid at the cap |
//! | `ellipsoid/team.rs` | the team's (8)-(20), (28) and [`ellipsoids`], the whole report |
//! | `ellipsoid/section.rs` | pure-force sections of the arm (5) and team (19), (28) force ellipsoids at a power level, what a viewer draws |
//! | `ellipsoid/table.rs` | [`render_table`], the report as text |

mod arm;
mod form;
mod section;
mod table;
mod team;

use thiserror::Error;

#[cfg(doc)]
use super::problem::Problem;
#[cfg(doc)]
use super::status::Settings;

pub use arm::ArmEllipsoids;
pub use form::{Ellipsoid, gamma_half_integer, unit_ball_volume};
pub use section::{arm_force_section, arm_matrix, force_rows, force_section, team_force_section};
pub use table::render_table;
pub use team::{EllipsoidReport, TeamEllipsoids, ellipsoids, ellipsoids_with_limit};

/// Why ellipsoids could not be computed. Every variant says what to change.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum EllipsoidError {
    /// Arm `arm` (input index `index`) is singular or past the condition limit:
    /// `condition = cond(J_k W_k^{1/2})` (exact 2-norm; `inf` when `A_k` is singular).
    #[error(
        "arm `{arm}` (index {index}) is singular: cond(J W^1/2) = {condition:.3e} exceeds the \
         limit {limit:.3e}; its manipulability ellipsoid is flat, its force ellipsoid \
         unbounded and M = sum_k A_k^-1 does not exist. Move the arm away from the singular \
         pose or raise max_condition"
    )]
    SingularArm {
        arm: String,
        index: usize,
        condition: f64,
        limit: f64,
    },

    /// The team matrix `M = sum_k A_k^-1` lost positive definiteness to rounding (only possible
    /// with a very large condition limit).
    #[error(
        "the team matrix M = sum_k A_k^-1 is numerically singular (smallest eigenvalue \
         {smallest:.3e}, largest {largest:.3e}); lower max_condition"
    )]
    SingularTeam { smallest: f64, largest: f64 },

    /// A number overflowed (Jacobian entries far outside the physical range).
    #[error("{what} is not finite: the Jacobian or weights are out of range for f64")]
    NotFinite { what: String },

    /// The condition limit is not finite or not > 1.
    #[error("max_condition is {0}: it must be finite and > 1")]
    MaxCondition(f64),

    /// [`Ellipsoid::from_quadratic_form`] was given a matrix that is not square, not finite or
    /// not positive definite.
    #[error("not an ellipsoid's quadratic form: {reason}")]
    InvalidForm { reason: String },
}
