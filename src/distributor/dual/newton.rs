//! The projected Newton iteration on the dual `d(lambda)` (module docs of `dual.rs`,
//! "Algorithm") and the dense N x N Cholesky factorisation its steps (and those of
//! `balanced.rs`) are solved with.

use nalgebra::{DefaultAllocator, DimName, allocator::Allocator};

use super::phi::{Phi, Work};
use crate::distributor::reduced::Reduced;
use crate::distributor::status::Settings;

/// Armijo sufficient-increase fraction.
const ARMIJO: f64 = 1e-4;
/// Relative predicted gain below which function values are round-off noise (full step).
pub(crate) const FLAT: f64 = 1e-11;
/// Largest number of step halvings in one line search.
const MAX_HALVINGS: usize = 60;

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
pub(super) enum Outcome {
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
pub(super) fn newton<D: DimName>(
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
