//! Splitting each grasp wrench into a manipulating part and an internal (squeezing) part.
//!
//! Every distribution satisfies `sum_k F_k = w_obj` (22). With the grasp matrix
//! `G = [G_1 ... G_N]`, where `G_k` moves a wrench from arm k's grasp point `p_k` (relative to
//! `O`, world frame) to `O` (`f` unchanged, `n_O = n_p + p_k x f`), the wrenches decompose as
//!
//! `F_k = F_k^man + F_k^int`, `F_k^man = Y_k Y^-1 w_obj`, `Y_k = G_k M_k G_k^T`, `Y = sum_k Y_k`,
//!
//! i.e. `h^man = M G^T (G M G^T)^-1 w_obj` in grasp-point form, a weighted pseudo-inverse of
//! `G` with the kinematic metric `M_k = diag(I_3, rho^2 I_3)` (planar: `diag(1, 1, rho^2)`).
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

use nalgebra::{DMatrix, DVector, Matrix3, Matrix6};

use super::problem::Problem;

/// Internal wrench of every arm (m x N, column k = `F_k^int` at `O`, world frame).
pub fn internal_wrenches(problem: &Problem, wrenches: &DMatrix<f64>, rho: f64) -> DMatrix<f64> {
    let m = problem.m();
    let n = problem.n_arms();
    let mut out = wrenches.clone();
    if wrenches.ncols() != n {
        return DMatrix::zeros(m, 0);
    }
    let w = problem.object_wrench();
    let any_grasp = problem.arms().iter().any(|a| a.grasp_point.is_some());
    if !any_grasp || !(m == 6 || m == 3) {
        for k in 0..n {
            for r in 0..m {
                out[(r, k)] -= w[r] / n as f64;
            }
        }
        return out;
    }
    let rho2 = rho * rho;
    let zero = DVector::zeros(if m == 6 { 3 } else { 2 });
    if m == 6 {
        let yk: Vec<Matrix6<f64>> = problem
            .arms()
            .iter()
            .map(|a| {
                let p = a.grasp_point.as_ref().unwrap_or(&zero);
                let px = skew(p[0], p[1], p[2]);
                // G_k M_k G_k^T with G_k = [[I, 0], [[p]x, I]], M_k = diag(I, rho^2 I).
                let mut y = Matrix6::zeros();
                y.fixed_view_mut::<3, 3>(0, 0).copy_from(&Matrix3::identity());
                y.fixed_view_mut::<3, 3>(0, 3).copy_from(&px.transpose());
                y.fixed_view_mut::<3, 3>(3, 0).copy_from(&px);
                y.fixed_view_mut::<3, 3>(3, 3)
                    .copy_from(&(px * px.transpose() + Matrix3::identity() * rho2));
                y
            })
            .collect();
        let y: Matrix6<f64> = yk.iter().sum();
        let z = y.cholesky().map(|c| c.solve(&nalgebra::Vector6::from_column_slice(w.as_slice())));
        let Some(z) = z else { return out };
        for (k, yk) in yk.iter().enumerate() {
            let man = yk * z;
            for r in 0..6 {
                out[(r, k)] -= man[r];
            }
        }
    } else {
        let yk: Vec<Matrix3<f64>> = problem
            .arms()
            .iter()
            .map(|a| {
                let p = a.grasp_point.as_ref().unwrap_or(&zero);
                // Planar [fx, fy, mz]: mz_O = mz_p + px fy - py fx.
                let g = Matrix3::new(1.0, 0.0, 0.0, 0.0, 1.0, 0.0, -p[1], p[0], 1.0);
                g * Matrix3::from_diagonal(&nalgebra::Vector3::new(1.0, 1.0, rho2)) * g.transpose()
            })
            .collect();
        let y: Matrix3<f64> = yk.iter().sum();
        let Some(c) = y.cholesky() else { return out };
        let z = c.solve(&nalgebra::Vector3::from_column_slice(w.as_slice()));
        for (k, yk) in yk.iter().enumerate() {
            let man = yk * z;
            for r in 0..3 {
                out[(r, k)] -= man[r];
            }
        }
    }
    out
}

fn skew(x: f64, y: f64, z: f64) -> Matrix3<f64> {
    Matrix3::new(0.0, -z, y, z, 0.0, -x, -y, x, 0.0)
}
