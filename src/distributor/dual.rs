//! `dual`: the exact power-capped optimum (39) by Newton's method on the concave dual
//! (THEORY.md, case 2). Polynomial in N: each step costs O(N m^3 + N^2 m + N^3).
//!
//! Problem (39) in the variables of `reduced.rs`, with effective caps `c_k = P_k,max - r_k`:
//! minimise `sum_k f_k^T A_k f_k` s.t. `sum_k f_k = alpha`, `f_k^T A_k f_k <= c_k` (capped k).
//!
//! **Dual.** With `u_k = 1 + lambda_k` (`u_k = 1` for uncapped arms), stationarity
//! `2 u_k A_k f_k + nu = 0` and `sum f_k = alpha` give `f_k = A_k^-1 z / u_k`, `nu = -2 z`,
//! `z = M(u)^-1 alpha`, `M(u) = sum_k A_k^-1 / u_k`, and the dual function
//! `d(lambda) = phi(u) - sum_k lambda_k c_k` with `phi(u) = alpha^T M(u)^-1 alpha`
//! (THEORY.md case 2; (29) at `u = 1`). `d` is concave; maximise it over `lambda >= 0`.
//!
//! **Derivatives of phi** (shared with `balanced.rs`, where `u = mu`). Write `L_i = f_i^T A_i
//! f_i = z^T A_i^-1 z / u_i^2` (arm i's load). From `dM/du_i = -A_i^-1 / u_i^2`:
//! - `d phi / du_i = -alpha^T M^-1 (dM/du_i) M^-1 alpha = z^T A_i^-1 z / u_i^2 = L_i`, so the
//!   dual gradient is `L_i - c_i` (THEORY.md: `P_i(lambda) - P_i,max`);
//! - `dz/du_j = -M^-1 (dM/du_j) z = M^-1 f_j / u_j`, hence
//!   `H_ij = dL_i/du_j = 2 f_i^T M^-1 f_j / (u_i u_j) - 2 delta_ij L_i / u_i`.
//! - Concavity: with `v = sum_i x_i f_i / u_i`, `x^T H x = 2 (v^T M^-1 v - sum_i x_i^2 L_i / u_i)`.
//!   By (28) with `A_i -> u_i A_i`, `v^T M^-1 v` is the least `sum_i g_i^T u_i A_i g_i` over
//!   splits `sum g_i = v`, and `g_i = x_i f_i / u_i` is one split, of value
//!   `sum_i x_i^2 L_i / u_i`: so `H <= 0`. Equality needs that split to be optimal, i.e.
//!   `x` proportional to `u`: `phi` is homogeneous of degree 1 (`M(t u) = M(u) / t`), `H u = 0`,
//!   and `H` is definite on any subset of arms that leaves one arm out.
//!
//! **Algorithm.** Projected Newton for bound constraints (Bertsekas, SIAM J. Control Optim.
//! 20(2), 1982): arms at `lambda_k = 0` whose gradient points outward are held (direction
//! `-lambda_k`), the rest take a Newton step on their block of `-H`; Armijo backtracking along
//! the projected arc `max(0, lambda + t p)`. The step first tried is Newton on the equivalent
//! equations `P_k^-1/2 = c_k^-1/2` (exact in one step for identical arms, where `P_k^-1/2` is
//! affine in `lambda_k`; fewer steps in general), the plain one if that is not an ascent
//! direction. Start: `lambda_k = sqrt(L0_k / c_k) - 1` from the unconstrained loads `L0`.
//! When every arm is capped and free, the block is singular along `u` (homogeneity); along
//! that ray `d` is linear with slope `d(lambda) - sum c_k < 0` for a feasible problem (weak
//! duality: `d <= p* <= sum c`), so the exact line search is `u <- u / min_k u_k`, and the arm
//! reaching `lambda = 0` is held for that step. Stop: natural KKT residual
//! `max_k |lambda_k - max(0, lambda_k + (L_k - c_k) / c_k)| <= tol` (primal feasibility and
//! complementarity relative to the caps; stationarity and `sum f = alpha` hold by construction).
//!
//! **Policies.** Fast path: the unconstrained optimum (36) when it meets every cap.
//! Feasibility is decided first (`balanced.rs`): the balanced dual multipliers `mu` certify
//! infeasibility when `g(mu) = phi(mu) + mu . r > 1 + tol`, i.e. `phi(mu) > sum mu_k c_k`, so
//! `d` grows without bound along `1 + lambda = t mu` (THEORY.md "Feasibility"); the status is
//! then `infeasible` with `s*` and the balanced distribution that test computed (the
//! dispatcher's infeasible policy, which other capped methods leave to the dispatcher). Arms
//! with an effective cap `c_k <= tol P_k,max` (zero caps) carry `f_k = 0` and leave the dual
//! (their multiplier is unbounded; reported as 0 with a note). If Newton
//! fails while `s* >= 1 - 100 tol` (the feasible set is numerically one point) the balanced
//! distribution is returned.

