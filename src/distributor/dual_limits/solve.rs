//! [`dual_limited`]: the policies of `dual_limits.rs` (module docs, "Algorithm"): the warm
//! start from the previous answers, then the cold route (the cap-only dual, the previous and
//! the heuristic active sets, the interior point, the canonical final Newton), and the
//! torque-scale answer when the limits cannot hold.

// Index loops over arms are the clearest form for the block-structured algebra here.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::data::{Limited, Point, zero_torque_multipliers};
use super::ipm::{Mode, ipm};
use super::kkt::{ActiveSet, KktWork, Tolerances, active_set_loop, clamp_multipliers};
use super::newton::{NewtonEnd, newton};
use crate::distributor::dual::{self, Phi};
use crate::distributor::problem::Problem;
use crate::distributor::reduced::Reduced;
use crate::distributor::solution::ReducedSolution;
use crate::distributor::status::{Settings, Status};
use crate::distributor::{closed_form, conic};

/// What a [`crate::distributor::Distributor`] keeps between solves: the active set of the
/// last torque-limited `dual` answer with the shape it belongs to (N and every `n_k`), and
/// the scratch space of the solve, sized by the first solve of a shape and reused (the
/// active-set path allocates nothing after that; module docs of `dual_limits.rs`).
#[derive(Debug, Clone)]
pub(crate) struct Warm<D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    stored: Stored<D>,
    work: Work<D>,
}

impl<D: DimName> Default for Warm<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    fn default() -> Self {
        Warm { stored: Stored::default(), work: Work::new() }
    }
}

/// The stored active set and its shape, and the last answer's point (scaled, with the
/// scales `phi`, `pi` it is expressed in) for the warm Newton start.
#[derive(Debug, Clone)]
struct Stored<D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    joints: Vec<usize>,
    limited: Vec<bool>,
    /// `set` holds the last answer's active set.
    has: bool,
    set: ActiveSet,
    /// `point` holds the last answer's point (only after an active-set answer, not after
    /// the fast path).
    has_point: bool,
    point: Point<D>,
    phi: f64,
    pi: f64,
    /// The last answer's forces (crate units), the scale reference of the next warm solve.
    f: Vec<OVector<f64, D>>,
    /// `prev` holds the answer before `point`, on the same active set and shape (with its
    /// scales): the warm start extrapolates linearly from the two.
    has_prev: bool,
    prev: Point<D>,
    prev_phi: f64,
    prev_pi: f64,
}

impl<D: DimName> Default for Stored<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    fn default() -> Self {
        Stored {
            joints: Vec::new(),
            limited: Vec::new(),
            has: false,
            set: ActiveSet::default(),
            has_point: false,
            point: Point::empty(),
            phi: 1.0,
            pi: 1.0,
            f: Vec::new(),
            has_prev: false,
            prev: Point::empty(),
            prev_phi: 1.0,
            prev_pi: 1.0,
        }
    }
}

impl<D: DimName> Stored<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    fn matches(&self, problem: &Problem) -> bool {
        self.has
            && self.joints.len() == problem.n_arms()
            && problem.arms().iter().zip(&self.joints).all(|(a, n)| a.joints() == *n)
            && problem.arms().iter().zip(&self.limited).all(|(a, l)| a.torque_limit.is_some() == *l)
    }

    /// Keep `set` (and no point: the next solve starts cold from the cap-only optimum).
    fn store(&mut self, problem: &Problem, set: &ActiveSet) {
        self.joints.clear();
        self.joints.extend(problem.arms().iter().map(|a| a.joints()));
        self.limited.clear();
        self.limited.extend(problem.arms().iter().map(|a| a.torque_limit.is_some()));
        self.set.assign(set);
        self.has = true;
        self.has_point = false;
        self.has_prev = false;
    }

    /// Keep `set` and the accepted point `p` of `lp`'s scales (the warm start of the next
    /// solve of this shape).
    fn store_point(&mut self, problem: &Problem, set: &ActiveSet, lp: &Limited<D>, p: &Point<D>) {
        // The point this one follows, when it belongs to the same set (and shape).
        let same = self.has_point && self.matches(problem) && self.set == *set;
        if same {
            std::mem::swap(&mut self.prev, &mut self.point);
            self.prev_phi = self.phi;
            self.prev_pi = self.pi;
        }
        self.store(problem, set);
        self.has_prev = same;
        self.point.assign(p);
        self.phi = lp.phi;
        self.pi = lp.pi;
        p.forces_into(lp, &mut self.f);
        self.has_point = true;
    }

    /// A stored point whose set holds at least one constraint: the warm start applies
    /// (module docs, "Warm start"); after the fast path the cold route is as fast.
    fn warm_start(&self, problem: &Problem) -> bool {
        self.has_point
            && self.matches(problem)
            && (self.set.rows.iter().any(|r| !r.is_empty()) || self.set.cap.iter().any(|c| *c))
    }
}

