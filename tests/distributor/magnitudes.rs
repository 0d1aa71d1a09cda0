//! The magnitude bounds of `distributor::MAX_MAGNITUDE` (issue 9, section 4) that are not
//! `socp`'s scaling (`conic/scaling.rs`): the lower bound of a positive power cap, the bound
//! of a torque limit, and a team that is singular as a whole (no arm to blame).

use crate::common;

use coload::distributor::{Arm, InputError, MAX_MAGNITUDE, Method, Problem, Settings, Status, distribute};
use nalgebra::DVector;

/// A team without bias power (n_k = m, r_k = 0) where a0 has the cap `cap0` and a1, a2 a
/// cap of 50 that cannot carry the object alone (s* about 4.2).
fn tiny_cap_team(cap0: f64) -> Result<Problem, InputError> {
    let p = common::random_problem(41, 3, 6, 6);
    let arms = p
        .arms()
        .iter()
        .enumerate()
        .map(|(k, a)| Arm { bias: DVector::zeros(6), ..a.clone() }.with_power_cap(if k == 0 { cap0 } else { 50.0 }))
        .collect();
    Problem::new(p.object_wrench().clone(), arms)
}

/// A positive cap at 1 / MAX_MAGNITUDE: every method's s* agrees with the cap-0 limit
/// (a0 carries nothing; `socp`'s `cap_scale_socp` oracle via `socp`, the dense balanced solve,
/// the certified Newton of `cap_scale.rs` via `paper`) to 1e-8. Below it the cap is refused,
/// naming the arm and the field (at 1e-300 `dual` and `balanced` would report s* off by
/// several percent, the balanced solve at its iteration limit); 0 stays allowed.
#[test]
fn a_positive_cap_below_the_inverse_bound_is_refused() {
    let s = Settings::default();
    let zero = tiny_cap_team(0.0).unwrap();
    let want = distribute(&zero, Method::Balanced, &s).unwrap().cap_scale_needed.unwrap();
    assert!(want > 4.0 && want < 4.5, "{want}");
    let p = tiny_cap_team(1.0 / MAX_MAGNITUDE).unwrap();
    for m in [Method::Balanced, Method::Dual, Method::Paper, Method::Socp] {
        let d = distribute(&p, m, &s).unwrap();
        assert_eq!(d.status, if m == Method::Balanced { Status::Optimal } else { Status::Infeasible }, "{m}: {:?}", d.notes);
        let got = d.cap_scale_needed.unwrap();
        assert!((got - want).abs() <= 1e-8 * want, "{m}: s* {got} vs {want}");
    }
    for bad in [0.99 / MAX_MAGNITUDE, 1e-300] {
        let e = tiny_cap_team(bad).unwrap_err();
        assert!(matches!(&e, InputError::OutOfRange { arm: Some(a), field, inverse: true, .. } if a == "a0" && field == "power_cap"), "{e:?}");
        let text = e.to_string();
        assert!(text.contains("a0") && text.contains("power_cap") && text.contains("1e15") && text.contains("at least 1 / that"), "{text}");
    }
}

/// Torque limits are bounded as every other magnitude: the bound is accepted (and solved by
/// `socp` as no limit at all: the unconstrained optimum), one past it and 1e300 are refused,
/// naming the arm and the joint.
#[test]
fn a_torque_limit_past_max_magnitude_is_refused_naming_arm_and_joint() {
    let p = common::random_problem(44, 3, 6, 7);
    let with = |k: usize, j: usize, v: f64| {
        let mut arms = p.arms().to_vec();
        let mut lim = DVector::from_element(7, MAX_MAGNITUDE);
        lim[j] = v;
        arms[k] = arms[k].clone().with_torque_limit(lim);
        Problem::new(p.object_wrench().clone(), arms)
    };
    let at = with(1, 3, MAX_MAGNITUDE).unwrap();
    let d = distribute(&at, Method::Socp, &Settings::default()).unwrap();
    let free = common::solve(&p, Method::Unconstrained);
    assert_eq!(d.status, Status::Optimal, "{:?}", d.notes);
    assert!((d.total_power - free.total_power).abs() <= 1e-9 * free.total_power);
    for bad in [MAX_MAGNITUDE * 1.01, 1e300] {
        let e = with(2, 4, bad).unwrap_err();
        assert_eq!(
            e,
            InputError::OutOfRange { arm: Some("a2".into()), field: "torque_limit[4]".into(), value: bad, limit: MAX_MAGNITUDE, inverse: false }
        );
        assert!(e.to_string().contains("arm `a2`: `torque_limit[4]`"), "{e}");
    }
}

