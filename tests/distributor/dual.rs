//! `dual` (THEORY.md case 2, (39)): exact power-capped optimum by Newton on the concave dual.
//!
//! Every check uses an oracle independent of the solver: the KKT conditions of (39) in the
//! original variables (`tau_k = C_k + J_k^T F_k`, `A_k = J_k W_k J_k^T` rebuilt here), weak and
//! strong duality through a dense weighted least-squares solve, and hand-computed optima.

use crate::common;

use coload::distributor::{Arm, Distribution, Method, Problem, Status};
use common::{power, solve, torque, weight_matrix, well_conditioned_jacobian};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Random team: N arms, m x n Jacobians, biases, optional random weights.
fn random_arms(rng: &mut ChaCha8Rng, n_arms: usize, m: usize, n: usize, weights: bool) -> (DVector<f64>, Vec<Arm>) {
    let arms = (0..n_arms)
        .map(|k| {
            let mut a = Arm::new(format!("a{k}"), well_conditioned_jacobian(rng, m, n), DVector::from_fn(n, |_, _| rng.random_range(-3.0..3.0)));
            if weights {
                a = a.with_weight(DVector::from_fn(n, |_, _| rng.random_range(0.5..2.0)));
            }
            a
        })
        .collect();
    (DVector::from_fn(m, |_, _| rng.random_range(-10.0..10.0)), arms)
}

/// The same team with `cap_k = frac[k] * (unconstrained power of arm k)` (`None`: uncapped).
fn with_caps(w: &DVector<f64>, arms: &[Arm], frac: &[Option<f64>]) -> Problem {
    let free = Problem::new(w.clone(), arms.to_vec()).unwrap();
    let d = solve(&free, Method::Unconstrained);
    let arms = arms
        .iter()
        .zip(frac)
        .enumerate()
        .map(|(k, (a, f))| match f {
            Some(f) => a.clone().with_power_cap(f * d.powers[k]),
            None => a.clone(),
        })
        .collect();
    Problem::new(w.clone(), arms).unwrap()
}

/// Dense oracle: `min sum_k u_k P_k(F_k)` s.t. `sum_k F_k = w`, as one (N m + m) KKT system
/// `2 u_k J W J^T F_k + 2 u_k J W C_k + nu = 0`, `sum F_k = w` (no change of variables).
fn weighted_min(p: &Problem, u: &[f64]) -> Vec<DVector<f64>> {
    let (m, n) = (p.m(), p.n_arms());
    let mut k = DMatrix::zeros(n * m + m, n * m + m);
    let mut rhs = DVector::zeros(n * m + m);
    for (i, arm) in p.arms().iter().enumerate() {
        let jw = &arm.jacobian * weight_matrix(arm) * (2.0 * u[i]);
        k.view_mut((i * m, i * m), (m, m)).copy_from(&(&jw * arm.jacobian.transpose()));
        k.view_mut((i * m, n * m), (m, m)).copy_from(&DMatrix::identity(m, m));
        k.view_mut((n * m, i * m), (m, m)).copy_from(&DMatrix::identity(m, m));
        rhs.rows_mut(i * m, m).copy_from(&(-(&jw * &arm.bias)));
    }
    rhs.rows_mut(n * m, m).copy_from(p.object_wrench());
    let x = k.lu().solve(&rhs).expect("oracle KKT system singular");
    (0..n).map(|i| x.rows(i * m, m).into_owned()).collect()
}

/// The Lagrange dual function of (39) at `lambda`: `min_F sum (1+l_k) P_k - sum l_k Pmax_k`.
fn dual_value(p: &Problem, lambda: &[f64]) -> f64 {
    let u: Vec<f64> = lambda.iter().map(|l| 1.0 + l).collect();
    let f = weighted_min(p, &u);
    p.arms()
        .iter()
        .enumerate()
        .map(|(k, a)| u[k] * power(a, &f[k]) - lambda[k] * a.power_cap.unwrap_or(0.0))
        .sum()
}

