//! Regime (a) of the balanced problem: Newton on the simplex `p . mu = 1`, `mu > 0` (module
//! docs of `balanced.rs`, "Newton on the simplex"), with the dense solves of `dual.rs`.

use nalgebra::{DefaultAllocator, DimName, allocator::Allocator};

use super::team::Ctx;
use crate::distributor::dual::{FLAT, chol_regularised, chol_solve};

/// Fraction-to-boundary factor of the simplex Newton step.
const TO_BOUNDARY: f64 = 0.995;

impl<D: DimName> Ctx<'_, D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// Regime (a): Newton on the simplex from `mu` (already evaluated in `ev`). Returns the
    /// upper bound `max_k P_k / p_k` of the final distribution, which is `s*` at convergence.
    pub(super) fn simplex_newton(&mut self, team: &[usize], mu: &mut [f64]) -> f64 {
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

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}
