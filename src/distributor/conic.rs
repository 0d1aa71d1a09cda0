//! `socp`: the general reference solver. Power caps (39) and joint torque limits together, as
//! one conic program solved by the interior-point solver Clarabel; and [`cap_scale_socp`], the
//! smallest common cap scale `s*` (THEORY.md, "Feasibility") as an independent SOCP oracle.
//!
//! # The problem
//! In the variables of `reduced.rs` (`f_k = F_k + o_k`, m each, N or N m), with
//! `A_k = J_k W_k J_k^T` (27, weighted), `alpha` (26) and the effective caps
//! `cap_k = P_k,max - r_k`:
//!
//! minimise `sum_k f_k^T A_k f_k` (27) (the total power `sum_k tau_k^T W_k tau_k` minus the
//! constant `sum_k r_k`), subject to
//! - `sum_k f_k = alpha` (30), i.e. `sum_k F_k = w_obj` (22);
//! - `f_k^T A_k f_k <= cap_k` for capped arms (39), i.e. `P_k <= P_k,max`;
//! - `|tau_k,j| <= tau_k,j,max` for arms with limits, where
//!   `tau_k = C_k + J_k^T F_k = d_k + J_k^T f_k` (21), `d_k = C_k - J_k^T o_k`: linear in `f`.
//!
//! A convex QP with second-order cones: one global optimum whenever it is feasible.
//!
//! # Scaling
//! Clarabel's tolerances are absolute and relative to the data norms, so the problem is
//! posed in the scaled variable `g = f / sigma` with `sigma = sqrt(P_min)`, `P_min =
//! alpha^T M^-1 alpha` (29) the unconstrained optimum (`sigma = 1` when `P_min` is zero or
//! not a normal number). Then the unconstrained objective is 1, and every right-hand side is
//! a force (or torque) divided by `sigma`. Clarabel's gap (absolute and relative) and
//! feasibility tolerances are `max(Settings::tolerance, 1e-9)`: at 1e-10 about a third of
//! typical capped problems end `AlmostSolved`, at 1e-9 few do. Its iteration limit is
//! `Settings::max_iterations`; it is silent.
//!
//! # Accuracy and the Newton polish
//! An interior-point answer is accurate to the tolerance in the objective, but near the
//! curved boundary of an active SOC only to about the square root of it in `f` (measured:
//! `|f - f*| / |f*| ~ 1e-6` at a 1e-10 gap, while the loads sit within 1e-9 of the caps).
//! So an optimal Clarabel answer is polished: Newton's method on the KKT equations of the
//! active set read off Clarabel's answer (interior-point indicator: a constraint is active
//! when its relative multiplier exceeds its relative slack), O(N) per step through a Schur
//! complement on `nu`, with active-set correction (see `polish`). The polished point is kept
//! only if its relative KKT residual is below `Settings::tolerance`, every multiplier has
//! the right sign and every constraint holds; otherwise Clarabel's answer is returned with a
//! note ("not polished"). On ~10^4 random feasible problems (m = 1, 2, 3, 6, N = 3-8,
//! redundant arms, weights, caps and limits) the polish never failed (2-4 Newton steps,
//! KKT residuals ~1e-15); it costs under 10% of the solve. It does fail on degenerate
//! active sets (dependent constraint gradients, e.g. two limits acting along the same task
//! direction), where the multipliers are not unique anyway.
//!
//! # Cone layout of [`socp`] (Clarabel form `min 1/2 x^T P x + q^T x`, `A x + s = b`,
//! `s` in the cone product)
//! `x = [g_0; ...; g_{N-1}]` (N m), `P = blockdiag(2 A_k)` (upper triangle given), `q = 0`.
//! Rows of `A` and `b`, in this order:
//! 1. Zero cone, `m (1 + Z)` rows: `sum_k g_k = alpha / sigma` (m rows); then `g_k = 0`
//!    (m rows) for each of the `Z` arms whose effective cap is exactly 0 (the cone
//!    `||L_k^T g_k|| <= 0` has no interior, so it is written as the equality it is).
//! 2. Nonnegative cone, `2 sum_{k limited} n_k` rows: for each arm with limits (in arm
//!    order), for each joint j: `(J_k^T g_k)_j <= (limit_j - d_k,j) / sigma` (upper), then
//!    `-(J_k^T g_k)_j <= (limit_j + d_k,j) / sigma` (lower). Omitted when no arm has limits.
//! 3. One second-order cone of dimension `m + 1` per arm with `cap_k > 0` (in arm order):
//!    `s = (sqrt(cap_k) / sigma, L_k^T g_k)`, i.e. `||L_k^T f_k|| <= sqrt(cap_k)`, which is
//!    `f_k^T A_k f_k <= cap_k` (39) since `A_k = L_k L_k^T` (`L_k` = `Reduced::a_chol`).
//!
//! A negative effective cap (`P_k,max < r_k`) is infeasible without a solve.
//!
//! # Multipliers
//! Clarabel returns `z` (in the dual cone) with stationarity `P x + A^T z = 0`. Our
//! convention (THEORY.md, case 2, with torque terms) is the Lagrangian
//! `sum f^T A f + nu^T (sum f - alpha) + sum lambda_k (f_k^T A_k f_k - cap_k)
//!  + sum mu+_kj (tau_kj - limit) + sum mu-_kj (-tau_kj - limit)`, i.e. stationarity
//!
//! `2 (1 + lambda_k) A_k f_k + nu + J_k mu_k = 0`, `mu_k = mu+_k - mu-_k` (signed).
//!
//! Multiplying the scaled Lagrangian by `sigma^2`:
//! - `nu = sigma z_eq` (the first m entries of `z`); `nu = -2 M^-1 alpha` when nothing binds,
//!   as in `closed_form.rs`;
//! - `mu_k,j = sigma (z_upper - z_lower)`: positive when the upper bound binds;
//! - SOC `(t, u) = (sqrt(cap_k)/sigma, L_k^T g_k)` with dual `(z0, z1)`: at complementarity
//!   `z1 = -(z0 / t) u`, so `A^T z` contributes `-L_k z1 = (z0 / t) A_k g_k`, which is
//!   `2 lambda_k A_k g_k` for `lambda_k = z0 / (2 t) = sigma z0 / (2 sqrt(cap_k))`
//!   (dimensionless; `z0 / (2 sqrt(cap_k))` in unscaled units). Checked numerically (unit
//!   test `raw_soc_dual_conversion`): the raw value agrees with the exact multiplier to
//!   ~1e-6 relative (the interior-point accuracy), and with the other reading of the same
//!   dual, `lambda = -z1.u / (2 |u|^2)`, to 1e-10. The polish then makes it exact; the
//!   tests check stationarity to 1e-9 and the closed form `f_i = A_i^-1 M(lambda)^-1 alpha
//!   / (1 + lambda_i)` of THEORY.md case 2 to 1e-10.
//! - Arms with an effective cap of exactly 0 get `lambda_k = 0` and a note: `f_k = 0` is
//!   forced and the cap has no finite multiplier in this normalisation.
//!
//! # Statuses
//! An inconclusive Clarabel run (iteration limit, numerical error, no progress) is retried
//! once without equilibration and with a 0.95 maximum step (this rescues the rare problems,
//! about 1 in 5000 random ones, where the default iteration cycles); a note says so. Then:
//! `Solved` -> `optimal`; `AlmostSolved` -> `optimal` (the note says so; the polish usually
//! restores full accuracy); `PrimalInfeasible`/`AlmostPrimalInfeasible` -> `infeasible`;
//! `MaxIterations` and anything else (`NumericalError`, `InsufficientProgress`, ...; seen on
//! problems within 0.1% of infeasibility, where Clarabel may also spin to the iteration
//! limit) -> the feasibility oracles below decide: if they prove infeasibility (torque scale
//! or `s*` above `1 + 1e-6`) the answer is `infeasible` as below, with a note naming
//! Clarabel's status; otherwise `iteration_limit` with a note (wrenches are the last iterate
//! when it is finite, none otherwise; a problem Clarabel refuses gives no wrenches either).
//!
//! On infeasibility with torque limits present, a second, cheap solve decides the cause:
//! minimise the common torque-limit scale `s_tau` (`|tau_k,j| <= s_tau limit_k,j`, a linear
//! objective with the same zero, nonnegative (with `-s_tau limit / sigma` in the `s_tau`
//! column, right-hand sides `-+ d / sigma`) and SOC rows) subject to the caps:
//! - infeasible: the caps alone are infeasible. `f` is returned empty (note "caps are
//!   infeasible by themselves"); the dispatcher fills in the balanced distribution and `s*`
//!   (which ignore the torque limits).
//! - solved: the caps alone are feasible and the torque limits cause the infeasibility.
//!   `f` is that minimiser (it meets the caps and overloads the torque limits least); the note
//!   gives `s_tau > 1` ("would have to be scaled by ..."); `s*` (from the dispatcher) is
//!   `<= 1`. This is also the answer without caps, where the dispatcher substitutes nothing.
//!
//! Without torque limits an infeasible solve means the caps are infeasible (empty `f`).