/// KKT of (39) for an `optimal` answer, skipping arms in `skip` (zero caps) for stationarity.
fn check_kkt(p: &Problem, d: &Distribution, skip: &[usize]) {
    assert_eq!(d.status, Status::Optimal, "notes: {:?}", d.notes);
    let n = p.n_arms();
    let lam = &d.multipliers.power_caps;
    let f: Vec<DVector<f64>> = (0..n).map(|k| d.wrench(k)).collect();
    let total: DVector<f64> = f.iter().fold(DVector::zeros(p.m()), |s, x| s + x);
    assert!((&total - p.object_wrench()).norm() <= 1e-9 * p.object_wrench().norm().max(1.0));
    let mut v_ref: Option<DVector<f64>> = None;
    let scale: f64 = (0..n).map(|k| power(&p.arms()[k], &f[k])).sum::<f64>().max(1e-300);
    for (k, arm) in p.arms().iter().enumerate() {
        let pk = power(arm, &f[k]);
        assert!((pk - d.powers[k]).abs() <= 1e-9 * scale, "reported power of arm {k}");
        assert!(lam[k] >= 0.0 && lam[k].is_finite(), "lambda_{k} = {}", lam[k]);
        match arm.power_cap {
            None => assert_eq!(lam[k], 0.0),
            Some(cap) => {
                assert!(pk <= cap * (1.0 + 1e-9) + 1e-12 * scale, "arm {k}: P = {pk} > cap {cap}");
                assert!(lam[k] * (cap - pk) <= 1e-8 * (1.0 + lam[k]) * cap.max(1e-12 * scale), "slackness {k}");
            }
        }
        if skip.contains(&k) {
            continue;
        }
        // Stationarity: 2 (1 + lambda_k) J_k W_k tau_k + nu = 0, the same nu for every arm.
        let v = &arm.jacobian * weight_matrix(arm) * torque(arm, &f[k]) * (2.0 * (1.0 + lam[k]));
        let nu = DVector::from_column_slice(&d.multipliers.equality);
        assert!((&v + &nu).norm() <= 1e-8 * nu.norm().max(1e-12), "stationarity arm {k}: {v} vs {nu}");
        match &v_ref {
            None => v_ref = Some(v),
            Some(v0) => assert!((&v - v0).norm() <= 1e-8 * v0.norm().max(1e-12)),
        }
    }
    if skip.is_empty() {
        // Strong duality: dual value at the returned lambda = primal value (weak duality makes
        // this a certificate of optimality).
        let q = dual_value(p, lam);
        assert!((q - d.total_power).abs() <= 1e-9 * d.total_power.max(1e-300), "dual {q} vs primal {}", d.total_power);
    }
}

/// Independent residual `r_k = min_F P_k(F)` = power of the part of `C_k` off `range(J^T)`.
fn residual(arm: &Arm) -> f64 {
    let w = weight_matrix(arm);
    let a = &arm.jacobian * &w * arm.jacobian.transpose();
    let b = &arm.jacobian * &w * &arm.bias;
    let o = a.lu().solve(&b).unwrap();
    let c = &arm.bias;
    (c.transpose() * &w * c)[0] - b.dot(&o)
}

#[test]
fn slack_caps_take_the_fast_path_and_match_unconstrained() {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    for (m, n) in [(6, 6), (3, 3), (6, 7)] {
        let (w, arms) = random_arms(&mut rng, 4, m, n, n > m);
        let p = with_caps(&w, &arms, &[Some(1.5), Some(1.01), None, Some(3.0)]);
        let d = solve(&p, Method::Dual);
        let u = solve(&p, Method::Unconstrained);
        assert_eq!(d.status, Status::Optimal);
        assert_eq!(d.iterations, 0);
        assert!(d.multipliers.power_caps.iter().all(|l| *l == 0.0));
        assert!((&d.wrenches - &u.wrenches).norm() <= 1e-8 * u.wrenches.norm());
        assert!(d.cap_scale_needed.unwrap() < 1.0);
        check_kkt(&p, &d, &[]);
    }
}

