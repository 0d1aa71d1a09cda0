//! Pure-force sections of the arm (5) and team (19), (28) force ellipsoids at a power level
//! (`ellipsoid/section.rs`), against oracles outside the module: hand-derived diagonal cases,
//! `A_k = J_k W_k J_k^T` (27) and `M = sum_k A_k^-1` formed with nalgebra products and LU
//! inverses, boundary points checked in the quadratic form, and the least total power of the
//! closed-form distributor (28) at pure-force wrenches.

use approx::assert_relative_eq;
use coload::distributor::ellipsoid::{arm_force_section, arm_matrix, force_rows, force_section, team_force_section};
use coload::distributor::{Arm, Method, Problem, Settings, distribute};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{check_structure, inv, rand_jac};

/// `A_k = J diag(w) J^T` by matrix products.
fn a_weighted(j: &DMatrix<f64>, w: &DVector<f64>) -> DMatrix<f64> {
    j * DMatrix::from_diagonal(w) * j.transpose()
}

/// Points on the boundary of the drawn set: `sum_i c_i s_i axis_i` with `|c| = 1`, for the
/// axis ends and random unit `c`.
fn boundary_points(e: &coload::distributor::Ellipsoid, rng: &mut ChaCha8Rng) -> Vec<DVector<f64>> {
    let r = e.dim();
    let mut pts: Vec<DVector<f64>> = (0..r).map(|i| e.boundary_point(i)).collect();
    for _ in 0..20 {
        let c: DVector<f64> = DVector::from_fn(r, |_, _| rng.random_range(-1.0..1.0));
        let c = &c / c.norm();
        pts.push((0..r).fold(DVector::zeros(r), |acc, i| acc + e.boundary_point(i) * c[i]));
    }
    pts
}

/// `[f; 0]`: a pure force in a wrench of dimension m.
fn pure(f: &DVector<f64>, m: usize) -> DVector<f64> {
    DVector::from_fn(m, |i, _| if i < f.len() { f[i] } else { 0.0 })
}

#[test]
fn force_rows_follow_the_wrench_layout() {
    assert_eq!(force_rows(6), Some(3));
    assert_eq!(force_rows(3), Some(2));
    for m in [0, 1, 2, 4, 5, 7] {
        assert_eq!(force_rows(m), None, "m = {m}");
    }
}

/// Diagonal, weighted arm (m = 6): `A = diag(j_i^2 w_i)`, so the section at power P has
/// semi-axes `sqrt(P / (j_i^2 w_i))` along the force unit vectors, i = 0..3; the moment rows
/// do not enter.
#[test]
fn diagonal_spatial_arm_by_hand() {
    let j = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 0.5, 1.0, 9.0, 7.0, 0.1]));
    let w = DVector::from_vec(vec![1.0, 4.0, 0.25, 3.0, 1.0, 2.0]);
    let arm = Arm::new("a0", j.clone(), DVector::zeros(6)).with_weight(w.clone());
    let a = arm_matrix(&arm);
    // diag(j^2 w) = (4, 1, 0.25, 243, 49, 0.02)
    assert_relative_eq!(a, DMatrix::from_diagonal(&DVector::from_vec(vec![4.0, 1.0, 0.25, 243.0, 49.0, 0.02])), epsilon = 1e-14);
    let e = arm_force_section(&a, 16.0).unwrap();
    assert_eq!(e.dim(), 3);
    // sqrt(16 / 0.25) = 8 along z, sqrt(16 / 1) = 4 along y, sqrt(16 / 4) = 2 along x.
    assert_relative_eq!(e.semi_axes, DVector::from_vec(vec![8.0, 4.0, 2.0]), max_relative = 1e-14);
    let unit = |i: usize| DVector::from_fn(3, |r, _| if r == i { 1.0 } else { 0.0 });
    assert_relative_eq!(e.axes, DMatrix::from_columns(&[unit(2), unit(1), unit(0)]), epsilon = 1e-14);
    check_structure(&e);
}

/// Planar arm (m = 3, `[fx, fz, my]`) with a coupled force block: `A_ff = [[5, 2], [2, 2]]`
/// has eigenvalues 6 and 1 with eigenvectors `(2, 1)/sqrt 5` and `(-1, 2)/sqrt 5`; at P = 6
/// the semi-axes are `sqrt(6 / 1)` and `sqrt(6 / 6) = 1`.
#[test]
fn planar_arm_by_hand() {
    // J = L, the Cholesky factor of the wanted A (A = L L^T); the moment row couples to the
    // forces, which the section ignores.
    let a_want = DMatrix::from_row_slice(3, 3, &[5.0, 2.0, 1.0, 2.0, 2.0, 0.5, 1.0, 0.5, 4.0]);
    let l = a_want.clone().cholesky().unwrap().l();
    let arm = Arm::new("a0", l, DVector::zeros(3));
    let a = arm_matrix(&arm);
    assert_relative_eq!(a, a_want, epsilon = 1e-14);
    let e = arm_force_section(&a, 6.0).unwrap();
    assert_eq!(e.dim(), 2);
    assert_relative_eq!(e.semi_axes, DVector::from_vec(vec![6f64.sqrt(), 1.0]), max_relative = 1e-14);
    let s5 = 5f64.sqrt();
    // Sign rule: the largest component of each axis is positive.
    assert_relative_eq!(e.axes, DMatrix::from_columns(&[DVector::from_vec(vec![-1.0 / s5, 2.0 / s5]), DVector::from_vec(vec![2.0 / s5, 1.0 / s5])]), epsilon = 1e-14);
    check_structure(&e);
}