// Index loops over arms are the clearest form for the block-structured algebra here.
#![allow(clippy::needless_range_loop)]

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    SupportedConeT::{NonnegativeConeT, SecondOrderConeT, ZeroConeT},
};
use nalgebra::{DMatrix, DVector, DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::closed_form;
use super::problem::Problem;
use super::reduced::Reduced;
use super::solution::ReducedSolution;
use super::status::{Settings, Status};

/// Minimum power with power caps and torque limits together (see the module documentation
/// for the formulation, the exact cone layout, the multiplier conversion and the statuses).
///
/// Returns `f_k` (m each, the reduced variables of `reduced.rs`; `[force; moment]` units),
/// `cap_multipliers` `lambda_k >= 0` (N, dimensionless, THEORY.md case 2 normalisation),
/// `equality_multiplier` `nu` (m; power per unit of wrench, e.g. N m^2 on force rows with
/// unit weights; same convention as `closed_form.rs`: `nu = -2 M^-1 alpha` (36) when nothing
/// binds), `torque_multipliers` (per arm, n_k each, signed: `+` upper bound active, `-`
/// lower, zeros for arms without limits; power per unit torque, N m with unit weights), and
/// Clarabel's iteration count (plus those of the diagnostic second solve on infeasibility;
/// Newton polish steps are in the notes). No `cap_scale_needed` (the dispatcher computes it).
///
/// `problem` must be the problem `r` was built from (torque limits, Jacobians and biases are
/// read from it).
pub fn socp<D: DimName>(problem: &Problem, r: &Reduced<D>, settings: &Settings) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n_arms = r.n_arms();
    if problem.n_arms() != n_arms || problem.m() != D::DIM {
        return failed("socp: problem and reduced problem disagree in size", 0);
    }
    // (39) with f^T A f >= 0: a negative effective cap can never be met.
    let negative: Vec<String> = (0..n_arms)
        .filter(|&k| r.cap[k].is_some_and(|c| c < 0.0))
        .map(|k| {
            format!(
                "arm `{}`: power cap {:.6e} is below the bias power r_k = {:.6e} that no grasp \
                 wrench can cancel",
                problem.arms()[k].name,
                r.cap[k].unwrap_or(0.0) + r.residual[k],
                r.residual[k]
            )
        })
        .collect();
    if !negative.is_empty() {
        let mut s = infeasible_empty(n_arms, 0);
        s.notes.extend(negative);
        s.notes
            .push("caps are infeasible by themselves (no solve needed)".into());
        return s;
    }

    let sigma = force_scale(r);
    let form = build(problem, r, sigma, Mode::Power);
    let out = match form.solve(settings) {
        Ok(o) => o,
        Err(e) => return failed(&format!("socp: Clarabel refused the problem: {e}"), 0),
    };
    let mut notes = Vec::new();
    if let Some(first) = out.retried {
        notes.push(format!(
            "Clarabel: first attempt ended {first}; retried without equilibration"
        ));
    }
    let status = match out.status {
        SolverStatus::Solved => Status::Optimal,
        SolverStatus::AlmostSolved => Status::Optimal,
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            if out.status == SolverStatus::AlmostPrimalInfeasible {
                notes.push("Clarabel: AlmostPrimalInfeasible (reduced accuracy)".into());
            }
            let mut s = diagnose_infeasible(problem, r, sigma, settings, out.iterations);
            notes.append(&mut s.notes);
            s.notes = notes;
            return s;
        }
        SolverStatus::MaxIterations => {
            match diagnose_failure(problem, r, sigma, settings, out.status, out.iterations) {
                Ok(s) => return s,
                Err(why) => {
                    notes.push(format!(
                        "Clarabel: iteration limit ({}) reached; wrenches are the last iterate ({why})",
                        settings.max_iterations
                    ));
                    Status::IterationLimit
                }
            }
        }
        other => match diagnose_failure(problem, r, sigma, settings, other, out.iterations) {
            Ok(s) => return s,
            Err(why) => {
                notes.push(format!(
                    "Clarabel stopped with status {other}; wrenches are the last iterate ({why})"
                ));
                Status::IterationLimit
            }
        },
    };
    let Some(mut kkt) = clarabel_point(problem, r, &form, &out, sigma) else {
        notes.push("socp: Clarabel returned a non-finite iterate".into());
        let mut s = failed("socp: no finite iterate", out.iterations);
        s.notes = notes;
        return s;
    };
    for (k, arm) in problem.arms().iter().enumerate() {
        if r.cap[k] == Some(0.0) {
            notes.push(format!(
                "arm `{}`: effective cap 0 forces f_k = 0; its multiplier is undefined and \
                 reported as 0",
                arm.name
            ));
        }
    }
    if status == Status::Optimal {
        let almost = if out.status == SolverStatus::AlmostSolved {
            " (AlmostSolved: Clarabel's reduced accuracy)"
        } else {
            ""
        };
        match polish(problem, r, &kkt, settings) {
            Ok((p, steps)) => {
                notes.push(format!(
                    "Clarabel: {} iterations{almost}; Newton polish on the active set: {steps} steps",
                    out.iterations
                ));
                kkt = p;
            }
            Err(why) => notes.push(format!(
                "Clarabel: {} iterations{almost}; not polished ({why}): expect about \
                 sqrt(tolerance) relative accuracy in the wrenches",
                out.iterations
            )),
        }
    }
    let mut s = ReducedSolution::optimal(kkt.f);
    s.status = status;
    s.cap_multipliers = kkt.lambda;
    s.equality_multiplier = Some(kkt.nu);
    s.torque_multipliers = Some(kkt.mu);
    s.iterations = out.iterations;
    s.notes = notes;
    s
}