#[test]
fn identical_arms_with_one_binding_cap() {
    // Zero bias, so f_k = F_k. Arm 0 capped at c < w^T A w / N^2: F_0 = t w, t = sqrt(c / w^T A w),
    // the others share (1 - t) w; stationarity (1 + lambda_0) A F_0 = A F_1 gives lambda_0.
    let mut rng = ChaCha8Rng::seed_from_u64(2);
    let j = well_conditioned_jacobian(&mut rng, 6, 6);
    let w = DVector::from_vec(vec![3.0, -1.0, 20.0, 0.4, -0.3, 0.2]);
    let waw = (w.transpose() * &j * j.transpose() * &w)[0];
    let n = 4;
    let c = 0.5 * waw / (n * n) as f64;
    let arms: Vec<Arm> = (0..n)
        .map(|k| {
            let a = Arm::new(format!("a{k}"), j.clone(), DVector::zeros(6));
            if k == 0 { a.with_power_cap(c) } else { a }
        })
        .collect();
    let p = Problem::new(w.clone(), arms).unwrap();
    let d = solve(&p, Method::Dual);
    check_kkt(&p, &d, &[]);
    let t = (c / waw).sqrt();
    assert!((d.wrench(0) - &w * t).norm() <= 1e-9 * w.norm());
    for k in 1..n {
        assert!((d.wrench(k) - &w * ((1.0 - t) / (n - 1) as f64)).norm() <= 1e-9 * w.norm());
    }
    let lambda0 = (1.0 - t) / ((n - 1) as f64 * t) - 1.0;
    assert!((d.multipliers.power_caps[0] - lambda0).abs() <= 1e-8 * lambda0);
    assert_eq!(d.active_set_names, vec!["a0:power".to_string()]);
}

#[test]
fn one_arm() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let (w, arms) = random_arms(&mut rng, 1, 6, 6, false);
    let pw = power(&arms[0], &w);
    let ok = Problem::new(w.clone(), vec![arms[0].clone().with_power_cap(pw * 1.1)]).unwrap();
    let d = solve(&ok, Method::Dual);
    check_kkt(&ok, &d, &[]);
    assert!((d.wrench(0) - &w).norm() <= 1e-10 * w.norm());
    // Too small a cap: infeasible, and s* = P / cap exactly (the one arm must carry w).
    let bad = Problem::new(w.clone(), vec![arms[0].clone().with_power_cap(pw * 0.5)]).unwrap();
    let d = solve(&bad, Method::Dual);
    assert_eq!(d.status, Status::Infeasible);
    assert!((d.cap_scale_needed.unwrap() - 2.0).abs() < 1e-10);
    assert!((d.wrench(0) - &w).norm() <= 1e-10 * w.norm());
}

/// m = 3, `J_k = diag(sqrt(a_k), 1, 1)`, zero bias, `w = (7, 0, 0)`: every force lies on the
/// first axis and (39) is the scalar problem `min sum a_k f_k^2`, `sum f_k = 7`, `a f^2 <= c`.
fn diagonal_problem(caps: [Option<f64>; 3]) -> Problem {
    let a = [1.0f64, 2.0, 4.0];
    let arms = (0..3)
        .map(|k| {
            let j = DMatrix::from_diagonal(&DVector::from_vec(vec![a[k].sqrt(), 1.0, 1.0]));
            let arm = Arm::new(format!("a{k}"), j, DVector::zeros(3));
            match caps[k] {
                Some(c) => arm.with_power_cap(c),
                None => arm,
            }
        })
        .collect();
    Problem::new(DVector::from_vec(vec![7.0, 0.0, 0.0]), arms).unwrap()
}

