//! The entry points of the balanced problem ([`balanced`], `cap_scale_with`, and `solve_with`
//! for `dual` and `cap_scale.rs`) and its full answer [`Balanced`]: the treatment of zero
//! caps and of an infinite `s*` (module docs of `balanced.rs`, "Edge cases") around the
//! recursion of `team.rs`.

use nalgebra::{DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::team::Ctx;
use crate::distributor::closed_form;
use crate::distributor::dual::Phi;
use crate::distributor::reduced::Reduced;
use crate::distributor::solution::ReducedSolution;
use crate::distributor::status::{Settings, Status};

/// Relative size below which a residual `r_k` is round-off (see `solve_with`).
const RESIDUAL_NOISE: f64 = 1e-9;

/// The full answer of the balanced problem (used by `balanced`, `cap_scale` and `dual`).
pub(crate) struct Balanced<D: DimName>
where
    DefaultAllocator: Allocator<D>,
{
    /// `s*`, dimensionless; `f64::INFINITY` when no scale of the caps suffices.
    pub scale: f64,
    /// The lexicographic min-max distribution (N vectors of length m).
    pub f: Vec<OVector<f64, D>>,
    /// Dual multipliers `mu_k >= 0` (N, 1 / power), `sum_k mu_k p_k = 1`.
    pub mu: Vec<f64>,
    /// `nu` in the normalisation `2 mu_k A_k f_k + nu = 0` (m).
    pub nu: OVector<f64, D>,
    /// `phi(mu) = alpha^T M(mu)^-1 alpha` at the returned `mu` (0 in regime (b)).
    pub phi: f64,
    /// Certified lower bound on `s*`: `g(mu)` at the returned `mu` (`scale` is the upper bound
    /// `max_k P_k / p_k` of the returned `f`; they agree to the tolerance when converged).
    pub lower: f64,
    /// Newton steps, over every nested level.
    pub iterations: usize,
    /// False when a Newton solve hit the iteration limit or stalled above the tolerance.
    pub converged: bool,
    /// Remarks (regime (b) pins, zero caps, infinite `s*`).
    pub notes: Vec<String>,
}

/// Solve the balanced problem with the evaluator `ev` (N arms); `l0`: the unconstrained
/// loads `f_k^T A_k f_k` of (36), if known (N). `None` when no arm is capped.
pub(crate) fn solve_with<D: DimName>(
    r: &Reduced<D>,
    settings: &Settings,
    ev: &mut Phi<D>,
    l0: Option<&[f64]>,
) -> Option<Balanced<D>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms();
    if r.cap.iter().all(Option::is_none) {
        return None;
    }
    // P_k,max = c_k + r_k (reduced.rs).
    let pmax: Vec<f64> = (0..n).map(|k| r.cap[k].map_or(0.0, |c| (c + r.residual[k]).max(0.0))).collect();
    let zero_cap = |k: usize| r.cap[k].is_some() && pmax[k] <= 0.0;
    // A residual at round-off level (relative to the arm's bias power C^T W C = r + o^T A o)
    // counts as zero: it is what n_k = m arms produce instead of an exact 0.
    let real_residual = |k: usize| {
        r.residual[k] > RESIDUAL_NOISE * (r.residual[k] + r.load(k, &r.offset[k]))
    };
    let team: Vec<usize> = (0..n).filter(|&k| !zero_cap(k)).collect();
    let (impossible, zeros): (Vec<usize>, Vec<usize>) = if team.len() < n {
        (0..n).filter(|&k| zero_cap(k)).partition(|&k| real_residual(k))
    } else {
        (Vec::new(), Vec::new())
    };
    let out = Balanced {
        scale: 0.0,
        f: vec![OVector::<f64, D>::zeros(); n],
        mu: vec![0.0; n],
        nu: OVector::<f64, D>::zeros(),
        phi: 0.0,
        lower: 0.0,
        iterations: 0,
        converged: true,
        notes: Vec::new(),
    };
    let mut ctx = Ctx { r, settings, ev, pmax: &pmax, l0, out };
    let s = ctx.team(&team);
    let mut out = ctx.out;
    out.scale = if s.is_finite() { s } else { f64::INFINITY };
    if !zeros.is_empty() {
        out.notes.push(format!("arms [{}] have a zero cap: they carry f_k = 0 (their mu is unbounded, reported 0)", r.arm_list(&zeros)));
    }
    if !impossible.is_empty() {
        out.scale = f64::INFINITY;
        let impossible = r.arm_list(&impossible);
        out.notes.push(format!(
            "arms [{impossible}] have a zero cap but uncancellable bias power r_k > 0: no cap scale \
             suffices (s* infinite); they carry f_k = 0, the other arms are balanced"
        ));
    }
    if !s.is_finite() {
        out.f = closed_form::unconstrained(r).f;
        if out.f.len() != n {
            out.f = vec![OVector::<f64, D>::zeros(); n];
        }
        out.notes.push("only zero-cap arms could carry the object: no cap scale suffices; returned (36)".into());
    }
    Some(out)
}

