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

use nalgebra::{DMatrix, DVector, SVD, SymmetricEigen};
use serde::{Serialize, Serializer};
use std::fmt::Write as _;
use thiserror::Error;

use super::problem::Problem;
use super::status::Settings;

/// `Gamma(k / 2)` for a positive integer `k`, exact up to floating-point rounding (no
/// approximation formula): `Gamma(1) = 1`, `Gamma(1/2) = sqrt(pi)` and `Gamma(x + 1) =
/// x Gamma(x)`. `k = 0` is the pole at 0 and gives `+inf`; so does overflow (`k > 342`).
pub fn gamma_half_integer(k: u32) -> f64 {
    if k == 0 {
        return f64::INFINITY;
    }
    // Start at Gamma(1) (k even) or Gamma(1/2) (k odd) and climb in unit steps.
    let (mut x, mut g) = if k.is_multiple_of(2) {
        (1.0, 1.0)
    } else {
        (0.5, std::f64::consts::PI.sqrt())
    };
    while 2.0 * x < f64::from(k) {
        g *= x;
        x += 1.0;
    }
    g
}

/// `D(m) = pi^(m/2) / Gamma(m/2 + 1)` (3): the volume of the unit ball in R^m
/// (`D(0) = 1`, `D(1) = 2`, `D(2) = pi`, `D(3) = 4 pi / 3`, `D(6) = pi^3 / 6`).
///
/// Evaluated as the product `D(m) = D(m - 2) * 2 pi / m`, which is (3) with the powers of pi
/// and the factors of [`gamma_half_integer`] interleaved: the same number, but it never
/// overflows (for large m it underflows gracefully towards 0).
pub fn unit_ball_volume(m: usize) -> f64 {
    let mut d = if m.is_multiple_of(2) { 1.0 } else { 2.0 };
    let mut j = if m.is_multiple_of(2) { 2 } else { 3 };
    while j <= m {
        d *= 2.0 * std::f64::consts::PI / j as f64;
        j += 2;
    }
    d
}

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

/// The ellipsoid `{x in R^m : x^T Q x <= 1}` (its boundary `x^T Q x = 1`), `Q` symmetric
/// positive definite, m x m. Units: those of the ellipsoid it describes (see the module docs).
///
/// JSON: `matrix` as a list of rows, `semi_axes` as a list, `axes` as a list of the m unit
/// principal directions (the columns), `volume` a number.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Ellipsoid {
    /// The quadratic-form matrix `Q` of `x^T Q x = 1` (m x m, symmetric).
    #[serde(serialize_with = "rows")]
    pub matrix: DMatrix<f64>,
    /// Semi-axis lengths `1/sqrt(eig(Q))`, descending (m).
    #[serde(serialize_with = "vector")]
    pub semi_axes: DVector<f64>,
    /// Columns: unit principal directions (eigenvectors of `Q`), in the order of `semi_axes`.
    /// Sign convention: each column's largest-magnitude component is positive (the first of
    /// equal-magnitude ones). Directions of repeated semi-axes are any orthonormal basis of
    /// their eigenspace.
    #[serde(serialize_with = "columns")]
    pub axes: DMatrix<f64>,
    /// Volume `D(m) prod_i semi_axes_i = D(m) / sqrt(det Q)`, cf. (2), (6), (20).
    pub volume: f64,
}

impl Ellipsoid {
    /// The ellipsoid `x^T Q x = 1` of a symmetric positive definite `Q` (symmetrised as
    /// `(Q + Q^T)/2`), via nalgebra's `SymmetricEigen`.
    ///
    /// # Errors
    /// [`EllipsoidError::InvalidForm`] when `Q` is empty, not square, not finite or not
    /// positive definite (smallest eigenvalue <= 0).
    pub fn from_quadratic_form(q: &DMatrix<f64>) -> Result<Ellipsoid, EllipsoidError> {
        let bad = |reason: String| Err(EllipsoidError::InvalidForm { reason });
        if q.nrows() != q.ncols() || q.nrows() == 0 {
            return bad(format!(
                "matrix is {} x {}, expected m x m with m >= 1",
                q.nrows(),
                q.ncols()
            ));
        }
        if q.iter().any(|x| !x.is_finite()) {
            return bad("matrix has a NaN or infinite entry".into());
        }
        let sym = (q + q.transpose()) * 0.5;
        let eig = SymmetricEigen::new(sym);
        let smallest = eig.eigenvalues.min();
        if smallest.is_nan() || smallest <= 0.0 {
            return bad(format!(
                "matrix is not positive definite (smallest eigenvalue {smallest:e})"
            ));
        }
        let semi: Vec<f64> = eig.eigenvalues.iter().map(|l| 1.0 / l.sqrt()).collect();
        Ok(Ellipsoid::from_semi_axes(&semi, &eig.eigenvectors))
    }

