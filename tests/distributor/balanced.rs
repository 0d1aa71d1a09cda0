//! `balanced` and `s*` (THEORY.md "Feasibility"): the smallest common cap scale and the
//! distribution minimising the largest load ratio `P_k / P_k,max`.
//!
//! Oracles, all independent of the solver: hand-computed cases; the dual bound
//! `g(mu) = min_F sum mu_k P_k(F) <= s*` evaluated by a dense least-squares solve in the
//! original variables (equal to the returned max ratio: a certificate of optimality); the
//! support-function bound `(w . alpha / sum_k sqrt(P_k,max w^T A_k^-1 w))^2 <= s*` (zero bias);
//! and brute force: no small perturbation `F_k + eps d_k`, `sum d_k = 0`, lowers the max ratio.

use crate::common;

use coload::distributor::{Arm, Distribution, Method, Problem, Status};
use common::{power, solve, weight_matrix, well_conditioned_jacobian};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random team; `frac[k]` scales arm k's cap from its unconstrained power (`None`: uncapped).
fn random_problem(rng: &mut ChaCha8Rng, m: usize, n: usize, bias: f64, frac: &[Option<f64>]) -> Problem {
    let arms: Vec<Arm> = frac
        .iter()
        .enumerate()
        .map(|(k, _)| {
            let mut a = Arm::new(format!("a{k}"), well_conditioned_jacobian(rng, m, n), DVector::from_fn(n, |_, _| bias * rng.random_range(-1.0..1.0)));
            if n > m {
                a = a.with_weight(DVector::from_fn(n, |_, _| rng.random_range(0.5..2.0)));
            }
            a
        })
        .collect();
    let w = DVector::from_fn(m, |_, _| rng.random_range(-10.0..10.0));
    let free = solve(&Problem::new(w.clone(), arms.clone()).unwrap(), Method::Unconstrained);
    let arms = arms
        .into_iter()
        .zip(frac)
        .enumerate()
        .map(|(k, (a, f))| match f {
            Some(f) => a.with_power_cap(f * free.powers[k]),
            None => a,
        })
        .collect();
    Problem::new(w, arms).unwrap()
}

fn max_ratio(p: &Problem, f: &[DVector<f64>]) -> f64 {
    p.arms().iter().zip(f).filter_map(|(a, fk)| a.power_cap.map(|c| power(a, fk) / c)).fold(0.0, f64::max)
}

fn wrenches(d: &Distribution) -> Vec<DVector<f64>> {
    (0..d.arms.len()).map(|k| d.wrench(k)).collect()
}

/// `r_k = min_F P_k(F)`, computed directly.
fn residual(arm: &Arm) -> f64 {
    let w = weight_matrix(arm);
    let a = &arm.jacobian * &w * arm.jacobian.transpose();
    let b = &arm.jacobian * &w * &arm.bias;
    (arm.bias.transpose() * &w * &arm.bias)[0] - b.dot(&a.lu().solve(&b).unwrap())
}

/// The dual bound `g(mu) = min_F sum_k mu_k P_k(F_k)` s.t. `sum F = w` (dense KKT, original
/// variables); an uncapped arm or one with `mu_k = 0` carries `w` for free: `g = sum mu_k r_k`.
fn dual_bound(p: &Problem, mu: &[f64]) -> f64 {
    let (m, n) = (p.m(), p.n_arms());
    if p.arms().iter().zip(mu).any(|(a, u)| a.power_cap.is_none() || *u == 0.0) {
        return p.arms().iter().zip(mu).map(|(a, u)| u * residual(a)).sum();
    }
    let mut k = DMatrix::zeros(n * m + m, n * m + m);
    let mut rhs = DVector::zeros(n * m + m);
    for (i, arm) in p.arms().iter().enumerate() {
        let jw = &arm.jacobian * weight_matrix(arm) * (2.0 * mu[i]);
        k.view_mut((i * m, i * m), (m, m)).copy_from(&(&jw * arm.jacobian.transpose()));
        k.view_mut((i * m, n * m), (m, m)).copy_from(&DMatrix::identity(m, m));
        k.view_mut((n * m, i * m), (m, m)).copy_from(&DMatrix::identity(m, m));
        rhs.rows_mut(i * m, m).copy_from(&(-(&jw * &arm.bias)));
    }
    rhs.rows_mut(n * m, m).copy_from(p.object_wrench());
    let x = k.lu().solve(&rhs).unwrap();
    p.arms().iter().enumerate().map(|(i, a)| mu[i] * power(a, &x.rows(i * m, m).into_owned())).sum()
}

