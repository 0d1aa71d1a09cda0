//! `unconstrained` (29)-(38) and `equal`, against analytic cases and an independent dense KKT
//! solve; the reduction (23)-(27); the internal-wrench decomposition; singular arms.

use crate::common;

use coload::distributor::{Arm, Method, Problem, Status};
use common::{solve, a_matrix, kkt_oracle, random_jacobian, random_problem, rel, rng};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::RngExt;

#[test]
fn identical_arms_share_equally() {
    let mut r = rng(1);
    let j = random_jacobian(&mut r, 6, 6, 2.0);
    let c = DVector::from_fn(6, |_, _| r.random_range(-2.0..2.0));
    let arms = (0..4).map(|k| Arm::new(format!("a{k}"), j.clone(), c.clone())).collect();
    let w = DVector::from_vec(vec![1.0, -2.0, 30.0, 0.5, -0.2, 0.1]);
    let p = Problem::new(w.clone(), arms).unwrap();
    let d = solve(&p, Method::Unconstrained);
    assert_eq!(d.status, Status::Optimal);
    for k in 0..4 {
        assert!(rel(&d.wrench(k), &(&w / 4.0)) < 1e-12, "arm {k}: {}", d.wrench(k));
    }
    // And the equal baseline is then optimal too.
    let e = solve(&p, Method::Equal);
    assert!((e.total_power - d.total_power).abs() <= 1e-10 * d.total_power);
}

#[test]
fn one_arm_carries_everything() {
    let p = random_problem(2, 1, 6, 6);
    let d = solve(&p, Method::Unconstrained);
    assert!(rel(&d.wrench(0), p.object_wrench()) < 1e-12);
    // tau = C + J^T w (21), and its power.
    let arm = &p.arms()[0];
    let tau = &arm.bias + arm.jacobian.transpose() * p.object_wrench();
    assert!(rel(&d.torques[0], &tau) < 1e-12);
    assert!((d.powers[0] - tau.norm_squared()).abs() < 1e-9 * tau.norm_squared());
}

#[test]
fn diagonal_arms_split_per_axis_in_inverse_proportion() {
    // A_k = diag(d_k^2): per axis j, f_kj = (1/a_kj) / sum_i (1/a_ij) * alpha_j (36).
    let dk = [[1.0, 2.0, 3.0], [2.0, 1.0, 0.5], [4.0, 1.0, 1.0]];
    let arms = dk
        .iter()
        .enumerate()
        .map(|(k, d)| Arm::new(format!("a{k}"), DMatrix::from_diagonal(&DVector::from_row_slice(d)), DVector::zeros(3)))
        .collect();
    let w = DVector::from_vec(vec![3.0, -6.0, 9.0]);
    let p = Problem::new(w.clone(), arms).unwrap();
    let d = solve(&p, Method::Unconstrained);
    let mut p_min = 0.0;
    for j in 0..3 {
        let inv: Vec<f64> = dk.iter().map(|d| 1.0 / (d[j] * d[j])).collect();
        let s: f64 = inv.iter().sum();
        for (k, inv_k) in inv.iter().enumerate() {
            let want = inv_k / s * w[j];
            assert!((d.wrenches[(j, k)] - want).abs() < 1e-12, "axis {j} arm {k}");
        }
        p_min += w[j] * w[j] / s; // (29) alpha^T M^-1 alpha, M diagonal
    }
    assert!((d.total_power - p_min).abs() < 1e-10 * p_min);
}

#[test]
fn minimum_power_is_alpha_m_inverse_alpha() {
    // (29): P_min = alpha^T M^-1 alpha with alpha = w + sum J^-T C (26), M = sum A^-1 (9).
    for seed in 0..20 {
        let p = random_problem(100 + seed, 3, 6, 6);
        let mut alpha = p.object_wrench().clone();
        let mut m = DMatrix::zeros(6, 6);
        for arm in p.arms() {
            alpha += arm.jacobian.transpose().lu().solve(&arm.bias).unwrap();
            m += a_matrix(arm).try_inverse().unwrap();
        }
        let p_min = alpha.dot(&m.lu().solve(&alpha).unwrap());
        let d = solve(&p, Method::Unconstrained);
        assert!((d.total_power - p_min).abs() < 1e-9 * p_min, "seed {seed}");
    }
}

