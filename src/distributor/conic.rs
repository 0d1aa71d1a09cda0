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
//! a force (or torque) divided by `sigma`. [`Settings::tolerance`] is used as Clarabel's gap
//! (absolute and relative) and feasibility tolerance, so it is relative to `P_min`.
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
//!   (dimensionless; `z0 / (2 sqrt(cap_k))` in unscaled units). Checked numerically by the
//!   stationarity tests in `tests/conic.rs`.
//! - Arms with an effective cap of exactly 0 get `lambda_k = 0` and a note: `f_k = 0` is
//!   forced and the cap has no finite multiplier in this normalisation.
//!
//! # Statuses
//! `Solved` -> `optimal`; `AlmostSolved` -> `optimal` with a note (reduced accuracy);
//! `PrimalInfeasible`/`AlmostPrimalInfeasible` -> `infeasible`; `MaxIterations` ->
//! `iteration_limit` (last iterate); anything else -> `iteration_limit` with a note naming
//! Clarabel's status (wrenches are the last iterate when it is finite, none otherwise).
//!
//! On infeasibility with torque limits present, a second, cheap solve decides the cause:
//! minimise the common torque-limit scale `s_tau` (`|tau_k,j| <= s_tau limit_k,j`) subject to
//! the caps. If that is infeasible, the caps alone are infeasible: `f` is returned empty and
//! the dispatcher fills in the balanced distribution and `s*`. Otherwise the caps alone are
//! feasible and the torque limits cause the infeasibility: `f` is that minimiser (it meets
//! the caps and overloads the torque limits least, by the factor `s_tau > 1` given in a note),
//! and `s*` (computed by the dispatcher) is `<= 1`.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
    SupportedConeT::{NonnegativeConeT, SecondOrderConeT, ZeroConeT},
};
use nalgebra::{DVector, DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::closed_form;
use super::problem::Problem;
use super::reduced::Reduced;
use super::solution::ReducedSolution;
use super::status::{Settings, Status};

/// Minimum power with power caps and torque limits together (see the module documentation
/// for the formulation, the exact cone layout, the multiplier conversion and the statuses).
///
/// Returns `f_k` (m each, the reduced variables of `reduced.rs`), `cap_multipliers`
/// `lambda_k >= 0` (dimensionless, THEORY.md case 2 normalisation), `equality_multiplier`
/// `nu` (m, units of force: same convention as `closed_form.rs`, `nu = -2 M^-1 alpha` (36)
/// when nothing binds), `torque_multipliers` (per arm, per joint, signed: `+` upper bound
/// active, `-` lower; zeros for arms without limits; units of force x length / torque, i.e.
/// those of `f`, since the objective is quadratic in torque), and Clarabel's iteration count
/// (plus those of the diagnostic second solve on infeasibility).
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
        s.notes.push("caps are infeasible by themselves (no solve needed)".into());
        return s;
    }

    let sigma = force_scale(r);
    let form = build(problem, r, sigma, Mode::Power);
    let out = match form.solve(settings) {
        Ok(o) => o,
        Err(e) => return failed(&format!("socp: Clarabel refused the problem: {e}"), 0),
    };
    let mut notes = Vec::new();
    let status = match out.status {
        SolverStatus::Solved => Status::Optimal,
        SolverStatus::AlmostSolved => {
            notes.push(
                "Clarabel: AlmostSolved (reduced accuracy; the requested tolerance was not \
                 reached)"
                    .into(),
            );
            Status::Optimal
        }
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
            notes.push(format!(
                "Clarabel: iteration limit ({}) reached; wrenches are the last iterate",
                settings.max_iterations
            ));
            Status::IterationLimit
        }
        other => {
            notes.push(format!(
                "Clarabel stopped with status {other}; wrenches are the last iterate"
            ));
            Status::IterationLimit
        }
    };
    let Some(f) = form.forces::<D>(&out.x, sigma) else {
        notes.push("socp: Clarabel returned a non-finite iterate".into());
        let mut s = failed("socp: no finite iterate", out.iterations);
        s.notes = notes;
        return s;
    };

    // Multipliers (module documentation, "Multipliers").
    let finite = |v: f64| if v.is_finite() { v } else { 0.0 };
    let nu = OVector::<f64, D>::from_iterator(out.z[..D::DIM].iter().map(|z| finite(sigma * z)));
    let mut lambda = vec![0.0; n_arms];
    for k in 0..n_arms {
        match (form.soc_row[k], r.cap[k]) {
            (Some(row), Some(cap)) if cap > 0.0 => {
                lambda[k] = finite(sigma * out.z[row] / (2.0 * cap.sqrt())).max(0.0);
                {
                    let m = D::DIM;
                    let z1 = &out.z[row + 1..row + 1 + m];
                    let u: Vec<f64> = (0..m).map(|i| (0..m).map(|j| r.a_chol[k][(j, i)] * out.x[k * m + j]).sum()).collect();
                    let zu: f64 = z1.iter().zip(&u).map(|(a, b)| a * b).sum();
                    let uu: f64 = u.iter().map(|a| a * a).sum();
                    let nz1: f64 = z1.iter().map(|a| a * a).sum::<f64>().sqrt();
                    eprintln!("DBG k {k} z0 {:e} |z1| {:e} t {:e} |u| {:e} lam0 {:e} lam1 {:e} s {}", out.z[row], nz1, cap.sqrt()/sigma, uu.sqrt(), lambda[k], -zu / (2.0 * uu), out.status);
                }
            }
            (None, Some(cap)) if cap == 0.0 => notes.push(format!(
                "arm `{}`: effective cap 0 forces f_k = 0; its multiplier is undefined and \
                 reported as 0",
                problem.arms()[k].name
            )),
            _ => {}
        }
    }
    let torque: Vec<DVector<f64>> = problem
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

    let mut s = ReducedSolution::optimal(f);
    s.status = status;
    s.cap_multipliers = lambda;
    s.equality_multiplier = Some(nu);
    s.torque_multipliers = Some(torque);
    s.iterations = out.iterations;
    s.notes = notes;
    s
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
    let p_max: Vec<Option<f64>> = (0..n_arms).map(|k| r.cap[k].map(|cap| (cap + r.residual[k]).max(0.0))).collect();
    let zero_arms: Vec<usize> = (0..n_arms).filter(|&k| p_max[k] == Some(0.0)).collect();
    let s_col = n_arms * m;
    let mut rows = Rows::default();
    // 1. zero cone.
    for i in 0..m {
        let row = rows.row(r.alpha[i] / sigma);
        for k in 0..n_arms {
            rows.entry(row, k * m + i, 1.0);
        }
    }
    for &k in &zero_arms {
        for i in 0..m {
            let row = rows.row(0.0);
            rows.entry(row, k * m + i, 1.0);
        }
    }
    rows.cones.push(ZeroConeT(m * (1 + zero_arms.len())));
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
    let form = Form { n_arms, n: s_col + 1, p: Triplets::default(), q, rows, soc_row: Vec::new(), torque_row: Vec::new() };
    let out = form.solve(settings).ok()?;
    let hopeless = zero_arms.iter().any(|&k| r.residual[k] > 0.0);
    match out.status {
        SolverStatus::Solved | SolverStatus::AlmostSolved => {
            let f = form.forces::<D>(&out.x, sigma)?;
            let s = out.x[s_col];
            if !s.is_finite() {
                return None;
            }
            let s_star = if hopeless { f64::INFINITY } else { s.max(0.0) * s.max(0.0) };
            Some((s_star, f))
        }
        SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
            let u = closed_form::unconstrained(r);
            let f = if u.f.len() == n_arms { u.f } else { vec![OVector::<f64, D>::zeros(); n_arms] };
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
    iterations: usize,
}

