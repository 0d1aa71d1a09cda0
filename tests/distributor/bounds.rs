//! The documented bounds of the distributor's input (issue 9, section 4): a power cap at
//! `MAX_MAGNITUDE` is solved right by every capped method, one past it is refused naming the
//! field; sizes past `limits.rs` are refused before anything of their size is allocated.

use crate::common;

use coload::distributor::{DENSE_MAX_ARMS, MAX_ARMS, MAX_JOINTS};
use coload::distributor::{Arm, InputError, MAX_MAGNITUDE, Method, Problem, Settings, Status, distribute};
use nalgebra::{DMatrix, DVector};

/// A team whose caps bind on a1 and a2, with a0's cap `cap0`.
fn team(cap0: Option<f64>) -> Problem {
    let p = common::random_problem(41, 3, 6, 6);
    let free = common::solve(&p, Method::Unconstrained);
    let arms: Vec<Arm> = p
        .arms()
        .iter()
        .enumerate()
        .map(|(k, a)| match (k, cap0) {
            (0, Some(c)) => a.clone().with_power_cap(c),
            (0, None) => a.clone(),
            _ => a.clone().with_power_cap(0.7 * free.powers[k]),
        })
        .collect();
    Problem::new(p.object_wrench().clone(), arms).unwrap()
}

/// A cap at the bound does not bind: every capped method returns the optimum of the team
/// without that cap (the oracle: the dense KKT system of `common::kkt_oracle` does not take
/// caps, so the reference is `dual` on the uncapped-a0 team, checked against `paper` and
/// `socp` there), meets the other caps, and reports s*.
#[test]
fn a_cap_at_max_magnitude_is_solved_right_by_every_capped_method() {
    let s = Settings::default();
    let huge = team(Some(MAX_MAGNITUDE));
    let reference = team(None);
    let want = distribute(&reference, Method::Dual, &s).unwrap();
    assert_eq!(want.status, Status::Optimal);
    for m in [Method::Paper, Method::Socp] {
        let d = distribute(&reference, m, &s).unwrap();
        assert!((d.total_power - want.total_power).abs() <= 1e-7 * want.total_power, "{m} on the reference");
    }
    // s*: a0 alone could carry the object at a tiny fraction of its cap; the dense balanced
    // solve is the oracle.
    let b = distribute(&huge, Method::Balanced, &s).unwrap();
    assert_eq!(b.status, Status::Optimal);
    let star = b.cap_scale_needed.unwrap();
    assert!(star > 0.0 && star < 1e-6, "{star}");
    for m in [Method::Paper, Method::Dual, Method::Socp] {
        let d = distribute(&huge, m, &s).unwrap();
        assert_eq!(d.status, Status::Optimal, "{m}: {:?}", d.notes);
        let rel = (d.total_power - want.total_power).abs() / want.total_power;
        assert!(rel <= 1e-7, "{m}: total power {} vs {} ({rel:e})", d.total_power, want.total_power);
        for k in 1..3 {
            let cap = huge.arms()[k].power_cap.unwrap();
            assert!(d.powers[k] <= cap * (1.0 + 1e-7), "{m}: a{k} at {} over its cap {cap}", d.powers[k]);
        }
        // sum F_k = w_obj.
        let sum: DVector<f64> = d.wrenches.column_iter().fold(DVector::zeros(6), |a, c| a + c);
        assert!((sum - huge.object_wrench()).norm() <= 1e-9 * huge.object_wrench().norm(), "{m}");
        let got = d.cap_scale_needed.unwrap();
        assert!((got - star).abs() <= 1e-8 * star, "{m}: s* {got} vs {star}");
    }
}

#[test]
fn a_cap_past_max_magnitude_is_refused_naming_the_field() {
    let p = common::random_problem(42, 3, 6, 6);
    let mut arms = p.arms().to_vec();
    arms[1].power_cap = Some(MAX_MAGNITUDE * 1.01);
    let e = Problem::new(p.object_wrench().clone(), arms.clone()).unwrap_err();
    assert!(matches!(&e, InputError::OutOfRange { field, .. } if field == "power_cap"), "{e:?}");
    let text = e.to_string();
    assert!(text.contains("a1") && text.contains("power_cap") && text.contains("1e15"), "{text}");
    arms[1].power_cap = Some(1e300);
    assert!(Problem::new(p.object_wrench().clone(), arms).is_err());
}