    /// Build from semi-axes and their unit directions (columns of `dirs`, same order, any
    /// order overall): sorts descending, fixes signs, forms `Q = V diag(1/s^2) V^T`.
    fn from_semi_axes(semi: &[f64], dirs: &DMatrix<f64>) -> Ellipsoid {
        let m = semi.len();
        let mut order: Vec<usize> = (0..m).collect();
        order.sort_by(|&a, &b| semi[b].total_cmp(&semi[a]));
        let mut axes = DMatrix::<f64>::zeros(m, m);
        let mut semi_axes = DVector::<f64>::zeros(m);
        for (c, &i) in order.iter().enumerate() {
            let mut v = dirs.column(i).into_owned();
            let n = v.norm();
            if n > 0.0 {
                v /= n;
            }
            let big = v.amax();
            // First component within rounding of the largest magnitude decides the sign.
            if let Some(p) = v.iter().position(|x| x.abs() >= big * (1.0 - 1e-9))
                && v[p] < 0.0
            {
                v = -v;
            }
            axes.set_column(c, &v);
            semi_axes[c] = semi[i];
        }
        let mut matrix = DMatrix::<f64>::zeros(m, m);
        for c in 0..m {
            let v = axes.column(c);
            let q = 1.0 / (semi_axes[c] * semi_axes[c]);
            matrix += (v * v.transpose()) * q;
        }
        matrix = (&matrix + matrix.transpose()) * 0.5;
        let volume = unit_ball_volume(m) * semi_axes.iter().product::<f64>();
        Ellipsoid {
            matrix,
            semi_axes,
            axes,
            volume,
        }
    }

    /// Dimension m.
    pub fn dim(&self) -> usize {
        self.semi_axes.len()
    }

    /// `x^T Q x` (1 on the boundary, < 1 inside). `x` has m entries.
    pub fn quadratic(&self, x: &DVector<f64>) -> f64 {
        x.dot(&(&self.matrix * x))
    }

    /// True when `x^T Q x <= 1`.
    pub fn contains(&self, x: &DVector<f64>) -> bool {
        self.quadratic(x) <= 1.0
    }

    /// The boundary point `semi_axes[i] * axes[:, i]` at the end of the i-th principal
    /// semi-axis (0 = largest).
    ///
    /// # Panics
    /// If `i >= m`.
    pub fn boundary_point(&self, i: usize) -> DVector<f64> {
        self.axes.column(i) * self.semi_axes[i]
    }

    /// Largest over smallest semi-axis (>= 1; 1 for a ball): the isotropy ratio. For an arm's
    /// ellipsoids it is `cond(J_k W_k^{1/2})`; for the team's it is `cond(M)^{1/2}`.
    pub fn axis_ratio(&self) -> f64 {
        self.semi_axes.max() / self.semi_axes.min()
    }

    /// The level set `{x : x^T Q x <= level}`: semi-axes times `sqrt(level)`, `Q / level`,
    /// volume times `level^(m/2)`. `None` unless `level` is finite and > 0 (level 0 is a
    /// point, which this type cannot represent).
    pub fn scaled(&self, level: f64) -> Option<Ellipsoid> {
        if !(level > 0.0 && level.is_finite()) {
            return None;
        }
        let s = level.sqrt();
        let semi: Vec<f64> = self.semi_axes.iter().map(|a| a * s).collect();
        let e = Ellipsoid::from_semi_axes(&semi, &self.axes);
        e.is_finite().then_some(e)
    }

    fn is_finite(&self) -> bool {
        self.volume.is_finite()
            && self.volume > 0.0
            && self.matrix.iter().all(|x| x.is_finite())
            && self.semi_axes.iter().all(|x| x.is_finite() && *x > 0.0)
    }
}

