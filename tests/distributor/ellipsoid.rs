//! Ellipsoids (1)-(20) and (28) through the public API, against independent oracles:
//! known closed forms, nalgebra's LU determinant and `try_inverse` (never the module's own
//! eigen-decomposition), Monte Carlo volumes, the closed-form distributor, and analytic cases.

use std::f64::consts::PI;

use approx::assert_relative_eq;
use coload::distributor::ellipsoid::{
    Ellipsoid, EllipsoidError, EllipsoidReport, ellipsoids, ellipsoids_with_limit,
    gamma_half_integer, render_table, unit_ball_volume,
};
use coload::distributor::{Arm, Method, Problem, Settings, distribute};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------- helpers

/// A random m x n Jacobian, well conditioned: uniform [-1, 1] entries plus 2.5 on the
/// leading diagonal.
fn rand_jac(rng: &mut ChaCha8Rng, m: usize, n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(m, n, |r, c| {
        rng.random_range(-1.0..1.0) + if r == c { 2.5 } else { 0.0 }
    })
}

fn rand_vec(rng: &mut ChaCha8Rng, m: usize, scale: f64) -> DVector<f64> {
    DVector::from_fn(m, |_, _| scale * rng.random_range(-1.0..1.0))
}

/// Arms `a0, a1, ...` with zero bias.
fn problem(wrench: DVector<f64>, jacs: &[DMatrix<f64>]) -> Problem {
    let arms = jacs
        .iter()
        .enumerate()
        .map(|(k, j)| Arm::new(format!("a{k}"), j.clone(), DVector::zeros(j.ncols())))
        .collect();
    Problem::new(wrench, arms).unwrap()
}

fn a_of(j: &DMatrix<f64>) -> DMatrix<f64> {
    j * j.transpose()
}

fn inv(a: &DMatrix<f64>) -> DMatrix<f64> {
    a.clone().try_inverse().expect("invertible")
}

/// `M = sum_k (J_k J_k^T)^-1` by LU inverses.
fn team_m(jacs: &[DMatrix<f64>]) -> DMatrix<f64> {
    let m = jacs[0].nrows();
    jacs.iter()
        .fold(DMatrix::zeros(m, m), |acc, j| acc + inv(&a_of(j)))
}

fn quad(q: &DMatrix<f64>, x: &DVector<f64>) -> f64 {
    x.dot(&(q * x))
}

/// Structural checks every ellipsoid must pass: descending positive semi-axes, orthonormal
/// axes, sign rule, `Q axis_i = axis_i / semi_i^2`, volume `D prod semi`.
fn check_structure(e: &Ellipsoid) {
    let m = e.dim();
    assert_eq!(e.matrix.shape(), (m, m));
    assert_eq!(e.axes.shape(), (m, m));
    for i in 0..m {
        assert!(e.semi_axes[i] > 0.0 && e.semi_axes[i].is_finite());
        if i + 1 < m {
            assert!(
                e.semi_axes[i] >= e.semi_axes[i + 1],
                "semi-axes not descending"
            );
        }
        let v = e.axes.column(i).into_owned();
        let big = v.amax();
        let p = v
            .iter()
            .position(|x| x.abs() >= big * (1.0 - 1e-9))
            .unwrap();
        assert!(v[p] > 0.0, "sign rule: largest component must be positive");
        let qv = &e.matrix * &v;
        let want = &v / (e.semi_axes[i] * e.semi_axes[i]);
        assert!(
            (qv - &want).norm() <= 1e-9 * want.norm(),
            "axis {i} is not an eigenvector of Q"
        );
    }
    let gram = e.axes.transpose() * &e.axes;
    assert!(
        (gram - DMatrix::identity(m, m)).amax() < 1e-12,
        "axes not orthonormal"
    );
    assert_relative_eq!(
        e.volume,
        unit_ball_volume(m) * e.semi_axes.iter().product::<f64>(),
        max_relative = 1e-12
    );
    assert_relative_eq!(e.matrix, e.matrix.transpose(), epsilon = 0.0);
}

/// Two ellipsoids are the same set: same `Q`, semi-axes, volume, and axes up to sign.
fn assert_same(a: &Ellipsoid, b: &Ellipsoid, tol: f64) {
    assert_relative_eq!(
        a.matrix,
        b.matrix,
        max_relative = tol,
        epsilon = tol * a.matrix.amax()
    );
    assert_relative_eq!(a.semi_axes, b.semi_axes, max_relative = tol);
    assert_relative_eq!(a.volume, b.volume, max_relative = tol);
    for i in 0..a.dim() {
        let d = a.axes.column(i).dot(&b.axes.column(i)).abs();
        assert!((d - 1.0).abs() < 1e-6, "axis {i} differs (|dot| = {d})");
    }
}

fn all_ellipsoids(r: &EllipsoidReport) -> Vec<&Ellipsoid> {
    let mut v = vec![&r.team.manipulability, &r.team.force];
    for a in &r.arms {
        v.push(&a.manipulability);
        v.push(&a.force);
        v.extend(a.force_at_cap.as_ref());
    }
    v.extend(r.team.force_at_total_cap.as_ref());
    v
}