/// Clarabel's primal-dual answer in our variables and multiplier convention (module
/// documentation, "Multipliers"); `None` if the primal iterate is not finite. Non-finite
/// multipliers become 0.
fn clarabel_point<D: DimName>(
    problem: &Problem,
    r: &Reduced<D>,
    form: &Form,
    out: &Outcome,
    sigma: f64,
) -> Option<KktPoint<D>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let f = form.forces::<D>(&out.x, sigma)?;
    let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
    // nu = sigma z_eq.
    let nu = OVector::<f64, D>::from_iterator(out.z[..D::DIM].iter().map(|z| finite(sigma * z)));
    // lambda_k = z0 / (2 t), t = sqrt(cap_k) / sigma.
    let lambda = (0..r.n_arms())
        .map(|k| match (form.soc_row[k], r.cap[k]) {
            (Some(row), Some(cap)) if cap > 0.0 => finite(sigma * out.z[row] / (2.0 * cap.sqrt())).max(0.0),
            _ => 0.0,
        })
        .collect();
    // mu_k,j = sigma (z_upper - z_lower).
    let mu = problem
        .arms()
        .iter()
        .enumerate()
        .map(|(k, arm)| match form.torque_row[k] {
            Some(row) => DVector::from_iterator(
                arm.joints(),
                (0..arm.joints()).map(|j| finite(sigma * (out.z[row + 2 * j] - out.z[row + 2 * j + 1]))),
            ),
            None => DVector::zeros(arm.joints()),
        })
        .collect();
    Some(KktPoint { f, nu, lambda, mu })
}

/// A primal-dual point in the convention of the module documentation.
#[derive(Clone)]
struct KktPoint<D: DimName>
where
    DefaultAllocator: Allocator<D>,
{
    f: Vec<OVector<f64, D>>,
    nu: OVector<f64, D>,
    lambda: Vec<f64>,
    mu: Vec<DVector<f64>>,
}

/// Largest relative slack of a constraint of Clarabel's answer that may still be taken as
/// active (the indicator test in [`polish`] decides below it).
const POLISH_ACTIVE: f64 = 1e-3;

/// `d_k = C_k - J_k^T o_k`, so that `tau_k = d_k + J_k^T f_k` (21).
fn torque_offset<D: DimName>(problem: &Problem, r: &Reduced<D>, k: usize) -> DVector<f64>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let arm = &problem.arms()[k];
    DVector::from_fn(arm.joints(), |j, _| {
        arm.bias[j] - (0..D::DIM).map(|i| arm.jacobian[(i, j)] * r.offset[k][i]).sum::<f64>()
    })
}

