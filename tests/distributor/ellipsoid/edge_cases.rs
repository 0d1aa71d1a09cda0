//! Edge cases: absent, zero and partial caps, effective caps below the residual power, and
//! singular or ill-conditioned arms (the condition limit).

use std::f64::consts::PI;

use approx::assert_relative_eq;
use coload::distributor::ellipsoid::{EllipsoidError, ellipsoids, ellipsoids_with_limit};
use coload::distributor::{Arm, Problem, Settings};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::{all_ellipsoids, problem, rand_jac};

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
