//! The recursion over sub-teams of the balanced problem (module docs of `balanced.rs`, "Two
//! regimes"): [`Ctx::team`] decides the regime, pins the arms `J` of regime (b) and recurses
//! on the rest, and picks the starting point of the simplex Newton of regime (a)
//! (`simplex.rs`).

use nalgebra::{DefaultAllocator, DimName, allocator::Allocator};

use super::solve::Balanced;
use crate::distributor::dual::Phi;
use crate::distributor::reduced::Reduced;
use crate::distributor::status::Settings;

/// The state of one balanced solve (`solve_with`): the problem, the evaluator of `phi` and
/// the answer being filled in, shared by the recursion here and the simplex Newton.
pub(super) struct Ctx<'a, D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    pub(super) r: &'a Reduced<D>,
    pub(super) settings: &'a Settings,
    pub(super) ev: &'a mut Phi<D>,
    /// `P_k,max` per arm (0 for uncapped arms).
    pub(super) pmax: &'a [f64],
    /// Unconstrained loads (36) of all N arms, when the caller has them.
    pub(super) l0: Option<&'a [f64]>,
    pub(super) out: Balanced<D>,
}

impl<D: DimName> Ctx<'_, D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// `s*` of the sub-team `team` (capped arms with `p_k > 0` and uncapped arms; every other
    /// arm carries `f_k = 0`); writes `f`, `mu`, `nu`, `phi`, `lower` for the team. `INFINITY`
    /// when the team is empty and `alpha != 0`.
    pub(super) fn team(&mut self, team: &[usize]) -> f64 {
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
}

fn r_alpha_zero<D: DimName>(r: &Reduced<D>) -> bool
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    r.alpha.iter().all(|a| *a == 0.0)
}