use nalgebra::{DefaultAllocator, DimName, OMatrix, OVector, allocator::Allocator};

use super::balanced;
use super::cap_scale;
use super::closed_form;
use super::reduced::Reduced;
use super::solution::{BALANCED_FALLBACK_NOTE, ReducedSolution};
use super::spd;
use super::status::{Settings, Status};

/// Armijo sufficient-increase fraction.
const ARMIJO: f64 = 1e-4;
/// Relative predicted gain below which function values are round-off noise (full step).
pub(crate) const FLAT: f64 = 1e-11;
/// Largest number of step halvings in one line search.
const MAX_HALVINGS: usize = 60;

/// Evaluator of `phi(u) = alpha^T M(u)^-1 alpha` (THEORY.md case 2) and its derivatives over a
/// subset of the arms, with buffers allocated once (N entries) and reused at every point.
pub(crate) struct Phi<D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// `z = M(u)^-1 alpha` (m).
    pub z: OVector<f64, D>,
    /// `phi(u) = alpha^T z`, (N m)^2 (the power unit).
    pub value: f64,
    /// `f_i = A_i^-1 z / u_i` per listed arm (m each): the minimiser of `sum u_i f_i^T A_i f_i`.
    pub f: Vec<OVector<f64, D>>,
    /// `L_i = f_i^T A_i f_i = d phi / du_i` per listed arm.
    pub load: Vec<f64>,
    /// `H_ij = d^2 phi / du_i du_j`, n x n row-major (n = number of listed arms).
    pub hess: Vec<f64>,
    /// Scratch space of the Newton solvers (taken out with `std::mem::take` while in use).
    pub work: Work,
    /// Cholesky factor of `M(u)` at the last point (`spd.rs`), valid when `chol_ok`.
    chol: OMatrix<f64, D, D>,
    chol_ok: bool,
    scratch: Vec<OVector<f64, D>>,
}

/// Scratch vectors of the Newton solvers, allocated once per solve.
#[derive(Debug, Default)]
pub(crate) struct Work {
    /// Seven vectors of N entries, back to back.
    v: Vec<f64>,
    /// Two N x N row-major matrices, back to back: a system and its Cholesky factor.
    m: Vec<f64>,
    /// N flags.
    flags: Vec<bool>,
    /// Up to N indices.
    idx: Vec<usize>,
}

impl Work {
    fn new(n: usize) -> Self {
        Work { v: vec![0.0; 7 * n], m: vec![0.0; 2 * n * n], flags: vec![false; n], idx: Vec::with_capacity(n) }
    }

    /// The first `n` entries of the seven vectors, the two matrices, `n` flags and the
    /// index list (`n <= N`).
    #[allow(clippy::type_complexity)]
    pub fn split(&mut self, n: usize) -> ([&mut [f64]; 7], &mut [f64], &mut [f64], &mut [bool], &mut Vec<usize>) {
        let cap = self.v.len() / 7;
        let mut rest: &mut [f64] = &mut self.v;
        let mut out: [&mut [f64]; 7] = Default::default();
        for o in out.iter_mut() {
            let (a, b) = std::mem::take(&mut rest).split_at_mut(cap);
            *o = &mut a[..n];
            rest = b;
        }
        let (sys, fac) = self.m.split_at_mut(cap * cap);
        (out, sys, fac, &mut self.flags[..n], &mut self.idx)
    }
}

