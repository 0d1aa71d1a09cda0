//! [`dual`]: the policies around the Newton iteration (module docs of `dual.rs`,
//! "Policies"): the unconstrained fast path, the feasibility certificate of `balanced.rs` (or
//! of `cap_scale.rs`), zero caps, and the fallbacks to the balanced distribution.

use nalgebra::{DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::newton::{Outcome, newton};
use super::phi::Phi;
use crate::distributor::reduced::Reduced;
use crate::distributor::solution::{BALANCED_FALLBACK_NOTE, ReducedSolution};
use crate::distributor::status::{Settings, Status};
use crate::distributor::{balanced, cap_scale, closed_form};

/// The infeasible answer: the balanced distribution `f` that the feasibility test computed
/// (the dispatcher's infeasible policy, without solving the balanced problem a second time).
fn infeasible<D: DimName>(mut out: ReducedSolution<D>, f: Vec<OVector<f64, D>>) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D>,
{
    out.cap_multipliers = vec![0.0; f.len()];
    out.f = f;
    out.notes.push(BALANCED_FALLBACK_NOTE.into());
    out
}

/// Exact power-capped optimum of (39) by Newton on the concave dual (module doc), with the
/// evaluator `ev` (grown to N arms if needed, then reused: the `Distributor` keeps one across
/// solves).
///
/// Writes status `optimal` with `f` (N vectors of length m, equivalent Cartesian forces),
/// `cap_multipliers = lambda` (N, dimensionless, 0 for uncapped and slack arms),
/// `equality_multiplier = -2 z` (m), `iterations` = Newton steps and `cap_scale_needed = s*`;
/// `infeasible` with `s*` (`None` when no scale suffices) and the balanced distribution as
/// `f` (the least-overloaded one, computed by the feasibility test; `cap_multipliers` zero)
/// when the caps cannot be met; `iteration_limit` with the last iterate.
///
/// Written into `out` (every field): the fast path (the closed form meets every cap, the
/// common case of a control loop) reuses `out`'s buffers and allocates nothing once `out` has
/// held N arms; the capped path builds a new answer.
pub(crate) fn dual_into<D: DimName>(r: &Reduced<D>, settings: &Settings, ev: &mut Phi<D>, out: &mut ReducedSolution<D>)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    // Fast path: lambda = 0, the closed form (36), when it already meets every cap.
    closed_form::unconstrained_into(r, out);
    if out.status != Status::Optimal {
        return;
    }
    let tol = settings.tolerance;
    if (0..r.n_arms()).all(|k| r.cap[k].is_none_or(|c| meets(unconstrained_load(r, out, k), c, tol))) {
        return;
    }
    let unconstrained = std::mem::replace(out, ReducedSolution::optimal(Vec::new()));
    *out = capped(r, settings, ev, unconstrained);
}

/// Arm k's unconstrained load `L0_k = f_k^T A_k f_k = f_k . z0`, since `A_k f_k = z0 = -nu / 2`
/// (36), of the closed form `u`.
fn unconstrained_load<D: DimName>(r: &Reduced<D>, u: &ReducedSolution<D>, k: usize) -> f64
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    match &u.equality_multiplier {
        Some(nu) => -0.5 * u.f[k].dot(nu),
        None => r.load(k, &u.f[k]),
    }
}

/// Whether the load `l0` meets the effective cap `c` (relative tolerance `tol`; a cap <= 0
/// admits no load).
fn meets(l0: f64, c: f64, tol: f64) -> bool {
    l0 <= if c > 0.0 { c * (1.0 + tol) } else { 0.0 }
}