#[test]
fn redundant_weighted_arms_match_the_dense_kkt_oracle() {
    let mut r = rng(7);
    for trial in 0..10 {
        let arms = (0..3)
            .map(|k| {
                let n = 6 + (k + trial) % 3; // 6, 7, 8 joints
                let j = random_jacobian(&mut r, 6, n, 2.0);
                let c = DVector::from_fn(n, |_, _| r.random_range(-5.0..5.0));
                let w = DVector::from_fn(n, |_, _| r.random_range(0.2..3.0));
                Arm::new(format!("a{k}"), j, c).with_weight(w)
            })
            .collect();
        let w = DVector::from_fn(6, |_, _| r.random_range(-10.0..10.0));
        let p = Problem::new(w, arms).unwrap();
        let d = solve(&p, Method::Unconstrained);
        let oracle = kkt_oracle(&p);
        for (k, want) in oracle.iter().enumerate() {
            assert!(rel(&d.wrench(k), want) < 1e-9, "trial {trial} arm {k}");
            let arm = &p.arms()[k];
            let tau = &arm.bias + arm.jacobian.transpose() * want;
            let pw: f64 = (0..arm.joints()).map(|j| arm.weight_of(j) * tau[j] * tau[j]).sum();
            assert!((d.powers[k] - pw).abs() < 1e-8 * pw.max(1.0));
        }
    }
}

#[test]
fn planar_problem_and_stationarity() {
    let p = random_problem(11, 5, 3, 3);
    let d = solve(&p, Method::Unconstrained);
    let oracle = kkt_oracle(&p);
    for (k, want) in oracle.iter().enumerate() {
        assert!(rel(&d.wrench(k), want) < 1e-10);
    }
    // Stationarity: 2 A_k f_k + nu = 0 with f_k = F_k + J^-T C_k, the same nu for every arm.
    let nu = DVector::from_vec(d.multipliers.equality.clone());
    for (k, arm) in p.arms().iter().enumerate() {
        let f = d.wrench(k) + arm.jacobian.transpose().lu().solve(&arm.bias).unwrap();
        let g = a_matrix(arm) * f * 2.0 + &nu;
        assert!(g.norm() < 1e-9 * nu.norm().max(1.0), "arm {k}: {g}");
    }
}

#[test]
fn sum_of_wrenches_is_the_object_wrench_for_every_closed_form() {
    let p = random_problem(12, 4, 6, 7);
    for m in [Method::Unconstrained, Method::Equal] {
        let d = solve(&p, m);
        let total: DVector<f64> = d.wrenches.column_sum();
        assert!(rel(&total, p.object_wrench()) < 1e-12, "{m}");
    }
}

#[test]
fn internal_wrench_is_zero_for_the_equal_split_and_linear_in_null_space_shifts() {
    // Grasp points on an equilateral triangle around O. The non-squeezing share of a pure
    // force f is f/N applied at each grasp point, i.e. [f/N; p_k x f/N] at O; so the equal
    // split at O, F_k = [f/N; 0], has the internal part [0; -p_k x f/N] (opposing couples that
    // twist the object). Adding null-space wrenches d_k (sum d_k = 0) adds exactly d_k.
    let mut r = rng(13);
    let arms: Vec<Arm> = (0..3)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0;
            Arm::new(format!("a{k}"), random_jacobian(&mut r, 6, 6, 2.0), DVector::zeros(6))
                .with_grasp_point(DVector::from_vec(vec![0.3 * a.cos(), 0.3 * a.sin(), 0.0]))
        })
        .collect();
    let w = DVector::from_vec(vec![1.0, 2.0, 20.0, 0.0, 0.0, 0.0]);
    let p = Problem::new(w, arms).unwrap();
    let e = solve(&p, Method::Equal);
    let f = nalgebra::Vector3::new(1.0, 2.0, 20.0) / 3.0;
    for k in 0..3 {
        let gp = p.arms()[k].grasp_point.as_ref().unwrap();
        let pk = nalgebra::Vector3::new(gp[0], gp[1], gp[2]);
        let want = -pk.cross(&f);
        let got = e.internal_wrench.column(k);
        assert!(got.rows(0, 3).norm() < 1e-12, "arm {k}: {got}");
        assert!((got.rows(3, 3) - want).norm() < 1e-12, "arm {k}: {got}");
    }
    let u = solve(&p, Method::Unconstrained);
    let shift = &u.wrenches - &e.wrenches; // columns sum to zero
    assert!((&u.internal_wrench - &e.internal_wrench - &shift).norm() < 1e-10);
    assert!(u.internal_wrench.column_sum().norm() < 1e-10);
}

#[test]
fn pure_moment_is_made_by_forces_perpendicular_to_the_grasp_points() {
    // Erhart-Hirche non-squeezing: for w = [0; n] the manipulating forces are tangential.
    let arms: Vec<Arm> = (0..3)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0 + 0.2;
            Arm::new(format!("a{k}"), DMatrix::identity(6, 6), DVector::zeros(6))
                .with_grasp_point(DVector::from_vec(vec![0.25 * a.cos(), 0.25 * a.sin(), 0.0]))
        })
        .collect();
    let w = DVector::from_vec(vec![0.0, 0.0, 0.0, 0.3, -0.2, 1.0]);
    let p = Problem::new(w, arms).unwrap();
    let d = solve(&p, Method::Unconstrained);
    let man = &d.wrenches - &d.internal_wrench;
    for k in 0..3 {
        let gp = p.arms()[k].grasp_point.as_ref().unwrap();
        let f = man.column(k).rows(0, 3).into_owned();
        assert!(f.dot(gp).abs() < 1e-12, "arm {k}: manipulating force {f} squeezes");
    }
    assert!(rel(&man.column_sum(), p.object_wrench()) < 1e-12);
}

