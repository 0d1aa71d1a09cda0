//! The change of variables (23)-(27) that turns every problem into the paper's form.
//!
//! With weights `W_k` and possibly redundant arms (`n_k >= m`), arm k's power is
//! `P_k = tau_k^T W_k tau_k` with `tau_k = C_k + J_k^T F_k` (21). Completing the square in
//! `F_k` with `A_k = J_k W_k J_k^T` (27, weighted) and `b_k = J_k W_k C_k`:
//!
//! `P_k = f_k^T A_k f_k + r_k`, `f_k = F_k + o_k`, `o_k = A_k^-1 b_k`,
//! `r_k = C_k^T W_k C_k - b_k^T A_k^-1 b_k >= 0`.
//!
//! For `n_k = m`, `W_k = I`: `o_k = J_k^-T C_k`, so `f_k` is the paper's equivalent Cartesian
//! force (23) and `r_k = 0`. `r_k` is the power of the part of `C_k` that no grasp wrench can
//! cancel (it lies in the null space of `J_k^T`'s range complement). The object constraint
//! `sum F_k = w_obj` (22) becomes `sum f_k = alpha`, `alpha = w_obj + sum_k o_k` (26), and a
//! cap `P_k <= P_k,max` becomes `f_k^T A_k f_k <= P_k,max - r_k` (39).

use std::sync::Arc;

use nalgebra::{DefaultAllocator, DimName, OMatrix, OVector, allocator::Allocator};

use super::spd;

use super::problem::Problem;

/// An arm whose `A_k` is singular or past the condition limit.
#[derive(Debug, Clone, PartialEq)]
pub struct SingularArm {
    /// Index of the arm.
    pub arm: usize,
    /// Estimated condition number of `J_k W_k^{1/2}` (infinite when `A_k` is not positive
    /// definite).
    pub condition: f64,
}

/// The problem in the paper's variables, with `m = D::DIM` fixed at compile time.
#[derive(Debug, Clone)]
pub struct Reduced<D: DimName>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// `A_k = J_k W_k J_k^T` (27), m x m, symmetric positive definite.
    pub a: Vec<OMatrix<f64, D, D>>,
    /// `A_k^-1`.
    pub a_inv: Vec<OMatrix<f64, D, D>>,
    /// Cholesky factor `L_k` of `A_k` (`A_k = L_k L_k^T`), lower triangular.
    pub a_chol: Vec<OMatrix<f64, D, D>>,
    /// `o_k = A_k^-1 J_k W_k C_k` (26): `f_k = F_k + o_k`.
    pub offset: Vec<OVector<f64, D>>,
    /// `r_k >= 0`: power of the bias that no grasp wrench can cancel (0 when `n_k = m`).
    pub residual: Vec<f64>,
    /// Effective cap on `f_k^T A_k f_k`: `P_k,max - r_k` (may be negative: infeasible).
    pub cap: Vec<Option<f64>>,
    /// `alpha = w_obj + sum_k o_k` (26), m.
    pub alpha: OVector<f64, D>,
    /// Estimated condition number of each `J_k W_k^{1/2}`.
    pub condition: Vec<f64>,
    /// The arm names of the problem last built (shared with it; `None` before the first
    /// build), for messages: see [`Reduced::arm_list`].
    pub names: Option<Arc<[String]>>,
}

