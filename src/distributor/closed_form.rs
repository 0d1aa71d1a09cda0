//! `unconstrained`: the closed-form minimum-power distribution (29)-(38), in its general form
//! (weights, redundant arms) through the reduction of `reduced.rs`; and `equal`, the baseline.
//!
//! Each has an `_into` form that writes into an existing [`ReducedSolution`] (reusing its
//! buffers: no allocation once they have held N arms) and a returning wrapper.

use nalgebra::{DefaultAllocator, DimName, OMatrix, OVector, allocator::Allocator};

use super::spd;

use super::reduced::Reduced;
use super::solution::ReducedSolution;
use super::status::Status;

/// Minimise `sum_k f_k^T A_k f_k` subject to `sum_k f_k = alpha` (30).
///
/// Lagrange: `2 A_i f_i + nu = 0`, so `f_i* = A_i^-1 M^-1 alpha` (36) with `M = sum_k A_k^-1`
/// (9), `P_min = alpha^T M^-1 alpha` (29), `nu = -2 M^-1 alpha`. In the original variables
/// this is `F_k = A_k^-1 (M^-1 beta - J_k W_k C_k)` with `beta = w_obj + sum_j A_j^-1 J_j W_j C_j`
/// (THEORY.md "General form"): the same equations, since `beta = alpha` and `o_k = A_k^-1 b_k`.
///
/// Status `optimal` with `f` (N vectors of length m), `cap_multipliers` N zeros and
/// `equality_multiplier = nu` (m); `singular` with no `f` if `M` is not numerically positive
/// definite (only through overflow). Allocates the result; see [`unconstrained_into`].
pub fn unconstrained<D: DimName>(r: &Reduced<D>) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let mut s = ReducedSolution::optimal(Vec::new());
    unconstrained_into(r, &mut s);
    s
}

/// [`unconstrained`] written into `out` (every field overwritten; the `f`,
/// `cap_multipliers` and `notes` buffers are reused, so nothing is allocated once `out` has
/// held N arms).
pub fn unconstrained_into<D: DimName>(r: &Reduced<D>, out: &mut ReducedSolution<D>)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms();
    // (9): M = sum_k A_k^-1.
    let mut m_total = OMatrix::<f64, D, D>::zeros();
    for ai in &r.a_inv {
        for (x, y) in m_total.as_mut_slice().iter_mut().zip(ai.as_slice()) {
            *x += y;
        }
    }
    // (36): z = M^-1 alpha, f_i = A_i^-1 z.
    let mut z = r.alpha.clone();
    if !spd::solve_spd_mut(&m_total, &mut z) {
        // M is a sum of positive definite matrices, so this only happens through overflow.
        out.reset(0);
        out.status = Status::Singular;
        return;
    }
    out.reset(n);
    for (f, ai) in out.f.iter_mut().zip(&r.a_inv) {
        mat_vec(ai, &z, f);
    }
    out.equality_multiplier = Some(z * -2.0);
}

/// `y = A x` for a static square `A`, by column axpys (contiguous, vectorised).
#[inline]
pub(crate) fn mat_vec<D: DimName>(a: &OMatrix<f64, D, D>, x: &OVector<f64, D>, y: &mut OVector<f64, D>)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    // Accumulate in a local: `y` may live in the same heap block as `A` as far as the
    // compiler knows, which would force a reload after every store.
    let mut acc = OVector::<f64, D>::zeros();
    {
        let a = &a.as_slice()[..m * m];
        let x = &x.as_slice()[..m];
        let acc = &mut acc.as_mut_slice()[..m];
        for (col, &xs) in a.chunks_exact(m).zip(x) {
            for (yi, aij) in acc.iter_mut().zip(col) {
                *yi += aij * xs;
            }
        }
    }
    *y = acc;
}

/// The baseline `F_k = w_obj / N`, i.e. `f_k = w_obj / N + o_k`, written into `out` (every
/// field overwritten, buffers reused). Status `optimal`, no multipliers.
pub fn equal_into<D: DimName>(r: &Reduced<D>, object_wrench: &[f64], out: &mut ReducedSolution<D>)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms() as f64;
    let share = OVector::<f64, D>::from_iterator(object_wrench.iter().map(|w| w / n));
    out.reset(r.n_arms());
    for (f, o) in out.f.iter_mut().zip(&r.offset) {
        f.copy_from(o);
        *f += &share;
    }
}
