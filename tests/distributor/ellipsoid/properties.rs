//! Property tests on random arms, m = 3 and m = 6 (n_k = m or m + 1): the erratum, boundary
//! points and volumes, identical arms, the least-power meaning (28), bias and residuals,
//! redundant arms, and the capped sets with their Minkowski bound.

use coload::distributor::ellipsoid::{ellipsoids, unit_ball_volume};
use coload::distributor::{Arm, Method, Problem, Settings, distribute};
use nalgebra::DVector;
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{
    a_of, all_ellipsoids, assert_same, check_structure, inv, problem, quad, rand_jac, rand_vec, team_m,
};

// ---------------------------------------------------------------- properties, m = 3 and m = 6

fn dims() -> impl Strategy<Value = (usize, usize)> {
    // (m, extra joints): m in {3, 6}, n_k = m or m + 1 (redundant).
    (prop_oneof![Just(3usize), Just(6usize)], 0usize..=1)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(48))]

    /// Erratum: for N = 1, `W_m = det(M)^{-1/2} = W_s` and the team ellipsoids are the arm's
    /// (`M = A^-1`). The printed `det(M)^{1/2}` is `1/W_s` instead.
    #[test]
    fn erratum_single_arm((m, extra) in dims(), seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let j = rand_jac(&mut rng, m, m + extra) * rng.random_range(0.3..3.0);
        let r = ellipsoids(&problem(DVector::zeros(m), std::slice::from_ref(&j))).unwrap();
        let a = &r.arms[0];
        let det_a = a_of(&j).determinant();
        prop_assert!((a.measure_ws - det_a.sqrt()).abs() <= 1e-10 * det_a.sqrt()); // (4)
        let det_m = inv(&a_of(&j)).determinant();
        prop_assert!((r.team.measure_wm - det_m.powf(-0.5)).abs() <= 1e-10 * r.team.measure_wm);
        prop_assert!((r.team.measure_wm - a.measure_ws).abs() <= 1e-10 * a.measure_ws);
        assert_same(&r.team.manipulability, &a.manipulability, 1e-9);
        assert_same(&r.team.force, &a.force, 1e-9);
    }

    /// Every ellipsoid: structure, and the ends of its semi-axes lie on the boundary of the
    /// quadratic form computed here independently (LU inverses).
    #[test]
    fn semi_axes_lie_on_boundary((m, extra) in dims(), n_arms in 1usize..=4, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let jacs: Vec<_> = (0..n_arms).map(|_| rand_jac(&mut rng, m, m + extra)).collect();
        let r = ellipsoids(&problem(DVector::zeros(m), &jacs)).unwrap();
        for e in all_ellipsoids(&r) {
            check_structure(e);
        }
        let mm = team_m(&jacs);
        let mut forms = vec![(&r.team.manipulability, mm.clone()), (&r.team.force, inv(&mm))];
        for (a, j) in r.arms.iter().zip(&jacs) {
            forms.push((&a.manipulability, inv(&a_of(j))));
            forms.push((&a.force, a_of(j)));
        }
        for (e, q) in forms {
            for i in 0..m {
                let v = quad(&q, &e.boundary_point(i));
                prop_assert!((v - 1.0).abs() < 1e-9, "x^T Q x = {}", v);
            }
        }
        // Volumes: V_m V_f = D^2 for each arm and for the team; V_mm = D W_m, V_mf = D / W_m.
        let d = unit_ball_volume(m);
        for a in &r.arms {
            prop_assert!((a.manipulability.volume * a.force.volume / (d * d) - 1.0).abs() < 1e-12);
            prop_assert!((a.manipulability.volume / (d * a.measure_ws) - 1.0).abs() < 1e-12);
        }
        prop_assert!((r.team.manipulability.volume / (d * r.team.measure_wm) - 1.0).abs() < 1e-12);
        prop_assert!((r.team.force.volume * r.team.measure_wm / d - 1.0).abs() < 1e-12);
        // W_m = det(M)^{-1/2} against the LU determinant.
        prop_assert!((r.team.measure_wm * mm.determinant().sqrt() - 1.0).abs() < 1e-9);
        // Axis ratio of an arm is cond(J W^1/2).
        for a in &r.arms {
            prop_assert!((a.manipulability.axis_ratio() / a.condition - 1.0).abs() < 1e-12);
            prop_assert!((a.force.axis_ratio() / a.condition - 1.0).abs() < 1e-12);
        }
    }

    /// N identical arms: `M = N A^-1`. Team force ellipsoid `zeta^T A zeta = N`:
    /// semi-axes `sqrt(eig M) = sqrt(N / eig A) = sqrt(N) * (arm force semi-axes)`, same axes.
    /// Team manipulability `xd^T A^-1 xd = 1/N`: semi-axes `(arm manipulability) / sqrt(N)`.
    /// `W_m = det(N A^-1)^{-1/2} = N^{-m/2} W_s`, `V_mf = N^{m/2} V_f`. And the least power
    /// for `alpha` is `alpha^T A alpha / N` (each arm carries `alpha / N`).
    #[test]
    fn identical_arms((m, extra) in dims(), n_arms in 1usize..=5, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let j = rand_jac(&mut rng, m, m + extra);
        let alpha = rand_vec(&mut rng, m, 10.0);
        let jacs = vec![j.clone(); n_arms];
        let r = ellipsoids(&problem(alpha.clone(), &jacs)).unwrap();
        let n = n_arms as f64;
        let a = &r.arms[0];
        let t = &r.team;
        for i in 0..m {
            prop_assert!((t.force.semi_axes[i] / (n.sqrt() * a.force.semi_axes[i]) - 1.0).abs() < 1e-10);
            prop_assert!((t.manipulability.semi_axes[i] * n.sqrt() / a.manipulability.semi_axes[i] - 1.0).abs() < 1e-10);
            // Same directions (the eigenvalues of a random A are distinct).
            prop_assert!((t.force.axes.column(i).dot(&a.force.axes.column(i)).abs() - 1.0).abs() < 1e-6);
        }
        prop_assert!((t.measure_wm / (n.powf(-(m as f64) / 2.0) * a.measure_ws) - 1.0).abs() < 1e-10);
        prop_assert!((t.force.volume / (n.powf(m as f64 / 2.0) * a.force.volume) - 1.0).abs() < 1e-10);
        let want = quad(&a_of(&j), &alpha) / n;
        prop_assert!((t.alpha_power / want - 1.0).abs() < 1e-10);
    }

    /// Meaning (28): with zero bias and `w_obj = alpha`, the closed-form optimum's total power
    /// is `alpha^T M^-1 alpha`, so `alpha / sqrt(P_min)` lies on the team force ellipsoid and
    /// `alpha` on the team force ellipsoid at total power `P_min`. Any other split (equal
    /// shares) needs at least as much power.
    #[test]
    fn team_force_ellipsoid_is_least_power((m, extra) in dims(), n_arms in 1usize..=4, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let jacs: Vec<_> = (0..n_arms).map(|_| rand_jac(&mut rng, m, m + extra) * rng.random_range(0.5..2.0)).collect();
        let alpha = rand_vec(&mut rng, m, 20.0);
        let p = problem(alpha.clone(), &jacs);
        let d = distribute(&p, Method::Unconstrained, &Settings::default()).unwrap();
        let p_min = d.total_power;
        let oracle = quad(&inv(&team_m(&jacs)), &alpha);
        prop_assert!((p_min / oracle - 1.0).abs() < 1e-9, "distributor {} vs alpha^T M^-1 alpha {}", p_min, oracle);
        let r = ellipsoids(&p).unwrap();
        let t = &r.team;
        prop_assert!((t.alpha_power / p_min - 1.0).abs() < 1e-9);
        prop_assert!((t.min_total_power / p_min - 1.0).abs() < 1e-9);
        prop_assert!((t.min_power(&alpha) / p_min - 1.0).abs() < 1e-9);
        prop_assert!((t.force.quadratic(&(&alpha / p_min.sqrt())) - 1.0).abs() < 1e-9);
        let at = t.force_at_power(p_min).unwrap();
        prop_assert!((at.quadratic(&alpha) - 1.0).abs() < 1e-9);
        let equal: f64 = jacs.iter().map(|j| quad(&a_of(j), &(&alpha / n_arms as f64))).sum();
        prop_assert!(equal >= p_min * (1.0 - 1e-12));
    }

    /// With bias and redundant arms: `alpha = w_obj + sum o_k` and the residual powers of
    /// `reduced.rs`; `alpha^T M^-1 alpha + sum r_k` is the unconstrained optimum's total power.
    #[test]
    fn least_power_with_bias(m in prop_oneof![Just(3usize), Just(6usize)], n_arms in 1usize..=4, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let arms: Vec<Arm> = (0..n_arms)
            .map(|k| {
                let n = m + k % 2; // mix of n = m and redundant n = m + 1
                Arm::new(format!("a{k}"), rand_jac(&mut rng, m, n), rand_vec(&mut rng, n, 5.0))
                    .with_weight(DVector::from_fn(n, |_, _| rng.random_range(0.5..2.0)))
            })
            .collect();
        let p = Problem::new(rand_vec(&mut rng, m, 20.0), arms).unwrap();
        let d = distribute(&p, Method::Unconstrained, &Settings::default()).unwrap();
        let r = ellipsoids(&p).unwrap();
        prop_assert!((r.team.min_total_power / d.total_power - 1.0).abs() < 1e-9,
            "{} vs {}", r.team.min_total_power, d.total_power);
        for (k, a) in r.arms.iter().enumerate() {
            if p.arms()[k].joints() == m {
                prop_assert!(a.residual_power.abs() < 1e-9 * (1.0 + p.arms()[k].bias.norm_squared()));
            }
        }
    }

    /// Redundant arm n = 7, m = 6: the manipulability ellipsoid is the image of the unit
    /// joint-speed ball, `{J qd : |qd| <= 1}`; its boundary point x is reached by the
    /// minimum-norm `qd = J^T (J J^T)^-1 x` of norm 1. The force boundary has unit power.
    #[test]
    fn redundant_arm_seven_joints(seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let j = rand_jac(&mut rng, 6, 7);
        let r = ellipsoids(&problem(DVector::zeros(6), std::slice::from_ref(&j))).unwrap();
        let a = &r.arms[0];
        prop_assert_eq!(a.joints, 7);
        let aa = a_of(&j);
        prop_assert!((a.measure_ws / aa.determinant().sqrt() - 1.0).abs() < 1e-10);
        let ai = inv(&aa);
        for i in 0..6 {
            let x = a.manipulability.boundary_point(i);
            let qd = j.transpose() * (&ai * &x);
            prop_assert!((qd.norm() - 1.0).abs() < 1e-9);
            let f = a.force.boundary_point(i);
            prop_assert!(((j.transpose() * f).norm_squared() - 1.0).abs() < 1e-9);
        }
        for _ in 0..20 {
            let mut qd = rand_vec(&mut rng, 7, 1.0);
            qd /= qd.norm() / rng.random_range(0.0..1.0);
            prop_assert!(a.manipulability.quadratic(&(&j * qd)) <= 1.0 + 1e-9);
        }
    }

    /// Caps: `force_at_cap` is `{f : f^T A_k f <= P_k,max}` (boundary at power P_k,max), and the
    /// Minkowski sum of the capped sets lies inside the team force ellipsoid at `sum P_k,max`.
    #[test]
    fn capped_sets_and_minkowski_bound((m, extra) in dims(), n_arms in 1usize..=4, seed in any::<u64>()) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let jacs: Vec<_> = (0..n_arms).map(|_| rand_jac(&mut rng, m, m + extra)).collect();
        let caps: Vec<f64> = (0..n_arms).map(|_| rng.random_range(1.0..100.0)).collect();
        let arms = jacs.iter().zip(&caps).enumerate()
            .map(|(k, (j, c))| Arm::new(format!("a{k}"), j.clone(), DVector::zeros(j.ncols())).with_power_cap(*c))
            .collect();
        let r = ellipsoids(&Problem::new(DVector::zeros(m), arms).unwrap()).unwrap();
        for ((a, j), c) in r.arms.iter().zip(&jacs).zip(&caps) {
            let e = a.force_at_cap.as_ref().unwrap();
            check_structure(e);
            for i in 0..m {
                prop_assert!((quad(&a_of(j), &e.boundary_point(i)) / c - 1.0).abs() < 1e-9);
                prop_assert!((e.semi_axes[i] / (c.sqrt() * a.force.semi_axes[i]) - 1.0).abs() < 1e-12);
            }
        }
        let total: f64 = caps.iter().sum();
        prop_assert!((r.team.total_cap.unwrap() / total - 1.0).abs() < 1e-12);
        let outer = r.team.force_at_total_cap.as_ref().unwrap();
        for _ in 0..50 {
            let mut zeta = DVector::zeros(m);
            for a in &r.arms {
                let e = a.force_at_cap.as_ref().unwrap();
                // A point of arm k's capped set: axes * (semi .* u), |u| <= 1.
                let mut u = rand_vec(&mut rng, m, 1.0);
                u /= u.norm() / rng.random_range(0.0..1.0f64).sqrt().max(0.5);
                zeta += &e.axes * u.component_mul(&e.semi_axes);
            }
            prop_assert!(outer.quadratic(&zeta) <= 1.0 + 1e-9);
        }
    }
}