// ---------------------------------------------------------------- D(m), Gamma (3)

#[test]
fn unit_ball_volume_known_values() {
    let known = [
        (0, 1.0),
        (1, 2.0),
        (2, PI),
        (3, 4.0 * PI / 3.0),
        (4, PI * PI / 2.0),
        (5, 8.0 * PI * PI / 15.0),
        (6, PI.powi(3) / 6.0),
        (7, 16.0 * PI.powi(3) / 105.0),
    ];
    for (m, d) in known {
        assert_relative_eq!(unit_ball_volume(m), d, max_relative = 1e-15);
    }
}

#[test]
fn gamma_half_integer_known_values() {
    let sp = PI.sqrt();
    assert_eq!(gamma_half_integer(0), f64::INFINITY);
    assert_relative_eq!(gamma_half_integer(1), sp, max_relative = 1e-15); // Gamma(1/2)
    assert_eq!(gamma_half_integer(2), 1.0); // Gamma(1)
    assert_relative_eq!(gamma_half_integer(3), sp / 2.0, max_relative = 1e-15); // Gamma(3/2)
    assert_eq!(gamma_half_integer(4), 1.0); // Gamma(2)
    assert_relative_eq!(gamma_half_integer(5), 3.0 * sp / 4.0, max_relative = 1e-15);
    assert_eq!(gamma_half_integer(10), 24.0); // Gamma(5) = 4!
    assert_eq!(gamma_half_integer(22), 3_628_800.0); // Gamma(11) = 10!
    // Gamma(n + 1/2) = (2n)! sqrt(pi) / (4^n n!), n = 6: 12! / (4096 * 720).
    assert_relative_eq!(
        gamma_half_integer(13),
        479_001_600.0 / (4096.0 * 720.0) * sp,
        max_relative = 1e-14
    );
}

#[test]
fn unit_ball_volume_matches_gamma_formula_and_never_nan() {
    for m in 0..=120usize {
        let formula = PI.powf(m as f64 / 2.0) / gamma_half_integer(m as u32 + 2);
        assert_relative_eq!(unit_ball_volume(m), formula, max_relative = 1e-12);
    }
    // D(m) peaks at m = 5 and tends to 0; large m must not give inf/inf = NaN.
    let big = unit_ball_volume(1000);
    assert!((0.0..1e-100).contains(&big));
}

// ---------------------------------------------------------------- Monte Carlo volume

/// Monte Carlo estimate of the volume of `{x : x^T Q x <= 1}` in its bounding box, whose
/// half-widths are `h_i = sqrt((Q^-1)_ii)` (the support function along `e_i`). Returns the
/// estimate and its standard error `box * sqrt(p (1 - p) / n)`.
fn monte_carlo_volume(q: &DMatrix<f64>, n: usize, seed: u64) -> (f64, f64) {
    let m = q.nrows();
    let qi = inv(q);
    let h: Vec<f64> = (0..m).map(|i| qi[(i, i)].sqrt()).collect();
    let boxv: f64 = h.iter().map(|x| 2.0 * x).product();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut x = DVector::zeros(m);
    let mut hits = 0usize;
    for _ in 0..n {
        for i in 0..m {
            x[i] = h[i] * rng.random_range(-1.0..1.0);
        }
        if quad(q, &x) <= 1.0 {
            hits += 1;
        }
    }
    let p = hits as f64 / n as f64;
    (boxv * p, boxv * (p * (1.0 - p) / n as f64).sqrt())
}

/// The volume of `x^T Q x = 1` is `D / sqrt(det Q)` (the basis of (2), (6), (20) and of the
/// erratum). n = 400 000 samples: the relative standard error is about
/// `sqrt((1 - p) / (p n)) ~ 2e-3` for the hit rates here (p ~ 0.3-0.8); we accept 4 standard
/// errors (a 6e-5 chance of a false alarm for a fresh seed; the seeds are fixed, so the test
/// is deterministic). Getting the exponent of det wrong (the erratum) changes the volume by a
/// factor `det Q`, here far from 1, so it would fail by hundreds of standard errors.
#[test]
fn volume_is_d_over_sqrt_det_q_monte_carlo() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    for (trial, m) in [2usize, 3, 3, 2].into_iter().enumerate() {
        let l = DMatrix::from_fn(m, m, |_, _| rng.random_range(-1.0..1.0));
        let q = (&l * l.transpose() + DMatrix::identity(m, m) * 0.3) * (1.0 + trial as f64);
        let det = q.clone().determinant(); // LU, independent of the eigen path
        assert!(
            (det - 1.0).abs() > 0.3,
            "want det Q far from 1 so the erratum matters"
        );
        let exact = unit_ball_volume(m) / det.sqrt();
        let e = Ellipsoid::from_quadratic_form(&q).unwrap();
        check_structure(&e);
        assert_relative_eq!(e.volume, exact, max_relative = 1e-12);
        let (est, se) = monte_carlo_volume(&q, 400_000, 100 + trial as u64);
        assert!(
            (est - exact).abs() < 4.0 * se,
            "m = {m}: MC {est} +- {se} vs {exact}"
        );
    }
}