/// Everything an optimal balanced answer must satisfy, by independent computation.
fn check_balanced(p: &Problem, d: &Distribution, rng: &mut ChaCha8Rng) {
    assert_eq!(d.status, Status::Optimal, "{:?}", d.notes);
    let s = d.cap_scale_needed.expect("s*");
    let f = wrenches(d);
    let total: DVector<f64> = f.iter().fold(DVector::zeros(p.m()), |a, b| a + b);
    assert!((&total - p.object_wrench()).norm() <= 1e-9 * p.object_wrench().norm().max(1.0));
    // Primal: the returned wrenches reach s*.
    let worst = max_ratio(p, &f);
    assert!((worst - s).abs() <= 1e-9 * s + 1e-12, "max ratio {worst} vs s* {s}");
    // Dual certificate: mu >= 0, sum mu_k P_k,max = 1, g(mu) = s*.
    let mu = &d.multipliers.power_caps;
    assert!(mu.iter().all(|u| *u >= 0.0 && u.is_finite()));
    let norm: f64 = p.arms().iter().zip(mu).map(|(a, u)| u * a.power_cap.unwrap_or(0.0)).sum();
    assert!((norm - 1.0).abs() < 1e-9, "sum mu P_max = {norm}");
    let g = dual_bound(p, mu);
    assert!((g - s).abs() <= 1e-8 * s + 1e-12, "dual bound {g} vs s* {s}");
    // Brute force: no perturbation along sum d_k = 0 lowers the largest ratio.
    let scale = f.iter().map(|x| x.norm()).fold(0.0, f64::max).max(1.0);
    for _ in 0..200 {
        let mut dirs: Vec<DVector<f64>> = (0..p.n_arms()).map(|_| DVector::from_fn(p.m(), |_, _| rng.random_range(-1.0..1.0))).collect();
        let mean = dirs.iter().fold(DVector::zeros(p.m()), |a, b| a + b) / p.n_arms() as f64;
        dirs.iter_mut().for_each(|x| *x -= &mean);
        for eps in [1e-2, 1e-4] {
            let g: Vec<DVector<f64>> = f.iter().zip(&dirs).map(|(a, b)| a + b * (eps * scale)).collect();
            assert!(max_ratio(p, &g) >= s * (1.0 - 1e-10), "a perturbation lowers the max ratio");
        }
    }
}

#[test]
fn identical_arms_share_equally() {
    // Zero bias, equal caps P: w / N each, s* = (w^T A w / N^2) / P = P_min / (N P) (29).
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let j = well_conditioned_jacobian(&mut rng, 6, 6);
    let w = DVector::from_vec(vec![1.0, -2.0, 30.0, 0.5, -0.2, 0.1]);
    let n = 4;
    let p_min = (w.transpose() * &j * j.transpose() * &w)[0] / n as f64;
    for cap in [0.5 * p_min, 2.0 * p_min] {
        let arms = (0..n).map(|k| Arm::new(format!("a{k}"), j.clone(), DVector::zeros(6)).with_power_cap(cap)).collect();
        let p = Problem::new(w.clone(), arms).unwrap();
        let d = solve(&p, Method::Balanced);
        check_balanced(&p, &d, &mut rng);
        assert!((d.cap_scale_needed.unwrap() - p_min / (n as f64 * cap)).abs() < 1e-12);
        for k in 0..n {
            assert!((d.wrench(k) - &w / n as f64).norm() < 1e-10 * w.norm());
            assert!((d.multipliers.power_caps[k] - 1.0 / (n as f64 * cap)).abs() < 1e-9 / cap);
        }
    }
}

