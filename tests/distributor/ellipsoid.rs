//! Ellipsoids (1)-(20) and (28) through the public API, against independent oracles:
//! known closed forms, nalgebra's LU determinant and `try_inverse` (never the module's own
//! eigen-decomposition), Monte Carlo volumes, the closed-form distributor, and analytic cases.
//!
//! Shared helpers and oracles here; the tests in `ellipsoid/`: `volume.rs` (`D(m)`, Gamma,
//! Monte Carlo volumes), `analytic.rs` (hand-derived cases), `properties.rs` (property
//! tests, m = 3 and m = 6), `edge_cases.rs` (caps, singular arms), `api.rs` (the `Ellipsoid`
//! type, JSON and table output), `section.rs` (pure-force sections at a power level, what the
//! recorder draws).

mod analytic;
mod api;
mod edge_cases;
mod properties;
mod section;
mod volume;

use approx::assert_relative_eq;
use coload::distributor::ellipsoid::{Ellipsoid, EllipsoidReport, unit_ball_volume};
use coload::distributor::{Arm, Problem};
use nalgebra::{DMatrix, DVector};
use rand::RngExt;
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