/// Same for an arm's manipulability ellipsoid `xd^T (J J^T)^-1 xd = 1` (1), volume
/// `D sqrt(det J J^T)` (2), and the team force ellipsoid (19), volume `D sqrt(det M)` (20).
#[test]
fn arm_and_team_volumes_monte_carlo() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let jacs: Vec<DMatrix<f64>> = (0..3).map(|_| rand_jac(&mut rng, 3, 3) * 0.7).collect();
    let r = ellipsoids(&problem(DVector::zeros(3), &jacs)).unwrap();
    let (est, se) = monte_carlo_volume(&inv(&a_of(&jacs[0])), 400_000, 1);
    assert!((est - r.arms[0].manipulability.volume).abs() < 4.0 * se);
    let mm = team_m(&jacs);
    let (est, se) = monte_carlo_volume(&inv(&mm), 400_000, 2);
    assert!((est - r.team.force.volume).abs() < 4.0 * se);
    assert_relative_eq!(
        r.team.force.volume,
        unit_ball_volume(3) * mm.determinant().sqrt(),
        max_relative = 1e-12
    );
}

// ---------------------------------------------------------------- analytic cases

/// Diagonal Jacobians: everything by hand.
#[test]
fn diagonal_arms_analytic() {
    let j1 = DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 0.5, 3.0])); // A1 = diag(4, 1/4, 9)
    let j2 = DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 1.0, 3.0])); // A2 = diag(1, 1, 9)
    let r = ellipsoids(&problem(DVector::zeros(3), &[j1, j2])).unwrap();
    let e = |i: usize| DVector::from_fn(3, |r, _| if r == i { 1.0 } else { 0.0 });
    let axes = |idx: [usize; 3]| DMatrix::from_columns(&idx.map(e));
    let a1 = &r.arms[0];
    // Manipulability: semi-axes sqrt(eig A) = (3, 2, 1/2) along e3, e1, e2.
    assert_relative_eq!(
        a1.manipulability.semi_axes,
        DVector::from_vec(vec![3.0, 2.0, 0.5]),
        max_relative = 1e-14
    );
    assert_relative_eq!(a1.manipulability.axes, axes([2, 0, 1]), epsilon = 1e-14);
    assert_relative_eq!(
        a1.manipulability.matrix,
        DMatrix::from_diagonal(&DVector::from_vec(vec![0.25, 4.0, 1.0 / 9.0])),
        epsilon = 1e-14
    );
    // Force: semi-axes 1/sqrt(eig A) = (2, 1/2, 1/3) along e2, e1, e3.
    assert_relative_eq!(
        a1.force.semi_axes,
        DVector::from_vec(vec![2.0, 0.5, 1.0 / 3.0]),
        max_relative = 1e-14
    );
    assert_relative_eq!(a1.force.axes, axes([1, 0, 2]), epsilon = 1e-14);
    assert_relative_eq!(a1.measure_ws, 3.0, max_relative = 1e-14); // |2 * 0.5 * 3|
    assert_relative_eq!(a1.manipulability.volume, 4.0 * PI, max_relative = 1e-14); // (4pi/3) 3
    assert_relative_eq!(a1.force.volume, 4.0 * PI / 9.0, max_relative = 1e-14); // (4pi/3) / 3
    assert_relative_eq!(a1.condition, 6.0, max_relative = 1e-14); // 3 / 0.5
    // Team: M = diag(1/4 + 1, 4 + 1, 1/9 + 1/9) = diag(5/4, 5, 2/9).
    let t = &r.team;
    assert_relative_eq!(
        t.manipulability.matrix,
        DMatrix::from_diagonal(&DVector::from_vec(vec![1.25, 5.0, 2.0 / 9.0])),
        epsilon = 1e-14
    );
    assert_relative_eq!(
        t.force.semi_axes,
        DVector::from_vec(vec![5f64.sqrt(), 1.25f64.sqrt(), (2.0f64 / 9.0).sqrt()]),
        max_relative = 1e-14
    );
    assert_relative_eq!(t.force.axes, axes([1, 0, 2]), epsilon = 1e-14);
    assert_relative_eq!(
        t.manipulability.semi_axes,
        DVector::from_vec(vec![4.5f64.sqrt(), 0.8f64.sqrt(), 0.2f64.sqrt()]),
        max_relative = 1e-14
    );
    assert_relative_eq!(t.manipulability.axes, axes([2, 0, 1]), epsilon = 1e-14);
    let det_m = 1.25 * 5.0 * 2.0 / 9.0;
    assert_relative_eq!(t.measure_wm, 1.0 / f64::sqrt(det_m), max_relative = 1e-14);
    assert_relative_eq!(
        t.manipulability.volume,
        4.0 * PI / 3.0 / det_m.sqrt(),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        t.force.volume,
        4.0 * PI / 3.0 * det_m.sqrt(),
        max_relative = 1e-14
    );
}

