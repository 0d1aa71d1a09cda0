//! A fixed-size dense LU with partial pivoting (M x M, on the stack) and its solve: the small
//! systems of the control law (`robot::control`: the task Jacobian, m = 3 or 6, or `J J^T`).
//!
//! The operations are nalgebra 0.35's `LU::new` followed by `LU::solve_mut`, in the same order
//! (pivot: the first entry of largest magnitude at or below the diagonal; the column below the
//! pivot scaled by the reciprocal of the pivot; the rank-one update column by column; the row
//! swaps then the unit-lower and the upper triangular solves), so the numbers are nalgebra's to
//! the last bit (the tests compare the two); written out on plain arrays because nalgebra's
//! generic views, strides and permutation sequence cost several times the arithmetic at
//! these sizes (about 2.2 k of the 2.5 k instructions of a 6 x 6 solve).

/// An LU factorisation `P A = L U` of an M x M matrix, stored row-major (`a[r][c]`): `U` on
/// and above the diagonal, `L` (unit diagonal) below it; `swaps[i]` the row swapped with row `i`
/// at step `i` (`i` for none).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Lu<const M: usize> {
    a: [[f64; M]; M],
    swaps: [usize; M],
}

// Index loops mirror the algorithm (rows and columns at and past the pivot).
#[allow(clippy::needless_range_loop)]
impl<const M: usize> Lu<M> {
    /// Factorise `a` (row-major). A column whose entries at and below the diagonal are all
    /// zero is skipped (its `U` diagonal stays 0), as nalgebra does.
    #[inline]
    pub(crate) fn new(a: [[f64; M]; M]) -> Self {
        let mut lu = Lu { a, swaps: [0; M] };
        lu.factor();
        lu
    }

    // The loops run over all M rows and columns with the triangle as a condition, so that
    // their trip counts are constants and the compiler unrolls them.
    #[inline]
    fn factor(&mut self) {
        let Lu { a, swaps } = self;
        for i in 0..M {
            swaps[i] = i;
            // nalgebra's `icamax`: the first index of the largest |x| (a NaN never replaces it).
            let (mut piv, mut big) = (i, a[i][i].abs());
            for r in 0..M {
                if r > i {
                    let v = a[r][i].abs();
                    if v > big {
                        big = v;
                        piv = r;
                    }
                }
            }
            let diag = a[piv][i];
            if diag == 0.0 {
                continue;
            }
            if piv != i {
                swaps[i] = piv;
                a.swap(i, piv);
            }
            let inv = 1.0 / diag;
            let pivot_row = a[i];
            for r in 0..M {
                if r > i {
                    let l = a[r][i] * inv;
                    a[r][i] = l;
                    for k in 0..M {
                        if k > i {
                            // nalgebra's axpy: `(-u_ik) * l_r * 1 + 1 * a_rk`, the same number.
                            a[r][k] -= pivot_row[k] * l;
                        }
                    }
                }
            }
        }
    }

    /// The diagonal of `U` (the pivots).
    #[inline]
    pub(crate) fn pivot(&self, i: usize) -> f64 {
        self.a[i][i]
    }

    /// Solve `A x = b` in place (`b` becomes `x`). `false` (b partly overwritten) when a
    /// pivot is exactly zero, as nalgebra's `solve_mut`.
    #[inline]
    pub(crate) fn solve_mut(&self, b: &mut [f64; M]) -> bool {
        let a = &self.a;
        for i in 0..M {
            b.swap(i, self.swaps[i]);
        }
        // Unit lower triangle, column by column (nalgebra divides by the unit diagonal: exact).
        for i in 0..M {
            let c = b[i];
            for r in 0..M {
                if r > i {
                    b[r] -= c * a[r][i];
                }
            }
        }
        for i in (0..M).rev() {
            let d = a[i][i];
            if d == 0.0 {
                return false;
            }
            let c = b[i] / d;
            b[i] = c;
            for r in 0..M {
                if r < i {
                    b[r] -= c * a[r][i];
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{SMatrix, SVector};
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The same bits (so the sign of a zero counts), or both NaN.
    fn same(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    /// Factorisation and solve against nalgebra's `LU::new` + `solve_mut`, bit for bit
    /// ([`same`]), on random matrices that need row swaps,
    /// with exact zeros, repeated magnitudes (pivot ties), a zero column and a NaN.
    fn check<const M: usize>(rng: &mut ChaCha8Rng)
    where
        nalgebra::Const<M>: nalgebra::DimMin<nalgebra::Const<M>, Output = nalgebra::Const<M>>,
    {
        for case in 0..400 {
            let mut a = [[0.0f64; M]; M];
            for row in a.iter_mut() {
                for x in row.iter_mut() {
                    *x = match rng.random_range(0..10) {
                        0 => 0.0,
                        1 => -0.0,
                        2 => 1.5,
                        3 => -1.5,
                        _ => rng.random_range(-3.0..3.0),
                    };
                }
            }
            if case % 50 == 7 {
                let c = case % M;
                for row in a.iter_mut() {
                    row[c] = 0.0;
                }
            }
            if case % 97 == 3 {
                a[case % M][(case / 2) % M] = f64::NAN;
            }
            let b0: [f64; M] = std::array::from_fn(|_| rng.random_range(-2.0..2.0));
            let mat = SMatrix::<f64, M, M>::from_fn(|r, c| a[r][c]);
            let nl = mat.lu();
            let mine = Lu::new(a);
            let u = nl.u();
            for i in 0..M {
                assert!(same(mine.pivot(i), u[(i, i)]), "case {case}: pivot {i}");
            }
            let mut want = SVector::<f64, M>::from_column_slice(&b0);
            let ok_want = nl.solve_mut(&mut want);
            let mut got = b0;
            let ok_got = mine.solve_mut(&mut got);
            assert_eq!(ok_got, ok_want, "case {case}");
            if ok_want {
                for i in 0..M {
                    assert!(same(got[i], want[i]), "case {case}: x[{i}] {} vs {}", got[i], want[i]);
                }
            }
        }
    }

    #[test]
    fn lu_solve_is_nalgebras_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(12);
        check::<3>(&mut rng);
        check::<6>(&mut rng);
    }
}