/// Ellipsoids of one arm, (1)-(6), with `A_k = J_k W_k J_k^T`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmEllipsoids {
    /// Arm name.
    pub name: String,
    /// Joints `n_k` (>= m; `n_k > m` is a redundant arm, handled the same way).
    pub joints: usize,
    /// `W_s = sqrt(det A_k)` (4) = product of the manipulability semi-axes.
    pub measure_ws: f64,
    /// `cond(J_k W_k^{1/2}) = sigma_max / sigma_min` (exact 2-norm), = the axis ratio of both
    /// ellipsoids of this arm.
    pub condition: f64,
    /// Manipulability ellipsoid `xd^T A_k^-1 xd = 1` (1): `Q = A_k^-1`, semi-axes
    /// `sqrt(eig A_k)` (twist units per unit joint-velocity norm), volume `D W_s` (2).
    pub manipulability: Ellipsoid,
    /// Force ellipsoid `f^T A_k f = 1` (5): `Q = A_k`, semi-axes `1/sqrt(eig A_k)` (force-like
    /// units per unit power^1/2), volume `D / W_s` (6). Same axes as the manipulability
    /// ellipsoid, in reverse order.
    pub force: Ellipsoid,
    /// `P_k,max` as given (`None`: uncapped).
    pub power_cap: Option<f64>,
    /// `r_k >= 0`: the power of the bias `C_k` that no grasp wrench can cancel
    /// (`reduced.rs`; 0 for `n_k = m`), in power units.
    pub residual_power: f64,
    /// `P_k,max - r_k`: the cap on `f_k^T A_k f_k` (negative: this arm alone is infeasible).
    pub effective_cap: Option<f64>,
    /// `o_k = A_k^-1 J_k W_k C_k` (m, wrench units): `f_k = F_k + o_k`, so in grasp-wrench
    /// space the capped set is centred at `F_k = -o_k`.
    #[serde(serialize_with = "vector")]
    pub offset: DVector<f64>,
    /// The force ellipsoid scaled by the cap, `{f : f^T A_k f <= P_k,max - r_k}` (39):
    /// semi-axes `sqrt((P_k,max - r_k) / eig A_k)`, force-like units. `None` when uncapped or
    /// the effective cap is <= 0.
    pub force_at_cap: Option<Ellipsoid>,
}

/// Ellipsoids of the team, (8)-(20) and (28), with `M = sum_k A_k^-1`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TeamEllipsoids {
    /// Number of arms N.
    pub arms: usize,
    /// `W_m = det(M)^{-1/2}` (erratum: printed as `det(M)^{1/2}`); equals `W_s` for N = 1.
    pub measure_wm: f64,
    /// Multi-arm manipulability ellipsoid `xd^T M xd = 1` (8)-(12): `Q = M`, semi-axes
    /// `1/sqrt(eig M)`, volume `V_mm = D W_m`.
    pub manipulability: Ellipsoid,
    /// Multi-arm force ellipsoid `zeta^T M^-1 zeta = 1` (19): `Q = M^-1`, semi-axes
    /// `sqrt(eig M)` (force-like units per unit power^1/2), volume `V_mf = D / W_m =
    /// D sqrt(det M)` (20). By (28), the total equivalent forces the team produces at unit
    /// total power with the optimal distribution.
    pub force: Ellipsoid,
    /// `alpha = w_obj + sum_k o_k` (26), m: the total equivalent force the problem needs.
    #[serde(serialize_with = "vector")]
    pub alpha: DVector<f64>,
    /// `alpha^T M^-1 alpha` (29): the level of the team force ellipsoid through `alpha`.
    pub alpha_power: f64,
    /// `sum_k r_k`: the power nothing can remove.
    pub residual_power: f64,
    /// `alpha_power + residual_power`: the least total power without caps, which the
    /// `unconstrained` method attains (its `total_power`).
    pub min_total_power: f64,
    /// `sum_k (P_k,max - r_k)` when every arm has a cap, else `None`.
    pub total_cap: Option<f64>,
    /// `{zeta : zeta^T M^-1 zeta <= total_cap}`: contains the Minkowski sum of the arms'
    /// `force_at_cap` sets (an outer bound of the feasible `alpha`). `None` when some arm is
    /// uncapped or `total_cap <= 0`.
    pub force_at_total_cap: Option<Ellipsoid>,
}