impl<D: DimName> Phi<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// Grow the buffers to hold at least `n` arms (no-op when they already do). Every
    /// buffer is written before it is read within an evaluation or a Newton solve, so a
    /// reused evaluator gives the same results as a fresh one.
    pub fn ensure(&mut self, n: usize) {
        if self.f.len() < n {
            self.f.resize(n, OVector::<f64, D>::zeros());
            self.scratch.resize(n, OVector::<f64, D>::zeros());
            self.load.resize(n, 0.0);
            self.hess.resize(n * n, 0.0);
        }
        if self.work.v.len() / 7 < n {
            self.work = Work::new(n);
        }
    }

    /// Buffers for up to `n` arms.
    pub fn new(n: usize) -> Self {
        Phi {
            z: OVector::<f64, D>::zeros(),
            value: 0.0,
            f: vec![OVector::<f64, D>::zeros(); n],
            load: vec![0.0; n],
            hess: vec![0.0; n * n],
            work: Work::new(n),
            chol: OMatrix::<f64, D, D>::zeros(),
            chol_ok: false,
            scratch: vec![OVector::<f64, D>::zeros(); n],
        }
    }

    /// Evaluate `z`, `phi`, `f_i`, `L_i` at `u` (`u[i] > 0` belongs to arm `arms[i]`).
    /// Returns false when `M(u)` is not numerically positive definite or a value overflows.
    pub fn point(&mut self, r: &Reduced<D>, arms: &[usize], u: &[f64]) -> bool {
        let mut m = OMatrix::<f64, D, D>::zeros();
        for (i, &k) in arms.iter().enumerate() {
            let w = 1.0 / u[i];
            for (x, y) in m.as_mut_slice().iter_mut().zip(r.a_inv[k].as_slice()) {
                *x += w * y; // M(u) = sum A_k^-1 / u_k
            }
        }
        self.chol_ok = spd::cholesky_into(&m, &mut self.chol);
        if !self.chol_ok {
            return false;
        }
        self.z.copy_from(&r.alpha);
        spd::solve_mut(&self.chol, &mut self.z); // z = M(u)^-1 alpha
        self.value = r.alpha.dot(&self.z);
        let mut ok = self.value.is_finite();
        for (i, &k) in arms.iter().enumerate() {
            let w = 1.0 / u[i];
            self.f[i].gemv(w, &r.a_inv[k], &self.z, 0.0); // f_i = A_i^-1 z / u_i
            self.load[i] = w * self.f[i].dot(&self.z); // L_i = z^T A_i^-1 z / u_i^2
            ok &= self.load[i].is_finite();
        }
        ok
    }

    /// Fill `hess` at the last point: `H_ij = 2 f_i^T M^-1 f_j / (u_i u_j) - 2 delta_ij L_i / u_i`
    /// (module doc). Returns false if no point has been evaluated.
    pub fn hessian(&mut self, u: &[f64]) -> bool {
        let n = u.len();
        if !self.chol_ok {
            return false;
        }
        for j in 0..n {
            self.scratch[j].copy_from(&self.f[j]);
            spd::solve_mut(&self.chol, &mut self.scratch[j]); // M^-1 f_j
        }
        for i in 0..n {
            for j in 0..=i {
                let h = 2.0 * self.f[i].dot(&self.scratch[j]) / (u[i] * u[j]);
                self.hess[i * n + j] = h;
                self.hess[j * n + i] = h;
            }
            self.hess[i * n + i] -= 2.0 * self.load[i] / u[i];
        }
        true
    }

    /// Write the block `-H[idx, idx]` (row-major, `idx.len()` square) into `out`: the free
    /// block of the dual Newton system, without the rows of held arms. False if no point.
    pub fn neg_hessian_block(&mut self, u: &[f64], idx: &[usize], out: &mut [f64]) -> bool {
        let nf = idx.len();
        if !self.chol_ok {
            return false;
        }
        for &j in idx {
            self.scratch[j].copy_from(&self.f[j]);
            spd::solve_mut(&self.chol, &mut self.scratch[j]); // M^-1 f_j
        }
        for (a, &i) in idx.iter().enumerate() {
            for (b, &j) in idx.iter().enumerate().take(a + 1) {
                let h = 2.0 * self.f[i].dot(&self.scratch[j]) / (u[i] * u[j]);
                out[a * nf + b] = -h;
                out[b * nf + a] = -h;
            }
            out[a * nf + a] += 2.0 * self.load[i] / u[i];
        }
        true
    }
}

/// `x . y` with four independent accumulators (vectorisable; the rows of the dense N x N
/// systems are contiguous), over the common length of the two slices.
#[inline]
pub(crate) fn dot(x: &[f64], y: &[f64]) -> f64 {
    let n = x.len().min(y.len());
    let (x, y) = (&x[..n], &y[..n]);
    let mut acc = [0.0f64; 4];
    let (xc, yc) = (x.chunks_exact(4), y.chunks_exact(4));
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (a, b) in xc.zip(yc) {
        for l in 0..4 {
            acc[l] += a[l] * b[l];
        }
    }
    let mut s = (acc[0] + acc[1]) + (acc[2] + acc[3]);
    for (a, b) in xr.iter().zip(yr) {
        s += a * b;
    }
    s
}

