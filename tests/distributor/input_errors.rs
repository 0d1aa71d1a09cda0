//! Every bad-input error: an `Err` naming the arm and the field, never a panic or a NaN.

use coload::distributor::spec::ProblemSpec;
use coload::distributor::{Arm, InputError, Method, Problem, Settings, distribute};
use nalgebra::{DMatrix, DVector};

fn arm(name: &str, m: usize, n: usize) -> Arm {
    let mut j = DMatrix::zeros(m, n);
    for i in 0..m.min(n) {
        j[(i, i)] = 1.0;
    }
    Arm::new(name, j, DVector::zeros(n))
}

fn err(w: usize, arms: Vec<Arm>) -> InputError {
    Problem::new(DVector::from_element(w, 1.0), arms).unwrap_err()
}

#[test]
fn structural_errors() {
    assert_eq!(err(6, vec![]), InputError::NoArms);
    assert_eq!(err(0, vec![arm("a", 0, 0)]), InputError::TaskDimension { got: 0 });
    assert_eq!(err(7, vec![arm("a", 7, 7)]), InputError::TaskDimension { got: 7 });
    match err(6, vec![arm("left", 5, 6)]) {
        InputError::Shape { arm, field, .. } => assert_eq!((arm.as_str(), field), ("left", "jacobian")),
        e => panic!("{e:?}"),
    }
    assert_eq!(
        err(6, vec![arm("short", 6, 5)]),
        InputError::Underactuated { arm: "short".into(), joints: 5, m: 6 }
    );
    assert_eq!(err(3, vec![arm("x", 3, 3), arm("x", 3, 3)]), InputError::DuplicateName { name: "x".into() });
    let mut a = arm("left", 3, 3);
    a.bias = DVector::zeros(2);
    assert!(matches!(err(3, vec![a]), InputError::Shape { field: "bias", .. }));
    let a = arm("left", 3, 3).with_weight(DVector::from_element(4, 1.0));
    assert!(matches!(err(3, vec![a]), InputError::Shape { field: "weight", .. }));
    let a = arm("left", 3, 3).with_torque_limit(DVector::from_element(2, 1.0));
    assert!(matches!(err(3, vec![a]), InputError::Shape { field: "torque_limit", .. }));
    let a = arm("left", 3, 3).with_grasp_point(DVector::from_element(3, 0.1));
    assert!(matches!(err(3, vec![a]), InputError::Shape { field: "grasp_point", .. }));
}

#[test]
fn non_finite_numbers_name_the_entry() {
    let mut a = arm("left", 3, 3);
    a.jacobian[(1, 2)] = f64::NAN;
    match err(3, vec![a]) {
        InputError::NotFinite { arm, field, .. } => {
            assert_eq!(arm.as_deref(), Some("left"));
            assert_eq!(field, "jacobian[1][2]");
        }
        e => panic!("{e:?}"),
    }
    let mut a = arm("left", 3, 3);
    a.bias[0] = f64::INFINITY;
    assert!(matches!(err(3, vec![a]), InputError::NotFinite { ref field, .. } if field == "bias[0]"));
    let a = arm("left", 3, 3).with_power_cap(f64::NAN);
    assert!(matches!(err(3, vec![a]), InputError::NotFinite { ref field, .. } if field == "power_cap"));
    let e = Problem::new(DVector::from_vec(vec![1.0, f64::NAN, 0.0]), vec![arm("a", 3, 3)]).unwrap_err();
    assert!(matches!(e, InputError::NotFinite { arm: None, ref field, .. } if field == "object_wrench[1]"));
    assert!(e.to_string().contains("object_wrench[1]"));
}

#[test]
fn out_of_range_values() {
    let a = arm("left", 3, 3).with_power_cap(-1.0);
    assert_eq!(err(3, vec![a]), InputError::NegativeCap { arm: "left".into(), value: -1.0 });
    let a = arm("left", 3, 3).with_weight(DVector::from_vec(vec![1.0, -2.0, 1.0]));
    assert!(matches!(err(3, vec![a]), InputError::NotPositive { field: "weight", index: 1, .. }));
    let a = arm("left", 3, 3).with_torque_limit(DVector::from_vec(vec![0.0, 2.0, 1.0]));
    assert!(matches!(err(3, vec![a]), InputError::NotPositive { field: "torque_limit", index: 0, .. }));
    // A zero cap is allowed (the arm must then carry no power).
    assert!(Problem::new(DVector::from_element(3, 1.0), vec![arm("a", 3, 3).with_power_cap(0.0)]).is_ok());
}