/// The buffers of one solve.
#[derive(Debug, Clone)]
struct Work<D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// The cap-only optimum (`dual.rs`; without caps the closed form (36)).
    base: ReducedSolution<D>,
    lp: Limited<D>,
    /// The canonical start (the cap-only optimum), the current point, the canonical re-solve.
    p0: Point<D>,
    p: Point<D>,
    pc: Point<D>,
    set: ActiveSet,
    kkt: KktWork<D>,
}

impl<D: DimName> Work<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    fn new() -> Self {
        Work {
            base: ReducedSolution::optimal(Vec::new()),
            lp: Limited::empty(),
            p0: Point::empty(),
            p: Point::empty(),
            pc: Point::empty(),
            set: ActiveSet::default(),
            kkt: KktWork::default(),
        }
    }
}

/// Stopping tolerance of the interior point (scaled units): it only identifies the active
/// set, which the Newton polish then solves exactly; tighter gains nothing (its systems reach
/// their round-off floor near 1e-9).
const IPM_EPS: f64 = 1e-8;

/// The largest `|tau_k,j| / t_k,j` over limited joints with `tau_k = C_k + J_k^T (f_k - o_k)`
/// (21) at the crate's forces `f` (zero for pinned arms, so their `tau_k = d_k` counts too),
/// from the raw problem: the fast path's test needs no scaled problem.
fn raw_torque_ratio<D: DimName>(problem: &Problem, r: &Reduced<D>, f: &[OVector<f64, D>]) -> f64
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let mut s: f64 = 0.0;
    for ((arm, fk), o) in problem.arms().iter().zip(f).zip(&r.offset) {
        let Some(lim) = &arm.torque_limit else { continue };
        // (Slices, not nalgebra's strided iterators: the same operations, a third of the instructions.)
        let (fk, o) = (fk.as_slice(), o.as_slice());
        for (col, (b, t)) in arm.jacobian.as_slice().chunks_exact(m).zip(arm.bias.as_slice().iter().zip(lim.as_slice())) {
            let tau: f64 = b + col.iter().zip(fk.iter().zip(o)).map(|(j, (x, y))| j * (x - y)).sum::<f64>();
            s = s.max(tau.abs() / t);
        }
    }
    s
}

/// `dst = src` for the fields a solver sets, reusing `dst`'s buffers (the torque
/// multipliers are left to the caller).
fn copy_solution<D: DimName>(dst: &mut ReducedSolution<D>, src: &ReducedSolution<D>)
where
    DefaultAllocator: Allocator<D>,
{
    dst.status = src.status;
    dst.f.clone_from(&src.f);
    dst.cap_multipliers.clone_from(&src.cap_multipliers);
    dst.equality_multiplier.clone_from(&src.equality_multiplier);
    dst.iterations = src.iterations;
    dst.cap_scale_needed = src.cap_scale_needed;
    dst.torque_scale_needed = src.torque_scale_needed;
    dst.notes.clone_from(&src.notes);
}