/// `A = J W J^T`: identity Jacobian with weights w gives `A = diag(w)`.
#[test]
fn weights_enter_a() {
    let arm = Arm::new("w", DMatrix::identity(3, 3), DVector::zeros(3))
        .with_weight(DVector::from_vec(vec![4.0, 1.0, 0.25]));
    let r = ellipsoids(&Problem::new(DVector::zeros(3), vec![arm]).unwrap()).unwrap();
    assert_relative_eq!(
        r.arms[0].manipulability.semi_axes,
        DVector::from_vec(vec![2.0, 1.0, 0.5]),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        r.arms[0].force.matrix,
        DMatrix::from_diagonal(&DVector::from_vec(vec![4.0, 1.0, 0.25])),
        epsilon = 1e-14
    );
    assert_relative_eq!(r.arms[0].measure_ws, 1.0, max_relative = 1e-14);
}

/// Random weighted redundant arm: the force ellipsoid's boundary is exactly unit weighted
/// power `tau^T W tau = 1` with `tau = J^T f` (27).
#[test]
fn weighted_force_boundary_is_unit_power() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let j = rand_jac(&mut rng, 3, 5);
    let w = DVector::from_fn(5, |_, _| rng.random_range(0.2..3.0));
    let arm = Arm::new("w", j.clone(), DVector::zeros(5)).with_weight(w.clone());
    let r = ellipsoids(&Problem::new(DVector::zeros(3), vec![arm.clone()]).unwrap()).unwrap();
    let a = &j * DMatrix::from_diagonal(&w) * j.transpose();
    assert_relative_eq!(r.arms[0].force.matrix, a, max_relative = 1e-12);
    assert_relative_eq!(
        r.arms[0].manipulability.matrix,
        inv(&a),
        max_relative = 1e-10
    );
    for i in 0..3 {
        let f = r.arms[0].force.boundary_point(i);
        let tau = j.transpose() * f;
        assert_relative_eq!(arm.power(tau.as_slice()), 1.0, max_relative = 1e-12);
    }
}

#[test]
fn one_dimensional_task() {
    let j = DMatrix::from_row_slice(1, 2, &[2.0, 1.0]); // A = 5
    let r = ellipsoids(&problem(DVector::from_vec(vec![1.0]), &[j])).unwrap();
    assert_relative_eq!(
        r.arms[0].manipulability.semi_axes[0],
        5f64.sqrt(),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        r.arms[0].manipulability.volume,
        2.0 * 5f64.sqrt(),
        max_relative = 1e-14
    );
    assert_relative_eq!(
        r.arms[0].force.volume,
        2.0 / 5f64.sqrt(),
        max_relative = 1e-14
    );
    assert_relative_eq!(r.team.alpha_power, 5.0, max_relative = 1e-14); // M = 1/A: alpha^2 A
}

// ---------------------------------------------------------------- properties, m = 3 and m = 6