#[test]
fn planar_pure_moment_uses_tangential_forces_in_the_x_z_plane() {
    // Planar convention: wrench [fx, fz, my], grasp points [x, z]; my = z fx - x fz.
    let arms: Vec<Arm> = (0..3)
        .map(|k| {
            let a = 2.0 * std::f64::consts::PI * k as f64 / 3.0 + 0.4;
            Arm::new(format!("a{k}"), DMatrix::identity(3, 3), DVector::zeros(3))
                .with_grasp_point(DVector::from_vec(vec![0.2 * a.cos(), 0.2 * a.sin()]))
        })
        .collect();
    let p = Problem::new(DVector::from_vec(vec![0.0, 0.0, 1.5]), arms).unwrap();
    let d = solve(&p, Method::Unconstrained);
    let man = &d.wrenches - &d.internal_wrench;
    let mut moment = 0.0;
    for k in 0..3 {
        let gp = p.arms()[k].grasp_point.as_ref().unwrap();
        let (fx, fz) = (man[(0, k)], man[(1, k)]);
        assert!((fx * gp[0] + fz * gp[1]).abs() < 1e-12, "arm {k} squeezes");
        // The force couple turns the same way as my (y-moment of a force at (x, z): z fx - x fz).
        assert!(gp[1] * fx - gp[0] * fz > 1e-3, "arm {k}: couple opposes the moment");
        moment += man[(2, k)]; // already at O
    }
    assert!((moment - 1.5).abs() < 1e-12, "{moment}");
}

#[test]
fn singular_jacobian_is_a_status_not_an_error() {
    let mut j = DMatrix::identity(6, 6);
    j[(5, 5)] = 1e-9; // cond = 1e9 > 1e6
    let arms = vec![
        Arm::new("good", DMatrix::identity(6, 6), DVector::zeros(6)),
        Arm::new("bad", j, DVector::zeros(6)),
    ];
    let p = Problem::new(DVector::from_element(6, 1.0), arms).unwrap();
    let d = solve(&p, Method::Unconstrained);
    assert_eq!(d.status, Status::Singular);
    assert_eq!(d.singular_arm.map(|s| s.0), Some(1));
    assert!(d.notes[0].contains("`bad`"));
    assert_eq!(d.wrenches.ncols(), 0);
    // Exactly rank deficient: A_k is not positive definite.
    let mut j = DMatrix::identity(6, 6);
    j[(2, 2)] = 0.0;
    let arms = vec![Arm::new("a0", j, DVector::zeros(6))];
    let p = Problem::new(DVector::from_element(6, 1.0), arms).unwrap();
    assert_eq!(solve(&p, Method::Unconstrained).status, Status::Singular);
    // A looser limit accepts the first case.
    let mut j = DMatrix::identity(6, 6);
    j[(5, 5)] = 1e-3;
    let p = Problem::new(DVector::from_element(6, 1.0), vec![Arm::new("a0", j, DVector::zeros(6))]).unwrap();
    assert_eq!(solve(&p, Method::Unconstrained).status, Status::Optimal);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 64, ..ProptestConfig::default() })]

    /// Random teams, any m in 1..=6, redundant arms: the closed form equals the dense KKT
    /// solve, and no null-space perturbation lowers the total power.
    #[test]
    fn closed_form_is_the_minimum(seed in 0u64..1_000_000, n_arms in 1usize..7, m in 1usize..7, extra in 0usize..3) {
        let p = random_problem(seed, n_arms, m, m + extra);
        let d = solve(&p, Method::Unconstrained);
        prop_assert_eq!(d.status, Status::Optimal);
        let oracle = kkt_oracle(&p);
        for (k, want) in oracle.iter().enumerate() {
            prop_assert!(rel(&d.wrench(k), want) < 1e-8);
        }
        let mut r = rng(seed ^ 0xabc);
        let delta = DVector::from_fn(m, |_, _| r.random_range(-1.0..1.0)) * 0.1;
        if n_arms >= 2 {
            let mut total = 0.0;
            for (k, arm) in p.arms().iter().enumerate() {
                let mut f = d.wrench(k);
                if k == 0 { f += &delta; }
                if k == 1 { f -= &delta; }
                let tau = &arm.bias + arm.jacobian.transpose() * f;
                total += tau.norm_squared();
            }
            prop_assert!(total >= d.total_power * (1.0 - 1e-12));
        }
    }
}