/// The exact minimum-power distribution under power caps (39) and torque limits
/// (THEORY.md "Torque limits and caps together") for a problem with torque limits, into
/// `sol`; `warm` holds the scratch space and supplies and receives the active set and the
/// answers of consecutive solves (`use_warm` false: cold, what is stored is ignored).
///
/// Writes `optimal` with `f`, `cap_multipliers`, `equality_multiplier`,
/// `torque_multipliers` (signed, per arm and joint) and `iterations` (Newton steps of the
/// cap-only dual plus Newton and interior-point steps here); `infeasible` with the cap-only
/// answer's balanced distribution when the caps alone are infeasible, or with
/// `torque_scale_needed` and the distribution that minimises the largest `|tau| / limit`
/// under the caps when the limits are the cause; `iteration_limit` otherwise. A warm answer
/// carries no `cap_scale_needed` (the cap-only dual that computes it did not run; `run`
/// computes s* when `report_cap_scale` asks). Allocates nothing on the active-set path once
/// `warm` and `sol` have held a problem of this shape (the cap-only dual of a capped problem
/// allocates on its own; the interior point and the infeasible answer allocate).
pub(crate) fn dual_limited<D: DimName>(
    problem: &Problem,
    r: &Reduced<D>,
    settings: &Settings,
    ev: &mut Phi<D>,
    warm: &mut Warm<D>,
    use_warm: bool,
    sol: &mut ReducedSolution<D>,
) where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms();
    let Warm { stored, work } = warm;
    let Work { base, lp, p0, p, pc, set, kkt } = work;
    let tol = Tolerances::from(settings.tolerance);
    // Warm start: Newton on the previous set from the previous answer (module docs).
    if use_warm
        && stored.warm_start(problem)
        && let Some(iterations) = warm_solve(problem, r, settings, stored, lp, p, pc, set, kkt, tol)
    {
        stored.store_point(problem, set, lp, p);
        finish(lp, p, problem, iterations, None, &[], sol);
        return;
    }
    if problem.has_caps() {
        dual::dual_into(r, settings, ev, base);
    } else {
        // What `dual_into` writes without caps, written in place.
        closed_form::unconstrained_into(r, base);
    }
    if base.status != Status::Optimal || base.f.len() != n {
        if base.status == Status::Infeasible {
            base.notes.push(
                "caps are infeasible by themselves, even without torque limits; the balanced \
                 distribution ignores torque limits"
                    .into(),
            );
        } else {
            base.notes.push("the cap-only dual did not converge; torque limits not enforced".into());
        }
        copy_solution(sol, base);
        sol.torque_multipliers = None;
        return;
    }
    // Fast path: the cap-only optimum already meets every limit (tested on the raw data).
    if raw_torque_ratio(problem, r, &base.f) <= 1.0 + tol.feas {
        copy_solution(sol, base);
        zero_torque_multipliers(problem, &mut sol.torque_multipliers);
        set.clear(n);
        stored.store(problem, set);
        return;
    }
    lp.rebuild(problem, r, &base.f, settings.tolerance);
    p0.set_from_forces(lp, &base.f, base.equality_multiplier.as_ref(), &base.cap_multipliers);
    // Room for every row in every list, once per shape: set changes never allocate.
    kkt.reserve(lp);
    set.reserve(lp);
    stored.set.reserve(lp);
    let mut iterations = base.iterations;
    let max_passes = 8;
    // Whether an accepted set (in `set`, its point in `p`) was found, and whether that point
    // is canonical (Newton on the accepted set from `p0`, the first set tried from `p0`).
    let mut found: Option<bool> = None;
    let mut notes = Vec::new();
    if lp.pinned_torque_ratio() <= 1.0 + tol.feas {
        // 1. The previous step's active set.
        if use_warm && stored.matches(problem) {
            set.assign(&stored.set);
            p.assign(p0);
            if let Some((s, passes)) = active_set_loop(lp, set, p, tol, max_passes, kkt) {
                iterations += s;
                found = Some(passes == 1);
            }
        }
        // 2. Cold: the limits the cap-only optimum violates and its held caps.
        if found.is_none() {
            set.clear(n);
            for k in 0..n {
                if lp.pinned[k] {
                    continue;
                }
                for (i, row) in lp.rows[k].iter().enumerate() {
                    if Limited::row_value(row, &p0.x[k]) > tol.feas {
                        set.rows[k].push(i);
                    }
                }
                set.cap[k] = lp.cap[k].is_some() && base.cap_multipliers[k] > 0.0;
            }
            p.assign(p0);
            if let Some((s, passes)) = active_set_loop(lp, set, p, tol, max_passes, kkt) {
                iterations += s;
                found = Some(passes == 1);
            }
        }
        // 3. The interior point identifies the active set; Newton polishes it.
        if found.is_none() {
            let out = ipm(lp, p0, Mode::Power, IPM_EPS, 100);
            iterations += out.iterations;
            if out.converged {
                set.assign(&ActiveSet::from_indicator(lp, &out.point));
                p.assign(&out.point);
                match active_set_loop(lp, set, p, tol, max_passes, kkt) {
                    Some((s, _)) => {
                        iterations += s;
                        found = Some(false);
                    }
                    None => {
                        notes.push(format!(
                            "interior point converged in {} iterations but the active-set polish \
                             failed (degenerate active set); returned the interior-point answer",
                            out.iterations
                        ));
                        finish(lp, &out.point, problem, iterations, base.cap_scale_needed, &base.notes, sol);
                        sol.notes.extend(notes);
                        return;
                    }
                }
            }
        }
    }
    let Some(canonical) = found else {
        infeasible_or_failed(lp, r, settings, p0, problem, iterations, base, tol, sol);
        return;
    };
    // Canonical final point: Newton on the accepted set from the cap-only optimum, so the
    // answer depends only on the problem and the set (warm == cold, bit for bit).
    if !canonical {
        pc.assign(p0);
        let (end, s) = newton(lp, set, pc, tol.kkt, 30, kkt.steps_mut());
        iterations += s;
        if end == NewtonEnd::Converged && kkt.verifies(lp, set, pc, tol) {
            clamp_multipliers(pc);
            std::mem::swap(p, pc);
        }
    }
    stored.store_point(problem, set, lp, p);
    finish(lp, p, problem, iterations, base.cap_scale_needed, &base.notes, sol);
    sol.notes.extend(notes);
}