fn dims() -> impl Strategy<Value = (usize, usize)> {
    // (m, extra joints): m in {3, 6}, n_k = m or m + 1 (redundant).
    (prop_oneof![Just(3usize), Just(6usize)], 0usize..=1)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Erratum: for N = 1, `W_m = det(M)^{-1/2} = W_s` and the team ellipsoids are the arm's
    /// (`M = A^-1`). The printed `det(M)^{1/2}` is `1/W_s` instead.
    #[test]
    fn erratum_single_arm((m, extra) in dims(), seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let j = rand_jac(&mut rng, m, m + extra) * rng.random_range(0.3..3.0);
        let r = ellipsoids(&problem(DVector::zeros(m), std::slice::from_ref(&j))).unwrap();
        let a = &r.arms[0];
        let det_a = a_of(&j).determinant();
        prop_assert!((a.measure_ws - det_a.sqrt()).abs() <= 1e-10 * det_a.sqrt()); // (4)
        let det_m = inv(&a_of(&j)).determinant();
        prop_assert!((r.team.measure_wm - det_m.powf(-0.5)).abs() <= 1e-10 * r.team.measure_wm);
        prop_assert!((r.team.measure_wm - a.measure_ws).abs() <= 1e-10 * a.measure_ws);
        assert_same(&r.team.manipulability, &a.manipulability, 1e-9);
        assert_same(&r.team.force, &a.force, 1e-9);
    }

    /// Every ellipsoid: structure, and the ends of its semi-axes lie on the boundary of the
    /// quadratic form computed here independently (LU inverses).
    #[test]
    fn semi_axes_lie_on_boundary((m, extra) in dims(), n_arms in 1usize..=4, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let jacs: Vec<_> = (0..n_arms).map(|_| rand_jac(&mut rng, m, m + extra)).collect();
        let r = ellipsoids(&problem(DVector::zeros(m), &jacs)).unwrap();
        for e in all_ellipsoids(&r) {
            check_structure(e);
        }
        let mm = team_m(&jacs);
        let mut forms = vec![(&r.team.manipulability, mm.clone()), (&r.team.force, inv(&mm))];
        for (a, j) in r.arms.iter().zip(&jacs) {
            forms.push((&a.manipulability, inv(&a_of(j))));
            forms.push((&a.force, a_of(j)));
        }
        for (e, q) in forms {
            for i in 0..m {
                let v = quad(&q, &e.boundary_point(i));
                prop_assert!((v - 1.0).abs() < 1e-9, "x^T Q x = {}", v);
            }
        }
        // Volumes: V_m V_f = D^2 for each arm and for the team; V_mm = D W_m, V_mf = D / W_m.
        let d = unit_ball_volume(m);
        for a in &r.arms {
            prop_assert!((a.manipulability.volume * a.force.volume / (d * d) - 1.0).abs() < 1e-12);
            prop_assert!((a.manipulability.volume / (d * a.measure_ws) - 1.0).abs() < 1e-12);
        }
        prop_assert!((r.team.manipulability.volume / (d * r.team.measure_wm) - 1.0).abs() < 1e-12);
        prop_assert!((r.team.force.volume * r.team.measure_wm / d - 1.0).abs() < 1e-12);
        // W_m = det(M)^{-1/2} against the LU determinant.
        prop_assert!((r.team.measure_wm * mm.determinant().sqrt() - 1.0).abs() < 1e-9);
        // Axis ratio of an arm is cond(J W^1/2).
        for a in &r.arms {
            prop_assert!((a.manipulability.axis_ratio() / a.condition - 1.0).abs() < 1e-12);
            prop_assert!((a.force.axis_ratio() / a.condition - 1.0).abs() < 1e-12);
        }
    }

    /// N identical arms: `M = N A^-1`. Team force ellipsoid `zeta^T A zeta = N`:
    /// semi-axes `sqrt(eig M) = sqrt(N / eig A) = sqrt(N) * (arm force semi-axes)`, same axes.
    /// Team manipulability `xd^T A^-1 xd = 1/N`: semi-axes `(arm manipulability) / sqrt(N)`.
    /// `W_m = det(N A^-1)^{-1/2} = N^{-m/2} W_s`, `V_mf = N^{m/2} V_f`. And the least power
    /// for `alpha` is `alpha^T A alpha / N` (each arm carries `alpha / N`).
    #[test]
    fn identical_arms((m, extra) in dims(), n_arms in 1usize..=5, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let j = rand_jac(&mut rng, m, m + extra);
        let alpha = rand_vec(&mut rng, m, 10.0);
        let jacs = vec![j.clone(); n_arms];
        let r = ellipsoids(&problem(alpha.clone(), &jacs)).unwrap();
        let n = n_arms as f64;
        let a = &r.arms[0];
        let t = &r.team;
        for i in 0..m {
            prop_assert!((t.force.semi_axes[i] / (n.sqrt() * a.force.semi_axes[i]) - 1.0).abs() < 1e-10);
            prop_assert!((t.manipulability.semi_axes[i] * n.sqrt() / a.manipulability.semi_axes[i] - 1.0).abs() < 1e-10);
            // Same directions (the eigenvalues of a random A are distinct).
            prop_assert!((t.force.axes.column(i).dot(&a.force.axes.column(i)).abs() - 1.0).abs() < 1e-6);
        }
        prop_assert!((t.measure_wm / (n.powf(-(m as f64) / 2.0) * a.measure_ws) - 1.0).abs() < 1e-10);
        prop_assert!((t.force.volume / (n.powf(m as f64 / 2.0) * a.force.volume) - 1.0).abs() < 1e-10);
        let want = quad(&a_of(&j), &alpha) / n;
        prop_assert!((t.alpha_power / want - 1.0).abs() < 1e-10);
    }

    /// Meaning (28): with zero bias and `w_obj = alpha`, the closed-form optimum's total power
    /// is `alpha^T M^-1 alpha`, so `alpha / sqrt(P_min)` lies on the team force ellipsoid and
    /// `alpha` on the team force ellipsoid at total power `P_min`. Any other split (equal
    /// shares) needs at least as much power.
    #[test]
    fn team_force_ellipsoid_is_least_power((m, extra) in dims(), n_arms in 1usize..=4, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let jacs: Vec<_> = (0..n_arms).map(|_| rand_jac(&mut rng, m, m + extra) * rng.random_range(0.5..2.0)).collect();
        let alpha = rand_vec(&mut rng, m, 20.0);
        let p = problem(alpha.clone(), &jacs);
        let d = distribute(&p, Method::Unconstrained, &Settings::default()).unwrap();
        let p_min = d.total_power;
        let oracle = quad(&inv(&team_m(&jacs)), &alpha);
        prop_assert!((p_min / oracle - 1.0).abs() < 1e-9, "distributor {} vs alpha^T M^-1 alpha {}", p_min, oracle);
        let r = ellipsoids(&p).unwrap();
        let t = &r.team;
        prop_assert!((t.alpha_power / p_min - 1.0).abs() < 1e-9);
        prop_assert!((t.min_total_power / p_min - 1.0).abs() < 1e-9);
        prop_assert!((t.min_power(&alpha) / p_min - 1.0).abs() < 1e-9);
        prop_assert!((t.force.quadratic(&(&alpha / p_min.sqrt())) - 1.0).abs() < 1e-9);
        let at = t.force_at_power(p_min).unwrap();
        prop_assert!((at.quadratic(&alpha) - 1.0).abs() < 1e-9);
        let equal: f64 = jacs.iter().map(|j| quad(&a_of(j), &(&alpha / n_arms as f64))).sum();
        prop_assert!(equal >= p_min * (1.0 - 1e-12));
    }

    /// With bias and redundant arms: `alpha = w_obj + sum o_k` and the residual powers of
    /// `reduced.rs`; `alpha^T M^-1 alpha + sum r_k` is the unconstrained optimum's total power.
    #[test]
    fn least_power_with_bias(m in prop_oneof![Just(3usize), Just(6usize)], n_arms in 1usize..=4, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let arms: Vec<Arm> = (0..n_arms)
            .map(|k| {
                let n = m + k % 2; // mix of n = m and redundant n = m + 1
                Arm::new(format!("a{k}"), rand_jac(&mut rng, m, n), rand_vec(&mut rng, n, 5.0))
                    .with_weight(DVector::from_fn(n, |_, _| rng.random_range(0.5..2.0)))
            })
            .collect();
        let p = Problem::new(rand_vec(&mut rng, m, 20.0), arms).unwrap();
        let d = distribute(&p, Method::Unconstrained, &Settings::default()).unwrap();
        let r = ellipsoids(&p).unwrap();
        prop_assert!((r.team.min_total_power / d.total_power - 1.0).abs() < 1e-9,
            "{} vs {}", r.team.min_total_power, d.total_power);
        for (k, a) in r.arms.iter().enumerate() {
            if p.arms()[k].joints() == m {
                prop_assert!(a.residual_power.abs() < 1e-9 * (1.0 + p.arms()[k].bias.norm_squared()));
            }
        }
    }

    /// Redundant arm n = 7, m = 6: the manipulability ellipsoid is the image of the unit
    /// joint-speed ball, `{J qd : |qd| <= 1}`; its boundary point x is reached by the
    /// minimum-norm `qd = J^T (J J^T)^-1 x` of norm 1. The force boundary has unit power.
    #[test]
    fn redundant_arm_seven_joints(seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let j = rand_jac(&mut rng, 6, 7);
        let r = ellipsoids(&problem(DVector::zeros(6), std::slice::from_ref(&j))).unwrap();
        let a = &r.arms[0];
        prop_assert_eq!(a.joints, 7);
        let aa = a_of(&j);
        prop_assert!((a.measure_ws / aa.determinant().sqrt() - 1.0).abs() < 1e-10);
        let ai = inv(&aa);
        for i in 0..6 {
            let x = a.manipulability.boundary_point(i);
            let qd = j.transpose() * (&ai * &x);
            prop_assert!((qd.norm() - 1.0).abs() < 1e-9);
            let f = a.force.boundary_point(i);
            prop_assert!(((j.transpose() * f).norm_squared() - 1.0).abs() < 1e-9);
        }
        for _ in 0..20 {
            let mut qd = rand_vec(&mut rng, 7, 1.0);
            qd /= qd.norm() / rng.random_range(0.0..1.0);
            prop_assert!(a.manipulability.quadratic(&(&j * qd)) <= 1.0 + 1e-9);
        }
    }

    /// Caps: `force_at_cap` is `{f : f^T A_k f <= P_k,max}` (boundary at power P_k,max), and the
    /// Minkowski sum of the capped sets lies inside the team force ellipsoid at `sum P_k,max`.
    #[test]
    fn capped_sets_and_minkowski_bound((m, extra) in dims(), n_arms in 1usize..=4, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let jacs: Vec<_> = (0..n_arms).map(|_| rand_jac(&mut rng, m, m + extra)).collect();
        let caps: Vec<f64> = (0..n_arms).map(|_| rng.random_range(1.0..100.0)).collect();
        let arms = jacs.iter().zip(&caps).enumerate()
            .map(|(k, (j, c))| Arm::new(format!("a{k}"), j.clone(), DVector::zeros(j.ncols())).with_power_cap(*c))
            .collect();
        let r = ellipsoids(&Problem::new(DVector::zeros(m), arms).unwrap()).unwrap();
        for ((a, j), c) in r.arms.iter().zip(&jacs).zip(&caps) {
            let e = a.force_at_cap.as_ref().unwrap();
            check_structure(e);
            for i in 0..m {
                prop_assert!((quad(&a_of(j), &e.boundary_point(i)) / c - 1.0).abs() < 1e-9);
                prop_assert!((e.semi_axes[i] / (c.sqrt() * a.force.semi_axes[i]) - 1.0).abs() < 1e-12);
            }
        }
        let total: f64 = caps.iter().sum();
        prop_assert!((r.team.total_cap.unwrap() / total - 1.0).abs() < 1e-12);
        let outer = r.team.force_at_total_cap.as_ref().unwrap();
        for _ in 0..50 {
            let mut zeta = DVector::zeros(m);
            for a in &r.arms {
                let e = a.force_at_cap.as_ref().unwrap();
                // A point of arm k's capped set: axes * (semi .* u), |u| <= 1.
                let mut u = rand_vec(&mut rng, m, 1.0);
                u /= u.norm() / rng.random_range(0.0..1.0f64).sqrt().max(0.5);
                zeta += &e.axes * u.component_mul(&e.semi_axes);
            }
            prop_assert!(outer.quadratic(&zeta) <= 1.0 + 1e-9);
        }
    }
}