impl TeamEllipsoids {
    /// The team force ellipsoid at total power `power` (28), `{zeta : zeta^T M^-1 zeta <=
    /// power}`: semi-axes `sqrt(power eig M)`. `None` unless `power` is finite and > 0.
    pub fn force_at_power(&self, power: f64) -> Option<Ellipsoid> {
        self.force.scaled(power)
    }

    /// `zeta^T M^-1 zeta` (28): the least total power `sum_k f_k^T A_k f_k` with which the team
    /// produces the total equivalent force `zeta` (m).
    pub fn min_power(&self, zeta: &DVector<f64>) -> f64 {
        self.force.quadratic(zeta)
    }
}

/// Every ellipsoid of a problem, built by [`ellipsoids`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EllipsoidReport {
    /// Task dimension m.
    pub m: usize,
    /// `D(m)` (3).
    pub unit_ball_volume: f64,
    /// The condition limit that was applied.
    pub max_condition: f64,
    /// One entry per arm, in input order.
    pub arms: Vec<ArmEllipsoids>,
    /// The team.
    pub team: TeamEllipsoids,
}

/// [`ellipsoids_with_limit`] with the default limit [`Settings::max_condition`] (1e6).
///
/// # Errors
/// See [`ellipsoids_with_limit`].
pub fn ellipsoids(problem: &Problem) -> Result<EllipsoidReport, EllipsoidError> {
    ellipsoids_with_limit(problem, Settings::default().max_condition)
}