/// Polish Clarabel's answer: Newton's method on the KKT equations restricted to an active
/// set, starting from Clarabel's point:
///
/// `2 (1 + lambda_k) A_k f_k + nu + J_k,T mu_k,T = 0`, `sum f_k = alpha` (30),
/// `f_k^T A_k f_k = cap_k` for active caps (39), `tau_k,j = +-limit_k,j` for active limits.
///
/// Why: an interior-point answer is accurate to the tolerance in the objective but only to
/// about its square root in `f` along the curved boundary of an active SOC (measured: ~1e-6
/// relative at a 1e-10 gap). Newton from there converges quadratically to machine precision.
///
/// Active set: caps and limits of relative slack at most [`POLISH_ACTIVE`] whose relative
/// multiplier (sensitivity `lambda_k cap_k / P`, `|mu_kj| limit_kj / P`, `P` the total load)
/// exceeds that slack, with the right sign. Corrections: if Newton fails (near-dependent
/// gradients) the weakest active constraint is dropped; if the Newton point violates an
/// inactive constraint it is added; if an active one gets a multiplier of the wrong sign it
/// is dropped; each time Newton restarts from Clarabel's point (at most [`POLISH_ROUNDS`]
/// rounds). Each Newton step eliminates every arm's local block (size `m + |S_k| + |T_k|`)
/// and solves the m x m Schur complement for `nu`: O(N) work. The polished point is
/// returned only if the relative KKT residual is below `settings.tolerance`, every
/// multiplier has the right sign and every constraint holds (to 1e-12 relative); otherwise
/// the reason. Arms with an effective cap of 0 stay at `f_k = 0`.
fn polish<D: DimName>(
    problem: &Problem,
    r: &Reduced<D>,
    start: &KktPoint<D>,
    settings: &Settings,
) -> Result<(KktPoint<D>, usize), String>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n_arms = r.n_arms();
    let arms = problem.arms();
    let ctx = PolishContext {
        arms,
        r,
        offsets: (0..n_arms).map(|k| torque_offset(problem, r, k)).collect(),
        fixed: (0..n_arms).map(|k| r.cap[k] == Some(0.0)).collect(),
    };
    // Sensitivity of the optimum to a relative change of each constraint, in units of the
    // total load: lambda_k cap_k / P and |mu_kj| limit_kj / P (Clarabel's values).
    let total: f64 = (0..n_arms)
        .map(|k| r.load(k, &start.f[k]))
        .sum::<f64>()
        .max(f64::MIN_POSITIVE);
    let weight_cap = |k: usize| start.lambda[k] * r.cap[k].unwrap_or(0.0) / total;
    let weight_lim = |k: usize, j: usize, target: f64| start.mu[k][j].abs() * target.abs() / total;
    // Initial active set from Clarabel's answer: relative slack below POLISH_ACTIVE and, as
    // the interior-point indicator (slack x multiplier ~ mu, so the larger one tells the
    // side), a relative multiplier larger than the relative slack (and of the right sign).
    // Degenerate constraints (both ~ 0) come back through the violation check below.
    let mut active = Active {
        cap: (0..n_arms)
            .map(|k| match r.cap[k] {
                Some(cap) if cap > 0.0 => {
                    let slack = (cap - r.load(k, &start.f[k])) / cap;
                    slack <= POLISH_ACTIVE && weight_cap(k) > slack
                }
                _ => false,
            })
            .collect(),
        limit: (0..n_arms)
            .map(|k| {
                let Some(lim) = &arms[k].torque_limit else {
                    return Vec::new();
                };
                if ctx.fixed[k] {
                    return Vec::new();
                }
                let tau = ctx.tau(k, &start.f[k]);
                (0..arms[k].joints())
                    .map(|j| (j, tau[j].signum() * lim[j]))
                    .filter(|&(j, target)| {
                        let slack = (lim[j] - tau[j].abs()) / lim[j];
                        slack <= POLISH_ACTIVE && start.mu[k][j] * target >= 0.0 && weight_lim(k, j, target) > slack
                    })
                    .collect()
            })
            .collect(),
    };
    let mut total_steps = 0;
    let mut last_err = String::new();
    for _ in 0..POLISH_ROUNDS {
        let newton = ctx
            .newton(&active, start, settings.max_iterations.min(20))
            .and_then(|(x, res, steps)| {
                total_steps += steps;
                if res.is_nan() || res > settings.tolerance {
                    Err(format!("Newton stalled at relative KKT residual {res:.2e}"))
                } else if !x.all_finite() {
                    Err("non-finite polished point".into())
                } else {
                    Ok(x)
                }
            });
        let mut x = match newton {
            Ok(x) => x,
            Err(e) => {
                // Near-degenerate active sets (dependent gradients, e.g. caps near s* = 1)
                // make Newton fail; retry without the weakest active constraint.
                let weakest_cap = (0..n_arms).filter(|&k| active.cap[k]).map(|k| (weight_cap(k), k, None));
                let weakest_lim = (0..n_arms)
                    .flat_map(|k| active.limit[k].iter().map(move |&(j, t)| (k, j, t)))
                    .map(|(k, j, t)| (weight_lim(k, j, t), k, Some(j)));
                let Some((_, k, j)) = weakest_cap.chain(weakest_lim).min_by(|a, b| a.0.total_cmp(&b.0)) else {
                    return Err(e);
                };
                match j {
                    None => active.cap[k] = false,
                    Some(j) => active.limit[k].retain(|(a, _)| *a != j),
                }
                last_err = e;
                continue;
            }
        };
        // Consistency: multiplier signs on the active set, feasibility off it.
        let mut changed = false;
        let lam_scale = 1.0 + x.lambda.iter().fold(0.0f64, |a, b| a.max(b.abs()));
        let mu_scale = 1.0 + x.mu.iter().fold(0.0f64, |a, v| a.max(v.amax()));
        for k in 0..n_arms {
            if active.cap[k] && x.lambda[k] < -SIGN_TOL * lam_scale {
                active.cap[k] = false;
                changed = true;
                last_err = format!("cap of arm `{}` kept a negative multiplier", arms[k].name);
            }
            if let Some(cap) = r.cap[k]
                && !active.cap[k]
                && !ctx.fixed[k]
                && r.load(k, &x.f[k]) > cap * (1.0 + FEAS_TOL)
            {
                active.cap[k] = true;
                changed = true;
                last_err = format!("cap of arm `{}` stayed violated", arms[k].name);
            }
            let before = active.limit[k].len();
            active.limit[k].retain(|&(j, target)| x.mu[k][j] * target.signum() >= -SIGN_TOL * mu_scale);
            if active.limit[k].len() != before {
                changed = true;
                last_err = format!("a torque limit of arm `{}` kept a wrong-sign multiplier", arms[k].name);
            }
            if let (Some(lim), false) = (&arms[k].torque_limit, ctx.fixed[k]) {
                let tau = ctx.tau(k, &x.f[k]);
                for j in 0..arms[k].joints() {
                    if !active.limit[k].iter().any(|(a, _)| *a == j) && tau[j].abs() > lim[j] * (1.0 + FEAS_TOL) {
                        active.limit[k].push((j, tau[j].signum() * lim[j]));
                        changed = true;
                        last_err = format!("torque limit {j} of arm `{}` stayed violated", arms[k].name);
                    }
                }
            }
        }
        if !changed {
            for k in 0..n_arms {
                x.lambda[k] = x.lambda[k].max(0.0);
                for &(j, target) in &active.limit[k] {
                    if x.mu[k][j] * target.signum() < 0.0 {
                        x.mu[k][j] = 0.0;
                    }
                }
            }
            return Ok((x, total_steps));
        }
    }
    Err(format!(
        "active set not settled after {POLISH_ROUNDS} rounds: {last_err}"
    ))
}

/// Rounds of active-set correction in [`polish`].
const POLISH_ROUNDS: usize = 6;
/// Relative tolerance for a wrong-sign multiplier in [`polish`].
const SIGN_TOL: f64 = 1e-8;
/// Relative violation of an inactive constraint tolerated in [`polish`].
const FEAS_TOL: f64 = 1e-12;

/// An active set: which caps hold with equality, which joints sit at which bound.
struct Active {
    cap: Vec<bool>,
    /// Per arm: (joint, signed bound `+-limit`).
    limit: Vec<Vec<(usize, f64)>>,
}

/// Problem data the polish needs.
struct PolishContext<'a, D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    arms: &'a [super::problem::Arm],
    r: &'a Reduced<D>,
    offsets: Vec<DVector<f64>>,
    fixed: Vec<bool>,
}

impl<D: DimName> KktPoint<D>
where
    DefaultAllocator: Allocator<D>,
{
    fn all_finite(&self) -> bool {
        self.f.iter().all(|v| v.iter().all(|e| e.is_finite()))
            && self.nu.iter().all(|e| e.is_finite())
            && self.lambda.iter().all(|e| e.is_finite())
            && self.mu.iter().all(|v| v.iter().all(|e| e.is_finite()))
    }
}