// ---------------------------------------------------------------- caps: edge cases

#[test]
fn caps_absent_zero_and_partial() {
    let j = DMatrix::identity(3, 3);
    let arms = vec![
        Arm::new("free", j.clone(), DVector::zeros(3)),
        Arm::new("zero", j.clone(), DVector::zeros(3)).with_power_cap(0.0),
        Arm::new("four", j, DVector::zeros(3)).with_power_cap(4.0),
    ];
    let r = ellipsoids(&Problem::new(DVector::zeros(3), arms).unwrap()).unwrap();
    assert!(r.arms[0].force_at_cap.is_none() && r.arms[0].effective_cap.is_none());
    assert!(
        r.arms[1].force_at_cap.is_none(),
        "cap 0 is a point, not an ellipsoid"
    );
    assert_eq!(r.arms[1].effective_cap, Some(0.0));
    let e = r.arms[2].force_at_cap.as_ref().unwrap();
    assert_relative_eq!(
        e.semi_axes,
        DVector::from_element(3, 2.0),
        max_relative = 1e-14
    );
    assert_relative_eq!(e.volume, 4.0 * PI / 3.0 * 8.0, max_relative = 1e-14);
    assert!(r.team.total_cap.is_none() && r.team.force_at_total_cap.is_none());
}