/// The balanced distribution: minimiser of the largest load ratio `P_k / P_k,max` (module doc).
///
/// Status `optimal` with `f` (N x m), `cap_scale_needed = s*`, `cap_multipliers = mu` (N,
/// 1 / power units, `sum mu_k P_k,max = 1`), `equality_multiplier = nu` in the normalisation
/// `2 mu_k A_k f_k + nu = 0`, `iterations` = Newton steps; `iteration_limit` if Newton did not
/// converge (then `s*` is the conservative upper bound); `infeasible` with `s* = None` when no
/// scale suffices. Without capped arms: the unconstrained optimum (36) and a note.
pub fn balanced<D: DimName>(r: &Reduced<D>, settings: &Settings) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    balanced_with(r, settings, &mut Phi::new(r.n_arms()))
}

/// [`balanced`] with the evaluator `ev` (grown to N arms if needed, then reused). Same
/// result as [`balanced`].
pub(crate) fn balanced_with<D: DimName>(r: &Reduced<D>, settings: &Settings, ev: &mut Phi<D>) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    ev.ensure(r.n_arms());
    let Some(b) = solve_with(r, settings, ev, None) else {
        let mut s = closed_form::unconstrained(r);
        s.notes.push("no arm is capped: the balanced distribution is the unconstrained optimum (36)".into());
        return s;
    };
    let mut s = ReducedSolution::optimal(b.f);
    s.status = if !b.scale.is_finite() {
        Status::Infeasible
    } else if b.converged {
        Status::Optimal
    } else {
        Status::IterationLimit
    };
    s.cap_multipliers = b.mu;
    s.equality_multiplier = Some(b.nu);
    s.iterations = b.iterations;
    s.cap_scale_needed = b.scale.is_finite().then_some(b.scale);
    s.notes = b.notes;
    s
}

/// `s*`, the smallest common scale of the caps that makes (39) feasible (dimensionless;
/// `> 1`: infeasible), with the evaluator `ev` (grown to N arms if needed, then reused).
/// `None` when no arm is capped or when no scale suffices.
pub(crate) fn cap_scale_with<D: DimName>(r: &Reduced<D>, settings: &Settings, ev: &mut Phi<D>) -> Option<f64>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    use crate::distributor::cap_scale::{Scale, scale};
    // The m-dimensional certificate (`cap_scale.rs`, every kind of team): the same s* to the
    // tolerance, linear in N. The N-dimensional balanced Newton only when it fails, and only
    // up to `DENSE_MAX_ARMS` arms (its memory and time grow as N^2 and N^3).
    match scale(r, settings) {
        Scale::NoCaps | Scale::Infinite => None,
        Scale::Finite(c) => Some(c.upper),
        Scale::Failed if r.n_arms() <= crate::distributor::limits::DENSE_MAX_ARMS => {
            ev.ensure(r.n_arms());
            solve_with(r, settings, ev, None).and_then(|b| b.scale.is_finite().then_some(b.scale))
        }
        Scale::Failed => None,
    }
}
