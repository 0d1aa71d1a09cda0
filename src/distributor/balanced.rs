//! `balanced`: the smallest common cap scale `s*` (THEORY.md "Feasibility") and the
//! distribution that attains it, the one that minimises the largest load ratio.
//!
//! **Problem.** With `p_k = P_k,max` and residuals `r_k` (`reduced.rs`, so `P_k = f_k^T A_k f_k
//! + r_k`): `s* = min t >= 0` s.t. `sum_k f_k = alpha`, `f_k^T A_k f_k + r_k <= t p_k` for capped
//! arms; uncapped arms are unconstrained. `s* > 1` means (39) is infeasible.
//!
//! **Dual.** Lagrangian `t + sum mu_k (f_k^T A_k f_k + r_k - t p_k) + nu^T (alpha - sum f_k)`:
//! minimising over `t` forces `sum_k mu_k p_k = 1`; over an uncapped arm's `f_k` (a linear
//! term) forces `nu = 0`; over a capped arm's, `2 mu_k A_k f_k = nu`. So, with
//! `phi(mu) = alpha^T M(mu)^-1 alpha`, `M(mu) = sum_k A_k^-1 / mu_k` (as in `dual.rs`, `u = mu`):
//! `s* = max { g(mu) = phi(mu) + sum_k mu_k r_k : mu >= 0, sum_k mu_k p_k = 1 }`, where
//! `phi = 0` as soon as one arm has `mu_k = 0` or is uncapped (that arm carries `alpha` for free).
//! `g` is concave and homogeneous of degree 1, `dg/dmu_i = P_i` (the power of arm i at
//! `f_i = A_i^-1 z / mu_i`, `z = M^-1 alpha`), Hessian as in `dual.rs`; `g(mu) <= s* <= max_i
//! P_i / p_i` brackets `s*` at every `mu` (duality gap).
//!
//! **Two regimes.** Let `rho = max_k r_k / p_k` (capped arms) and `J` its arg-max. Every arm
//! has ratio `>= r_k / p_k`, so `s* >= rho`; on the boundary of the simplex `g = mu . r <= rho`.
//! - (a) `s* > rho`: the maximiser is interior, every capped arm has `mu_k > 0` and ratio `s*`,
//!   and `g` is strictly concave on the simplex (its Hessian vanishes only along `mu`), so
//!   `mu` and `f` are unique. Solved by Newton on the simplex.
//! - (b) `s* = rho`: arms `J` must carry `f_k = 0` (ratio `r_k / p_k = rho`) and the others
//!   must carry `alpha` at ratio `<= rho`. This happens iff the team without `J` reaches
//!   `s*_{-J} <= rho`, and always when an arm is uncapped. The minimiser is then not unique;
//!   we return the one obtained by recursing on the team without `J` (progressive filling):
//!   the lexicographic min-max distribution (minimise the largest ratio, then the largest
//!   among the remaining arms, ...). With uncapped arms this makes every capped arm carry
//!   `f_k = 0` (its least possible power `r_k`) and the uncapped arms share `alpha` at least
//!   power (36). The multipliers are `mu_k = 1 / (|J| p_k)` on `J`, 0 elsewhere; `nu = 0`.
//!
//! Regime test: any `mu` with `g(mu) > rho` proves (a); we try the Newton starting point, and
//! only if it fails do we solve the team without `J` (at most N nested levels: polynomial).
//! When (a) holds only through that sub-team, the maximiser sits near the vertex of `J`
//! (`mu = (1 - e) v_J + e mu_-J + ...`, `g = rho + e (s*_-J - rho) + O(e^2)`), a two-scale
//! point that Newton from a generic start can miss by sliding into the face along a wrong
//! direction; there the start is the best point of that segment (golden section on `log e`).
//!
//! **Newton on the simplex.** Maximise `g` s.t. `p . mu = 1`, `mu > 0`: the step solves
//! `-H d = grad - sigma p`, `p . d = 0`. `H` is singular along `mu` (homogeneity), but
//! `K = -H + kappa p p^T` is positive definite (`p . mu = 1 != 0`) and equals `-H` on
//! `p . d = 0`: `d = K^-1 grad - sigma K^-1 p`, `sigma = p.K^-1 grad / p.K^-1 p`. As in
//! `dual.rs` the step tried first is Newton on the equivalent equations
//! `(P_i / p_i)^-1/2 = s^-1/2` (fewer steps), the plain one if it is not an ascent direction;
//! then a fraction-to-boundary rule and Armijo backtracking. Start: `mu_k ~ sqrt(L0_k / p_k)`
//! with `L0_k` the unconstrained loads (36), exact when all `A_k` are proportional and `r = 0`.
//! Stop: relative duality gap `(max_i P_i / p_i - g(mu)) / max_i P_i / p_i <= tol`; the
//! reported `s*` is the upper end (the largest ratio of the returned `f`), the lower end
//! `g(mu)` is what `dual` uses to certify infeasibility.
//!
//! **Edge cases.** No capped arm: `cap_scale` is `None`, `balanced` returns (36) with a note.
//! A capped arm with `p_k = 0`: it must carry `f_k = 0`; if its residual `r_k > 0` (beyond
//! round-off, `1e-9` of its bias power `C_k^T W_k C_k`), no scale works: `s*` is infinite,
//! reported as `None` (JSON has no infinity) with status `infeasible` and a note, and the
//! other arms are balanced among themselves. Likewise when only zero-cap arms remain to carry
//! a non-zero `alpha` (then `f` is (36)). `alpha = 0`: `f = 0`, `s* = rho`.