/// One arm's Jacobian 2.5e13 times the others' (each J W J^T positive definite, the reduction
/// accepts every arm): `paper`'s `B^T Q B` is not positive definite in floating point. The
/// answer is `singular` for the team, with no arm named (a0, with an infinite condition
/// number, would be the wrong arm to blame: it is an ordinary arm) and no NaN; `dual` solves
/// it.
#[test]
fn a_team_singular_in_the_solver_names_no_arm() {
    let base = common::random_problem(41, 3, 6, 6);
    let arms: Vec<Arm> = base
        .arms()
        .iter()
        .enumerate()
        .map(|(k, a)| if k == 1 { Arm { jacobian: &a.jacobian * 2.5e13, ..a.clone() } } else { a.clone() })
        .collect();
    let p = Problem::new(base.object_wrench() * 1e-7, arms).unwrap();
    let d = distribute(&p, Method::Paper, &Settings::default()).unwrap();
    assert_eq!(d.status, Status::Singular, "{:?}", d.notes);
    assert_eq!(d.singular_arm, None);
    let text = d.notes.join(" ");
    assert!(text.contains("team is singular") && !text.contains("arm `a0`") && !text.contains("NaN"), "{text}");
    assert!(!serde_json::to_string(&d).unwrap().contains("NaN"));
    let dual = distribute(&p, Method::Dual, &Settings::default()).unwrap();
    assert_eq!(dual.status, Status::Optimal, "{:?}", dual.notes);
}

/// A team whose arms' weights differ by `spread` (a0's weights scaled by 1 / spread), with
/// caps that bind (a1 and a2 at 60 % of their unconstrained power).
fn spread_team(spread: f64) -> Problem {
    let p = common::random_problem(47, 3, 6, 7);
    let free = distribute(&p, Method::Unconstrained, &Settings::default()).unwrap();
    let arms = p
        .arms()
        .iter()
        .enumerate()
        .map(|(k, a)| {
            let a = if k == 0 { a.clone().with_weight(DVector::from_element(7, 1.0 / spread)) } else { a.clone() };
            if k == 0 { a } else { a.with_power_cap(0.6 * free.powers[k]) }
        })
        .collect();
    Problem::new(p.object_wrench().clone(), arms).unwrap()
}

/// At the documented spread of weights between arms (1e9, `limits::MAX_WEIGHT_SPREAD`) every
/// capped method agrees with `dual` (total power to 1e-7, the equality to 1e-9); past it
/// `socp` and `paper` are refused naming both arms and pointing at `dual`, which solves it
/// (measured past the bound: `socp` at its iteration limit, `paper` calling it infeasible).
#[test]
fn weight_spreads_past_the_bound_are_refused_for_socp_and_paper() {
    let s = Settings::default();
    let at = spread_team(1e9);
    let dual = distribute(&at, Method::Dual, &s).unwrap();
    assert_eq!(dual.status, Status::Optimal, "{:?}", dual.notes);
    for m in [Method::Socp, Method::Paper] {
        let d = distribute(&at, m, &s).unwrap();
        assert_eq!(d.status, Status::Optimal, "{m}: {:?}", d.notes);
        assert!((d.total_power - dual.total_power).abs() <= 1e-7 * dual.total_power, "{m}: {} vs {}", d.total_power, dual.total_power);
        let sum: DVector<f64> = (0..3).map(|k| d.wrench(k)).fold(DVector::zeros(6), |a, b| a + b);
        assert!((sum - at.object_wrench()).norm() <= 1e-9 * at.object_wrench().norm().max(1.0), "{m}");
    }
    let past = spread_team(1e12);
    for m in [Method::Socp, Method::Paper] {
        let e = distribute(&past, m, &s).unwrap_err();
        let text = e.to_string();
        assert!(matches!(e, InputError::WeightSpread { .. }), "{m}: {e:?}");
        assert!(text.contains("a0") && text.contains("use `dual`") && text.contains("1e9"), "{text}");
    }
    let d = distribute(&past, Method::Dual, &s).unwrap();
    assert_eq!(d.status, Status::Optimal, "dual is exact at any spread: {:?}", d.notes);
}