#[test]
fn diagonal_arms_by_hand() {
    // Unconstrained: f = (4, 2, 1), P = (16, 8, 4). Cap arm 0 at 9: f_0 = 3, arms 1, 2 share 4
    // in proportion 1/2 : 1/4, so f = (3, 8/3, 4/3); z = a_1 f_1 = 16/3 = (1 + l_0) a_0 f_0.
    type Case = ([Option<f64>; 3], [f64; 3], [f64; 3]); // caps, f, lambda
    let cases: [Case; 2] = [
        ([Some(9.0), None, Some(100.0)], [3.0, 8.0 / 3.0, 4.0 / 3.0], [7.0 / 9.0, 0.0, 0.0]),
        // Caps 9 and 8 bind: f = (3, 2, 2), z = a_2 f_2 = 8: l_0 = 8/3 - 1, l_1 = 8/4 - 1.
        ([Some(9.0), Some(8.0), Some(17.0)], [3.0, 2.0, 2.0], [5.0 / 3.0, 1.0, 0.0]),
    ];
    for (caps, f, lam) in cases {
        let p = diagonal_problem(caps);
        let d = solve(&p, Method::Dual);
        check_kkt(&p, &d, &[]);
        for k in 0..3 {
            assert!((d.wrench(k)[0] - f[k]).abs() < 1e-9, "f_{k} = {}", d.wrench(k)[0]);
            assert!(d.wrench(k).rows(1, 2).norm() < 1e-12);
            assert!((d.multipliers.power_caps[k] - lam[k]).abs() < 1e-8, "lambda_{k}");
        }
    }
    // Caps (9, 8, 4): at most 3 + 2 + 1 = 6 < 7. s* solves sqrt(s) (3 + 2 + 1) = 7.
    let p = diagonal_problem([Some(9.0), Some(8.0), Some(4.0)]);
    let d = solve(&p, Method::Dual);
    assert_eq!(d.status, Status::Infeasible);
    assert!((d.cap_scale_needed.unwrap() - 49.0 / 36.0).abs() < 1e-10);
    assert!(d.notes.iter().any(|n| n.contains("Certificate")), "{:?}", d.notes);
    let s = 7.0 / 6.0;
    for (k, fk) in [3.0, 2.0, 1.0].iter().enumerate() {
        assert!((d.wrench(k)[0] - fk * s).abs() < 1e-9, "balanced wrench {k}");
    }
}

#[test]
fn identical_arms_infeasible_scale() {
    // N identical arms, zero bias, equal caps P: the balanced split is w / N, so
    // s* = (w^T A w / N^2) / P = P_min / (N P) with P_min = w^T A w / N (29).
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    let j = well_conditioned_jacobian(&mut rng, 3, 3);
    let w = DVector::from_vec(vec![2.0, -5.0, 1.0]);
    let n = 3;
    let p_min = (w.transpose() * &j * j.transpose() * &w)[0] / n as f64;
    let cap = 0.7 * p_min / n as f64;
    let arms = (0..n).map(|k| Arm::new(format!("a{k}"), j.clone(), DVector::zeros(3)).with_power_cap(cap)).collect();
    let p = Problem::new(w.clone(), arms).unwrap();
    let d = solve(&p, Method::Dual);
    assert_eq!(d.status, Status::Infeasible);
    assert!((d.cap_scale_needed.unwrap() - p_min / (n as f64 * cap)).abs() < 1e-10);
    for k in 0..n {
        assert!((d.wrench(k) - &w / n as f64).norm() < 1e-9 * w.norm());
    }
}

#[test]
fn zero_cap_arm_carries_nothing() {
    // With n_k = m a zero cap forces tau_k = 0, i.e. F_k = -J_k^-T C_k; the other arms then
    // solve (39) for w - F_k, checked against a separate solve of that smaller problem.
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let (w, mut arms) = random_arms(&mut rng, 4, 6, 6, false);
    let free = solve(&Problem::new(w.clone(), arms.clone()).unwrap(), Method::Unconstrained);
    for (k, arm) in arms.iter_mut().enumerate().skip(1) {
        *arm = arm.clone().with_power_cap(if k == 1 { 0.9 } else { 4.0 } * free.powers[k]);
    }
    arms[0] = arms[0].clone().with_power_cap(0.0);
    let p = Problem::new(w.clone(), arms.clone()).unwrap();
    let d = solve(&p, Method::Dual);
    check_kkt(&p, &d, &[0]);
    assert!(d.torques[0].norm() < 1e-10 * d.torques[1].norm());
    assert_eq!(d.multipliers.power_caps[0], 0.0);
    let f0 = d.wrench(0);
    let sub = Problem::new(&w - &f0, arms[1..].to_vec()).unwrap();
    let ds = solve(&sub, Method::Dual);
    check_kkt(&sub, &ds, &[]);
    for k in 1..4 {
        assert!((d.wrench(k) - ds.wrench(k - 1)).norm() <= 1e-8 * w.norm());
    }
}