use nalgebra::{DefaultAllocator, DimName, OVector, allocator::Allocator};

use super::closed_form;
use super::dual::{FLAT, Phi, chol_regularised, chol_solve};
use super::reduced::Reduced;
use super::solution::ReducedSolution;
use super::status::{Settings, Status};

/// Relative size below which a residual `r_k` is round-off (see `solve_with`).
const RESIDUAL_NOISE: f64 = 1e-9;
/// Fraction-to-boundary factor of the simplex Newton step.
const TO_BOUNDARY: f64 = 0.995;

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

struct Ctx<'a, D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    r: &'a Reduced<D>,
    settings: &'a Settings,
    ev: &'a mut Phi<D>,
    /// `P_k,max` per arm (0 for uncapped arms).
    pmax: &'a [f64],
    /// Unconstrained loads (36) of all N arms, when the caller has them.
    l0: Option<&'a [f64]>,
    out: Balanced<D>,
}

impl<D: DimName> Ctx<'_, D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// `s*` of the sub-team `team` (capped arms with `p_k > 0` and uncapped arms; every other
    /// arm carries `f_k = 0`); writes `f`, `mu`, `nu`, `phi`, `lower` for the team. `INFINITY`
    /// when the team is empty and `alpha != 0`.
    fn team(&mut self, team: &[usize]) -> f64 {
        let r = self.r;
        let tol = self.settings.tolerance;
        let capped = || team.iter().copied().filter(|&k| r.cap[k].is_some());
        let n_capped = capped().count();
        let pmax = self.pmax;
        let ratio = |k: usize| r.residual[k] / pmax[k];
        let rho = capped().map(ratio).fold(0.0, f64::max);
        // J: the arms at the largest residual ratio (ties within the tolerance).
        let pinned = || -> Vec<usize> { capped().filter(|&k| ratio(k) >= rho * (1.0 - tol)).collect() };
        if r_alpha_zero(r) {
            for &k in team {
                self.out.f[k].fill(0.0);
            }
            return self.regime_b(team, &pinned(), rho, false);
        }
        if team.is_empty() {
            self.out.lower = f64::INFINITY;
            return f64::INFINITY;
        }
        if n_capped == 0 {
            // Only uncapped arms: their least-power split (36); no ratio to balance.
            let ones = vec![1.0; team.len()];
            self.place(team, &ones);
            self.out.phi = 0.0;
            self.out.lower = 0.0;
            return 0.0;
        }
        if n_capped < team.len() {
            return self.regime_b(team, &pinned(), rho, true);
        }
        if team.len() == 1 {
            let k = team[0];
            self.out.f[k] = r.alpha.clone();
            self.out.mu[k] = 1.0 / self.pmax[k];
            self.out.nu = (&r.a[k] * &r.alpha) * (-2.0 * self.out.mu[k]);
            self.out.phi = self.out.mu[k] * r.load(k, &r.alpha);
            self.out.lower = (r.load(k, &r.alpha) + r.residual[k]) / self.pmax[k];
            return self.out.lower;
        }
        let mut mu = vec![0.0; team.len()];
        let mut g0 = self.start(team, &mut mu);
        if rho > 0.0 && (g0.is_nan() || g0 <= rho) {
            // Regime test: does the team without J meet ratio rho?
            let pinned = pinned();
            let rest: Vec<usize> = team.iter().copied().filter(|k| !pinned.contains(k)).collect();
            let notes = self.out.notes.len();
            if self.team(&rest) <= rho * (1.0 + tol) {
                return self.regime_b(team, &pinned, rho, false);
            }
            self.out.notes.truncate(notes); // regime (a): the sub-team's remarks do not apply
            g0 = if rest.is_empty() { self.start(team, &mut mu) } else { self.start_near_face(team, &pinned, &mut mu) };
        }
        if !g0.is_finite() {
            self.out.converged = false;
            self.out.lower = 0.0;
            return f64::INFINITY;
        }
        self.simplex_newton(team, &mut mu)
    }

    /// Regime (b): arms `pinned` carry `f = 0` at ratio `rho`; the rest are balanced
    /// recursively (when `recurse`). `mu` sits on `pinned`, `nu = 0`.
    fn regime_b(&mut self, team: &[usize], pinned: &[usize], rho: f64, recurse: bool) -> f64 {
        for &k in pinned {
            self.out.f[k].fill(0.0);
        }
        if recurse {
            let rest: Vec<usize> = team.iter().copied().filter(|k| !pinned.contains(k)).collect();
            self.team(&rest);
        }
        for &k in team {
            self.out.mu[k] = 0.0;
        }
        for &k in pinned {
            self.out.mu[k] = 1.0 / (pinned.len() as f64 * self.pmax[k]);
        }
        self.out.nu.fill(0.0);
        self.out.phi = 0.0;
        self.out.lower = rho;
        if !pinned.is_empty() && !r_alpha_zero(self.r) {
            let pinned = self.r.arm_list(pinned);
            self.out.notes.push(format!(
                "arms [{pinned}] carry f_k = 0 at their residual ratio r_k / P_k,max = {rho:.9}, which \
                 no distribution lowers; the other arms are balanced among themselves \
                 (lexicographic min-max)"
            ));
        }
        rho
    }

    /// Write `f_k = A_k^-1 z / u_k` and `nu = -2 z` for `team` at `u`.
    fn place(&mut self, team: &[usize], u: &[f64]) {
        if !self.ev.point(self.r, team, u) {
            self.out.converged = false;
        }
        for (i, &k) in team.iter().enumerate() {
            self.out.f[k] = self.ev.f[i].clone();
        }
        self.out.nu = &self.ev.z * -2.0;
    }

    /// Newton starting point `mu_k ~ sqrt(L0_k / p_k)`, `p . mu = 1`, then one multiplicative
    /// correction; returns `g(mu)` with `ev` at `mu`.
    fn start(&mut self, team: &[usize], mu: &mut [f64]) -> f64 {
        match self.l0 {
            Some(l0) if team.len() == l0.len() => mu.copy_from_slice(l0),
            _ => {
                mu.fill(1.0);
                if !self.ev.point(self.r, team, mu) {
                    return f64::NAN;
                }
                mu.copy_from_slice(&self.ev.load[..team.len()]);
            }
        }
        let top = mu.iter().copied().fold(0.0, f64::max);
        for (i, &k) in team.iter().enumerate() {
            mu[i] = (mu[i].max(1e-12 * top) / self.pmax[k]).sqrt();
        }
        let norm: f64 = team.iter().zip(mu.iter()).map(|(&k, m)| m * self.pmax[k]).sum();
        mu.iter_mut().for_each(|m| *m /= norm);
        if !self.ev.point(self.r, team, mu) {
            return f64::NAN;
        }
        let g = self.ev.value + team.iter().zip(mu.iter()).map(|(&k, m)| m * self.r.residual[k]).sum::<f64>();
        // One multiplicative correction mu_k *= sqrt(P_k / (g p_k)) (exact if z stayed fixed,
        // as P_k - r_k ~ 1 / mu_k^2 then): a Jacobi-like step that saves Newton iterations.
        for (i, &k) in team.iter().enumerate() {
            let q = (self.ev.load[i] + self.r.residual[k]) / (self.pmax[k] * g);
            mu[i] *= q.sqrt();
        }
        let norm: f64 = team.iter().zip(mu.iter()).map(|(&k, m)| m * self.pmax[k]).sum();
        mu.iter_mut().for_each(|m| *m /= norm);
        if !self.ev.point(self.r, team, mu) {
            return f64::NAN;
        }
        self.ev.value + team.iter().zip(mu.iter()).map(|(&k, m)| m * self.r.residual[k]).sum::<f64>()
    }

    /// Starting point when `s*` exceeds `rho` only because the team without `J` does: the
    /// maximiser then lies near the vertex of `J`, `mu ~ (1 - e) v_J + e mu_-J` with `mu_-J`
    /// the sub-team's multipliers (just computed, in `out.mu`) and `e` small: to first order
    /// `g = rho + e (s*_-J - rho)` (module doc). Newton from a generic start can slide into
    /// that face along a wrong direction of the small block, so pick `e` on the segment by a
    /// golden-section search on `log10 e` in [-16, 0] (`g` is concave along the segment).
    /// Returns `g(mu)` with `ev` at `mu`.
    fn start_near_face(&mut self, team: &[usize], pinned: &[usize], mu: &mut [f64]) -> f64 {
        let n = team.len();
        let mut v = vec![0.0; n];
        let mut w = vec![0.0; n];
        for (i, &k) in team.iter().enumerate() {
            if pinned.contains(&k) {
                v[i] = 1.0 / (pinned.len() as f64 * self.pmax[k]);
            } else {
                w[i] = self.out.mu[k];
            }
        }
        let mut eval = |x: f64, mu: &mut [f64]| {
            let e = 10f64.powf(x);
            for i in 0..n {
                mu[i] = (1.0 - e) * v[i] + e * w[i];
            }
            if self.ev.point(self.r, team, mu) {
                self.ev.value + team.iter().zip(mu.iter()).map(|(&k, m)| m * self.r.residual[k]).sum::<f64>()
            } else {
                f64::NEG_INFINITY
            }
        };
        let golden = 0.5 * (5f64.sqrt() - 1.0);
        let (mut lo, mut hi) = (-16.0f64, 0.0f64);
        let (mut x1, mut x2) = (hi - golden * (hi - lo), lo + golden * (hi - lo));
        let (mut g1, mut g2) = (eval(x1, mu), eval(x2, mu));
        for _ in 0..40 {
            if g1 >= g2 {
                (hi, x2, g2) = (x2, x1, g1);
                x1 = hi - golden * (hi - lo);
                g1 = eval(x1, mu);
            } else {
                (lo, x1, g1) = (x1, x2, g2);
                x2 = lo + golden * (hi - lo);
                g2 = eval(x2, mu);
            }
        }
        eval(if g1 >= g2 { x1 } else { x2 }, mu)
    }

    /// Regime (a): Newton on the simplex from `mu` (already evaluated in `ev`). Returns the
    /// upper bound `max_k P_k / p_k` of the final distribution, which is `s*` at convergence.
    fn simplex_newton(&mut self, team: &[usize], mu: &mut [f64]) -> f64 {
        let (r, n, tol) = (self.r, team.len(), self.settings.tolerance);
        let mut work = std::mem::take(&mut self.ev.work);
        let ([p, res, grad, a, b, d, trial], sys, fac, ..) = work.split(n);
        for (i, &k) in team.iter().enumerate() {
            p[i] = self.pmax[k];
            res[i] = r.residual[k];
        }
        let mut upper;
        let mut lower;
        let mut it = 0;
        let converged = loop {
            // Bracket: g(mu) <= s* <= max_i P_i / p_i, with dg/dmu_i = P_i = L_i + r_i.
            let g = self.ev.value + (0..n).map(|i| mu[i] * res[i]).sum::<f64>();
            lower = g;
            upper = 0.0f64;
            for i in 0..n {
                grad[i] = self.ev.load[i] + res[i];
                upper = upper.max(grad[i] / p[i]);
            }
            if upper - g <= tol * upper {
                break true;
            }
            if it >= self.settings.max_iterations || !self.ev.hessian(mu) {
                break false;
            }
            it += 1;
            // K = -H + kappa p p^T is positive definite and equals -H on p . d = 0, so
            // -H d = v - sigma u, p . d = 0 is d = K^-1 v - sigma K^-1 u.
            let trace: f64 = (0..n).map(|i| -self.ev.hess[i * n + i]).sum();
            let pp: f64 = p.iter().map(|x| x * x).sum();
            let kappa = trace.max(f64::MIN_POSITIVE) / pp;
            for i in 0..n {
                for j in 0..n {
                    sys[i * n + j] = -self.ev.hess[i * n + j] + kappa * p[i] * p[j];
                }
            }
            if !chol_regularised(n, sys, fac) {
                break false;
            }
            // First Newton on the equivalent equations (P_i / p_i)^-1/2 = s^-1/2 (rows of the
            // Jacobian scaled by -P_i^-3/2 p_i^1/2 / 2): -H d = w (rho - sigma) with
            // w_i = -2 P_i^3/2 / p_i^1/2, rho_i = (P_i / p_i)^-1/2, so w rho = -2 P; affine in
            // 1/mu_i when z is fixed, as for identical arms. Fallback: the plain step
            // -H d = grad - sigma p (w = p, rho = P / p).
            let mut accepted = false;
            for transformed in [true, false] {
                for i in 0..n {
                    (a[i], b[i]) = if transformed {
                        (-2.0 * grad[i], -2.0 * grad[i] * (grad[i] / p[i]).sqrt())
                    } else {
                        (grad[i], p[i])
                    };
                }
                chol_solve(n, fac, a);
                chol_solve(n, fac, b);
                let sigma = dot(p, a) / dot(p, b); // p . d = 0
                for i in 0..n {
                    d[i] = a[i] - sigma * b[i];
                }
                // grad . d, written as (grad - g p) . d (equal since p . d = 0) to avoid the
                // cancellation of the large g p . d near the optimum.
                let slope: f64 = (0..n).map(|i| (grad[i] - g * p[i]) * d[i]).sum();
                if slope.is_nan() || slope < 0.0 {
                    continue;
                }
                let mut t: f64 = 1.0;
                for i in 0..n {
                    if d[i] < 0.0 {
                        t = t.min(TO_BOUNDARY * mu[i] / -d[i]); // fraction to the boundary
                    }
                }
                for _ in 0..60 {
                    for i in 0..n {
                        trial[i] = mu[i] + t * d[i];
                    }
                    let norm = dot(p, trial);
                    trial.iter_mut().for_each(|m| *m /= norm);
                    if self.ev.point(r, team, trial) {
                        let g_t = self.ev.value + dot(trial, res);
                        if slope <= FLAT * g.abs() || g_t >= g + 1e-4 * t * slope {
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
                self.ev.point(r, team, mu);
                break upper - g <= 100.0 * tol * upper;
            }
            mu.copy_from_slice(trial);
        };
        self.ev.work = work;
        self.out.iterations += it;
        self.out.converged &= converged;
        for (i, &k) in team.iter().enumerate() {
            self.out.f[k] = self.ev.f[i].clone(); // f_k = A_k^-1 z / mu_k
            self.out.mu[k] = mu[i];
        }
        self.out.nu = &self.ev.z * -2.0;
        self.out.phi = self.ev.value;
        self.out.lower = lower;
        upper
    }
}

fn r_alpha_zero<D: DimName>(r: &Reduced<D>) -> bool
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    r.alpha.iter().all(|a| *a == 0.0)
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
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
/// `> 1`: infeasible). `None` when no arm is capped or when no scale suffices.
pub fn cap_scale<D: DimName>(r: &Reduced<D>, settings: &Settings) -> Option<f64>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    cap_scale_with(r, settings, &mut Phi::new(r.n_arms()))
}

/// [`cap_scale`] with the evaluator `ev` (grown to N arms if needed, then reused).
pub(crate) fn cap_scale_with<D: DimName>(r: &Reduced<D>, settings: &Settings, ev: &mut Phi<D>) -> Option<f64>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    // The m-dimensional certificate (`cap_scale.rs`) when it covers the problem: the same
    // s* to the tolerance, without the N-dimensional Newton.
    if let Some(c) = super::cap_scale::certified(r, settings) {
        return Some(c.upper);
    }
    ev.ensure(r.n_arms());
    solve_with(r, settings, ev, None).and_then(|b| b.scale.is_finite().then_some(b.scale))
}
