//! The team's ellipsoids (8)-(20) and (28), with `M = sum_k A_k^-1`, and the whole report of a
//! problem: [`ellipsoids`], [`ellipsoids_with_limit`]. One arm's are in `arm.rs`.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use serde::Serialize;

use super::arm::arm_ellipsoids;
use super::form::{unit_ball_volume, vector};
use super::{ArmEllipsoids, Ellipsoid, EllipsoidError};
use crate::distributor::problem::Problem;
use crate::distributor::status::Settings;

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
        let (a, sigma, u) = arm_ellipsoids(index, arm, max_condition)?;
        // M += A_k^-1 = U_k S_k^-2 U_k^T.
        for (i, s) in sigma.iter().enumerate() {
            let ui = u.column(i);
            team_m += (ui * ui.transpose()) / (s * s);
        }
        alpha += &a.offset;
        residual_total += a.residual_power;
        total_cap = match (total_cap, a.effective_cap) {
            (Some(t), Some(e)) => Some(t + e),
            _ => None,
        };
        arms.push(a);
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