#[test]
fn scalar_arms_by_hand() {
    // m = 3, J_k = diag(sqrt(a_k), 1, 1), w = (7, 0, 0): the forces lie on axis 0 and every
    // arm ends at ratio s: f_k = sqrt(s p_k / a_k), sum f_k = 7, s = (7 / sum sqrt(p_k / a_k))^2.
    let (a, caps) = ([1.0f64, 2.0, 4.0], [9.0f64, 8.0, 4.0]);
    let arms = (0..3)
        .map(|k| {
            let j = DMatrix::from_diagonal(&DVector::from_vec(vec![a[k].sqrt(), 1.0, 1.0]));
            Arm::new(format!("a{k}"), j, DVector::zeros(3)).with_power_cap(caps[k])
        })
        .collect();
    let p = Problem::new(DVector::from_vec(vec![7.0, 0.0, 0.0]), arms).unwrap();
    let d = solve(&p, Method::Balanced);
    check_balanced(&p, &d, &mut ChaCha8Rng::seed_from_u64(2));
    let s = 49.0 / 36.0;
    assert!((d.cap_scale_needed.unwrap() - s).abs() < 1e-12);
    for k in 0..3 {
        assert!((d.wrench(k)[0] - (s * caps[k] / a[k]).sqrt()).abs() < 1e-10);
    }
}

#[test]
fn support_function_bound_is_tight() {
    // Zero bias (r = 0, alpha = w): for every direction v,
    // s* >= (v . w / sum_k sqrt(P_k,max v^T A_k^-1 v))^2, with equality at v = A_k f_k.
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let p = random_problem(&mut rng, 6, 6, 0.0, &[Some(0.5), Some(0.9), Some(0.7), Some(1.3)]);
    let d = solve(&p, Method::Balanced);
    check_balanced(&p, &d, &mut rng);
    let s = d.cap_scale_needed.unwrap();
    let a_inv: Vec<DMatrix<f64>> = p.arms().iter().map(|a| (&a.jacobian * a.jacobian.transpose()).try_inverse().unwrap()).collect();
    let bound = |v: &DVector<f64>| {
        let den: f64 = p.arms().iter().zip(&a_inv).map(|(a, ai)| (a.power_cap.unwrap() * (v.transpose() * ai * v)[0]).sqrt()).sum();
        (v.dot(p.object_wrench()) / den).powi(2)
    };
    for _ in 0..500 {
        let v = DVector::from_fn(6, |_, _| rng.random_range(-1.0..1.0));
        assert!(bound(&v) <= s * (1.0 + 1e-12));
    }
    let arm = &p.arms()[0];
    let v = &arm.jacobian * arm.jacobian.transpose() * d.wrench(0); // A_0 f_0 = z / mu_0
    assert!((bound(&v) - s).abs() < 1e-9 * s);
}

#[test]
fn uncapped_arm_takes_everything_when_residuals_vanish() {
    // n_k = m: residuals are zero, so with an uncapped partner s* = 0 and the capped arms
    // carry F_k = -J_k^-T C_k (tau_k = 0).
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let p = random_problem(&mut rng, 6, 6, 3.0, &[Some(0.5), None, Some(0.8)]);
    let d = solve(&p, Method::Balanced);
    assert_eq!(d.status, Status::Optimal);
    assert!(d.cap_scale_needed.unwrap().abs() < 1e-12);
    assert!(d.torques[0].norm() < 1e-9 && d.torques[2].norm() < 1e-9);
    let f = wrenches(&d);
    let total: DVector<f64> = f.iter().fold(DVector::zeros(6), |a, b| a + b);
    assert!((&total - p.object_wrench()).norm() < 1e-9);
}