/// Every ellipsoid of `problem`: per arm (1)-(6) and the power-scaled force ellipsoid at the
/// cap, and the team's (8)-(20), (28).
///
/// Arm k: the SVD `J_k W_k^{1/2} = U S V^T` gives `A_k = U S^2 U^T` (manipulability semi-axes
/// `S`, force `1/S`, axes `U`) without forming `A_k`, so small semi-axes keep their relative
/// accuracy. Team: `M = sum_k U_k S_k^-2 U_k^T`, then `SymmetricEigen`.
///
/// # Errors
/// - [`EllipsoidError::MaxCondition`] when `max_condition` is not finite and > 1.
/// - [`EllipsoidError::SingularArm`] for the first arm with `cond(J_k W_k^{1/2}) >
///   max_condition` (or singular `A_k`).
/// - [`EllipsoidError::SingularTeam`], [`EllipsoidError::NotFinite`]: numerical range
///   failures, only for extreme inputs.
pub fn ellipsoids_with_limit(
    problem: &Problem,
    max_condition: f64,
) -> Result<EllipsoidReport, EllipsoidError> {
    if !(max_condition > 1.0 && max_condition.is_finite()) {
        return Err(EllipsoidError::MaxCondition(max_condition));
    }
    let m = problem.m();
    let mut arms = Vec::with_capacity(problem.n_arms());
    let mut team_m = DMatrix::<f64>::zeros(m, m);
    let mut alpha = problem.object_wrench().clone();
    let mut residual_total = 0.0;
    let mut total_cap = Some(0.0);
    for (index, arm) in problem.arms().iter().enumerate() {
        let n = arm.joints();
        // B = J_k W_k^{1/2} (m x n), c = W_k^{1/2} C_k.
        let mut b = arm.jacobian.clone();
        let mut c = arm.bias.clone();
        for j in 0..n {
            let s = arm.weight_of(j).sqrt();
            b.column_mut(j).scale_mut(s);
            c[j] *= s;
        }
        let svd = SVD::new(b, true, true);
        let sigma: Vec<f64> = svd.singular_values.iter().copied().collect();
        let (u, v_t) = match (svd.u, svd.v_t) {
            (Some(u), Some(v_t)) => (u, v_t),
            _ => unreachable!("SVD computed with u and v"),
        };
        let s_max = sigma.iter().copied().fold(0.0, f64::max);
        let s_min = sigma.iter().copied().fold(f64::INFINITY, f64::min);
        let condition = if s_min > 0.0 {
            s_max / s_min
        } else {
            f64::INFINITY
        };
        if condition.is_nan() || condition > max_condition {
            return Err(EllipsoidError::SingularArm {
                arm: arm.name.clone(),
                index,
                condition: if condition.is_nan() {
                    f64::INFINITY
                } else {
                    condition
                },
                limit: max_condition,
            });
        }
        let not_finite = |what: &str| EllipsoidError::NotFinite {
            what: format!("arm `{}`: {what}", arm.name),
        };
        let manipulability = Ellipsoid::from_semi_axes(&sigma, &u);
        let inv: Vec<f64> = sigma.iter().map(|s| 1.0 / s).collect();
        let force = Ellipsoid::from_semi_axes(&inv, &u);
        if !manipulability.is_finite() || !force.is_finite() {
            return Err(not_finite("an ellipsoid"));
        }
        let measure_ws: f64 = sigma.iter().product();
        // Offset and residual (reduced.rs): o = A^-1 B c = U S^-1 V^T c, r = ||c||^2 - ||V^T c||^2.
        let vc = &v_t * &c;
        let mut scaled = vc.clone();
        for (i, s) in sigma.iter().enumerate() {
            scaled[i] /= s;
        }
        let offset = &u * scaled;
        let residual_power = (c.norm_squared() - vc.norm_squared()).max(0.0);
        if !measure_ws.is_finite()
            || !residual_power.is_finite()
            || offset.iter().any(|x| !x.is_finite())
        {
            return Err(not_finite("W_s, offset or residual power"));
        }
        for (i, s) in sigma.iter().enumerate() {
            let ui = u.column(i);
            team_m += (ui * ui.transpose()) / (s * s);
        }
        alpha += &offset;
        residual_total += residual_power;
        let effective_cap = arm.power_cap.map(|p| p - residual_power);
        total_cap = match (total_cap, effective_cap) {
            (Some(t), Some(e)) => Some(t + e),
            _ => None,
        };
        arms.push(ArmEllipsoids {
            name: arm.name.clone(),
            joints: n,
            measure_ws,
            condition,
            force_at_cap: effective_cap.and_then(|p| force.scaled(p)),
            manipulability,
            force,
            power_cap: arm.power_cap,
            residual_power,
            effective_cap,
            offset,
        });
    }
    team_m = (&team_m + team_m.transpose()) * 0.5;
    if team_m.iter().any(|x| !x.is_finite()) {
        return Err(EllipsoidError::NotFinite {
            what: "M = sum_k A_k^-1".into(),
        });
    }
    let eig = SymmetricEigen::new(team_m);
    let (smallest, largest) = (eig.eigenvalues.min(), eig.eigenvalues.max());
    if !(smallest > 0.0 && largest.is_finite()) {
        return Err(EllipsoidError::SingularTeam { smallest, largest });
    }
    let mu: Vec<f64> = eig.eigenvalues.iter().copied().collect();
    let manip_semi: Vec<f64> = mu.iter().map(|x| 1.0 / x.sqrt()).collect();
    let force_semi: Vec<f64> = mu.iter().map(|x| x.sqrt()).collect();
    let manipulability = Ellipsoid::from_semi_axes(&manip_semi, &eig.eigenvectors);
    let force = Ellipsoid::from_semi_axes(&force_semi, &eig.eigenvectors);
    if !manipulability.is_finite() || !force.is_finite() {
        return Err(EllipsoidError::NotFinite {
            what: "a team ellipsoid".into(),
        });
    }
    let measure_wm: f64 = manip_semi.iter().product();
    // alpha^T M^-1 alpha = sum_i (e_i . alpha)^2 / mu_i.
    let alpha_power: f64 = (0..m)
        .map(|i| {
            let p = eig.eigenvectors.column(i).dot(&alpha);
            p * p / mu[i]
        })
        .sum();
    if !measure_wm.is_finite() || !alpha_power.is_finite() {
        return Err(EllipsoidError::NotFinite {
            what: "W_m or alpha^T M^-1 alpha".into(),
        });
    }
    let force_at_total_cap = total_cap.and_then(|p| force.scaled(p));
    let team = TeamEllipsoids {
        arms: arms.len(),
        measure_wm,
        manipulability,
        force,
        alpha,
        alpha_power,
        residual_power: residual_total,
        min_total_power: alpha_power + residual_total,
        total_cap,
        force_at_total_cap,
    };
    Ok(EllipsoidReport {
        m,
        unit_ball_volume: unit_ball_volume(m),
        max_condition,
        arms,
        team,
    })
}