#[test]
fn partially_capped_team_with_redundant_weighted_arms() {
    // n_k = 7 > m = 6 with weights: residuals r_k > 0. Tight caps on three arms; the uncapped
    // arm keeps the problem feasible as long as every cap exceeds its residual.
    let mut rng = ChaCha8Rng::seed_from_u64(6);
    for seed in 0..5 {
        let (w, arms) = random_arms(&mut rng, 4, 6, 7, seed % 2 == 0);
        let p = with_caps(&w, &arms, &[Some(0.3), Some(0.5), None, Some(0.8)]);
        let d = solve(&p, Method::Dual);
        if p.arms().iter().all(|a| a.power_cap.is_none_or(|c| c > residual(a))) {
            check_kkt(&p, &d, &[]);
            assert!(!d.active_set.is_empty());
        } else {
            assert_eq!(d.status, Status::Infeasible);
        }
    }
}

#[test]
fn residual_above_cap_is_infeasible_with_the_residual_ratio() {
    // A redundant arm whose bias lies in the null space of J: r_0 = |C_0|^2 > cap, so no
    // wrench helps; with an uncapped partner s* = r_0 / cap exactly.
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut j = DMatrix::zeros(3, 4);
    j.view_mut((0, 0), (3, 3)).copy_from(&well_conditioned_jacobian(&mut rng, 3, 3));
    let c = DVector::from_vec(vec![0.0, 0.0, 0.0, 2.0]);
    let a0 = Arm::new("a0", j, c).with_power_cap(3.0);
    assert!((residual(&a0) - 4.0).abs() < 1e-12);
    let a1 = Arm::new("a1", well_conditioned_jacobian(&mut rng, 3, 3), DVector::from_vec(vec![1.0, 0.0, -1.0]));
    let p = Problem::new(DVector::from_vec(vec![1.0, 2.0, 3.0]), vec![a0, a1]).unwrap();
    let d = solve(&p, Method::Dual);
    assert_eq!(d.status, Status::Infeasible);
    assert!((d.cap_scale_needed.unwrap() - 4.0 / 3.0).abs() < 1e-12);
    assert!((d.powers[0] - 4.0).abs() < 1e-9, "the balanced wrenches leave arm 0 its residual only");
}