#[test]
fn residual_ratio_pins_an_arm() {
    // Redundant arm 0 with bias in the null space of J_0: r_0 = 4, cap 2, so s* >= 2 and no
    // distribution lowers arm 0 below ratio 2. The partners can carry w below ratio 2, so
    // s* = 2 exactly, arm 0 carries f_0 = 0 (its power is r_0) and mu sits on arm 0.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut j = DMatrix::zeros(3, 4);
    j.view_mut((0, 0), (3, 3)).copy_from(&well_conditioned_jacobian(&mut rng, 3, 3));
    let a0 = Arm::new("a0", j, DVector::from_vec(vec![0.0, 0.0, 0.0, 2.0])).with_power_cap(2.0);
    let w = DVector::from_vec(vec![1.0, -1.0, 2.0]);
    let partners: Vec<Arm> = (1..3).map(|k| Arm::new(format!("a{k}"), well_conditioned_jacobian(&mut rng, 3, 3), DVector::zeros(3))).collect();
    let free = solve(&Problem::new(w.clone(), partners.clone()).unwrap(), Method::Unconstrained);
    let mut arms = vec![a0];
    arms.extend(partners.into_iter().enumerate().map(|(k, a)| a.with_power_cap(free.powers[k])));
    let p = Problem::new(w, arms).unwrap();
    let d = solve(&p, Method::Balanced);
    check_balanced(&p, &d, &mut rng);
    assert!((d.cap_scale_needed.unwrap() - 2.0).abs() < 1e-12);
    assert!((d.powers[0] - 4.0).abs() < 1e-9);
    assert!((d.multipliers.power_caps[0] - 0.5).abs() < 1e-12);
    assert!(d.notes.iter().any(|n| n.contains("lexicographic")), "{:?}", d.notes);
    // The partners are balanced among themselves: both at their own (lower) common ratio.
    let (r1, r2) = (d.powers[1] / free.powers[0], d.powers[2] / free.powers[1]);
    assert!((r1 - r2).abs() < 1e-9 && r1 < 2.0);
}

#[test]
fn zero_caps() {
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    // A zero cap with n_k = m: tau_0 = 0, and the others are balanced for w - F_0.
    let p = random_problem(&mut rng, 6, 6, 3.0, &[Some(0.0), Some(0.6), Some(0.9), Some(0.7)]);
    let d = solve(&p, Method::Balanced);
    assert_eq!(d.status, Status::Optimal);
    assert!(d.torques[0].norm() < 1e-9);
    let sub = Problem::new(p.object_wrench() - d.wrench(0), p.arms()[1..].to_vec()).unwrap();
    let ds = solve(&sub, Method::Balanced);
    check_balanced(&sub, &ds, &mut rng);
    assert!((d.cap_scale_needed.unwrap() - ds.cap_scale_needed.unwrap()).abs() < 1e-10);
    // A zero cap on an arm with uncancellable bias power: no scale suffices.
    let mut j = DMatrix::zeros(3, 4);
    j.view_mut((0, 0), (3, 3)).copy_from(&well_conditioned_jacobian(&mut rng, 3, 3));
    let bad = Arm::new("a0", j, DVector::from_vec(vec![0.0, 0.0, 0.0, 1.0])).with_power_cap(0.0);
    let other = Arm::new("a1", well_conditioned_jacobian(&mut rng, 3, 3), DVector::zeros(3)).with_power_cap(10.0);
    let p = Problem::new(DVector::from_vec(vec![1.0, 2.0, 3.0]), vec![bad, other]).unwrap();
    for m in [Method::Balanced, Method::Dual] {
        let d = solve(&p, m);
        assert_eq!(d.status, Status::Infeasible, "{m}");
        assert_eq!(d.cap_scale_needed, None);
        assert!(d.wrenches.iter().all(|x| x.is_finite()));
    }
    // Every arm capped at zero and a load to carry: infeasible at any scale.
    let arms = (0..3).map(|k| Arm::new(format!("a{k}"), well_conditioned_jacobian(&mut rng, 3, 3), DVector::zeros(3)).with_power_cap(0.0)).collect();
    let p = Problem::new(DVector::from_vec(vec![1.0, 0.0, 0.0]), arms).unwrap();
    let d = solve(&p, Method::Balanced);
    assert_eq!((d.status, d.cap_scale_needed), (Status::Infeasible, None));
    assert!((d.wrenches.clone() - solve(&p, Method::Unconstrained).wrenches).norm() < 1e-12);
}