impl<D: DimName> Reduced<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// A reduced problem with no arms, to be filled by [`Reduced::rebuild`]. Allocates nothing.
    pub fn empty() -> Self {
        Reduced {
            a: Vec::new(),
            a_inv: Vec::new(),
            a_chol: Vec::new(),
            offset: Vec::new(),
            residual: Vec::new(),
            cap: Vec::new(),
            alpha: OVector::<f64, D>::zeros(),
            condition: Vec::new(),
            names: None,
        }
    }

    /// Build the reduced problem (allocates its seven per-arm vectors, N entries each).
    ///
    /// # Errors
    /// The first arm whose estimated condition number exceeds `max_condition` (a value,
    /// reported as status `singular`, not an input error).
    ///
    /// # Panics
    /// If `problem.m() != D::DIM` (the dispatcher in `mod.rs` guarantees it).
    pub fn new(problem: &Problem, max_condition: f64) -> Result<Self, SingularArm> {
        let mut out = Self::empty();
        out.rebuild(problem, max_condition)?;
        Ok(out)
    }

    /// Rebuild `self` in place for `problem`: the same result as [`Reduced::new`], bit for
    /// bit, reusing the per-arm buffers (no allocation once they have held `problem.n_arms()`
    /// arms; a larger N grows them as a `Vec` grows). [`Reduced::new`] is `empty` + `rebuild`.
    ///
    /// Per arm k: `A_k`, `b_k = J_k W_k C_k` and `C_k^T W_k C_k` in one pass over the columns
    /// of `J_k` (rank-1 updates `A_k += w_l j_l j_l^T` on the lower triangle, then mirrored so
    /// `A_k` is exactly symmetric); the Cholesky factor `L_k` (`spd.rs`); `A_k^-1 = L_k^-T
    /// L_k^-1` and the condition estimate `sqrt(||A_k||_F ||A_k^-1||_F)`; `o_k = A_k^-1 b_k`
    /// as the product with that inverse (the same forward-error bound, `~ cond(A_k) eps`, as
    /// the two triangular solves, without their dependency chains); `r_k` and the effective
    /// cap. Each stage runs over all arms before the next (the arms are independent, so the
    /// processor overlaps their latency-bound factorisations); everything is written straight
    /// into the per-arm slots.
    ///
    /// # Errors
    /// As [`Reduced::new`]; `self` is then left empty (no arms), its buffers kept.
    ///
    /// # Panics
    /// If `problem.m() != D::DIM`.
    pub fn rebuild(&mut self, problem: &Problem, max_condition: f64) -> Result<(), SingularArm> {
        let m = D::DIM;
        assert_eq!(problem.m(), m, "Reduced<D> built with the wrong task dimension");
        let n_arms = problem.n_arms();
        self.names = Some(problem.names().clone()); // a reference count, no allocation
        // Buffers only grow (once per larger N): later rebuilds reuse them.
        let zero_m = OMatrix::<f64, D, D>::zeros();
        for v in [&mut self.a, &mut self.a_inv, &mut self.a_chol] {
            v.truncate(n_arms);
            v.resize(n_arms, zero_m.clone());
        }
        self.offset.truncate(n_arms);
        self.offset.resize(n_arms, OVector::<f64, D>::zeros());
        for v in [&mut self.residual, &mut self.condition] {
            v.clear();
            v.reserve(n_arms);
        }
        self.cap.clear();
        self.cap.reserve(n_arms);
        self.alpha.fill(0.0);
        // The work runs in stages over all arms rather than arm by arm: the arms are
        // independent, so consecutive factorisations (chains of dependent divisions and
        // multiply-adds) overlap in the processor. The error is still that of the first
        // failing arm in order, as arm by arm.
        // 1. A_k, b_k (in `offset`) and C_k^T W_k C_k (in `residual`, until step 4).
        for (k, arm) in problem.arms().iter().enumerate() {
            let ctwc = normal_terms(arm, &mut self.a[k], &mut self.offset[k]);
            self.residual.push(ctwc);
        }
        // 2. L_k; arms past the first failure are not needed.
        let mut factored = n_arms;
        for k in 0..n_arms {
            if !spd::cholesky_into(&self.a[k], &mut self.a_chol[k]) {
                factored = k;
                break;
            }
        }
        // 3. A_k^-1 and the condition estimate.
        for k in 0..factored {
            spd::inverse_from_cholesky_into(&self.a_chol[k], &mut self.a_inv[k]);
            // cond_F(A) = ||A||_F ||A^-1||_F bounds cond_2(A) within a factor m; cond(J W^1/2)
            // is its square root.
            let norm2 = |a: &OMatrix<f64, D, D>| spd::frobenius2_sym::<D>(a.as_slice());
            let condition = (norm2(&self.a[k]).sqrt() * norm2(&self.a_inv[k]).sqrt()).sqrt();
            // Infinity fails as `max_condition` is finite (`Settings` checks it).
            if condition.is_nan() || condition > max_condition {
                self.clear();
                // NaN (0 * inf: A_k underflows while its inverse overflows) is reported as inf.
                let condition = if condition.is_nan() { f64::INFINITY } else { condition };
                return Err(SingularArm { arm: k, condition });
            }
            self.condition.push(condition);
        }
        if factored < n_arms {
            self.clear();
            return Err(SingularArm { arm: factored, condition: f64::INFINITY });
        }
        // 4. o_k = A_k^-1 b_k (the product with the inverse: no substitution chains), r_k, the
        // effective caps and alpha.
        for (k, arm) in problem.arms().iter().enumerate() {
            let b = self.offset[k].clone();
            let o = &mut self.offset[k];
            super::closed_form::mat_vec(&self.a_inv[k], &b, o);
            let ctwc = self.residual[k];
            // r_k is exactly 0 for n_k = m (J_k^T is onto); elsewhere drop rounding noise.
            let residual = if arm.jacobian.ncols() == m { 0.0 } else { ctwc - b.dot(o) };
            let residual = if residual <= 1e-12 * ctwc { 0.0 } else { residual };
            self.alpha += &*o;
            self.cap.push(arm.power_cap.map(|p| p - residual));
            self.residual[k] = residual;
        }
        // (26): alpha = w_obj + sum_k o_k.
        for (x, w) in self.alpha.iter_mut().zip(problem.object_wrench().iter()) {
            *x += w;
        }
        Ok(())
    }

    /// Drop every arm, keeping the buffers.
    fn clear(&mut self) {
        self.a.clear();
        self.a_inv.clear();
        self.a_chol.clear();
        self.offset.clear();
        self.residual.clear();
        self.cap.clear();
        self.condition.clear();
        self.alpha.fill(0.0);
    }

    /// The arms `ks` by name, for messages: `a0, a2` (indices `#k` before the first build).
    pub fn arm_list(&self, ks: &[usize]) -> String {
        let name = |k: usize| match &self.names {
            Some(n) if k < n.len() => n[k].clone(),
            _ => format!("#{k}"),
        };
        ks.iter().map(|&k| name(k)).collect::<Vec<_>>().join(", ")
    }

    /// Number of arms.
    pub fn n_arms(&self) -> usize {
        self.a.len()
    }

    /// `M(lambda) = sum_k A_k^-1 / (1 + lambda_k)` (THEORY.md case 2); with `lambda = 0` the
    /// multi-arm matrix `M = sum_k A_k^-1` of (9).
    pub fn m_of(&self, lambda: &[f64]) -> OMatrix<f64, D, D> {
        let mut m = OMatrix::<f64, D, D>::zeros();
        for (k, ai) in self.a_inv.iter().enumerate() {
            let s = 1.0 / (1.0 + lambda.get(k).copied().unwrap_or(0.0));
            m.zip_apply(ai, |x, y| *x += s * y);
        }
        m
    }

    /// `f_k^T A_k f_k`, the cap-relevant part of arm k's power.
    pub fn load(&self, k: usize, f: &OVector<f64, D>) -> f64 {
        (self.a_chol[k].tr_mul(f)).norm_squared()
    }

    /// Arm k's power `P_k = f_k^T A_k f_k + r_k`.
    pub fn power(&self, k: usize, f: &OVector<f64, D>) -> f64 {
        self.load(k, f) + self.residual[k]
    }
}

