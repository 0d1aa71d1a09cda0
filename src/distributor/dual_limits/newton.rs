//! Newton's method on the KKT equations of a fixed active set (module docs of
//! `dual_limits.rs`, "Active set"; the equations and the range-space step in `kkt.rs`).
//!
//! One iteration is two passes over the arms. The first evaluates the residuals (`r1_k`, the
//! held `r23_k`, the balance) and keeps what the step reuses (`A_k x_k`, `r1_k`, `r23_k`), so
//! the convergence test and the step share one evaluation. The second forms the per-arm
//! pieces of the range-space method with `V = Ah_k^-1 / (2 u_k)` read off the reduction's
//! inverse (no per-arm factorisation of the m x m Hessian), the q x q `S = E V E^T` of the
//! q held constraints factorised at its own size (q is 1 or 2 in most steps, never padded to
//! m), and every product over held constraints only: multipliers of the other rows are zero
//! (set so on entry), so they are skipped. Cost per iteration: O(N (m^2 + q m^2 + q^3)) and
//! one m x m Cholesky of `sum_k P_k`.

// Index loops over arms, held constraints and matrix entries are the clearest form here.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DefaultAllocator, DimName, OMatrix, OVector, allocator::Allocator};

use super::data::{Limited, Point};
use super::kkt::ActiveSet;
use crate::distributor::closed_form::mat_vec;
use crate::distributor::spd;

/// How the Newton solve of one active set ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum NewtonEnd {
    /// Residual below the target.
    Converged,
    /// A per-arm or the m x m system was singular, a Hessian lost definiteness (`l_k < -1`),
    /// or the iteration did not converge.
    Failed,
}

/// Per-arm scratch of one Newton step, fixed size: at most m constraints are held per arm
/// (more would make `S` singular, `E` having m columns); the leading q columns / entries /
/// q x q block are the ones in use.
#[derive(Debug, Clone)]
pub(crate) struct ArmStep<D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// The arm takes part (not pinned).
    on: bool,
    /// Held constraints (rows, then the cap).
    q: usize,
    /// `1 / (2 u_k)`, `V = c Ah_k^-1` (set by the step).
    c: f64,
    /// `Ah_k x_k`, `r1_k` and the held residuals `r23_k` of the first pass.
    ax: OVector<f64, D>,
    r1: OVector<f64, D>,
    r23: OVector<f64, D>,
    /// `a_k` of the range-space method (module docs of `kkt.rs`).
    a: OVector<f64, D>,
    /// `Y = V E^T` (first q columns).
    y: OMatrix<f64, D, D>,
    /// `S^-1` (leading q x q).
    sinv: OMatrix<f64, D, D>,
    /// `S^-1 (E u + r23)` (first q entries).
    y0: OVector<f64, D>,
}

impl<D: DimName> ArmStep<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    pub(crate) fn new() -> Self {
        ArmStep {
            on: false,
            q: 0,
            c: 0.0,
            ax: OVector::<f64, D>::zeros(),
            r1: OVector::<f64, D>::zeros(),
            r23: OVector::<f64, D>::zeros(),
            a: OVector::<f64, D>::zeros(),
            y: OMatrix::<f64, D, D>::zeros(),
            sinv: OMatrix::<f64, D, D>::zeros(),
            y0: OVector::<f64, D>::zeros(),
        }
    }
}

/// Newton's method on the KKT equations of `set` from `p` (multipliers of constraints
/// outside `set` are set to zero first). `target`: residual to reach (scaled units, the
/// infinity norm of stationarity, the held rows, the held caps relative to the cap, and the
/// balance). Returns how it ended and the number of Newton steps taken. Allocation-free once
/// `steps` has held N arms.
pub(crate) fn newton<D: DimName>(
    lp: &Limited<D>,
    set: &ActiveSet,
    p: &mut Point<D>,
    target: f64,
    max_steps: usize,
    steps: &mut Vec<ArmStep<D>>,
) -> (NewtonEnd, usize)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = lp.n_arms();
    for k in 0..n {
        for (i, mu) in p.mu[k].iter_mut().enumerate() {
            if !set.rows[k].contains(&i) {
                *mu = 0.0;
            }
        }
        if !set.cap[k] {
            p.l[k] = 0.0;
        }
    }
    if steps.len() < n {
        steps.resize_with(n, ArmStep::new);
    }
    let steps = &mut steps[..n];
    let mut best = f64::INFINITY;
    for step in 0..=max_steps {
        let (res, re) = residuals(lp, set, p, steps);
        if !res.is_finite() {
            return (NewtonEnd::Failed, step);
        }
        if res <= target {
            return (NewtonEnd::Converged, step);
        }
        if step == max_steps {
            break;
        }
        // Stagnation (round-off floor above the target) after the quadratic phase.
        if step >= 3 && res > 0.5 * best {
            return if res <= 1e3 * target { (NewtonEnd::Converged, step) } else { (NewtonEnd::Failed, step) };
        }
        best = best.min(res);
        if !newton_step(lp, set, p, steps, re) {
            return (NewtonEnd::Failed, step);
        }
    }
    let res = residuals(lp, set, p, steps).0;
    if res <= 1e3 * target { (NewtonEnd::Converged, max_steps) } else { (NewtonEnd::Failed, max_steps) }
}