#[test]
fn no_caps_and_no_load() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let p = random_problem(&mut rng, 3, 3, 1.0, &[None, None]);
    let d = solve(&p, Method::Balanced);
    assert_eq!((d.status, d.cap_scale_needed), (Status::Optimal, None));
    assert!((d.wrenches.clone() - solve(&p, Method::Unconstrained).wrenches).norm() < 1e-12);
    assert!(d.notes.iter().any(|n| n.contains("no arm is capped")));
    // Zero bias and zero wrench: nothing to carry, s* = 0.
    let arms = (0..3).map(|k| Arm::new(format!("a{k}"), well_conditioned_jacobian(&mut rng, 6, 6), DVector::zeros(6)).with_power_cap(1.0)).collect();
    let p = Problem::new(DVector::zeros(6), arms).unwrap();
    let d = solve(&p, Method::Balanced);
    assert_eq!((d.status, d.cap_scale_needed), (Status::Optimal, Some(0.0)));
    assert!(d.wrenches.norm() == 0.0);
}

#[test]
fn one_arm() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let p = random_problem(&mut rng, 6, 7, 2.0, &[Some(0.4)]);
    let d = solve(&p, Method::Balanced);
    check_balanced(&p, &d, &mut rng);
    assert!((d.cap_scale_needed.unwrap() - 2.5).abs() < 1e-10);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    /// Random teams (m = 3 or 6, redundant weighted arms with residuals, biases): the
    /// primal-dual certificate, the brute-force check, scale covariance `s*(c P) = s*(P) / c`,
    /// and agreement with the feasibility verdict of `dual`.
    #[test]
    fn random_teams(seed in any::<u64>(), n_arms in 2usize..7, planar in any::<bool>(), redundant in any::<bool>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = if planar { 3 } else { 6 };
        let n = if redundant { m + 1 } else { m };
        let frac: Vec<Option<f64>> = (0..n_arms).map(|_| Some(rng.random_range(0.2..1.6))).collect();
        let p = random_problem(&mut rng, m, n, 3.0, &frac);
        let d = solve(&p, Method::Balanced);
        check_balanced(&p, &d, &mut rng);
        let s = d.cap_scale_needed.unwrap();
        let scaled = |c: f64| {
            let arms = p.arms().iter().map(|a| a.clone().with_power_cap(a.power_cap.unwrap() * c)).collect();
            Problem::new(p.object_wrench().clone(), arms).unwrap()
        };
        let d2 = solve(&scaled(3.0), Method::Balanced);
        prop_assert!((d2.cap_scale_needed.unwrap() * 3.0 - s).abs() <= 1e-9 * s);
        // The same verdict as dual (which decides it through s*, up to the tolerance).
        let verdict = solve(&p, Method::Dual).status;
        if (s - 1.0).abs() > 1e-8 {
            prop_assert_eq!(verdict == Status::Infeasible, s > 1.0);
        }
        // Caps scaled to s* (1 + 1e-6) are feasible: dual finds an optimum meeting them.
        let q = scaled(s * (1.0 + 1e-6));
        let dq = solve(&q, Method::Dual);
        prop_assert_eq!(dq.status, Status::Optimal, "{:?}", dq.notes);
        for (k, a) in q.arms().iter().enumerate() {
            prop_assert!(dq.powers[k] <= a.power_cap.unwrap() * (1.0 + 1e-9));
        }
    }
}