/// In-place Cholesky factorisation `A = L L^T` of a dense symmetric n x n row-major matrix
/// (lower triangle read and overwritten). False when `A` is not numerically positive definite.
pub(crate) fn chol_factor(n: usize, a: &mut [f64]) -> bool {
    for j in 0..n {
        let rj = &a[j * n..j * n + j];
        let d = a[j * n + j] - dot(rj, rj);
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let (head, tail) = a.split_at_mut(i * n);
            let s = tail[j] - dot(&tail[..j], &head[j * n..j * n + j]);
            tail[j] = s / d;
        }
    }
    true
}

/// Solve `L L^T x = b` in place with the factor of [`chol_factor`].
pub(crate) fn chol_solve(n: usize, l: &[f64], b: &mut [f64]) {
    for i in 0..n {
        let s = b[i] - dot(&l[i * n..i * n + i], &b[..i]);
        b[i] = s / l[i * n + i];
    }
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

/// Factor the symmetric positive semidefinite `sys` (n x n) into `fac`, adding
/// `delta * max_i sys_ii` to the diagonal (delta = 0, then 1e-14, 1e-12, ...) until it works.
pub(crate) fn chol_regularised(n: usize, sys: &[f64], fac: &mut [f64]) -> bool {
    let scale = (0..n).map(|i| sys[i * n + i].abs()).fold(0.0, f64::max).max(f64::MIN_POSITIVE);
    let mut delta = 0.0;
    for _ in 0..8 {
        fac[..n * n].copy_from_slice(&sys[..n * n]);
        for i in 0..n {
            fac[i * n + i] += delta * scale;
        }
        if chol_factor(n, fac) {
            return true;
        }
        delta = if delta == 0.0 { 1e-14 } else { delta * 100.0 };
    }
    false
}

/// How the Newton iteration ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Outcome {
    /// Natural KKT residual below the tolerance.
    Converged,
    /// `d(lambda) > sum_k c_k`: the caps cannot be met (weak duality).
    Infeasible,
    /// The line search found no increase (round-off level).
    Stalled,
    /// `max_iterations` Newton steps.
    Limit,
    /// `M(lambda)` lost positive definiteness or overflowed.
    Failed,
}

/// Projected Newton on `d(lambda)` over the arms `arms`, `cap[i]` the effective cap of
/// `arms[i]` (`None`: uncapped, `lambda = 0`). `lambda` (per listed arm) is the start and the
/// result; on return `ev` holds the point at `lambda`. Returns the outcome, the Newton steps
/// and the final natural residual `max_i |lambda_i - max(0, lambda_i + (L_i - c_i) / c_i)|`.
fn newton<D: DimName>(
    r: &Reduced<D>,
    arms: &[usize],
    cap: &[Option<f64>],
    lambda: &mut [f64],
    ev: &mut Phi<D>,
    settings: &Settings,
) -> (Outcome, usize, f64)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let mut work = std::mem::take(&mut ev.work);
    let out = newton_in(r, arms, cap, lambda, ev, &mut work, settings);
    ev.work = work;
    out
}