/// The capped path of [`dual_into`] (some cap is exceeded by the closed form `unconstrained`).
fn capped<D: DimName>(r: &Reduced<D>, settings: &Settings, ev: &mut Phi<D>, unconstrained: ReducedSolution<D>) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms();
    let tol = settings.tolerance;
    let l0: Vec<f64> = (0..n).map(|k| unconstrained_load(r, &unconstrained, k)).collect();
    // Feasibility first: s* and its certificate (THEORY.md "Feasibility"). When the
    // m-dimensional certificate of `cap_scale.rs` proves s* < 1 - 200 tol, the problem is
    // feasible and not degenerate, and the balanced solve (whose distribution only the
    // infeasible and degenerate answers use) is skipped: the same decisions, s* to the
    // tolerance. Otherwise the full balanced solve (balanced.rs).
    ev.ensure(n);
    let mut out = ReducedSolution::optimal(Vec::new());
    out.status = Status::Infeasible;
    let fast = cap_scale::certified(r, settings).filter(|c| c.upper < 1.0 - 200.0 * tol);
    let (scale, mut bal) = match fast {
        Some(c) => (c.upper, None),
        None => {
            let Some(bal) = balanced::solve_with(r, settings, ev, Some(&l0)) else { return unconstrained };
            if !bal.scale.is_finite() {
                out.notes.push(
                    "infeasible for every cap scale: an arm with zero cap has uncancellable bias power, \
                     or the zero-cap arms would have to carry the object"
                        .into(),
                );
                return infeasible(out, bal.f);
            }
            out.cap_scale_needed = Some(bal.scale);
            // Infeasible when the certified lower bound g(mu) <= s* exceeds 1: mu is the
            // certificate.
            if bal.lower > 1.0 + tol {
                let mu_c: f64 = (0..n).map(|k| bal.mu[k] * r.cap[k].unwrap_or(0.0)).sum();
                out.notes.push(format!(
                    "infeasible: s* = {:.9} > 1. Certificate mu = {:?} (mu >= 0, the balanced dual \
                     multipliers): alpha^T M(mu)^-1 alpha = {:.6e} > sum_k mu_k c_k = {:.6e}, so the dual \
                     d(t mu - 1) grows without bound as t -> infinity",
                    bal.scale, bal.mu, bal.phi, mu_c
                ));
                return infeasible(out, bal.f);
            }
            (bal.scale, Some(bal))
        }
    };
    out.cap_scale_needed = Some(scale);
    // Zero effective caps pin f_k = 0 (lambda_k -> infinity); the other arms form the dual.
    let pmax = |k: usize| r.cap[k].map_or(0.0, |c| c + r.residual[k]);
    let is_pinned = |k: usize| r.cap[k].is_some_and(|c| c <= tol * pmax(k));
    let arms: Vec<usize> = (0..n).filter(|&k| !is_pinned(k)).collect();
    let any_pinned = arms.len() < n;
    let cap: Vec<Option<f64>> = arms.iter().map(|&k| r.cap[k]).collect();
    // Warm start: lambda_k = sqrt(L0_k / c_k) - 1 would meet cap k if z stayed at z0
    // (P_k = L0_k / (1 + lambda_k)^2); z grows as the capped arms shed load, so this errs low.
    let mut lambda = vec![0.0; arms.len()];
    if !any_pinned {
        for (i, &k) in arms.iter().enumerate() {
            if let Some(c) = r.cap[k] {
                lambda[i] = ((l0[k] / c).sqrt() - 1.0).max(0.0);
            }
        }
    }
    let (outcome, iterations, res) = if arms.is_empty() {
        (Outcome::Failed, 0, f64::INFINITY)
    } else {
        newton(r, &arms, &cap, &mut lambda, ev, settings)
    };
    out.iterations = iterations;
    // (Only with the balanced solve: the fast path above implies s* < 1 - 200 tol and no
    // zero caps, so neither fallback below can apply to it.)
    let degenerate = scale >= 1.0 - 100.0 * tol;
    if let Some(bal) = bal.take_if(|_| outcome != Outcome::Converged && degenerate) {
        // The feasible set is (numerically) the single point of the balanced distribution.
        out.status = if bal.converged { Status::Optimal } else { Status::IterationLimit };
        out.f = bal.f;
        out.cap_multipliers = vec![0.0; n];
        out.notes.push(format!(
            "s* = {:.12} is within tolerance of 1: the feasible set is numerically one point, \
             returned the balanced distribution (Newton on the dual: {outcome:?})",
            bal.scale
        ));
        return out;
    }
    if let Some(bal) = bal.take_if(|_| outcome == Outcome::Failed && arms.is_empty()) {
        out.status = Status::IterationLimit;
        out.f = bal.f;
        out.cap_multipliers = vec![0.0; n];
        out.notes.push("every arm has a zero cap; returned the balanced distribution".into());
        return out;
    }
    out.status = match outcome {
        Outcome::Converged => Status::Optimal,
        Outcome::Stalled if res <= 1e3 * tol => Status::Optimal,
        _ => Status::IterationLimit,
    };
    if out.status != Status::Optimal || outcome != Outcome::Converged {
        out.notes.push(format!("dual Newton ended {outcome:?} with KKT residual {res:.3e}"));
    }
    out.f = vec![OVector::<f64, D>::zeros(); n];
    out.cap_multipliers = vec![0.0; n];
    for (i, &k) in arms.iter().enumerate() {
        out.f[k] = ev.f[i].clone(); // f_k = A_k^-1 z / (1 + lambda_k)
        out.cap_multipliers[k] = lambda[i];
    }
    out.equality_multiplier = Some(&ev.z * -2.0); // nu = -2 z
    if any_pinned {
        let pinned: Vec<usize> = (0..n).filter(|&k| is_pinned(k)).collect();
        let pinned = r.arm_list(&pinned);
        out.notes.push(format!(
            "arms [{pinned}] have a zero effective cap: they carry f_k = 0 and their multiplier \
             is unbounded (reported as 0); stationarity holds among the other arms"
        ));
    }
    out
}
