//! The null-space parametrisation `f = f_0 + B y` of (40)-(41) with the Helmert basis `B`,
//! the stationary point `y0(lambda)` (45)/(48) and the Jacobian of the cap equations (module
//! docs of `paper_active_set.rs`).

use nalgebra::{Cholesky, DMatrix, DVector, DefaultAllocator, DimName, Dyn, allocator::Allocator};

use crate::distributor::reduced::Reduced;

/// The null-space parametrisation `f = f_0 + B y` of (40)-(41) and the precomputed blocks of
/// (48).
pub(super) struct NullSpace {
    /// Number of arms N.
    pub(super) n: usize,
    /// Task dimension m.
    pub(super) m: usize,
    /// `f_0 = W^+ alpha` (Nm): every block `alpha / N`.
    f0: DVector<f64>,
    /// `B` (Nm x (N-1)m), orthonormal basis of `null(W)`.
    b: DMatrix<f64>,
    /// `A_k` (m x m).
    a: Vec<DMatrix<f64>>,
    /// `B_k^T A_k B_k` ((N-1)m square), the blocks of `H(lambda)` (48).
    kk: Vec<DMatrix<f64>>,
    /// `B_k^T A_k f_{0,k}` ((N-1)m), the blocks of `b(lambda)` (48).
    vk: Vec<DVector<f64>>,
    /// Effective caps (`None`: uncapped).
    cap: Vec<Option<f64>>,
}

/// `y0(lambda)` and everything derived from it.
#[derive(Clone)]
pub(super) struct Point {
    /// Multipliers (N; zero outside the subset).
    pub(super) lambda: Vec<f64>,
    /// Cholesky factor of `H(lambda)` (`None` when `(N-1)m = 0`, i.e. N = 1).
    pub(super) chol: Option<Cholesky<f64, Dyn>>,
    /// `f = f_0 + B y0` (Nm).
    pub(super) f: DVector<f64>,
    /// `A_k f_k` per arm (m each).
    af: Vec<DVector<f64>>,
    /// `f_k^T A_k f_k` per arm.
    pub(super) load: Vec<f64>,
}

/// `B = H_N (x) I_m` with `H_N` the normalised Helmert contrasts (N x (N-1)).
fn helmert_basis(n: usize, m: usize) -> DMatrix<f64> {
    let mut b = DMatrix::zeros(n * m, (n - 1) * m);
    for j in 1..n {
        let norm = ((j * (j + 1)) as f64).sqrt();
        for row in 0..=j {
            let h = if row < j { 1.0 / norm } else { -(j as f64) / norm };
            for d in 0..m {
                b[(row * m + d, (j - 1) * m + d)] = h;
            }
        }
    }
    b
}

impl NullSpace {
    pub(super) fn new<D: DimName>(r: &Reduced<D>) -> Self
    where
        DefaultAllocator: Allocator<D, D> + Allocator<D>,
    {
        let n = r.n_arms();
        let m = D::DIM;
        let b = helmert_basis(n, m);
        // f_0 = W^T (W W^T)^-1 alpha = W^T alpha / N: every block alpha / N.
        let mut f0 = DVector::zeros(n * m);
        for k in 0..n {
            for d in 0..m {
                f0[k * m + d] = r.alpha[d] / n as f64;
            }
        }
        let a: Vec<DMatrix<f64>> =
            r.a.iter().map(|a| DMatrix::from_column_slice(m, m, a.as_slice())).collect();
        let mut kk = Vec::with_capacity(n);
        let mut vk = Vec::with_capacity(n);
        for (k, ak) in a.iter().enumerate() {
            let bk = b.rows(k * m, m);
            let abk = ak * bk; // A_k B_k, m x (N-1)m
            let mut kmat = bk.transpose() * &abk; // B_k^T A_k B_k (48)
            kmat = (&kmat + kmat.transpose()) * 0.5;
            kk.push(kmat);
            vk.push(abk.transpose() * f0.rows(k * m, m)); // B_k^T A_k f_{0,k} (48)
        }
        NullSpace { n, m, f0, b, a, kk, vk, cap: r.cap.clone() }
    }

    /// `y0(lambda)` (45)/(48) and `f = f_0 + B y0`; `None` if `H(lambda)` is not positive
    /// definite or anything is not finite.
    pub(super) fn eval(&self, lambda: &[f64]) -> Option<Point> {
        let (n, m) = (self.n, self.m);
        let ny = (n - 1) * m;
        let mut f = self.f0.clone();
        let mut chol = None;
        if ny > 0 {
            // H(lambda) = sum_k (1 + lambda_k) B_k^T A_k B_k,
            // b(lambda) = sum_k (1 + lambda_k) B_k^T A_k f_{0,k}  (48)
            let mut h = DMatrix::zeros(ny, ny);
            let mut rhs = DVector::zeros(ny);
            for (k, l) in lambda.iter().enumerate() {
                let w = 1.0 + l;
                h.zip_apply(&self.kk[k], |x, y| *x += w * y);
                rhs.axpy(-w, &self.vk[k], 1.0);
            }
            // y0 = -H(lambda)^-1 b(lambda)  (45)
            let c = Cholesky::new(h)?;
            let y = c.solve(&rhs);
            f.gemv(1.0, &self.b, &y, 1.0); // f = f_0 + B y0
            chol = Some(c);
        }
        let mut af = Vec::with_capacity(n);
        let mut load = Vec::with_capacity(n);
        for k in 0..n {
            let fk = f.rows(k * m, m);
            let a_f = &self.a[k] * fk;
            load.push(fk.dot(&a_f)); // f_k^T A_k f_k, so g_k = load_k - P_k,max (41)
            af.push(a_f);
        }
        if !f.iter().chain(load.iter()).all(|x| x.is_finite()) {
            return None;
        }
        Some(Point { lambda: lambda.to_vec(), chol, f, af, load })
    }

    /// `g_i = f_i^T A_i f_i - P_i,max` for `i in s` (41).
    pub(super) fn residuals(&self, p: &Point, s: &[usize]) -> Vec<f64> {
        s.iter().map(|&i| p.load[i] - self.cap[i].unwrap_or(f64::INFINITY)).collect()
    }

    /// `J_ij = dg_i/dlambda_j = -2 u_i^T H^-1 u_j`, `u_j = B_j^T A_j f_j` (implicit
    /// differentiation of (48)), symmetric.
    pub(super) fn jacobian(&self, p: &Point, s: &[usize]) -> DMatrix<f64> {
        let k = s.len();
        let Some(chol) = &p.chol else { return DMatrix::zeros(k, k) };
        let m = self.m;
        let ny = (self.n - 1) * m;
        let mut u = DMatrix::zeros(ny, k);
        for (c, &j) in s.iter().enumerate() {
            let bj = self.b.rows(j * m, m);
            u.column_mut(c).copy_from(&(bj.transpose() * &p.af[j]));
        }
        let x = chol.solve(&u); // H^-1 U, so dy0/dlambda_j = -x_j
        u.transpose() * x * -2.0
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn helmert_basis_is_orthonormal_null_space_of_w() {
        for n in 1..=6 {
            for m in [1, 3, 6] {
                let b = helmert_basis(n, m);
                assert_eq!(b.shape(), (n * m, (n - 1) * m));
                let btb = b.transpose() * &b;
                assert!((btb - DMatrix::identity((n - 1) * m, (n - 1) * m)).norm() < 1e-13);
                let mut w = DMatrix::zeros(m, n * m);
                for k in 0..n {
                    w.view_mut((0, k * m), (m, m)).fill_with_identity();
                }
                assert!((w * &b).norm() < 1e-13);
            }
        }
    }
}