/// Most active-set passes of a warm solve before it gives up and the cold route runs.
const WARM_PASSES: usize = 3;

/// The warm solve (module docs, "Warm start"): the problem scaled by the previous answer's
/// forces, the previous answer's point rescaled to it, then the active-set loop from the
/// previous set. Returns the Newton steps taken when a set verified (its point in `p`, the
/// set in `set`); `None` sends the solve down the cold route (pinned arms, which the
/// cap-only dual reports on, included).
#[allow(clippy::too_many_arguments)]
fn warm_solve<D: DimName>(
    problem: &Problem,
    r: &Reduced<D>,
    settings: &Settings,
    stored: &Stored<D>,
    lp: &mut Limited<D>,
    p: &mut Point<D>,
    scratch: &mut Point<D>,
    set: &mut ActiveSet,
    kkt: &mut KktWork<D>,
    tol: Tolerances,
) -> Option<usize>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    lp.rebuild(problem, r, &stored.f, settings.tolerance);
    if lp.pinned.iter().any(|x| *x) {
        return None;
    }
    p.assign(&stored.point);
    p.rescale(stored.phi, stored.pi, lp.phi, lp.pi);
    if stored.has_prev {
        // Linear extrapolation from the last two answers (a smooth trajectory: the start's
        // error is second order in the step, one Newton step fewer with held caps).
        scratch.assign(&stored.prev);
        scratch.rescale(stored.prev_phi, stored.prev_pi, lp.phi, lp.pi);
        p.extrapolate_from(scratch);
    }
    kkt.reserve(lp);
    set.reserve(lp);
    set.assign(&stored.set);
    for (c, held) in lp.cap.iter().zip(set.cap.iter_mut()) {
        *held &= c.is_some();
    }
    active_set_loop(lp, set, p, tol, WARM_PASSES, kkt).map(|(steps, _)| steps)
}

/// An optimal answer from a scaled point, into `sol` (buffers reused).
fn finish<D: DimName>(
    lp: &Limited<D>,
    p: &Point<D>,
    problem: &Problem,
    iterations: usize,
    cap_scale_needed: Option<f64>,
    notes: &[String],
    sol: &mut ReducedSolution<D>,
) where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    sol.status = Status::Optimal;
    p.forces_into(lp, &mut sol.f);
    for (k, f) in sol.f.iter_mut().enumerate() {
        if lp.pinned[k] {
            f.fill(0.0);
        }
    }
    sol.cap_multipliers.clone_from(&p.l);
    sol.equality_multiplier = Some(p.nu_crate(lp));
    p.torque_multipliers_into(lp, problem, &mut sol.torque_multipliers);
    sol.iterations = iterations;
    sol.cap_scale_needed = cap_scale_needed;
    sol.torque_scale_needed = None;
    sol.notes.clear();
    sol.notes.extend_from_slice(notes);
}