/// [`newton`] with its scratch space.
fn newton_in<D: DimName>(
    r: &Reduced<D>,
    arms: &[usize],
    cap: &[Option<f64>],
    lambda: &mut [f64],
    ev: &mut Phi<D>,
    work: &mut Work,
    settings: &Settings,
) -> (Outcome, usize, f64)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = arms.len();
    let tol = settings.tolerance;
    let any_uncapped = cap.iter().any(Option::is_none);
    let sum_c: f64 = cap.iter().flatten().sum();
    let c = |i: usize| cap[i].unwrap_or(0.0);
    let ([u, trial, u_trial, grad, step, ..], sys, fac, free, idx) = work.split(n);
    for i in 0..n {
        u[i] = 1.0 + lambda[i];
    }
    if !ev.point(r, arms, u) {
        return (Outcome::Failed, 0, f64::INFINITY);
    }
    let mut it = 0;
    loop {
        // Gradient L_i - c_i (THEORY.md case 2) and the natural residual of the KKT system.
        let mut res: f64 = 0.0;
        for i in 0..n {
            grad[i] = if cap[i].is_some() { ev.load[i] - c(i) } else { 0.0 };
            if cap[i].is_some() {
                let g = grad[i] / c(i);
                res = res.max(if lambda[i] + g > 0.0 { g.abs() } else { lambda[i] });
            }
        }
        if res <= tol {
            return (Outcome::Converged, it, res);
        }
        if it >= settings.max_iterations {
            return (Outcome::Limit, it, res);
        }
        it += 1;
        let mut d = ev.value - (0..n).map(|i| lambda[i] * c(i)).sum::<f64>();
        // Bertsekas' epsilon-active set: at the bound with the gradient pointing outward.
        let eps = res.min(1e-3);
        for i in 0..n {
            free[i] = cap[i].is_some() && !(lambda[i] <= eps && grad[i] <= 0.0);
        }
        if !any_uncapped && free.iter().all(|&x| x) {
            if d > sum_c * (1.0 + tol) {
                return (Outcome::Infeasible, it, res); // weak duality: d <= p* <= sum c
            }
            // Exact line search along the ray u -> t u (d linear there, slope d - sum c < 0).
            let (j, umin) =
                u.iter().copied().enumerate().fold((0, f64::INFINITY), |a, b| if b.1 < a.1 { b } else { a });
            if umin > 1.0 {
                for i in 0..n {
                    u[i] = if i == j { 1.0 } else { u[i] / umin };
                    lambda[i] = u[i] - 1.0;
                }
                if !ev.point(r, arms, u) {
                    return (Outcome::Failed, it, res);
                }
                for (i, g) in grad.iter_mut().enumerate() {
                    *g = ev.load[i] - c(i);
                }
                d = ev.value - (0..n).map(|i| lambda[i] * c(i)).sum::<f64>();
            }
            free[j] = false;
        }
        // Newton step on the free block, held arms move to 0 (p_A = -lambda_A). First try
        // Newton on the equivalent equations P_k^-1/2 = c_k^-1/2 (Jacobian: a positive row
        // scaling of H): (-H_FF) p_F = g~_F, g~_k = 2 P_k (sqrt(P_k / c_k) - 1). With identical
        // arms P_k(lambda_k)^-1/2 is affine, so this converges in one step there and in fewer
        // steps in general (g~ = g (1 + O(g)): the same local quadratic convergence). If that
        // direction is not an ascent direction or its line search fails, the plain Newton
        // step (-H_FF) p_F = g_F.
        idx.clear();
        idx.extend((0..n).filter(|&i| free[i]));
        let nf = idx.len();
        if !ev.neg_hessian_block(u, idx, sys) {
            return (Outcome::Failed, it, res);
        }
        if nf > 0 && !chol_regularised(nf, sys, fac) {
            return (Outcome::Failed, it, res);
        }
        let mut accepted = false;
        for transformed in [true, false] {
            for (a, &i) in idx.iter().enumerate() {
                let (l, ci) = (ev.load[i], c(i));
                trial[a] = if transformed && cap[i].is_some() && l > 0.0 { 2.0 * l * ((l / ci).sqrt() - 1.0) } else { grad[i] };
            }
            chol_solve(nf, fac, &mut trial[..nf]);
            let mut slope = 0.0;
            for i in 0..n {
                step[i] = if cap[i].is_none() { 0.0 } else { -lambda[i] };
            }
            for (a, &i) in idx.iter().enumerate() {
                step[i] = trial[a];
                slope += grad[i] * trial[a];
            }
            if slope.is_nan() || slope < 0.0 {
                continue;
            }
            // Armijo backtracking along the projected arc lambda(t) = max(0, lambda + t p).
            let mut t = 1.0;
            for _ in 0..MAX_HALVINGS {
                for i in 0..n {
                    trial[i] = (lambda[i] + t * step[i]).max(0.0);
                    u_trial[i] = 1.0 + trial[i];
                }
                if ev.point(r, arms, u_trial) {
                    let d_t = ev.value - (0..n).map(|i| trial[i] * c(i)).sum::<f64>();
                    let held: f64 = (0..n).filter(|&i| !free[i]).map(|i| grad[i] * (trial[i] - lambda[i])).sum();
                    // Near the optimum the predicted gain drops below the round-off of d:
                    // there Newton converges locally and the full step is taken.
                    let flat = slope + held <= FLAT * (d.abs() + ev.value.abs());
                    if flat || d_t >= d + ARMIJO * (t * slope + held) {
                        accepted = true;
                        break;
                    }
                }
                t *= 0.5;
            }
            if accepted {
                break;
            }
        }
        if !accepted {
            let ok = ev.point(r, arms, u);
            return (if ok { Outcome::Stalled } else { Outcome::Failed }, it, res);
        }
        lambda.copy_from_slice(trial);
        u.copy_from_slice(u_trial);
    }
}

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

