//! The unit-ball volume `D(m)` and `Gamma(k / 2)` (3) against known values, and ellipsoid
//! volumes (2), (6), (20) against Monte Carlo estimates.

use std::f64::consts::PI;

use approx::assert_relative_eq;
use coload::distributor::ellipsoid::{Ellipsoid, ellipsoids, gamma_half_integer, unit_ball_volume};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{a_of, check_structure, inv, problem, quad, rand_jac, team_m};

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
