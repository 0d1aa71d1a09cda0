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
}

impl<D: DimName> Reduced<D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    /// Build the reduced problem.
    ///
    /// # Errors
    /// The first arm whose estimated condition number exceeds `max_condition` (a value,
    /// reported as status `singular`, not an input error).
    ///
    /// # Panics
    /// If `problem.m() != D::DIM` (the dispatcher in `mod.rs` guarantees it).
    pub fn new(problem: &Problem, max_condition: f64) -> Result<Self, SingularArm> {
        let m = D::DIM;
        assert_eq!(problem.m(), m, "Reduced<D> built with the wrong task dimension");
        let n_arms = problem.n_arms();
        let mut out = Reduced {
            a: Vec::with_capacity(n_arms),
            a_inv: Vec::with_capacity(n_arms),
            a_chol: Vec::with_capacity(n_arms),
            offset: Vec::with_capacity(n_arms),
            residual: Vec::with_capacity(n_arms),
            cap: Vec::with_capacity(n_arms),
            alpha: OVector::<f64, D>::zeros(),
            condition: Vec::with_capacity(n_arms),
        };
        for (k, arm) in problem.arms().iter().enumerate() {
            let j = &arm.jacobian;
            let n = j.ncols();
            // (27): A_k = J_k W_k J_k^T and b_k = J_k W_k C_k, by hand to avoid temporaries.
            let mut a = OMatrix::<f64, D, D>::zeros();
            let mut b = OVector::<f64, D>::zeros();
            let mut ctwc = 0.0;
            let js = j.as_slice(); // column-major: column l is js[l m .. (l + 1) m]
            for (l, col) in js.chunks_exact(m).enumerate().take(n) {
                let w = arm.weight_of(l);
                let c = arm.bias[l];
                ctwc += w * c * c;
                for r in 0..m {
                    let jr = col[r] * w;
                    b[r] += jr * c;
                    for s in 0..=r {
                        a[(r, s)] += jr * col[s];
                    }
                }
            }
            for r in 0..m {
                for s in 0..r {
                    a[(s, r)] = a[(r, s)];
                }
            }
            let singular = SingularArm { arm: k, condition: f64::INFINITY };
            let Some(chol) = spd::cholesky(&a) else { return Err(singular) };
            let a_inv = spd::inverse_from_cholesky(&chol);
            // cond_F(A) = ||A||_F ||A^-1||_F bounds cond_2(A) within a factor m; cond(J W^1/2)
            // is its square root.
            let condition = (a.norm() * a_inv.norm()).sqrt();
            if !condition.is_finite() || condition > max_condition {
                return Err(SingularArm { arm: k, condition });
            }
            let o = spd::solve(&chol, &b);
            // r_k is exactly 0 for n_k = m (J_k^T is onto); elsewhere drop rounding noise.
            let residual = if n == m { 0.0 } else { ctwc - b.dot(&o) };
            let residual = if residual <= 1e-12 * ctwc { 0.0 } else { residual };
            out.alpha += &o;
            out.cap.push(arm.power_cap.map(|p| p - residual));
            out.a_chol.push(chol);
            out.a.push(a);
            out.a_inv.push(a_inv);
            out.offset.push(o);
            out.residual.push(residual);
            out.condition.push(condition);
        }
        // (26): alpha = w_obj + sum_k o_k.
        for r in 0..m {
            out.alpha[r] += problem.object_wrench()[r];
        }
        Ok(out)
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
