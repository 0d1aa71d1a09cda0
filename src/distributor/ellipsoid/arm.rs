//! One arm's ellipsoids (1)-(6), with `A_k = J_k W_k J_k^T` (27), and its power-scaled force
//! ellipsoid at the cap: [`ArmEllipsoids`]. The team's are in `team.rs`.

use nalgebra::{DMatrix, DVector, SVD};
use serde::Serialize;

use super::form::vector;
use super::{Ellipsoid, EllipsoidError};
use crate::distributor::problem::Arm;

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

/// The per-arm part of `ellipsoids_with_limit` for `arm` (input index `index`): the SVD
/// `J_k W_k^{1/2} = U S V^T` gives the ellipsoids without forming `A_k = U S^2 U^T`, the
/// offset `o_k` and the residual power `r_k` (`reduced.rs`). Also returns the singular values
/// `S` (semi-axes of the manipulability ellipsoid, twist units) and `U` (m x m), from which the
/// caller adds `A_k^-1 = U S^-2 U^T` to `M`.
///
/// # Errors
/// [`EllipsoidError::SingularArm`] when `cond(J_k W_k^{1/2}) > max_condition` (or `A_k` is
/// singular), [`EllipsoidError::NotFinite`] when a result overflows.
pub(super) fn arm_ellipsoids(
    index: usize,
    arm: &Arm,
    max_condition: f64,
) -> Result<(ArmEllipsoids, Vec<f64>, DMatrix<f64>), EllipsoidError> {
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
    let effective_cap = arm.power_cap.map(|p| p - residual_power);
    let ellipsoids = ArmEllipsoids {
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
    };
    Ok((ellipsoids, sigma, u))
}