impl<D: DimName> PolishContext<'_, D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// `tau_k = d_k + J_k^T f_k` (21).
    fn tau(&self, k: usize, f: &OVector<f64, D>) -> DVector<f64> {
        let j = &self.arms[k].jacobian;
        DVector::from_fn(j.ncols(), |c, _| {
            self.offsets[k][c] + (0..D::DIM).map(|i| j[(i, c)] * f[i]).sum::<f64>()
        })
    }

    /// Stationarity residual of arm k, `2 (1 + lambda_k) A_k f_k + nu + J_k mu_k`, and the
    /// size of its largest term.
    fn stationarity(&self, k: usize, x: &KktPoint<D>) -> (OVector<f64, D>, f64) {
        let a = (&self.r.a[k] * &x.f[k]) * (2.0 * (1.0 + x.lambda[k]));
        let jac = &self.arms[k].jacobian;
        let jm = OVector::<f64, D>::from_fn(|i, _| (0..jac.ncols()).map(|c| jac[(i, c)] * x.mu[k][c]).sum::<f64>());
        let terms = a.norm().max(jm.norm());
        (a + &x.nu + jm, terms)
    }

    /// Largest relative KKT residual on the active set (stationarity, (30), active rows).
    fn residual(&self, active: &Active, x: &KktPoint<D>) -> f64 {
        let r = self.r;
        let mut worst: f64 = 0.0;
        let mut sum = -r.alpha.clone();
        let mut scale = r.alpha.norm();
        let mut stat_scale = x.nu.norm();
        let mut stat: f64 = 0.0;
        for k in 0..r.n_arms() {
            sum += &x.f[k];
            scale += x.f[k].norm();
            if self.fixed[k] {
                continue;
            }
            let (g, terms) = self.stationarity(k, x);
            stat_scale = stat_scale.max(terms);
            stat = stat.max(g.norm());
            if active.cap[k] {
                let cap = r.cap[k].unwrap_or(1.0);
                worst = worst.max((r.load(k, &x.f[k]) - cap).abs() / cap);
            }
            let tau = self.tau(k, &x.f[k]);
            for &(j, target) in &active.limit[k] {
                worst = worst.max((tau[j] - target).abs() / target.abs());
            }
        }
        let tiny = f64::MIN_POSITIVE;
        worst.max(sum.norm() / scale.max(tiny)).max(stat / stat_scale.max(tiny))
    }

    /// Newton on the active-set KKT equations from `start`; returns the best point, its
    /// residual and the number of steps.
    fn newton(
        &self,
        active: &Active,
        start: &KktPoint<D>,
        max_steps: usize,
    ) -> Result<(KktPoint<D>, f64, usize), String> {
        let m = D::DIM;
        let r = self.r;
        let n_arms = r.n_arms();
        let mut x = start.clone();
        for k in 0..n_arms {
            if self.fixed[k] {
                x.f[k].fill(0.0);
            }
            if !active.cap[k] {
                x.lambda[k] = 0.0;
            }
            x.mu[k].fill(0.0);
            for &(j, _) in &active.limit[k] {
                x.mu[k][j] = start.mu[k][j];
            }
        }
        let mut res = self.residual(active, &x);
        let mut steps = 0;
        while res > 1e-15 && steps < max_steps {
            steps += 1;
            // Local blocks K_k = [[2 (1 + lambda_k) A_k, 2 A_k f_k, J_T], [2 f_k^T A_k, 0, 0],
            // [J_T^T, 0, 0]], right-hand sides r_k; K_k d_k + E dnu = -r_k with E = [I; 0].
            // Then d_k = -y_k - Y_k dnu (y_k = K_k^-1 r_k, Y_k = K_k^-1 E) and
            // sum_k E^T d_k = -(sum f - alpha) gives (sum_k E^T Y_k) dnu = R_eq - sum E^T y_k.
            let mut schur = DMatrix::<f64>::zeros(m, m);
            let mut rhs = DVector::<f64>::from_fn(m, |i, _| (0..n_arms).map(|k| x.f[k][i]).sum::<f64>() - r.alpha[i]);
            let mut local = Vec::with_capacity(n_arms);
            for k in 0..n_arms {
                if self.fixed[k] {
                    local.push(None);
                    continue;
                }
                let s = usize::from(active.cap[k]);
                let t = active.limit[k].len();
                let dim = m + s + t;
                let mut kk = DMatrix::<f64>::zeros(dim, dim);
                let mut rl = DVector::<f64>::zeros(dim);
                let a = &r.a[k];
                let (g, _) = self.stationarity(k, &x);
                for i in 0..m {
                    rl[i] = g[i];
                    for j in 0..m {
                        kk[(i, j)] = 2.0 * (1.0 + x.lambda[k]) * a[(i, j)];
                    }
                }
                if s == 1 {
                    let af = a * &x.f[k];
                    for i in 0..m {
                        kk[(i, m)] = 2.0 * af[i];
                        kk[(m, i)] = 2.0 * af[i];
                    }
                    rl[m] = r.load(k, &x.f[k]) - r.cap[k].unwrap_or(0.0);
                }
                let tau = self.tau(k, &x.f[k]);
                for (c, &(j, target)) in active.limit[k].iter().enumerate() {
                    for i in 0..m {
                        kk[(i, m + s + c)] = self.arms[k].jacobian[(i, j)];
                        kk[(m + s + c, i)] = self.arms[k].jacobian[(i, j)];
                    }
                    rl[m + s + c] = tau[j] - target;
                }
                let lu = kk.lu();
                let e = DMatrix::<f64>::from_fn(dim, m, |i, j| if i == j { 1.0 } else { 0.0 });
                let (Some(y_mat), Some(y)) = (lu.solve(&e), lu.solve(&rl)) else {
                    return Err(format!("singular active-set block for arm `{}`", self.arms[k].name));
                };
                for i in 0..m {
                    rhs[i] -= y[i];
                    for j in 0..m {
                        schur[(i, j)] += y_mat[(i, j)];
                    }
                }
                local.push(Some((y_mat, y, s)));
            }
            let Some(dnu) = schur.lu().solve(&rhs) else {
                return Err("singular Schur complement".into());
            };
            let mut next = x.clone();
            for i in 0..m {
                next.nu[i] += dnu[i];
            }
            for (k, l) in local.iter().enumerate() {
                let Some((y_mat, y, s)) = l else { continue };
                let d = -(y + y_mat * &dnu);
                for i in 0..m {
                    next.f[k][i] += d[i];
                }
                if *s == 1 {
                    next.lambda[k] += d[m];
                }
                for (c, &(j, _)) in active.limit[k].iter().enumerate() {
                    next.mu[k][j] += d[m + s + c];
                }
            }
            let next_res = self.residual(active, &next);
            if next_res.is_nan() || next_res >= res {
                break;
            }
            x = next;
            res = next_res;
        }
        Ok((x, res, steps))
    }
}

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

/// What a formulation minimises.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Mode {
    /// `sum f^T A f` under caps and torque limits (the `socp` method).
    Power,
    /// The common torque-limit scale `s_tau` under the caps (infeasibility diagnosis); one
    /// extra variable `s_tau` after the forces.
    TorqueScale,
}

/// Sparse triplets.
#[derive(Default)]
struct Triplets {
    i: Vec<usize>,
    j: Vec<usize>,
    v: Vec<f64>,
}

/// Constraint rows `A x + s = b` with their cones.
#[derive(Default)]
struct Rows {
    a: Triplets,
    b: Vec<f64>,
    cones: Vec<SupportedConeT<f64>>,
}

impl Rows {
    fn row(&mut self, b: f64) -> usize {
        self.b.push(b);
        self.b.len() - 1
    }

    fn entry(&mut self, row: usize, col: usize, v: f64) {
        if v != 0.0 {
            self.a.i.push(row);
            self.a.j.push(col);
            self.a.v.push(v);
        }
    }
}