impl Form {
    fn solve(&self, settings: &Settings) -> Result<Outcome, String> {
        let m_rows = self.rows.b.len();
        let p = CscMatrix::new_from_triplets(self.n, self.n, self.p.i.clone(), self.p.j.clone(), self.p.v.clone());
        let a = CscMatrix::new_from_triplets(
            m_rows,
            self.n,
            self.rows.a.i.clone(),
            self.rows.a.j.clone(),
            self.rows.a.v.clone(),
        );
        let mut solver = DefaultSolver::new(&p, &self.q, &a, &self.rows.b, &self.rows.cones, clarabel_settings(settings))
            .map_err(|e| format!("{e:?}"))?;
        solver.solve();
        let sol = &solver.solution;
        Ok(Outcome {
            status: sol.status,
            x: sol.x.clone(),
            z: sol.z.clone(),
            iterations: sol.iterations as usize,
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

/// Clarabel settings from ours: tolerance as gap (absolute and relative) and feasibility
/// tolerance, iteration limit, silent.
fn clarabel_settings(s: &Settings) -> DefaultSettings<f64> {
    let mut c = DefaultSettings::<f64>::default();
    let tol = s.tolerance.clamp(1e-14, 1e-2);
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
    for i in 0..m {
        let row = rows.row(r.alpha[i] / sigma);
        for k in 0..n_arms {
            rows.entry(row, k * m + i, 1.0);
        }
    }
    for &k in &zero_arms {
        for i in 0..m {
            let row = rows.row(0.0);
            rows.entry(row, k * m + i, 1.0);
        }
    }
    rows.cones.push(ZeroConeT(m * (1 + zero_arms.len())));

    // 2. Nonnegative cone: torque boxes, tau_k = d_k + J_k^T f_k (21), d_k = C_k - J_k^T o_k.
    let first = rows.b.len();
    for (k, arm) in problem.arms().iter().enumerate() {
        let Some(limit) = &arm.torque_limit else { continue };
        torque_row[k] = Some(rows.b.len());
        let jac = &arm.jacobian;
        for j in 0..arm.joints() {
            let d = arm.bias[j] - (0..m).map(|i| jac[(i, j)] * r.offset[k][i]).sum::<f64>();
            let (lim, d) = (limit[j] / sigma, d / sigma);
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
    Form { n_arms, n, p, q, rows, soc_row, torque_row }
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

/// The main solve was infeasible: find out whether the caps alone are (module docs).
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
    let has_caps = problem.has_caps();
    if !problem.has_torque_limits() {
        let mut s = infeasible_empty(n_arms, iterations);
        s.notes.push("caps are infeasible (the problem has no torque limits)".into());
        return s;
    }
    let form = build(problem, r, sigma, Mode::TorqueScale);
    let out = form.solve(settings);
    let (status, iters) = match &out {
        Ok(o) => (Some(o.status), o.iterations),
        Err(_) => (None, 0),
    };
    let total = iterations + iters;
    match (status, &out) {
        (Some(SolverStatus::Solved | SolverStatus::AlmostSolved), Ok(o)) => {
            let s_tau = o.x[form.n - 1];
            if let Some(f) = form.forces::<D>(&o.x, sigma).filter(|_| s_tau.is_finite()) {
                let mut s = ReducedSolution::optimal(f);
                s.status = Status::Infeasible;
                s.iterations = total;
                s.notes.push(format!(
                    "torque limits make the problem infeasible{}: they would have to be scaled by \
                     {s_tau:.6} (second solve, {iters} iterations); wrenches minimise the largest \
                     |tau|/limit{}",
                    if has_caps { " (the caps alone are feasible)" } else { "" },
                    if has_caps { " subject to the caps" } else { "" },
                ));
                return s;
            }
        }
        (Some(SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible), _) if has_caps => {
            let mut s = infeasible_empty(n_arms, total);
            s.notes.push(format!(
                "caps are infeasible by themselves, even without torque limits (second solve, \
                 {iters} iterations); the balanced distribution ignores torque limits"
            ));
            return s;
        }
        _ => {}
    }
    let why = format!(
        "infeasible; the cause could not be determined (second solve: {})",
        match (status, &out) {
            (Some(st), _) => format!("{st}"),
            (None, Err(e)) => e.clone(),
            _ => "no answer".into(),
        }
    );
    if has_caps {
        let mut s = infeasible_empty(n_arms, total);
        s.notes.push(why);
        s
    } else {
        // Never return an empty f without caps: the dispatcher only fills it in for capped
        // problems. The unconstrained distribution is the reference.
        let mut s = closed_form::unconstrained(r);
        if s.f.len() != n_arms {
            return failed(&why, total);
        }
        s.status = Status::Infeasible;
        s.equality_multiplier = None;
        s.iterations = total;
        s.notes.push(why);
        s.notes.push("wrenches are the unconstrained distribution (36)".into());
        s
    }
}
