//! Hand-derived cases: diagonal Jacobians, weights in `A = J W J^T` (27), the unit-power
//! boundary of a weighted force ellipsoid, and a one-dimensional task.

use std::f64::consts::PI;

use approx::assert_relative_eq;
use coload::distributor::ellipsoid::ellipsoids;
use coload::distributor::{Arm, Problem};
use nalgebra::{DMatrix, DVector};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{inv, problem, rand_jac};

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