#[test]
fn tiny_and_nearly_degenerate_caps() {
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let (w, mut arms) = random_arms(&mut rng, 3, 6, 6, false);
    arms.iter_mut().for_each(|a| a.bias.fill(0.0));
    // A cap of 1e-12 times the unconstrained power: lambda_0 ~ 1e6, still a KKT point.
    let p = with_caps(&w, &arms, &[Some(1e-12), None, Some(2.0)]);
    let d = solve(&p, Method::Dual);
    check_kkt(&p, &d, &[]);
    assert!(d.multipliers.power_caps[0] > 1e5);
    // Caps scaled to s* (1 + e): the feasible set shrinks to one point as e -> 0. Newton
    // converges for e = 1e-6; at e <= 1e-9 either Newton or the balanced fallback answers.
    let frac = [0.5, 0.6, 0.9];
    let s = solve(&with_caps(&w, &arms, &frac.map(Some)), Method::Balanced).cap_scale_needed.unwrap();
    assert!(s > 1.0);
    for e in [1e-6, 1e-9, 0.0] {
        let q = with_caps(&w, &arms, &frac.map(|f| Some(f * s * (1.0 + e))));
        let d = solve(&q, Method::Dual);
        assert_eq!(d.status, Status::Optimal, "{:?}", d.notes);
        for (k, a) in q.arms().iter().enumerate() {
            assert!(d.powers[k] <= a.power_cap.unwrap() * (1.0 + 1e-9));
        }
        if e == 1e-6 {
            check_kkt(&q, &d, &[]);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, failure_persistence: None, ..ProptestConfig::default() })]

    /// Random teams, caps a random fraction of the unconstrained powers (some bind, some
    /// problems infeasible): optimal answers pass KKT and strong duality; infeasible ones carry
    /// `s* > 1` and the balanced wrenches, whose largest load ratio is `s*`.
    #[test]
    fn random_problems(seed in any::<u64>(), n_arms in 2usize..7, planar in any::<bool>(), redundant in any::<bool>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = if planar { 3 } else { 6 };
        let n = if redundant { m + 1 } else { m };
        let (w, arms) = random_arms(&mut rng, n_arms, m, n, redundant);
        let frac: Vec<Option<f64>> = (0..n_arms)
            .map(|_| if rng.random_range(0.0..1.0) < 0.15 { None } else { Some(rng.random_range(0.3..1.6)) })
            .collect();
        let p = with_caps(&w, &arms, &frac);
        let d = solve(&p, Method::Dual);
        prop_assert!(d.wrenches.iter().all(|x| x.is_finite()));
        match d.status {
            Status::Optimal => {
                check_kkt(&p, &d, &[]);
                prop_assert_eq!(d.cap_scale_needed.is_some(), p.has_caps());
                prop_assert!(d.cap_scale_needed.unwrap_or(0.0) <= 1.0 + 1e-9);
            }
            Status::Infeasible => {
                let s = d.cap_scale_needed.unwrap();
                prop_assert!(s > 1.0);
                let worst = (0..n_arms)
                    .filter_map(|k| p.arms()[k].power_cap.map(|c| d.powers[k] / c))
                    .fold(0.0, f64::max);
                prop_assert!((worst - s).abs() <= 1e-8 * s, "max ratio {} vs s* {}", worst, s);
            }
            other => prop_assert!(false, "status {:?}: {:?}", other, d.notes),
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, failure_persistence: None, ..ProptestConfig::default() })]

    /// `s*` of `dual` and `socp` (the m-dimensional certificate of `cap_scale.rs` whenever
    /// every arm is capped and `n_k = m`) against `balanced`, which always runs the full
    /// N-dimensional balanced solve: equal to 1e-9 relative, feasible or not, N up to 64.
    /// `dual` still passes KKT.
    #[test]
    fn cap_scale_matches_the_full_balanced_solve(seed in any::<u64>(), n_arms in 2usize..65, planar in any::<bool>(), tight in any::<bool>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let m = if planar { 3 } else { 6 };
        let (w, arms) = random_arms(&mut rng, n_arms, m, m, false);
        let (lo, hi) = if tight { (0.3, 1.2) } else { (0.7, 4.0) };
        let frac: Vec<Option<f64>> = (0..n_arms).map(|_| Some(rng.random_range(lo..hi))).collect();
        let p = with_caps(&w, &arms, &frac);
        let full = solve(&p, Method::Balanced).cap_scale_needed.unwrap();
        let d = solve(&p, Method::Dual);
        let s = d.cap_scale_needed.unwrap();
        prop_assert!((s - full).abs() <= 1e-9 * full, "dual s* {} vs balanced {}", s, full);
        if n_arms <= 16 {
            let c = solve(&p, Method::Socp).cap_scale_needed.unwrap();
            prop_assert!((c - full).abs() <= 1e-9 * full, "socp s* {} vs balanced {}", c, full);
        }
        match d.status {
            Status::Optimal => check_kkt(&p, &d, &[]),
            Status::Infeasible => prop_assert!(s > 1.0),
            other => prop_assert!(false, "status {:?}: {:?}", other, d.notes),
        }
    }
}
