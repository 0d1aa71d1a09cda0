//! The independent feasibility oracle [`cap_scale_socp`]: the smallest common cap scale
//! `s*` (THEORY.md, "Feasibility"; dimensionless) as its own SOCP, in the scaled variables
//! `g = f / sigma` of the `socp` formulation plus the scale variable `s = sqrt(s*)`.

use clarabel::solver::{
    SolverStatus,
    SupportedConeT::{NonnegativeConeT, SecondOrderConeT},
};
use nalgebra::{DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::assembly::{Form, Rows, Triplets, force_scale, push_balance_rows, push_chol_rows};
use crate::distributor::closed_form;
use crate::distributor::reduced::Reduced;
use crate::distributor::status::Settings;

/// The smallest common cap scale `s*` of THEORY.md ("Feasibility"), with its minimiser,
/// solved as an SOCP by Clarabel: an oracle independent of `balanced.rs`.
///
/// `s* = min t` subject to `sum_k f_k = alpha` (30) and `f_k^T A_k f_k + r_k <= t P_k,max`
/// for every capped arm, with `P_k,max = r.cap[k] + r.residual[k]` the cap as given (power
/// units). `s* <= 1` iff the capped problem (39) is feasible. Returns `(s*, f)` with `f` the
/// minimising `f_k` (m each, the reduced variables; not unique in general: arms whose load
/// ratio is below `s*` may share load differently), or `None` when no arm is capped, or when
/// Clarabel fails to converge.
///
/// Formulation (`t = s^2`, so `min s` is a linear objective with a plain SOC): variables
/// `x = [g_0; ...; g_{N-1}; s]` (N m + 1), `g = f / sigma` (`sigma` as in [`socp`]),
/// `q = e_s`, `P = 0`. Rows, in order:
/// 1. zero cone: `sum_k g_k = alpha / sigma` (m rows), then `g_k = 0` (m rows) for each
///    capped arm with `P_k,max = 0`;
/// 2. nonnegative cone, 1 row: `s >= 0`;
/// 3. per capped arm with `P_k,max > 0` (arm order), an SOC of dimension `m + 2`
///    (`m + 1` when `r_k = 0`): `(sqrt(P_k,max) s / sigma, L_k^T g_k, sqrt(r_k) / sigma)`,
///    i.e. `f_k^T A_k f_k + r_k <= s^2 P_k,max`.
///
/// Accuracy: `s*` to about Clarabel's tolerance (`max(settings.tolerance, 1e-9)`, relative);
/// `f` only to about its square root (interior-point iterates near a curved cone boundary,
/// see [`socp`]'s polish, which this function does not do): use `s*` as the oracle.
///
/// `s* = +inf` when no scale helps: an arm with `P_k,max = 0` but `r_k > 0`, or zero caps
/// that leave `alpha` unreachable (then `f` is the unconstrained distribution (36)).
///
/// [`socp`]: super::socp
pub fn cap_scale_socp<D: DimName>(r: &Reduced<D>, settings: &Settings) -> Option<(f64, Vec<OVector<f64, D>>)>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let n_arms = r.n_arms();
    if r.cap.iter().all(Option::is_none) {
        return None;
    }
    let sigma = force_scale(r);
    let c = sigma * sigma;
    let p_max: Vec<Option<f64>> = (0..n_arms)
        .map(|k| r.cap[k].map(|cap| (cap + r.residual[k]).max(0.0)))
        .collect();
    let zero_arms: Vec<usize> = (0..n_arms).filter(|&k| p_max[k] == Some(0.0)).collect();
    let s_col = n_arms * m;
    let mut rows = Rows::default();
    // 1. zero cone.
    push_balance_rows(&mut rows, r, sigma, &zero_arms);
    // 2. s >= 0.
    let row = rows.row(0.0);
    rows.entry(row, s_col, -1.0);
    rows.cones.push(NonnegativeConeT(1));
    // 3. cones.
    for k in 0..n_arms {
        let Some(p) = p_max[k] else { continue };
        if p <= 0.0 {
            continue;
        }
        let row = rows.row(0.0);
        rows.entry(row, s_col, -(p / c).sqrt());
        push_chol_rows(&mut rows, r, k, -1.0);
        let rho = r.residual[k] / c;
        if rho > 0.0 {
            rows.row(rho.sqrt());
            rows.cones.push(SecondOrderConeT(m + 2));
        } else {
            rows.cones.push(SecondOrderConeT(m + 1));
        }
    }
    let mut q = vec![0.0; s_col + 1];
    q[s_col] = 1.0;
    let form = Form {
        n_arms,
        n: s_col + 1,
        p: Triplets::default(),
        q,
        rows,
        soc_row: Vec::new(),
        torque_row: Vec::new(),
    };
    let out = form.solve(settings).ok()?;
    let hopeless = zero_arms.iter().any(|&k| r.residual[k] > 0.0);
    match out.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let f = form.forces::<D>(&out.x, sigma)?;
            let s = out.x[s_col];
            if !s.is_finite() {
                return None;
            }
            let s_star = if hopeless {
                f64::INFINITY
            } else {
                s.max(0.0) * s.max(0.0)
            };
            Some((s_star, f))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            let u = closed_form::unconstrained(r);
            let f = if u.f.len() == n_arms {
                u.f
            } else {
                vec![OVector::<f64, D>::zeros(); n_arms]
            };
            Some((f64::INFINITY, f))
        }
        _ => None,
    }
}
