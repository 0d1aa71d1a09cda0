//! Small symmetric positive definite kernels (m <= 6) written for speed: Cholesky, inverse and
//! solves with the dimension known at compile time, no allocation. nalgebra's general
//! `Cholesky::inverse` goes through generic triangular solves that cost ~5x more at m = 6.
//!
//! Tested against nalgebra's `Cholesky` in the unit tests below.

use nalgebra::{DefaultAllocator, DimName, OMatrix, OVector, allocator::Allocator};

/// Cholesky factor `L` (lower triangular, `A = L L^T`) of a symmetric positive definite `A`;
/// `None` when a pivot is not positive and finite.
#[inline]
pub fn cholesky<D: DimName>(a: &OMatrix<f64, D, D>) -> Option<OMatrix<f64, D, D>>
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = D::DIM;
    let mut l = OMatrix::<f64, D, D>::zeros();
    for j in 0..n {
        let mut d = a[(j, j)];
        for k in 0..j {
            d -= l[(j, k)] * l[(j, k)];
        }
        if !(d > 0.0 && d.is_finite()) {
            return None;
        }
        let d = d.sqrt();
        l[(j, j)] = d;
        let inv = 1.0 / d;
        for i in (j + 1)..n {
            let mut s = a[(i, j)];
            for k in 0..j {
                s -= l[(i, k)] * l[(j, k)];
            }
            l[(i, j)] = s * inv;
        }
    }
    Some(l)
}

/// `A^-1 = L^-T L^-1` from the Cholesky factor `L`.
#[inline]
pub fn inverse_from_cholesky<D: DimName>(l: &OMatrix<f64, D, D>) -> OMatrix<f64, D, D>
where
    DefaultAllocator: Allocator<D, D>,
{
    let n = D::DIM;
    // X = L^-1 (lower triangular), by forward substitution column by column.
    let mut x = OMatrix::<f64, D, D>::zeros();
    for j in 0..n {
        x[(j, j)] = 1.0 / l[(j, j)];
        for i in (j + 1)..n {
            let mut s = 0.0;
            for k in j..i {
                s -= l[(i, k)] * x[(k, j)];
            }
            x[(i, j)] = s / l[(i, i)];
        }
    }
    // A^-1 = X^T X (symmetric).
    let mut out = OMatrix::<f64, D, D>::zeros();
    for i in 0..n {
        for j in 0..=i {
            let mut s = 0.0;
            for k in i..n {
                s += x[(k, i)] * x[(k, j)];
            }
            out[(i, j)] = s;
            out[(j, i)] = s;
        }
    }
    out
}

/// Solve `A x = b` with the Cholesky factor `L` of `A`.
#[inline]
pub fn solve<D: DimName>(l: &OMatrix<f64, D, D>, b: &OVector<f64, D>) -> OVector<f64, D>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let n = D::DIM;
    let mut y = b.clone();
    for i in 0..n {
        let mut s = y[i];
        for k in 0..i {
            s -= l[(i, k)] * y[k];
        }
        y[i] = s / l[(i, i)];
    }
    for i in (0..n).rev() {
        let mut s = y[i];
        for k in (i + 1)..n {
            s -= l[(k, i)] * y[k];
        }
        y[i] = s / l[(i, i)];
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{Matrix6, U6, Vector6};

    fn spd(seed: u64) -> Matrix6<f64> {
        // A deterministic, well-conditioned SPD matrix: B B^T + I.
        let b = Matrix6::from_fn(|i, j| (((i * 7 + j * 13) as u64 * (seed + 3)) % 17) as f64 / 8.0 - 1.0);
        b * b.transpose() + Matrix6::identity()
    }

    #[test]
    fn matches_nalgebra() {
        for seed in 0..10 {
            let a = spd(seed);
            let l = cholesky::<U6>(&a).unwrap();
            let reference = a.cholesky().unwrap();
            assert!((l - reference.l()).norm() < 1e-12);
            let inv = inverse_from_cholesky::<U6>(&l);
            assert!((inv * a - Matrix6::identity()).norm() < 1e-10);
            let b = Vector6::from_fn(|i, _| i as f64 - 2.5);
            assert!((a * solve::<U6>(&l, &b) - b).norm() < 1e-10);
        }
    }

    #[test]
    fn rejects_indefinite_and_nan() {
        let mut a = Matrix6::<f64>::identity();
        a[(3, 3)] = -1.0;
        assert!(cholesky::<U6>(&a).is_none());
        a[(3, 3)] = f64::NAN;
        assert!(cholesky::<U6>(&a).is_none());
    }
}
