//! [`Phi`]: the evaluator of the dual function's smooth part `phi(u) = alpha^T M(u)^-1 alpha`,
//! its gradient (the arm loads `L_i`) and Hessian `H`, whose derivation is in the module docs
//! of `dual.rs`; shared by the Newton solvers of `dual` and `balanced`. Units: `phi` and `L_i`
//! in power units ((N m)^2 with unit weights), `u` dimensionless.

use nalgebra::{DefaultAllocator, DimName, OMatrix, OVector, allocator::Allocator};

use crate::distributor::reduced::Reduced;
use crate::distributor::spd;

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
