//! Degenerate and edge inputs: dependent active limits (no LICQ), zero loads, zero caps,
//! huge and tiny magnitudes, and starved settings; anything `Problem::new` accepts must give
//! no panic and no NaN.

use approx::assert_relative_eq;
use coload::distributor::{Arm, Method, Problem, Settings, Status, distribute};
use nalgebra::{DMatrix, DVector};

use super::helpers::{finite, kkt, settings, solve};

// ---------------------------------------------------------------------------------------
// Degenerate and edge inputs (anything Problem::new accepts: no panic, no NaN)
// ---------------------------------------------------------------------------------------

/// Two limits of one arm binding together in m = 1 (J_0 = [1 1], |tau_0,j| <= 0.5): the
/// constraint gradients are dependent (no LICQ), the multipliers are not unique, the polish
/// cannot run; Clarabel's answer is still optimal: F_0 = 0.5, F_1 = 2.5.
#[test]
fn dependent_active_limits() {
    let arms = vec![
        Arm::new("a0", DMatrix::from_row_slice(1, 2, &[1.0, 1.0]), DVector::zeros(2))
            .with_torque_limit(DVector::from_element(2, 0.5)),
        Arm::new("a1", DMatrix::from_element(1, 1, 1.0), DVector::zeros(1)),
    ];
    let p = Problem::new(DVector::from_element(1, 3.0), arms).unwrap();
    let d = solve(&p, Method::Socp);
    finite(&d);
    assert_eq!(d.status, Status::Optimal);
    assert_relative_eq!(d.wrenches[(0, 0)], 0.5, epsilon = 1e-7);
    assert_relative_eq!(d.wrenches[(0, 1)], 2.5, epsilon = 1e-7);
    // Stationarity of arm 0 fixes only mu_0 + mu_1 (= 2 tau_1 - 2 (tau_0,0 + tau_0,1) = 3).
    let mu = &d.multipliers.torque_limits.as_ref().unwrap()[0];
    assert_relative_eq!(mu[0] + mu[1], 3.0, epsilon = 1e-5);
    assert!(mu[0] >= -1e-9 && mu[1] >= -1e-9);
    kkt(&p, &d, 1e-6);
}

#[test]
fn edge_inputs() {
    let id = |m: usize| DMatrix::<f64>::identity(m, m);
    let cases: Vec<Problem> = vec![
        // Nothing to carry, caps and limits: F = 0.
        Problem::new(
            DVector::zeros(6),
            (0..3)
                .map(|k| {
                    Arm::new(format!("a{k}"), id(6), DVector::zeros(6))
                        .with_power_cap(1.0)
                        .with_torque_limit(DVector::from_element(6, 1.0))
                })
                .collect(),
        )
        .unwrap(),
        // Nothing to carry but a bias (alpha = o_0 = (3, 0, 0)) that the limit of arm 0 keeps
        // it from carrying its unconstrained third of: tau_0,x = 1 (upper bound).
        Problem::new(
            DVector::zeros(3),
            vec![
                Arm::new("a0", id(3), DVector::from_vec(vec![3.0, 0.0, 0.0]))
                    .with_torque_limit(DVector::from_element(3, 0.5)),
                Arm::new("a1", id(3), DVector::zeros(3)).with_power_cap(5.0),
                Arm::new("a2", id(3), DVector::zeros(3)),
            ],
        )
        .unwrap(),
        // Every cap zero and nothing to carry.
        Problem::new(
            DVector::zeros(3),
            (0..3)
                .map(|k| Arm::new(format!("a{k}"), id(3), DVector::zeros(3)).with_power_cap(0.0))
                .collect(),
        )
        .unwrap(),
        // Every cap zero with a load: infeasible.
        Problem::new(
            DVector::from_element(3, 1.0),
            (0..3)
                .map(|k| Arm::new(format!("a{k}"), id(3), DVector::zeros(3)).with_power_cap(0.0))
                .collect(),
        )
        .unwrap(),
        // Huge and tiny magnitudes.
        Problem::new(
            DVector::from_element(6, 1e9),
            (0..3)
                .map(|k| Arm::new(format!("a{k}"), id(6) * 1e-3, DVector::from_element(6, 1e3)).with_power_cap(1e13))
                .collect(),
        )
        .unwrap(),
        Problem::new(
            DVector::from_element(2, 1e-9),
            (0..3)
                .map(|k| {
                    Arm::new(format!("a{k}"), id(2), DVector::zeros(2))
                        .with_power_cap(1e-15)
                        .with_torque_limit(DVector::from_element(2, 1e-9))
                })
                .collect(),
        )
        .unwrap(),
    ];
    for (i, p) in cases.iter().enumerate() {
        let d = solve(p, Method::Socp);
        finite(&d);
        match d.status {
            Status::Optimal => {
                kkt(p, &d, 1e-6);
            }
            Status::Infeasible => {}
            s => panic!("case {i}: status {s}, {:?}", d.notes),
        }
        if i == 0 {
            assert_eq!(d.status, Status::Optimal);
            assert!(d.wrenches.norm() < 1e-9);
        }
        if i == 1 {
            // Unconstrained f_k = alpha / 3 = (1, 0, 0) would give tau_0,x = 1 > 0.5.
            assert_eq!(d.status, Status::Optimal, "{:?}", d.notes);
            assert_relative_eq!(d.torques[0][0], 0.5, epsilon = 1e-9);
            assert_eq!(d.active_set_names, vec!["a0:j1:upper".to_string()]);
        }
        if i == 2 {
            assert_eq!(d.status, Status::Optimal, "{:?}", d.notes);
        }
        if i == 3 {
            assert_eq!(d.status, Status::Infeasible);
        }
        for st in [
            Settings {
                max_iterations: 1,
                ..settings()
            },
            Settings {
                tolerance: 1e-3,
                ..settings()
            },
        ] {
            let d = distribute(p, Method::Socp, &st).unwrap();
            finite(&d);
        }
    }
}