/// `A_k = J_k W_k J_k^T` into `a` and `b_k = J_k W_k C_k` into `b` (27), by rank-1 updates
/// over the columns `j_l` of `J_k`: `A += (w_l j_l) j_l^T` on the lower triangle (then
/// mirrored, so `A_k` is exactly symmetric), `b += (w_l C_l) j_l`. Returns `C_k^T W_k C_k`.
/// Overwrites `a` and `b`.
///
/// The sums run in locals (registers), not in the destination: the compiler cannot tell
/// that a heap destination does not alias the heap storage of `J_k` and would otherwise
/// reload after every store. The loop over the columns of `A` is written out (`unroll!` of
/// `spd.rs`) so that every index is a constant, and the unweighted case has its own loop.
#[inline]
fn normal_terms<D: DimName>(arm: &super::problem::Arm, a: &mut OMatrix<f64, D, D>, b: &mut OVector<f64, D>) -> f64
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let mut acc = OMatrix::<f64, D, D>::zeros();
    let mut bacc = OVector::<f64, D>::zeros();
    let bias = arm.bias.as_slice();
    let n = bias.len();
    // Column-major: column l of J_k is js[l m .. (l + 1) m].
    let js = &arm.jacobian.as_slice()[..n * m];
    let ctwc;
    {
        let acc = &mut acc.as_mut_slice()[..m * m];
        let bacc = &mut bacc.as_mut_slice()[..m];
        ctwc = match &arm.weight {
            None => rank1_updates::<D, false>(js, bias, &[], acc, bacc),
            Some(w) => rank1_updates::<D, true>(js, bias, &w.as_slice()[..n], acc, bacc),
        };
        // Mirror the lower triangle: (s, r) = (r, s) exactly.
        spd::unroll!(s in 0..m => {
            for r in s + 1..m {
                acc[r * m + s] = acc[s * m + r];
            }
        });
    }
    *a = acc;
    *b = bacc;
    ctwc
}

/// The loop of [`normal_terms`]: `acc` (lower triangle, column-major m x m) `+= w_l j_l j_l^T`,
/// `bacc += w_l C_l j_l`; returns `sum_l w_l C_l^2`. `WEIGHTED = false` takes `w_l = 1`.
#[inline(always)]
fn rank1_updates<D: DimName, const WEIGHTED: bool>(
    js: &[f64],
    bias: &[f64],
    weights: &[f64],
    acc: &mut [f64],
    bacc: &mut [f64],
) -> f64
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let mut ctwc = 0.0;
    for (l, &c) in bias.iter().enumerate() {
        let mut j = OVector::<f64, D>::zeros();
        j.as_mut_slice().copy_from_slice(&js[l * m..l * m + m]);
        let j = &j.as_slice()[..m];
        let (w, wc) = if WEIGHTED { (weights[l], weights[l] * c) } else { (1.0, c) };
        ctwc += wc * c;
        for r in 0..m {
            bacc[r] += wc * j[r];
        }
        spd::unroll!(s in 0..m => {
            let ws = if WEIGHTED { w * j[s] } else { j[s] };
            for r in s..m {
                acc[s * m + r] += j[r] * ws;
            }
        });
    }
    ctwc
}