/// Append the zero cone of the object balance, `sum_k g_k = alpha / sigma` (26), (30), with
/// the stacked scaled forces `g_k` in columns `k m .. (k + 1) m`, and `g_k = 0` for every arm
/// in `zero_arms` (caps of exactly 0).
fn push_balance_rows<D: DimName>(rows: &mut Rows, r: &Reduced<D>, sigma: f64, zero_arms: &[usize])
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let n_arms = r.n_arms();
    for i in 0..m {
        let row = rows.row(r.alpha[i] / sigma);
        for k in 0..n_arms {
            rows.entry(row, k * m + i, 1.0);
        }
    }
    for &k in zero_arms {
        for i in 0..m {
            let row = rows.row(0.0);
            rows.entry(row, k * m + i, 1.0);
        }
    }
    rows.cones.push(ZeroConeT(m * (1 + zero_arms.len())));
}

/// Append the m rows `sign * L_k^T g_k` (row i: `sum_{j >= i} L_k[j, i] g_k,j`).
fn push_chol_rows<D: DimName>(rows: &mut Rows, r: &Reduced<D>, k: usize, sign: f64)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let l = &r.a_chol[k];
    for i in 0..m {
        let row = rows.row(0.0);
        for j in i..m {
            rows.entry(row, k * m + j, sign * l[(j, i)]);
        }
    }
}

/// One conic program plus where its arm-specific rows start.
struct Form {
    /// Number of arms (the first `n_arms * m` variables are the `g_k`).
    n_arms: usize,
    /// Number of variables.
    n: usize,
    p: Triplets,
    q: Vec<f64>,
    rows: Rows,
    /// First row of arm k's SOC (its `t` row), when it has a positive cap.
    soc_row: Vec<Option<usize>>,
    /// First row of arm k's torque rows (upper, lower per joint), when it has limits.
    torque_row: Vec<Option<usize>>,
}

/// What Clarabel returned.
struct Outcome {
    status: SolverStatus,
    x: Vec<f64>,
    z: Vec<f64>,
    /// Iterations of all attempts.
    iterations: usize,
    /// The status of the first attempt, when this is a retry.
    retried: Option<SolverStatus>,
}

/// Clarabel reached a verdict (optimal or infeasible, possibly at reduced accuracy).
fn conclusive(s: SolverStatus) -> bool {
    matches!(
        s,
        SolverStatus::Solved
            | SolverStatus::AlmostSolved
            | SolverStatus::PrimalInfeasible
            | SolverStatus::AlmostPrimalInfeasible
    )
}

impl Form {
    /// Solve with Clarabel; if it ends inconclusively (iteration limit, numerical error, no
    /// progress), retry once without equilibration and with a shorter maximum step, which
    /// rescues the rare problems where the default iteration cycles (seen about once in
    /// 5000 random problems), and keep the retry if it is conclusive.
    fn solve(&self, settings: &Settings) -> Result<Outcome, String> {
        let first = self.solve_once(clarabel_settings(settings))?;
        if conclusive(first.status) {
            return Ok(first);
        }
        let mut c = clarabel_settings(settings);
        c.equilibrate_enable = false;
        c.max_step_fraction = 0.95;
        match self.solve_once(c) {
            Ok(mut second) if conclusive(second.status) => {
                second.iterations += first.iterations;
                second.retried = Some(first.status);
                Ok(second)
            }
            _ => Ok(first),
        }
    }

    fn solve_once(&self, c: DefaultSettings<f64>) -> Result<Outcome, String> {
        let m_rows = self.rows.b.len();
        let p = CscMatrix::new_from_triplets(self.n, self.n, self.p.i.clone(), self.p.j.clone(), self.p.v.clone());
        let a = CscMatrix::new_from_triplets(
            m_rows,
            self.n,
            self.rows.a.i.clone(),
            self.rows.a.j.clone(),
            self.rows.a.v.clone(),
        );
        let mut solver =
            DefaultSolver::new(&p, &self.q, &a, &self.rows.b, &self.rows.cones, c).map_err(|e| format!("{e:?}"))?;
        solver.solve();
        let sol = &solver.solution;
        Ok(Outcome {
            status: sol.status,
            x: sol.x.clone(),
            z: sol.z.clone(),
            iterations: sol.iterations as usize,
            retried: None,
        })
    }

    /// `f_k = sigma g_k` from the first N m entries of `x`; `None` if any is not finite.
    fn forces<D: DimName>(&self, x: &[f64], sigma: f64) -> Option<Vec<OVector<f64, D>>>
    where
        DefaultAllocator: Allocator<D>,
    {
        let m = D::DIM;
        if x.len() < self.n_arms * m {
            return None;
        }
        let f: Vec<OVector<f64, D>> = (0..self.n_arms)
            .map(|k| OVector::<f64, D>::from_iterator(x[k * m..(k + 1) * m].iter().map(|v| sigma * v)))
            .collect();
        f.iter().all(|v| v.iter().all(|x| x.is_finite())).then_some(f)
    }
}

/// Tightest gap / feasibility tolerance handed to Clarabel.
const CLARABEL_MIN_TOL: f64 = 1e-9;

/// Clarabel settings from ours: tolerance as gap (absolute and relative) and feasibility
/// tolerance, iteration limit, silent.
fn clarabel_settings(s: &Settings) -> DefaultSettings<f64> {
    let mut c = DefaultSettings::<f64>::default();
    // Clarabel reaches a 1e-10 gap on only about two thirds of these problems (the rest end
    // AlmostSolved); 1e-9 almost always. The Newton polish supplies the final accuracy.
    let tol = s.tolerance.clamp(CLARABEL_MIN_TOL, 1e-2);
    c.verbose = false;
    c.max_iter = u32::try_from(s.max_iterations.max(1)).unwrap_or(u32::MAX);
    c.tol_gap_abs = tol;
    c.tol_gap_rel = tol;
    c.tol_feas = tol;
    // Infeasibility certificates keep Clarabel's defaults unless ours is looser.
    c.tol_infeas_abs = c.tol_infeas_abs.max(tol);
    c.tol_infeas_rel = c.tol_infeas_rel.max(tol);
    c
}

/// `sigma = sqrt(P_min)`, `P_min = alpha^T M^-1 alpha` (29); 1 when that is 0 or abnormal.
fn force_scale<D: DimName>(r: &Reduced<D>) -> f64
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let u = closed_form::unconstrained(r);
    if u.f.len() != r.n_arms() {
        return 1.0;
    }
    let p: f64 = u.f.iter().enumerate().map(|(k, f)| r.load(k, f)).sum();
    let s = p.sqrt();
    if s.is_normal() { s } else { 1.0 }
}