/// A redundant arm with bias: the cap applies to `f^T A f + r_k`, so the capped set uses
/// `P_k,max - r_k`; a cap below `r_k` leaves no set.
#[test]
fn effective_cap_subtracts_residual() {
    // J = [I 0] (3 x 4): the bias on joint 3 cannot be cancelled by any grasp wrench.
    let mut j = DMatrix::zeros(3, 4);
    for i in 0..3 {
        j[(i, i)] = 1.0;
    }
    let bias = DVector::from_vec(vec![1.0, 0.0, 0.0, 2.0]); // r = 2^2 = 4, o = (1, 0, 0)
    let arms = vec![
        Arm::new("ok", j.clone(), bias.clone()).with_power_cap(13.0),
        Arm::new("short", j, bias).with_power_cap(3.0),
    ];
    let r = ellipsoids(&Problem::new(DVector::zeros(3), arms).unwrap()).unwrap();
    assert_relative_eq!(r.arms[0].residual_power, 4.0, max_relative = 1e-12);
    assert_relative_eq!(
        r.arms[0].offset,
        DVector::from_vec(vec![1.0, 0.0, 0.0]),
        epsilon = 1e-12
    );
    assert_relative_eq!(r.arms[0].effective_cap.unwrap(), 9.0, max_relative = 1e-12);
    assert_relative_eq!(
        r.arms[0].force_at_cap.as_ref().unwrap().semi_axes,
        DVector::from_element(3, 3.0),
        max_relative = 1e-12
    );
    assert!(r.arms[1].effective_cap.unwrap() < 0.0 && r.arms[1].force_at_cap.is_none());
    assert_relative_eq!(
        r.team.alpha,
        DVector::from_vec(vec![2.0, 0.0, 0.0]),
        epsilon = 1e-12
    );
}

// ---------------------------------------------------------------- singular arms

#[test]
fn singular_arm_is_an_error_with_its_name() {
    let good = DMatrix::identity(3, 3);
    let mut flat = DMatrix::identity(3, 3);
    flat[(2, 2)] = 0.0; // rank 2: A singular
    let err = ellipsoids(&problem(DVector::zeros(3), &[good.clone(), flat])).unwrap_err();
    match &err {
        EllipsoidError::SingularArm {
            arm,
            index,
            condition,
            limit,
        } => {
            assert_eq!(arm, "a1");
            assert_eq!(*index, 1);
            assert_eq!(*condition, f64::INFINITY);
            assert_eq!(*limit, Settings::default().max_condition);
        }
        e => panic!("wrong error {e:?}"),
    }
    assert!(err.to_string().contains("`a1`"));

    // Redundant 6 x 7 of rank 5.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut j7 = rand_jac(&mut rng, 6, 7);
    let row = j7.row(0).into_owned();
    j7.set_row(5, &(row * 2.0));
    let err = ellipsoids(&problem(DVector::zeros(6), &[j7])).unwrap_err();
    assert!(
        matches!(err, EllipsoidError::SingularArm { index: 0, condition, .. } if condition > 1e6)
    );
}

#[test]
fn condition_limit_is_exact_and_configurable() {
    let diag = |s: f64| DMatrix::from_diagonal(&DVector::from_vec(vec![1.0, 1.0, s]));
    let r = ellipsoids(&problem(DVector::zeros(3), &[diag(1e-5)])).unwrap();
    assert_relative_eq!(r.arms[0].condition, 1e5, max_relative = 1e-12);
    for e in all_ellipsoids(&r) {
        assert!(e.volume.is_finite() && e.matrix.iter().all(|x| x.is_finite()));
    }
    match ellipsoids(&problem(DVector::zeros(3), &[diag(1e-7)])).unwrap_err() {
        EllipsoidError::SingularArm { condition, .. } => {
            assert_relative_eq!(condition, 1e7, max_relative = 1e-9)
        }
        e => panic!("wrong error {e:?}"),
    }
    assert!(ellipsoids_with_limit(&problem(DVector::zeros(3), &[diag(1e-7)]), 1e8).is_ok());
    for bad in [1.0, 0.5, f64::NAN, f64::INFINITY] {
        assert!(matches!(
            ellipsoids_with_limit(&problem(DVector::zeros(3), &[diag(1.0)]), bad),
            Err(EllipsoidError::MaxCondition(_))
        ));
    }
}