/// Random weighted, redundant arms (m = 3 and 6): every boundary point `f` of the section has
/// `[f; 0]^T A_k [f; 0] = P` with `A_k` formed by products, and `arm_matrix` equals it.
#[test]
fn arm_section_boundary_satisfies_the_quadratic_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for m in [3, 6] {
        for extra in [0, 1, 2] {
            let j = rand_jac(&mut rng, m, m + extra) * rng.random_range(0.3..3.0);
            let w = DVector::from_fn(m + extra, |_, _| rng.random_range(0.2..5.0));
            let arm = Arm::new("a0", j.clone(), DVector::zeros(m + extra)).with_weight(w.clone());
            let a_oracle = a_weighted(&j, &w);
            let a = arm_matrix(&arm);
            assert_relative_eq!(a, a_oracle, max_relative = 1e-13, epsilon = 1e-13 * a_oracle.amax());
            assert_eq!(a, a.transpose(), "A_k must be exactly symmetric");
            let level = rng.random_range(0.1..50.0);
            let e = arm_force_section(&a, level).unwrap();
            assert_eq!(Some(e.dim()), force_rows(m));
            check_structure(&e);
            for f in boundary_points(&e, &mut rng) {
                let x = pure(&f, m);
                let q = x.dot(&(&a_oracle * &x));
                assert!((q / level - 1.0).abs() < 1e-11, "m {m}: [f;0]^T A [f;0] = {q}, level {level}");
            }
        }
    }
}

/// The team section at total power P: its boundary points `f` need exactly P as the least
/// total power for the pure wrench `[f; 0]` (28): the closed-form distributor (`unconstrained`,
/// zero bias, `w_obj = [f; 0]`) returns `total_power = P`; and `[f; 0]^T M^-1 [f; 0] = P` with
/// `M` from LU inverses.
#[test]
fn team_section_boundary_is_the_least_power_level() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for m in [3, 6] {
        for n_arms in [1, 3, 4] {
            let jacs: Vec<DMatrix<f64>> = (0..n_arms).map(|_| rand_jac(&mut rng, m, m) * rng.random_range(0.5..2.0)).collect();
            let a: Vec<DMatrix<f64>> = jacs.iter().map(|j| j * j.transpose()).collect();
            let m_oracle = a.iter().fold(DMatrix::zeros(m, m), |acc, a_k| acc + inv(a_k));
            let m_inv = inv(&m_oracle);
            let level = rng.random_range(1.0..100.0);
            let e = team_force_section(&a, level).unwrap();
            check_structure(&e);
            for f in boundary_points(&e, &mut rng) {
                let zeta = pure(&f, m);
                let q = zeta.dot(&(&m_inv * &zeta));
                assert!((q / level - 1.0).abs() < 1e-10, "m {m} N {n_arms}: zeta^T M^-1 zeta = {q}, level {level}");
                let arms = jacs.iter().enumerate().map(|(k, j)| Arm::new(format!("a{k}"), j.clone(), DVector::zeros(m))).collect();
                let p = Problem::new(zeta, arms).unwrap();
                let d = distribute(&p, Method::Unconstrained, &Settings::default()).unwrap();
                assert!((d.total_power / level - 1.0).abs() < 1e-9, "m {m} N {n_arms}: least power {} vs level {level}", d.total_power);
            }
        }
    }
}

/// One arm: the team's section is the arm's (`M^-1 = A`).
#[test]
fn team_of_one_is_the_arm() {
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let j = rand_jac(&mut rng, 6, 6);
    let a = &j * j.transpose();
    let (t, s) = (team_force_section(std::slice::from_ref(&a), 3.0).unwrap(), arm_force_section(&a, 3.0).unwrap());
    assert_relative_eq!(t.matrix, s.matrix, max_relative = 1e-10);
    assert_relative_eq!(t.semi_axes, s.semi_axes, max_relative = 1e-10);
}

/// No ellipsoid (and no panic, no NaN) for a level that is not finite and > 0, a singular
/// force block, a singular arm in the team, an empty team, mismatched shapes, or a task
/// dimension without a force/moment split.
#[test]
fn degenerate_inputs_give_none() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let j = rand_jac(&mut rng, 6, 6);
    let a = &j * j.transpose();
    for level in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert!(arm_force_section(&a, level).is_none(), "level {level}");
        assert!(team_force_section(std::slice::from_ref(&a), level).is_none(), "level {level}");
    }
    // A rank-deficient force block (a Jacobian without x rows): the section is unbounded.
    let mut flat = j.clone();
    flat.row_mut(0).fill(0.0);
    let a_flat = &flat * flat.transpose();
    assert!(arm_force_section(&a_flat, 1.0).is_none());
    assert!(team_force_section(&[a.clone(), a_flat], 1.0).is_none());
    assert!(team_force_section(&[], 1.0).is_none());
    let j3 = rand_jac(&mut rng, 3, 3);
    assert!(team_force_section(&[a.clone(), &j3 * j3.transpose()], 1.0).is_none());
    for m in [2, 4, 5] {
        let q = DMatrix::<f64>::identity(m, m);
        assert!(force_section(&q, 1.0).is_none(), "m = {m}");
    }
    assert!(force_section(&DMatrix::<f64>::identity(6, 5), 1.0).is_none());
    let mut nan = a.clone();
    nan[(0, 0)] = f64::NAN;
    assert!(arm_force_section(&nan, 1.0).is_none());
}