/// The first pass: residuals of `p` on `set` into `steps` (`ax`, `r1`, `r23`, `q`, `on`);
/// returns the infinity norm of every residual and the balance residual `sum_k x_k - beta`.
fn residuals<D: DimName>(lp: &Limited<D>, set: &ActiveSet, p: &Point<D>, steps: &mut [ArmStep<D>]) -> (f64, OVector<f64, D>)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let mut res: f64 = 0.0;
    let mut sum = -lp.beta.clone();
    for (k, st) in steps.iter_mut().enumerate() {
        st.on = !lp.pinned[k];
        if !st.on {
            continue;
        }
        let x = &p.x[k];
        sum += x;
        mat_vec(&lp.a[k], x, &mut st.ax);
        st.r1.copy_from(&p.nu);
        st.r1.axpy(2.0 * (1.0 + p.l[k]), &st.ax, 1.0);
        let rows = &lp.rows[k];
        for (a, &i) in set.rows[k].iter().enumerate() {
            let row = &rows[i];
            st.r1.axpy(p.mu[k][i], &row.g, 1.0);
            let v = Limited::row_value(row, x);
            // (More than m held constraints: the step refuses them; only the residual counts.)
            if a < D::DIM {
                st.r23[a] = v;
            }
            res = res.max(v.abs());
        }
        let mut q = set.rows[k].len();
        if set.cap[k] {
            let c = lp.cap[k].unwrap_or(0.0);
            let v = st.ax.dot(x) - c;
            if q < D::DIM {
                st.r23[q] = v;
            }
            res = res.max((v / c).abs());
            q += 1;
        }
        st.q = q;
        res = res.max(st.r1.amax());
    }
    (res.max(sum.amax()), sum)
}

/// The second pass: one Newton step from the residuals of [`residuals`] (`re` the balance
/// residual), applied to `p`. False when a system is singular or a Hessian is not definite.
///
/// `P_k = V - Y S^-1 Y^T` is never formed: only its lower triangle enters `sum_k P_k` (the
/// Cholesky of the sum reads one triangle, so the sum is exactly symmetric), and the update
/// `dx = a - P dnu` is applied as `a - V dnu + Y z` with `z = S^-1 Y^T dnu`, the same `z`
/// that gives `dy = y0 - z`.
fn newton_step<D: DimName>(lp: &Limited<D>, set: &ActiveSet, p: &mut Point<D>, steps: &mut [ArmStep<D>], re: OVector<f64, D>) -> bool
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let mut psum = OMatrix::<f64, D, D>::zeros();
    let mut rhs = re;
    let mut u = OVector::<f64, D>::zeros();
    let mut col = OVector::<f64, D>::zeros();
    for (k, st) in steps.iter_mut().enumerate() {
        if !st.on {
            continue;
        }
        let u_k = 1.0 + p.l[k];
        if u_k <= 0.0 {
            return false;
        }
        // V = Ah^-1 / (2 u_k), from the reduction's inverse; u = -V r1.
        let c = 0.5 / u_k;
        st.c = c;
        let ainv = &lp.a_inv[k];
        mat_vec(ainv, &st.r1, &mut u);
        u *= -c;
        add_lower(&mut psum, c, ainv);
        let q = st.q;
        if q == 0 {
            rhs += &u;
            st.a.copy_from(&u);
            continue;
        }
        if q > m || q > 6 {
            return false;
        }
        // The held gradients e_a (the rows' g, then 2 Ah x for the cap): Y = V E^T column by
        // column, S = E Y (lower triangle), E u + r23 into y0 for now.
        let nrows = set.rows[k].len();
        let held = |a: usize| if a < nrows { (&lp.rows[k][set.rows[k][a]].g, 1.0) } else { (&st.ax, 2.0) };
        for a in 0..q {
            let (e, fa) = held(a);
            mat_vec(ainv, e, &mut col);
            col *= fa * c;
            st.y.set_column(a, &col);
            st.y0[a] = fa * e.dot(&u) + st.r23[a];
            for b in 0..=a {
                let (eb, fb) = held(b);
                st.sinv[(a, b)] = fb * eb.dot(&col);
            }
        }
        if !small_spd_inverse(&mut st.sinv, q) {
            return false;
        }
        // y0 = S^-1 (E u + r23), a = u - Y y0.
        let mut eu = [0.0; 6];
        eu[..q].copy_from_slice(&st.y0.as_slice()[..q]);
        for a in 0..q {
            let mut v = 0.0;
            for b in 0..q {
                v += st.sinv[(a, b)] * eu[b];
            }
            st.y0[a] = v;
        }
        st.a.copy_from(&u);
        for a in 0..q {
            st.a.axpy(-st.y0[a], &st.y.column(a), 1.0);
        }
        // sum P -= Y S^-1 Y^T = sum_a w_a y_a^T, w = Y S^-1 (lower triangle).
        for a in 0..q {
            col.fill(0.0);
            for b in 0..q {
                col.axpy(st.sinv[(b, a)], &st.y.column(b), 1.0);
            }
            let ya = st.y.column(a);
            let ps = psum.as_mut_slice();
            for j in 0..m {
                let yj = ya[j];
                for i in j..m {
                    ps[j * m + i] -= col[i] * yj;
                }
            }
        }
        rhs += &st.a;
    }
    let mut dnu = rhs;
    if !spd::solve_spd_mut(&psum, &mut dnu) {
        return false;
    }
    for (k, st) in steps.iter().enumerate() {
        if !st.on {
            continue;
        }
        // dx = a - V dnu + Y z, z = S^-1 Y^T dnu; dy = y0 - z (first q entries).
        let c = st.c;
        mat_vec(&lp.a_inv[k], &dnu, &mut col);
        let x = &mut p.x[k];
        *x += &st.a;
        x.axpy(-c, &col, 1.0);
        let q = st.q;
        if q == 0 {
            continue;
        }
        let mut ytd = [0.0; 6];
        for a in 0..q {
            ytd[a] = st.y.column(a).dot(&dnu);
        }
        let nrows = set.rows[k].len();
        for a in 0..q {
            let mut z = 0.0;
            for b in 0..q {
                z += st.sinv[(a, b)] * ytd[b];
            }
            x.axpy(z, &st.y.column(a), 1.0);
            let dy = st.y0[a] - z;
            if a < nrows {
                p.mu[k][set.rows[k][a]] += dy;
            } else {
                p.l[k] += dy;
            }
        }
    }
    p.nu += dnu;
    true
}

