//! Infeasible and edge cases: caps no distribution meets, a negative effective cap, a single
//! arm, zero caps, a zero object wrench, and the arm limit of the subset search (N = 12, 13).

use approx::assert_relative_eq;
use coload::distributor::{Arm, Method, Problem, Settings, Status, distribute};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::problems::{arm, check_kkt, random_arms, unconstrained_powers};
use super::{assert_infeasible, paper, solve};

// ---------------------------------------------------------------------------------------------
// Infeasible and edge cases
// ---------------------------------------------------------------------------------------------

/// Three identical arms `J = I`, caps 1 each, `|w| = 9.81 > 3 sqrt(1)`: no distribution
/// meets the caps (`|sum f| <= sum |f| <= 3`). `s* = (9.81 / 3)^2` decides it before the
/// search (the search alone can accept roots at its floating-point floor).
#[test]
fn infeasible_identical_arms() {
    let arms: Vec<Arm> = (0..3)
        .map(|k| arm(&format!("a{k}"), DMatrix::identity(3, 3), DVector::zeros(3), Some(1.0)))
        .collect();
    let p = Problem::new(DVector::from_vec(vec![0.0, 9.81, 0.0]), arms).unwrap();
    let notes = assert_infeasible(&p);
    assert!(notes.iter().any(|s| s.contains("s* = 10.69290000") && s.contains("search skipped")), "{notes:?}");
    let d = solve(&p, Method::Paper);
    assert_relative_eq!(d.cap_scale_needed.unwrap(), (9.81f64 / 3.0).powi(2), max_relative = 1e-12);
}

/// A redundant arm whose bias has a part no grasp wrench can cancel (`r_k = 25 > cap = 10`):
/// the effective cap is negative, so no subset can pass.
#[test]
fn negative_effective_cap_is_infeasible() {
    let j0 = DMatrix::from_row_slice(1, 2, &[1.0, 0.0]);
    let a0 = arm("a0", j0, DVector::from_vec(vec![0.0, 5.0]), Some(10.0));
    let a1 = arm("a1", DMatrix::from_element(1, 1, 1.0), DVector::zeros(1), None);
    let p = Problem::new(DVector::from_element(1, 1.0), vec![a0, a1]).unwrap();
    let notes = assert_infeasible(&p);
    assert!(notes.iter().any(|s| s.contains("negative effective cap")), "{notes:?}");
}

#[test]
fn single_arm() {
    let j = DMatrix::from_row_slice(3, 3, &[2.0, 0.1, 0.0, 0.0, 1.0, 0.3, 0.2, 0.0, 1.5]);
    let c = DVector::from_vec(vec![0.5, -0.2, 1.0]);
    let w = DVector::from_vec(vec![1.0, 2.0, -1.0]);
    let free = Problem::new(w.clone(), vec![arm("a0", j.clone(), c.clone(), None)]).unwrap();
    let p_need = paper(&free).powers[0];
    // slack cap: F = w
    let p = Problem::new(w.clone(), vec![arm("a0", j.clone(), c.clone(), Some(2.0 * p_need))]).unwrap();
    let d = paper(&p);
    assert_eq!(d.status, Status::Optimal);
    assert!((d.wrench(0) - &w).norm() <= 1e-12 * w.norm());
    check_kkt(&p, &d, 1e-9);
    // binding cap: impossible with one arm
    let p = Problem::new(w.clone(), vec![arm("a0", j, c, Some(0.5 * p_need))]).unwrap();
    assert_infeasible(&p);
}

/// A zero cap (arm must carry no load, `tau_0 = 0`): no KKT point exists (Slater fails), the
/// algorithm drives `lambda_0` up until `P_0 <= tol * P_ref`. The result must match the
/// unconstrained optimum of the other arms with arm 0 removed, to about `sqrt(tol)` (the
/// leftover force share of arm 0 is `O(sqrt(tol))` and saves power to first order).
#[test]
fn zero_cap_arm_carries_nothing() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let (w, mut arms) = random_arms(&mut rng, 4, 3, 0);
    arms[0].bias.fill(0.0);
    arms[0].power_cap = Some(0.0);
    let p = Problem::new(w.clone(), arms.clone()).unwrap();
    let d = paper(&p);
    assert_eq!(d.status, Status::Optimal, "{:?}", d.notes);
    let rest = Problem::new(w, arms[1..].to_vec()).unwrap();
    let r = solve(&rest, Method::Unconstrained);
    assert!(d.powers[0] <= 1e-8 * r.total_power, "P_0 = {}", d.powers[0]);
    assert_relative_eq!(d.total_power, r.total_power, max_relative = 1e-4);
    assert!(d.total_power <= r.total_power);
    assert!(d.multipliers.power_caps[0] > 1e3);
}

#[test]
fn zero_object_wrench_and_zero_bias() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (_, mut arms) = random_arms(&mut rng, 3, 6, 0);
    for a in &mut arms {
        a.bias.fill(0.0);
        a.power_cap = Some(0.0);
    }
    let p = Problem::new(DVector::zeros(6), arms).unwrap();
    let d = paper(&p);
    assert_eq!(d.status, Status::Optimal);
    assert!(d.wrenches.norm() == 0.0 && d.total_power == 0.0);
}

/// N = 12 (the default `paper_max_arms`) with two binding caps on the last arms, so that
/// every 1-subset and most 2-subsets are visited; N = 13 is refused by the dispatcher.
#[test]
fn twelve_arms_and_the_limit() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let (w, mut arms) = random_arms(&mut rng, 12, 6, 0);
    let base = Problem::new(w.clone(), arms.clone()).unwrap();
    let unc = unconstrained_powers(&base);
    for (k, a) in arms.iter_mut().enumerate() {
        a.power_cap = Some(
            unc[k]
                * if k == 10 {
                    0.8
                } else if k == 11 {
                    0.9
                } else {
                    5.0
                },
        );
    }
    let p = Problem::new(w.clone(), arms.clone()).unwrap();
    let d = paper(&p);
    check_kkt(&p, &d, 1e-7);
    assert_eq!(d.active_set_names, vec!["a10:power".to_string(), "a11:power".to_string()]);
    // {}, 12 singletons, then the pairs in lexicographic order up to {10, 11}, the last one
    let subsets = 1 + 12 + 66;
    assert!(d.notes.iter().any(|s| s.contains(&format!("after {subsets} subsets"))), "{:?}", d.notes);
    let mut more = arms.clone();
    more.push(arm("a12", DMatrix::identity(6, 6), DVector::zeros(6), None));
    let p13 = Problem::new(w, more).unwrap();
    assert!(distribute(&p13, Method::Paper, &Settings::default()).is_err());
}