/// Exact power-capped optimum of (39) by Newton on the concave dual (module doc).
///
/// Returns status `optimal` with `f` (N vectors of length m, equivalent Cartesian forces),
/// `cap_multipliers = lambda` (N, dimensionless, 0 for uncapped and slack arms),
/// `equality_multiplier = -2 z` (m), `iterations` = Newton steps and `cap_scale_needed = s*`;
/// `infeasible` with `s*` (`None` when no scale suffices) and the balanced distribution as
/// `f` (the least-overloaded one, computed by the feasibility test; `cap_multipliers` zero)
/// when the caps cannot be met; `iteration_limit` with the last iterate.
pub fn dual<D: DimName>(r: &Reduced<D>, settings: &Settings) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    dual_with(r, settings, &mut Phi::new(r.n_arms()))
}

/// [`dual`] with the evaluator `ev` (grown to N arms if needed, then reused: the
/// `Distributor` keeps one across solves). Same result as [`dual`].
pub(crate) fn dual_with<D: DimName>(r: &Reduced<D>, settings: &Settings, ev: &mut Phi<D>) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms();
    let tol = settings.tolerance;
    // Fast path: lambda = 0, the closed form (36), when it already meets every cap.
    let unconstrained = closed_form::unconstrained(r);
    if unconstrained.status != Status::Optimal {
        return unconstrained;
    }
    // Unconstrained loads L0_k = f_k^T A_k f_k = f_k . z0, since A_k f_k = z0 = -nu / 2 (36).
    let l0: Vec<f64> = (0..n)
        .map(|k| match &unconstrained.equality_multiplier {
            Some(nu) => -0.5 * unconstrained.f[k].dot(nu),
            None => r.load(k, &unconstrained.f[k]),
        })
        .collect();
    let meets = |k: usize, c: f64| l0[k] <= if c > 0.0 { c * (1.0 + tol) } else { 0.0 };
    if (0..n).all(|k| r.cap[k].is_none_or(|c| meets(k, c))) {
        return unconstrained;
    }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distributor::problem::{Arm, Problem};
    use nalgebra::{DMatrix, DVector, U3};

    /// The analytic gradient and Hessian of phi (module doc) against central differences.
    #[test]
    fn derivatives_match_finite_differences() {
        let j = |s: f64| DMatrix::from_fn(3, 3, |a, b| if a == b { 2.0 + s } else { 0.3 * (a as f64 - b as f64) + s * 0.1 });
        let arms = (0..3).map(|k| Arm::new(format!("a{k}"), j(k as f64), DVector::zeros(3))).collect();
        let p = Problem::new(DVector::from_vec(vec![1.0, -2.0, 0.5]), arms).unwrap();
        let r = Reduced::<U3>::new(&p, 1e6).unwrap();
        let idx = [0, 1, 2];
        let u = [1.3, 2.0, 0.7];
        let mut ev = Phi::<U3>::new(3);
        assert!(ev.point(&r, &idx, &u) && ev.hessian(&u));
        let (load, hess) = (ev.load.clone(), ev.hess.clone());
        let h = 1e-5;
        for j in 0..3 {
            let mut up = u;
            let mut dn = u;
            up[j] += h;
            dn[j] -= h;
            assert!(ev.point(&r, &idx, &up));
            let (vp, lp) = (ev.value, ev.load.clone());
            assert!(ev.point(&r, &idx, &dn));
            let (vm, lm) = (ev.value, ev.load.clone());
            assert!(((vp - vm) / (2.0 * h) - load[j]).abs() < 1e-7 * load[j].abs().max(1.0));
            for i in 0..3 {
                let fd = (lp[i] - lm[i]) / (2.0 * h);
                assert!((fd - hess[i * 3 + j]).abs() < 1e-6, "H[{i}{j}] {fd} vs {}", hess[i * 3 + j]);
            }
        }
        // Homogeneity: H u = 0.
        for i in 0..3 {
            let hu: f64 = (0..3).map(|j| hess[i * 3 + j] * u[j]).sum();
            assert!(hu.abs() < 1e-12 * load.iter().sum::<f64>());
        }
    }
}