/// The formulation of the module documentation (`Mode::Power`), or its torque-scale variant.
fn build<D: DimName>(problem: &Problem, r: &Reduced<D>, sigma: f64, mode: Mode) -> Form
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let n_arms = r.n_arms();
    let s_col = n_arms * m;
    let n = if mode == Mode::TorqueScale { s_col + 1 } else { s_col };
    let mut rows = Rows::default();
    let mut soc_row = vec![None; n_arms];
    let mut torque_row = vec![None; n_arms];

    // 1. Zero cone: sum_k g_k = alpha / sigma (26), (30); g_k = 0 for zero caps.
    let zero_arms: Vec<usize> = (0..n_arms).filter(|&k| r.cap[k] == Some(0.0)).collect();
    push_balance_rows(&mut rows, r, sigma, &zero_arms);

    // 2. Nonnegative cone: torque boxes, tau_k = d_k + J_k^T f_k (21), d_k = C_k - J_k^T o_k.
    let first = rows.b.len();
    for (k, arm) in problem.arms().iter().enumerate() {
        let Some(limit) = &arm.torque_limit else { continue };
        torque_row[k] = Some(rows.b.len());
        let jac = &arm.jacobian;
        let offset = torque_offset(problem, r, k);
        for j in 0..arm.joints() {
            let (lim, d) = (limit[j] / sigma, offset[j] / sigma);
            let (bu, bl) = match mode {
                Mode::Power => (lim - d, lim + d),
                Mode::TorqueScale => (-d, d),
            };
            let up = rows.row(bu);
            let lo = rows.row(bl);
            for i in 0..m {
                rows.entry(up, k * m + i, jac[(i, j)]);
                rows.entry(lo, k * m + i, -jac[(i, j)]);
            }
            if mode == Mode::TorqueScale {
                rows.entry(up, s_col, -lim);
                rows.entry(lo, s_col, -lim);
            }
        }
    }
    if rows.b.len() > first {
        rows.cones.push(NonnegativeConeT(rows.b.len() - first));
    }

    // 3. Second-order cones: ||L_k^T g_k|| <= sqrt(cap_k) / sigma, i.e. (39).
    for k in 0..n_arms {
        let Some(cap) = r.cap[k] else { continue };
        if cap <= 0.0 {
            continue;
        }
        soc_row[k] = Some(rows.row(cap.sqrt() / sigma));
        push_chol_rows(&mut rows, r, k, -1.0);
        rows.cones.push(SecondOrderConeT(m + 1));
    }

    // Objective.
    let mut p = Triplets::default();
    let mut q = vec![0.0; n];
    match mode {
        Mode::Power => {
            // 1/2 x^T P x = sum_k g_k^T A_k g_k: P = blockdiag(2 A_k), upper triangle.
            for (k, a) in r.a.iter().enumerate() {
                for col in 0..m {
                    for row in 0..=col {
                        let v = 2.0 * a[(row, col)];
                        if v != 0.0 {
                            p.i.push(k * m + row);
                            p.j.push(k * m + col);
                            p.v.push(v);
                        }
                    }
                }
            }
        }
        Mode::TorqueScale => q[s_col] = 1.0,
    }
    Form {
        n_arms,
        n,
        p,
        q,
        rows,
        soc_row,
        torque_row,
    }
}

/// Infeasible, no wrenches: the dispatcher substitutes the balanced distribution and `s*`.
fn infeasible_empty<D: DimName>(n_arms: usize, iterations: usize) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D>,
{
    let mut s = ReducedSolution::optimal(Vec::new());
    s.status = Status::Infeasible;
    s.cap_multipliers = vec![0.0; n_arms];
    s.iterations = iterations;
    s
}

/// No usable answer (the dispatcher reports the status without wrenches).
fn failed<D: DimName>(note: &str, iterations: usize) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D>,
{
    let mut s = ReducedSolution::optimal(Vec::new());
    s.status = Status::IterationLimit;
    s.iterations = iterations;
    s.notes.push(note.into());
    s
}

/// Why a problem is (or may be) infeasible, from the auxiliary solves.
enum Diagnosis<D: DimName>
where
    DefaultAllocator: Allocator<D>,
{
    /// The caps alone are feasible; the torque limits would have to be scaled by `s_tau`;
    /// `f` minimises the largest `|tau| / limit` subject to the caps.
    TorqueLimits {
        s_tau: f64,
        f: Vec<OVector<f64, D>>,
        iterations: usize,
    },
    /// The caps alone are infeasible (`s_star` when it was computed).
    Caps { s_star: Option<f64>, iterations: usize },
    /// Undetermined (an auxiliary solve failed) or, when not `certified`, feasible.
    Unknown { why: String, iterations: usize },
}

/// Diagnose infeasibility (module documentation, "Statuses"). `certified`: Clarabel proved
/// the main problem infeasible; then without torque limits the caps are the cause and no
/// further solve is needed. Otherwise (the main solve failed numerically) the oracles
/// decide: the torque-scale solve with torque limits, [`cap_scale_socp`] without.
fn diagnose<D: DimName>(
    problem: &Problem,
    r: &Reduced<D>,
    sigma: f64,
    settings: &Settings,
    certified: bool,
) -> Diagnosis<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    if !problem.has_torque_limits() {
        if certified {
            return Diagnosis::Caps {
                s_star: None,
                iterations: 0,
            };
        }
        return match cap_scale_socp(r, settings) {
            Some((s_star, _)) if s_star > 1.0 + ORACLE_MARGIN => Diagnosis::Caps {
                s_star: Some(s_star),
                iterations: 0,
            },
            Some((s_star, _)) => Diagnosis::Unknown {
                why: format!("s* = {s_star:.8} <= 1: feasible"),
                iterations: 0,
            },
            None => Diagnosis::Unknown {
                why: "no caps, no torque limits: feasible".into(),
                iterations: 0,
            },
        };
    }
    let form = build(problem, r, sigma, Mode::TorqueScale);
    let out = match form.solve(settings) {
        Ok(o) => o,
        Err(e) => {
            return Diagnosis::Unknown {
                why: format!("torque-scale solve refused: {e}"),
                iterations: 0,
            };
        }
    };
    let iterations = out.iterations;
    match out.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let s_tau = out.x[form.n - 1];
            match form.forces::<D>(&out.x, sigma) {
                Some(f) if s_tau.is_finite() => Diagnosis::TorqueLimits { s_tau, f, iterations },
                _ => Diagnosis::Unknown {
                    why: "torque-scale solve: non-finite answer".into(),
                    iterations,
                },
            }
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible if problem.has_caps() => {
            Diagnosis::Caps {
                s_star: None,
                iterations,
            }
        }
        other => {
            // Fall back on s* for the caps alone.
            let why = format!("torque-scale solve: {other}");
            match cap_scale_socp(r, settings) {
                Some((s_star, _)) if s_star > 1.0 + ORACLE_MARGIN => Diagnosis::Caps {
                    s_star: Some(s_star),
                    iterations,
                },
                Some((s_star, _)) => Diagnosis::Unknown {
                    why: format!("{why}; s* = {s_star:.8}"),
                    iterations,
                },
                None => Diagnosis::Unknown { why, iterations },
            }
        }
    }
}

/// Margin by which an oracle's scale must exceed 1 to overrule a failed main solve.
const ORACLE_MARGIN: f64 = 1e-6;

