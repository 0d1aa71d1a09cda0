//! Splitting each grasp wrench into a manipulating part and an internal (squeezing) part.
//!
//! Every distribution satisfies `sum_k F_k = w_obj` (22). With the grasp matrix
//! `G = [G_1 ... G_N]`, where `G_k` moves a wrench from arm k's grasp point `p_k` (relative to
//! `O`, world frame) to `O` (`f` unchanged, `n_O = n_p + p_k x f`), the wrenches decompose as
//!
//! `F_k = F_k^man + F_k^int`, `F_k^man = Y_k Y^-1 w_obj`, `Y_k = G_k M_k G_k^T`, `Y = sum_k Y_k`,
//!
//! i.e. `h^man = M G^T (G M G^T)^-1 w_obj` in grasp-point form, a weighted pseudo-inverse of
//! `G` with the kinematic metric `M_k = diag(I_3, rho^2 I_3)` (planar, x-z plane `[fx, fz, my]`: `diag(1, 1, rho^2)`).
//! This is the non-squeezing pseudo-inverse of Erhart and Hirche (IEEE T-RO 2016, "Model and
//! analysis of the interaction dynamics in cooperative manipulation tasks") for equal virtual
//! masses: when `O` is the centroid of the grasp points, a pure force is shared equally
//! (`F_k^man = f / N`, no squeezing) and a pure moment is produced by grasp forces
//! perpendicular to `p_k` plus pure moments, split according to `rho` (m), the
//! characteristic length ([`crate::distributor::Settings::internal_length`]). `F^int` sums to
//! zero across arms: it squeezes or twists the object and does not move it.
//!
//! Without grasp points (all `p_k = 0`) this reduces to the Moore-Penrose split
//! `F_k^man = w_obj / N`. For task dimensions other than 6 and 3 the same `w_obj / N` is used.

use nalgebra::{DMatrix, Matrix3, Matrix6};

use super::problem::Problem;

/// Internal wrench of every arm (m x N, column k = `F_k^int` at `O`, world frame; m x 0
/// when `wrenches` does not have N columns) written into `out`, which is reshaped (reallocated) only when its
/// shape is not already the result's. No other allocation: the per-arm `Y_k` are rebuilt on
/// the stack where needed instead of stored.
pub fn internal_wrenches_into(problem: &Problem, wrenches: &DMatrix<f64>, rho: f64, out: &mut DMatrix<f64>) {
    let m = problem.m();
    let n = problem.n_arms();
    if wrenches.ncols() != n {
        if out.shape() != (m, 0) {
            *out = DMatrix::zeros(m, 0);
        }
        return;
    }
    if out.shape() != wrenches.shape() {
        *out = DMatrix::zeros(m, n);
    }
    let w = problem.object_wrench();
    let any_grasp = problem.arms().iter().any(|a| a.grasp_point.is_some());
    if !any_grasp || !(m == 6 || m == 3) {
        // F_k^int = F_k - w_obj / N, with w_obj / N once (m <= 6: `Problem::new` checks it).
        let mut share = [0.0; 6];
        for (s, x) in share.iter_mut().zip(w.as_slice()) {
            *s = x / n as f64;
        }
        let share = &share[..m];
        let columns = out.as_mut_slice().chunks_exact_mut(m).zip(wrenches.as_slice().chunks_exact(m));
        for (o, f) in columns {
            for ((o, f), s) in o.iter_mut().zip(f).zip(share) {
                *o = f - s;
            }
        }
        return;
    }
    out.as_mut_slice().copy_from_slice(wrenches.as_slice());
    let rho2 = rho * rho;
    let point = |k: usize| -> [f64; 3] {
        match &problem.arms()[k].grasp_point {
            Some(p) if m == 6 => [p[0], p[1], p[2]],
            Some(p) => [p[0], p[1], 0.0],
            None => [0.0; 3],
        }
    };
    if m == 6 {
        let yk = |k: usize| {
            let [x, y, z] = point(k);
            let px = skew(x, y, z);
            // G_k M_k G_k^T with G_k = [[I, 0], [[p]x, I]], M_k = diag(I, rho^2 I).
            let mut y = Matrix6::zeros();
            y.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
            y.fixed_view_mut::<3, 3>(0, 3).copy_from(&px.transpose());
            y.fixed_view_mut::<3, 3>(3, 0).copy_from(&px);
            y.fixed_view_mut::<3, 3>(3, 3).copy_from(&(px * px.transpose() + Matrix3::identity() * rho2));
            y
        };
        let y: Matrix6<f64> = (0..n).map(yk).sum();
        let z = y.cholesky().map(|c| c.solve(&nalgebra::Vector6::from_column_slice(w.as_slice())));
        let Some(z) = z else { return };
        for k in 0..n {
            let man = yk(k) * z;
            for r in 0..6 {
                out[(r, k)] -= man[r];
            }
        }
    } else {
        let yk = |k: usize| {
            let [x, z, _] = point(k);
            // Planar, vertical x-z plane as the planar scene: wrench [fx, fz, my], grasp point
            // (px, pz); my_O = my_p + (p x f)_y = my_p + pz fx - px fz.
            let g = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, z, -x, 1.0);
            g * Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, rho2)) * g.transpose()
        };
        let y: Matrix3<f64> = (0..n).map(yk).sum();
        let Some(c) = y.cholesky() else { return };
        let z = c.solve(&nalgebra::Vector3::from_column_slice(w.as_slice()));
        for k in 0..n {
            let man = yk(k) * z;
            for r in 0..3 {
                out[(r, k)] -= man[r];
            }
        }
    }
}

fn skew(x: f64, y: f64, z: f64) -> Matrix3<f64> {
    Matrix3::new(0.0, -z, y, z, 0.0, -x, -y, x, 0.0)
}
