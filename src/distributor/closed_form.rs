//! `unconstrained`: the closed-form minimum-power distribution (29)-(38), in its general form
//! (weights, redundant arms) through the reduction of `reduced.rs`; and `equal`, the baseline.

use nalgebra::{DefaultAllocator, DimName, OVector, allocator::Allocator};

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
pub fn unconstrained<D: DimName>(r: &Reduced<D>) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m_total = r.m_of(&[]);
    let Some(chol) = spd::cholesky(&m_total) else {
        // M is a sum of positive definite matrices, so this only happens through overflow.
        let mut s = ReducedSolution::optimal(Vec::new());
        s.status = Status::Singular;
        return s;
    };
    // (36): z = M^-1 alpha, f_i = A_i^-1 z.
    let z = spd::solve(&chol, &r.alpha);
    let f: Vec<OVector<f64, D>> = r.a_inv.iter().map(|ai| ai * &z).collect();
    let mut s = ReducedSolution::optimal(f);
    s.equality_multiplier = Some(z * -2.0);
    s
}

/// The baseline `F_k = w_obj / N`, i.e. `f_k = w_obj / N + o_k`.
pub fn equal<D: DimName>(r: &Reduced<D>, object_wrench: &[f64]) -> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = r.n_arms() as f64;
    let share = OVector::<f64, D>::from_iterator(object_wrench.iter().map(|w| w / n));
    let f = r.offset.iter().map(|o| o + &share).collect();
    ReducedSolution::optimal(f)
}