// ---------------------------------------------------------------- Ellipsoid API

#[test]
fn from_quadratic_form_rejects_bad_matrices() {
    let bad = [
        DMatrix::zeros(2, 3),
        DMatrix::zeros(0, 0),
        DMatrix::from_row_slice(2, 2, &[1.0, f64::NAN, 0.0, 1.0]),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, -1.0]),
        DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 0.0]),
    ];
    for q in bad {
        assert!(matches!(
            Ellipsoid::from_quadratic_form(&q),
            Err(EllipsoidError::InvalidForm { .. })
        ));
    }
}

#[test]
fn scaling_and_sign_convention() {
    // Q = [[2, -1], [-1, 2]]: eigenvalues 1 (axis (1, 1)/sqrt2) and 3 (axis (1, -1)/sqrt2).
    let q = DMatrix::from_row_slice(2, 2, &[2.0, -1.0, -1.0, 2.0]);
    let e = Ellipsoid::from_quadratic_form(&q).unwrap();
    check_structure(&e);
    assert_relative_eq!(
        e.semi_axes,
        DVector::from_vec(vec![1.0, 1.0 / 3f64.sqrt()]),
        max_relative = 1e-14
    );
    let s = 0.5f64.sqrt();
    assert_relative_eq!(
        e.axes,
        DMatrix::from_row_slice(2, 2, &[s, s, s, -s]),
        epsilon = 1e-14
    );
    assert_relative_eq!(e.volume, PI / 3f64.sqrt(), max_relative = 1e-14);
    let big = e.scaled(4.0).unwrap();
    assert_relative_eq!(big.semi_axes, &e.semi_axes * 2.0, max_relative = 1e-14);
    assert_relative_eq!(big.matrix, &q / 4.0, max_relative = 1e-14);
    assert_relative_eq!(big.volume, e.volume * 4.0, max_relative = 1e-14); // level^(m/2)
    assert!(e.scaled(0.0).is_none() && e.scaled(-1.0).is_none() && e.scaled(f64::NAN).is_none());
    // Deterministic: same input, same output, bit for bit.
    assert_eq!(Ellipsoid::from_quadratic_form(&q).unwrap(), e);
}

// ---------------------------------------------------------------- output

#[test]
fn json_shape() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let jacs: Vec<_> = (0..3).map(|_| rand_jac(&mut rng, 6, 6)).collect();
    let r = ellipsoids(&problem(rand_vec(&mut rng, 6, 1.0), &jacs)).unwrap();
    let v = serde_json::to_value(&r).unwrap();
    assert_eq!(v["m"], 6);
    let arm = &v["arms"][1];
    assert_eq!(arm["name"], "a1");
    let axes = arm["manipulability"]["axes"].as_array().unwrap();
    assert_eq!(axes.len(), 6);
    for (c, col) in axes.iter().enumerate() {
        let col: Vec<f64> = col
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(
            col.as_slice(),
            r.arms[1].manipulability.axes.column(c).as_slice(),
            "axes are columns"
        );
    }
    let rows = arm["force"]["matrix"].as_array().unwrap();
    assert_eq!(rows.len(), 6);
    assert_eq!(rows[0].as_array().unwrap().len(), 6);
    assert_eq!(arm["force"]["semi_axes"].as_array().unwrap().len(), 6);
    assert!(arm["force_at_cap"].is_null());
    assert!(v["team"]["measure_wm"].as_f64().unwrap() > 0.0);
    assert_eq!(v["team"]["alpha"].as_array().unwrap().len(), 6);
}

#[test]
fn table_lists_arms_and_team() {
    let jacs = [
        DMatrix::from_diagonal(&DVector::from_vec(vec![2.0, 0.5, 3.0])),
        DMatrix::identity(3, 3),
    ];
    let arms = jacs
        .iter()
        .enumerate()
        .map(|(k, j)| {
            Arm::new(format!("a{k}"), j.clone(), DVector::zeros(3)).with_power_cap(2.0 + k as f64)
        })
        .collect();
    let r =
        ellipsoids(&Problem::new(DVector::from_vec(vec![1.0, 0.0, 0.0]), arms).unwrap()).unwrap();
    let t = render_table(&r);
    println!("{t}"); // shown with --nocapture
    let lines: Vec<&str> = t.lines().collect();
    assert!(
        lines
            .iter()
            .any(|l| l.starts_with("a0 ") && l.contains("3.0000e0") && l.contains("6.0000e0"))
    );
    assert!(lines.iter().any(|l| l.starts_with("a1 ")));
    assert!(lines.iter().any(|l| l.starts_with("team ")));
    assert!(t.contains("W_s") && t.contains("W_m") && t.contains("cond"));
    assert!(t.contains("at the caps") && t.contains("at total cap"));
}