#[test]
fn settings_and_method_limits() {
    let p = Problem::new(DVector::from_element(3, 1.0), (0..13).map(|k| arm(&format!("a{k}"), 3, 3)).collect())
        .unwrap();
    let e = distribute(&p, Method::Paper, &Settings::default()).unwrap_err();
    assert!(matches!(e, InputError::TooManyArms { arms: 13, .. }));
    assert!(e.to_string().contains("paper_max_arms"));
    for (s, field) in [
        (Settings { tolerance: 0.0, ..Settings::default() }, "tolerance"),
        (Settings { max_condition: f64::NAN, ..Settings::default() }, "max_condition"),
        (Settings { max_iterations: 0, ..Settings::default() }, "max_iterations"),
        (Settings { internal_length: -1.0, ..Settings::default() }, "internal_length"),
    ] {
        match distribute(&p, Method::Dual, &s).unwrap_err() {
            InputError::Setting { field: f, .. } => assert_eq!(f, field),
            e => panic!("{e:?}"),
        }
    }
}

#[test]
fn file_errors_carry_line_and_column() {
    let (line, col, msg) = ProblemSpec::parse("object_wrench: [1, 2]\narms: []\nbogus: 3\n").unwrap_err();
    assert!(msg.contains("bogus"), "{msg}");
    assert!(line >= 1 && col >= 1, "{line}:{col}");
    let (line, _, _) = ProblemSpec::parse("{\"object_wrench\": [1,\n 2,, 3]}").unwrap_err();
    assert_eq!(line, 2);
    let spec = ProblemSpec::parse("object_wrench: [1, 2, 3]\narms:\n  - jacobian: [[1, 0, 0], [0, 1]]\n    bias: [0, 0, 0]\n")
        .unwrap();
    let e = spec.to_problem().unwrap_err();
    assert!(matches!(e, InputError::Shape { ref arm, field: "jacobian", .. } if arm == "a0"), "{e:?}");
}

/// Finite numbers so large that the solvers' products would overflow (once: `optimal` with
/// powers of `null`, or `singular` with a condition number of NaN) are refused, naming the
/// entry; the bound itself is accepted.
#[test]
fn out_of_range_numbers_name_the_entry() {
    use coload::distributor::MAX_MAGNITUDE;
    let big = 1e300;
    let range = |e: InputError| match e {
        InputError::OutOfRange { arm, field, value, .. } => (arm, field, value),
        e => panic!("{e:?}"),
    };
    let mut w = DVector::from_element(3, 1.0);
    w[1] = big;
    let e = Problem::new(w, vec![arm("a", 3, 3)]).unwrap_err();
    assert!(e.to_string().contains("`object_wrench[1]` is 1e300"), "{e}");
    assert_eq!(range(e), (None, "object_wrench[1]".into(), big));
    let mut a = arm("a", 3, 3);
    a.jacobian[(2, 1)] = -1e150;
    assert_eq!(range(err(3, vec![a])), (Some("a".into()), "jacobian[2][1]".into(), -1e150));
    let mut a = arm("a", 3, 3);
    a.bias[0] = 1e160;
    assert_eq!(range(err(3, vec![a])), (Some("a".into()), "bias[0]".into(), 1e160));
    for wv in [1e-300, 1e300] {
        let a = arm("a", 3, 3).with_weight(DVector::from_vec(vec![1.0, wv, 1.0]));
        assert_eq!(range(err(3, vec![a])), (Some("a".into()), "weight[1]".into(), wv));
    }
    let a = arm("a", 6, 6).with_grasp_point(DVector::from_vec(vec![0.0, big, 0.0]));
    assert_eq!(range(err(6, vec![a])), (Some("a".into()), "grasp_point[1]".into(), big));
    // At the bound: accepted, and every method's answer is finite.
    let mut a = arm("a", 3, 3);
    a.bias[0] = MAX_MAGNITUDE;
    let p = Problem::new(DVector::from_element(3, MAX_MAGNITUDE), vec![a, arm("b", 3, 3).with_weight(DVector::from_element(3, 1.0 / MAX_MAGNITUDE))]).unwrap();
    for m in [Method::Unconstrained, Method::Dual, Method::Equal] {
        let d = distribute(&p, m, &Settings::default()).unwrap();
        assert!(d.powers.iter().all(|x| x.is_finite()) && d.total_power.is_finite(), "{m}: {:?}", d.powers);
    }
}