/// A plain-text table for people: one row per arm (joints, `W_s`, manipulability and force
/// volumes, largest/smallest semi-axes of each, condition number), then the team row (`W_m`,
/// `V_mm`, `V_mf`, semi-axes, axis ratio `cond(M)^{1/2}`), then `alpha`'s power and the caps.
pub fn render_table(report: &EllipsoidReport) -> String {
    let mut s = String::new();
    let e = |x: f64| format!("{x:.4e}");
    let name_w = report
        .arms
        .iter()
        .map(|a| a.name.len())
        .chain([4])
        .max()
        .unwrap_or(4);
    let _ = writeln!(
        s,
        "ellipsoids (1)-(20), m = {}, D(m) = {:.6}; W_m = det(M)^-1/2 (erratum)",
        report.m, report.unit_ball_volume
    );
    let _ = writeln!(
        s,
        "{:<name_w$}  {:>3}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}",
        "arm",
        "n",
        "W_s|W_m",
        "V_manip",
        "V_force",
        "manip max",
        "manip min",
        "force max",
        "force min",
        "cond"
    );
    let row = |s: &mut String,
               name: &str,
               n: usize,
               w: f64,
               me: &Ellipsoid,
               fe: &Ellipsoid,
               cond: f64| {
        let _ = writeln!(
            s,
            "{:<name_w$}  {:>3}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}  {:>10}",
            name,
            n,
            e(w),
            e(me.volume),
            e(fe.volume),
            e(me.semi_axes.max()),
            e(me.semi_axes.min()),
            e(fe.semi_axes.max()),
            e(fe.semi_axes.min()),
            e(cond)
        );
    };
    for a in &report.arms {
        row(
            &mut s,
            &a.name,
            a.joints,
            a.measure_ws,
            &a.manipulability,
            &a.force,
            a.condition,
        );
    }
    let t = &report.team;
    let joints = report.arms.iter().map(|a| a.joints).sum();
    row(
        &mut s,
        "team",
        joints,
        t.measure_wm,
        &t.manipulability,
        &t.force,
        t.manipulability.axis_ratio(),
    );
    let _ = writeln!(
        s,
        "manip semi-axes: twist per unit joint-speed norm; force semi-axes: force-like units per \
         unit power^1/2; team cond = cond(M)^1/2"
    );
    let _ = writeln!(
        s,
        "alpha^T M^-1 alpha = {} (28), residual power = {}, least total power = {}",
        e(t.alpha_power),
        e(t.residual_power),
        e(t.min_total_power)
    );
    let caps: Vec<String> = report
        .arms
        .iter()
        .filter_map(|a| {
            a.effective_cap.map(|c| {
                let vol = a
                    .force_at_cap
                    .as_ref()
                    .map_or("-".to_string(), |f| e(f.volume));
                format!(
                    "{}: cap {} effective {} volume {}",
                    a.name,
                    e(a.power_cap.unwrap_or(c)),
                    e(c),
                    vol
                )
            })
        })
        .collect();
    if !caps.is_empty() {
        let _ = writeln!(s, "force ellipsoids at the caps: {}", caps.join("; "));
    }
    if let Some(tc) = t.total_cap {
        let vol = t
            .force_at_total_cap
            .as_ref()
            .map_or("-".to_string(), |f| e(f.volume));
        let _ = writeln!(
            s,
            "team force ellipsoid at total cap {}: volume {} (outer bound of the feasible alpha)",
            e(tc),
            vol
        );
    }
    s
}

fn rows<S: Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
    let v: Vec<Vec<f64>> = m.row_iter().map(|r| r.iter().copied().collect()).collect();
    v.serialize(s)
}

fn columns<S: Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
    let v: Vec<Vec<f64>> = m
        .column_iter()
        .map(|c| c.iter().copied().collect())
        .collect();
    v.serialize(s)
}

fn vector<S: Serializer>(v: &DVector<f64>, s: S) -> Result<S::Ok, S::Error> {
    v.as_slice().serialize(s)
}