/// `s += c a` on the lower triangle (column-major storage).
fn add_lower<D: DimName>(s: &mut OMatrix<f64, D, D>, c: f64, a: &OMatrix<f64, D, D>)
where
    DefaultAllocator: Allocator<D, D>,
{
    let m = D::DIM;
    let (s, a) = (s.as_mut_slice(), a.as_slice());
    for j in 0..m {
        for i in j..m {
            s[j * m + i] += c * a[j * m + i];
        }
    }
}

/// Invert the symmetric positive definite leading `q x q` block of `s` in place (its lower
/// triangle read, the whole block written); false when a pivot is not positive and finite.
/// Cholesky `S = L L^T`, `L^-1` by forward substitution, `S^-1 = L^-T L^-1`: O(q^3), q <= 6.
fn small_spd_inverse<D: DimName>(s: &mut OMatrix<f64, D, D>, q: usize) -> bool
where
    DefaultAllocator: Allocator<D, D>,
{
    const M: usize = 6;
    debug_assert!(q <= M);
    // Row-major q x q factor and its inverse in local storage.
    let mut l = [0.0f64; M * M];
    for j in 0..q {
        let mut d = s[(j, j)];
        for k in 0..j {
            d -= l[j * M + k] * l[j * M + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let dj = d.sqrt();
        l[j * M + j] = dj;
        for i in j + 1..q {
            let mut v = s[(i, j)];
            for k in 0..j {
                v -= l[i * M + k] * l[j * M + k];
            }
            l[i * M + j] = v / dj;
        }
    }
    let mut li = [0.0f64; M * M];
    for j in 0..q {
        li[j * M + j] = 1.0 / l[j * M + j];
        for i in j + 1..q {
            let mut v = 0.0;
            for k in j..i {
                v -= l[i * M + k] * li[k * M + j];
            }
            li[i * M + j] = v / l[i * M + i];
        }
    }
    for a in 0..q {
        for b in 0..=a {
            let mut v = 0.0;
            for k in a..q {
                v += li[k * M + a] * li[k * M + b];
            }
            s[(a, b)] = v;
            s[(b, a)] = v;
        }
    }
    true
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, U6};

    #[test]
    fn small_inverse_matches_nalgebra_on_every_leading_block() {
        // A random SPD 6 x 6 (B B^T + I) and every leading q x q block.
        let b = Matrix6::from_fn(|i, j| ((i * 7 + j * 3) as f64 * 0.37).sin());
        let a = b * b.transpose() + Matrix6::identity();
        for q in 1..=6 {
            let mut s: OMatrix<f64, U6, U6> = a;
            assert!(small_spd_inverse(&mut s, q));
            let block = a.view((0, 0), (q, q)).clone_owned();
            let want = block.try_inverse().unwrap();
            for i in 0..q {
                for j in 0..q {
                    assert!((s[(i, j)] - want[(i, j)]).abs() <= 1e-12 * want.amax(), "q {q} ({i}, {j})");
                }
            }
        }
        let mut bad: OMatrix<f64, U6, U6> = -Matrix6::identity();
        assert!(!small_spd_inverse(&mut bad, 2));
    }
}