/// Sizes: N past MAX_ARMS and n_k past MAX_JOINTS are refused (naming the field and the
/// limit) before the problem is built; `dual` and `balanced` refuse N past DENSE_MAX_ARMS
/// before allocating their N x N system, while `unconstrained` solves that team.
#[test]
fn sizes_past_the_limits_are_refused_before_allocating() {
    let arm = |k: usize, n: usize| Arm::new(format!("a{k}"), DMatrix::from_fn(3, n, |i, j| if i == j { 1.0 } else { 0.0 }), DVector::zeros(n));
    let w = DVector::from_vec(vec![1.0, 2.0, 3.0]);
    let e = Problem::new(w.clone(), vec![arm(0, 3), arm(1, MAX_JOINTS + 1)]).unwrap_err();
    assert!(matches!(&e, InputError::TooLarge { field: "jacobian", limit, .. } if *limit == MAX_JOINTS), "{e:?}");
    assert!(e.to_string().contains("a1") && e.to_string().contains(&MAX_JOINTS.to_string()), "{e}");
    assert!(Problem::new(w.clone(), vec![arm(0, 3), arm(1, MAX_JOINTS)]).is_ok());
    // MAX_ARMS + 1 arms (each a clone of one small arm: the same memory a YAML alias makes).
    let one = arm(0, 3);
    let many: Vec<Arm> = (0..=MAX_ARMS).map(|k| Arm { name: format!("a{k}"), ..one.clone() }).collect();
    let e = Problem::new(w.clone(), many).unwrap_err();
    assert!(matches!(&e, InputError::TooLarge { field: "arms", .. }), "{e:?}");
    assert!(e.to_string().contains(&MAX_ARMS.to_string()), "{e}");
    // DENSE_MAX_ARMS + 1: refused by the dense methods, solved (with s*) by unconstrained.
    let team: Vec<Arm> = (0..=DENSE_MAX_ARMS).map(|k| Arm { name: format!("a{k}"), ..one.clone() }.with_power_cap(1.0)).collect();
    let p = Problem::new(w, team).unwrap();
    for m in [Method::Dual, Method::Balanced] {
        let e = distribute(&p, m, &Settings::default()).unwrap_err();
        assert!(matches!(&e, InputError::TooManyArms { .. }), "{m}: {e:?}");
        assert!(e.to_string().contains(&DENSE_MAX_ARMS.to_string()), "{e}");
    }
    let d = distribute(&p, Method::Unconstrained, &Settings::default()).unwrap();
    // Identical arms share alpha / N: s* = |alpha / N|^2 / 1.
    let share = 14.0 / ((DENSE_MAX_ARMS + 1) as f64).powi(2);
    assert!((d.cap_scale_needed.unwrap() - share).abs() <= 1e-12 * share, "{:?}", d.cap_scale_needed);
}

/// A Jacobian so small that `A_k = J J^T` underflows while its inverse overflows has a NaN
/// condition estimate: the note and `singular_arm` never hold NaN.
#[test]
fn an_underflowing_jacobian_is_singular_without_nan() {
    let p = common::random_problem(43, 3, 3, 3);
    let mut arms = p.arms().to_vec();
    arms[2].jacobian = DMatrix::identity(3, 3) * 1e-160;
    let p = Problem::new(p.object_wrench().clone(), arms).unwrap();
    for m in [Method::Unconstrained, Method::Dual, Method::Paper] {
        let d = distribute(&p, m, &Settings::default()).unwrap();
        assert_eq!(d.status, Status::Singular, "{m}");
        let (arm, cond) = d.singular_arm.unwrap();
        assert_eq!(arm, 2);
        assert!(!cond.is_nan(), "{m}: condition {cond}");
        let text = d.notes.join(" ");
        assert!(!text.contains("NaN") && text.contains("a2"), "{m}: {text}");
        let json = serde_json::to_string(&d).unwrap();
        assert!(!json.contains("NaN"), "{json}");
    }
}