/// The answer for a problem Clarabel proved infeasible (module documentation, "Statuses").
fn diagnose_infeasible<D: DimName>(
    problem: &Problem,
    r: &Reduced<D>,
    sigma: f64,
    settings: &Settings,
    iterations: usize,
) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n_arms = r.n_arms();
    match diagnose(problem, r, sigma, settings, true) {
        Diagnosis::TorqueLimits {
            s_tau,
            f,
            iterations: iters,
        } => torque_infeasible(problem, f, s_tau, iterations + iters),
        Diagnosis::Caps { iterations: iters, .. } => {
            let mut s = infeasible_empty(n_arms, iterations + iters);
            s.notes.push(if problem.has_torque_limits() {
                format!(
                    "caps are infeasible by themselves, even without torque limits (second solve, \
                     {iters} iterations); the balanced distribution ignores torque limits"
                )
            } else {
                "caps are infeasible (the problem has no torque limits)".into()
            });
            s
        }
        Diagnosis::Unknown { why, iterations: iters } => {
            let why = format!("infeasible; the cause could not be determined ({why})");
            if problem.has_caps() {
                let mut s = infeasible_empty(n_arms, iterations + iters);
                s.notes.push(why);
                s
            } else {
                // Never return an empty f without caps: the dispatcher only fills it in for
                // capped problems. The unconstrained distribution is the reference.
                let mut s = closed_form::unconstrained(r);
                if s.f.len() != n_arms {
                    return failed(&why, iterations + iters);
                }
                s.status = Status::Infeasible;
                s.equality_multiplier = None;
                s.iterations = iterations + iters;
                s.notes.push(why);
                s.notes.push("wrenches are the unconstrained distribution (36)".into());
                s
            }
        }
    }
}

/// Infeasible because of the torque limits: `f` from the torque-scale solve.
fn torque_infeasible<D: DimName>(
    problem: &Problem,
    f: Vec<OVector<f64, D>>,
    s_tau: f64,
    iterations: usize,
) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D>,
{
    let has_caps = problem.has_caps();
    let mut s = ReducedSolution::optimal(f);
    s.status = Status::Infeasible;
    s.iterations = iterations;
    s.notes.push(format!(
        "torque limits make the problem infeasible{}: they would have to be scaled by {s_tau:.8} \
         (second solve); wrenches minimise the largest |tau|/limit{}",
        if has_caps { " (the caps alone are feasible)" } else { "" },
        if has_caps { " subject to the caps" } else { "" },
    ));
    s
}

/// Clarabel failed (numerical error, no progress, ...): let the oracles decide whether the
/// problem is infeasible; `None` if they find it feasible or cannot tell.
fn diagnose_failure<D: DimName>(
    problem: &Problem,
    r: &Reduced<D>,
    sigma: f64,
    settings: &Settings,
    clarabel: SolverStatus,
    iterations: usize,
) -> Result<ReducedSolution<D>, String>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let because = format!("Clarabel stopped with status {clarabel} after {iterations} iterations");
    match diagnose(problem, r, sigma, settings, false) {
        Diagnosis::TorqueLimits {
            s_tau,
            f,
            iterations: iters,
        } if s_tau > 1.0 + ORACLE_MARGIN => {
            let mut s = torque_infeasible(problem, f, s_tau, iterations + iters);
            s.notes
                .insert(0, format!("{because}; the torque-scale solve shows infeasibility"));
            Ok(s)
        }
        Diagnosis::TorqueLimits { s_tau, .. } => {
            Err(format!("the torque-scale solve finds it feasible (s_tau = {s_tau:.8})"))
        }
        Diagnosis::Caps {
            s_star,
            iterations: iters,
        } => {
            let mut s = infeasible_empty(r.n_arms(), iterations + iters);
            s.notes.push(format!(
                "{because}; the caps are infeasible by themselves{}",
                s_star.map_or(String::new(), |x| format!(" (s* = {x:.8})"))
            ));
            Ok(s)
        }
        Diagnosis::Unknown { why, .. } => Err(why),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributor::problem::Arm;
    use nalgebra::{DMatrix, U3};

    /// The raw SOC-dual conversion `lambda_k = sigma z0 / (2 sqrt(cap_k))` (before the
    /// polish): it must agree with the polished (exact) multiplier to the interior-point
    /// accuracy, and with the alternative reading `-z1.u / (2 |u|^2)` of the same dual.
    #[test]
    fn raw_soc_dual_conversion() {
        let j = |s: f64, t: f64| DMatrix::from_row_slice(3, 3, &[s, 0.2, 0.0, 0.1, s, 0.3, 0.0, -0.2, t]);
        let arms = vec![
            Arm::new("a0", j(1.0, 2.0), DVector::from_vec(vec![0.1, 0.0, -0.2])).with_power_cap(2.0),
            Arm::new("a1", j(2.0, 1.0), DVector::zeros(3)).with_power_cap(3.0),
            Arm::new("a2", j(1.5, 1.5), DVector::from_vec(vec![0.0, 0.3, 0.0])),
        ];
        let p = Problem::new(DVector::from_vec(vec![6.0, -4.0, 3.0]), arms).unwrap();
        let r = Reduced::<U3>::new(&p, 1e6).unwrap();
        let settings = Settings::default();
        let sigma = force_scale(&r);
        assert!((sigma - 1.0).abs() > 0.1, "the test needs sigma != 1 to see the factor");
        let form = build(&p, &r, sigma, Mode::Power);
        let out = form.solve(&settings).unwrap();
        assert_eq!(out.status, SolverStatus::Solved);
        let raw = clarabel_point(&p, &r, &form, &out, sigma).unwrap();
        let (exact, _) = polish(&p, &r, &raw, &settings).unwrap();
        for k in 0..2 {
            let row = form.soc_row[k].unwrap();
            let m = 3;
            let z1 = &out.z[row + 1..row + 1 + m];
            let u: Vec<f64> = (0..m)
                .map(|i| (i..m).map(|jj| r.a_chol[k][(jj, i)] * out.x[k * m + jj]).sum())
                .collect();
            let zu: f64 = z1.iter().zip(&u).map(|(a, b)| a * b).sum();
            let uu: f64 = u.iter().map(|a| a * a).sum();
            let alt = -zu / (2.0 * uu);
            assert!(exact.lambda[k] > 0.1, "cap {k} binds");
            assert!(
                (raw.lambda[k] - exact.lambda[k]).abs() <= 1e-5 * exact.lambda[k],
                "{} vs {}",
                raw.lambda[k],
                exact.lambda[k]
            );
            assert!(
                (alt - raw.lambda[k]).abs() <= 1e-7 * raw.lambda[k],
                "{alt} vs {}",
                raw.lambda[k]
            );
        }
        assert!((&raw.nu - &exact.nu).norm() <= 1e-5 * exact.nu.norm());
    }
}