/// No active set passed: decide by the torque scale (module docs, "Infeasible limits").
#[allow(clippy::too_many_arguments)]
fn infeasible_or_failed<D: DimName>(
    lp: &Limited<D>,
    r: &Reduced<D>,
    settings: &Settings,
    p0: &Point<D>,
    problem: &Problem,
    iterations: usize,
    base: &ReducedSolution<D>,
    tol: Tolerances,
    out_sol: &mut ReducedSolution<D>,
) where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    // The scale problem as an SOCP without regularisation (Clarabel, `conic::torque_scale`);
    // the interior point's scale mode only when Clarabel fails (module docs, "Infeasible
    // limits": that mode's regularisation limits its accuracy).
    let (mut f, iterations, converged, how) = match conic::torque_scale(problem, r, settings) {
        Some(t) => (t.f, iterations + t.iterations, true, "conic"),
        None => {
            let out = ipm(lp, p0, Mode::Scale, IPM_EPS, 100);
            (out.point.forces(lp), iterations + out.iterations, out.converged, "interior-point")
        }
    };
    for (k, fk) in f.iter_mut().enumerate() {
        if lp.pinned[k] {
            fk.fill(0.0);
        }
    }
    // The scale the returned point needs (achievable: the limits scaled by it hold there;
    // the minimum to the solver's accuracy).
    let s_tau = raw_torque_ratio(problem, r, &f);
    let mut sol = ReducedSolution::optimal(f);
    sol.iterations = iterations;
    sol.cap_scale_needed = base.cap_scale_needed;
    sol.notes = base.notes.clone();
    sol.torque_multipliers = None;
    if converged && s_tau > 1.0 + tol.feas {
        sol.status = Status::Infeasible;
        sol.torque_scale_needed = Some(s_tau);
        sol.notes.push(format!(
            "torque limits make the problem infeasible{}: they would have to be scaled by {s_tau:.8}; \
             wrenches minimise the largest |tau|/limit{}",
            if base.cap_scale_needed.is_some() { " (the caps alone are feasible)" } else { "" },
            if base.cap_scale_needed.is_some() { " subject to the caps" } else { "" },
        ));
    } else {
        sol.status = Status::IterationLimit;
        sol.f = base.f.clone();
        zero_torque_multipliers(problem, &mut sol.torque_multipliers);
        sol.notes.push(format!(
            "torque-limited dual: no active set verified and the {how} torque-scale solve {} (s_tau = \
             {s_tau:.8}); returned the cap-only optimum, which may exceed the limits",
            if converged { "finds the limits feasible" } else { "did not converge" }
        ));
    }
    *out_sol = sol;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributor::random::limited_problem;
    use nalgebra::U6;

    /// The oracle: the same ratio from the scaled problem's rows (`g . x - b0`).
    fn torque_ratio<D: DimName>(lp: &Limited<D>, f: &[OVector<f64, D>]) -> f64
    where
        DefaultAllocator: Allocator<D, D> + Allocator<D>,
    {
        let mut s: f64 = 0.0;
        for k in 0..lp.n_arms() {
            // tau_j / t_j = (phi / t_j) J[.., j] . (f / phi) + d_j / t_j = g . x - b0.
            let x = &f[k] / lp.phi;
            for row in lp.rows[k].iter().filter(|r| r.upper) {
                s = s.max((row.g.dot(&x) - row.b0).abs());
            }
        }
        s
    }

    /// The fast path's test on the raw data equals the scaled problem's, on random problems
    /// with binding and slack limits, at the unconstrained optimum.
    #[test]
    fn raw_torque_ratio_matches_the_scaled_rows() {
        let mut checked = 0;
        for seed in 1..20 {
            let p = limited_problem(4, seed, false, true).unwrap();
            let mut r = Reduced::<U6>::empty();
            r.rebuild(&p, 1e6).unwrap();
            let f = closed_form::unconstrained(&r).f;
            let mut lp = Limited::empty();
            lp.rebuild(&p, &r, &f, 1e-10);
            let (raw, scaled) = (raw_torque_ratio(&p, &r, &f), torque_ratio(&lp, &f));
            assert!((raw - scaled).abs() <= 1e-12 * scaled.max(1.0), "seed {seed}: {raw} vs {scaled}");
            checked += usize::from(scaled > 1.0);
        }
        assert!(checked >= 10, "limits bind at the unconstrained optimum on only {checked} of 19");
    }
}
