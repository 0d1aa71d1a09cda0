//! Answers known exactly: the closed form when nothing binds, and hand-solved cases with a
//! binding torque limit or power cap (wrenches in N / N m, multipliers in the crate's
//! convention of THEORY.md case 2).

use approx::assert_relative_eq;
use coload::distributor::{Arm, Distribution, Method, Problem, Reduced, Status, socp};
use nalgebra::{DMatrix, DVector, U6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::helpers::{e, finite, identical, kkt, random_arm, random_wrench, settings, solve};

// ---------------------------------------------------------------------------------------
// Nothing binds: the closed form
// ---------------------------------------------------------------------------------------

fn slack_problem(seed: u64, n_arms: usize, m: usize, extra_joints: usize) -> (Problem, Distribution) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let arms: Vec<Arm> = (0..n_arms)
        .map(|k| random_arm(&mut rng, format!("a{k}"), m, m + extra_joints, seed.is_multiple_of(2)))
        .collect();
    let w = random_wrench(&mut rng, m);
    let p0 = Problem::new(w.clone(), arms.clone()).unwrap();
    let u = solve(&p0, Method::Unconstrained);
    let arms = arms
        .into_iter()
        .enumerate()
        .map(|(k, a)| {
            let lim = u.torques[k].map(|t| 2.0 * t.abs() + 0.5);
            a.with_power_cap(2.0 * u.powers[k] + 1.0).with_torque_limit(lim)
        })
        .collect();
    (Problem::new(w, arms).unwrap(), u)
}

#[test]
fn agrees_with_closed_form_when_nothing_binds() {
    for (seed, n_arms, m, extra) in [(1, 3, 6, 0), (2, 4, 6, 1), (3, 5, 3, 0), (4, 3, 3, 2), (5, 8, 6, 0)] {
        let (p, u) = slack_problem(seed, n_arms, m, extra);
        let d = solve(&p, Method::Socp);
        finite(&d);
        kkt(&p, &d, 1e-6);
        assert!(d.active_set.is_empty(), "{:?}", d.active_set_names);
        let scale = u.wrenches.norm();
        assert!(
            (&d.wrenches - &u.wrenches).norm() <= 1e-8 * scale,
            "seed {seed}: {}",
            (&d.wrenches - &u.wrenches).norm() / scale
        );
        assert_relative_eq!(d.total_power, u.total_power, max_relative = 1e-8);
        // nu = -2 M^-1 alpha, as in closed_form.rs.
        let nu_d = DVector::from_column_slice(&d.multipliers.equality);
        let nu_u = DVector::from_column_slice(&u.multipliers.equality);
        assert!((&nu_d - &nu_u).norm() <= 1e-7 * nu_u.norm(), "nu {nu_d} vs {nu_u}");
        assert!(
            d.multipliers.power_caps.iter().all(|l| *l < 1e-7),
            "{:?}",
            d.multipliers.power_caps
        );
        assert!(d.iterations > 0);
    }
}

#[test]
fn no_constraints_at_all_is_the_closed_form() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let arms: Vec<Arm> = (0..4)
        .map(|k| random_arm(&mut rng, format!("a{k}"), 6, 6, true))
        .collect();
    let p = Problem::new(random_wrench(&mut rng, 6), arms).unwrap();
    let d = solve(&p, Method::Socp);
    let u = solve(&p, Method::Unconstrained);
    kkt(&p, &d, 1e-6);
    assert!((&d.wrenches - &u.wrenches).norm() <= 1e-8 * u.wrenches.norm());
}

// ---------------------------------------------------------------------------------------
// Hand-solved cases
// ---------------------------------------------------------------------------------------

/// m = 1, three one-joint arms, J = 1, bias C = (0.2, 0, 0), w = 3. Unconstrained:
/// tau_k = 1 each. Limit arm 0 to |tau_0| <= 0.5: tau_0 = 0.5, F_0 = 0.3, the others share
/// 2.7: F_1 = F_2 = 1.35. Stationarity 2 tau_k + nu + mu_k = 0: nu = -2.7, mu_0 = 1.7.
#[test]
fn binding_torque_limit_m1_by_hand() {
    let arm = |k: usize, c: f64| {
        Arm::new(
            format!("a{k}"),
            DMatrix::from_element(1, 1, 1.0),
            DVector::from_element(1, c),
        )
    };
    for sign in [1.0, -1.0] {
        let arms = vec![
            arm(0, 0.2 * sign).with_torque_limit(DVector::from_element(1, 0.5)),
            arm(1, 0.0),
            arm(2, 0.0).with_torque_limit(DVector::from_element(1, 10.0)),
        ];
        let p = Problem::new(DVector::from_element(1, 3.0 * sign), arms).unwrap();
        let d = solve(&p, Method::Socp);
        kkt(&p, &d, 1e-7);
        let f = d.wrenches.row(0).into_owned();
        assert_relative_eq!(f[0], 0.3 * sign, epsilon = 1e-9);
        assert_relative_eq!(f[1], 1.35 * sign, epsilon = 1e-9);
        assert_relative_eq!(f[2], 1.35 * sign, epsilon = 1e-9);
        assert_relative_eq!(d.multipliers.equality[0], -2.7 * sign, epsilon = 1e-7);
        let mu = d.multipliers.torque_limits.as_ref().unwrap();
        assert_relative_eq!(mu[0][0], 1.7 * sign, epsilon = 1e-7);
        assert!(mu[2][0].abs() < 1e-8);
        let name = if sign > 0.0 { "a0:j1:upper" } else { "a0:j1:lower" };
        assert_eq!(d.active_set_names, vec![name.to_string()]);
    }
}

/// Diagonal Jacobians and weights decouple into m one-dimensional problems, each solved
/// by hand: axis i minimises sum_k a_ki F_ki^2 (a_ki = w_ki j_ki^2) with sum_k F_ki = w_i;
/// arm 0's joint 0 limit fixes F_00 = (lim - C_00) / j_00 and the rest share the remainder
/// in proportion to 1 / a_ki.
#[test]
fn binding_torque_limit_diagonal_m3_by_hand() {
    let m = 3;
    let jd = [[1.0, 2.0, 0.5], [1.5, 1.0, 1.0], [0.8, 1.2, 2.0]];
    let wd = [[1.0, 0.5, 2.0], [2.0, 1.0, 1.0], [1.0, 3.0, 0.7]];
    let w = DVector::from_vec(vec![4.0, -2.0, 1.0]);
    let c00 = 0.1;
    let arms: Vec<Arm> = (0..3)
        .map(|k| {
            let mut c = DVector::zeros(m);
            if k == 0 {
                c[0] = c00;
            }
            let arm = Arm::new(
                format!("a{k}"),
                DMatrix::from_diagonal(&DVector::from_row_slice(&jd[k])),
                c,
            )
            .with_weight(DVector::from_row_slice(&wd[k]));
            if k == 0 {
                arm.with_torque_limit(DVector::from_vec(vec![1.0, 100.0, 100.0]))
            } else {
                arm
            }
        })
        .collect();
    let p = Problem::new(w.clone(), arms).unwrap();
    let d = solve(&p, Method::Socp);
    kkt(&p, &d, 1e-7);
    for i in 0..m {
        let a: Vec<f64> = (0..3).map(|k| wd[k][i] * jd[k][i] * jd[k][i]).collect();
        let mut f = [0.0; 3];
        if i == 0 {
            // Unconstrained tau_00 would be 0.1 + 1 * F_00 with F_00 = 4 (1/1)/(1 + 1/4.5 + 1/0.64)
            // = 1.44 > 1: the limit binds.
            f[0] = (1.0 - c00) / jd[0][0];
            let rest = w[i] - f[0];
            let s: f64 = (1..3).map(|k| 1.0 / a[k]).sum();
            for k in 1..3 {
                f[k] = rest / a[k] / s;
            }
        } else {
            let s: f64 = a.iter().map(|x| 1.0 / x).sum();
            for k in 0..3 {
                f[k] = w[i] / a[k] / s;
            }
        }
        for k in 0..3 {
            assert_relative_eq!(d.wrenches[(i, k)], f[k], epsilon = 1e-8);
        }
    }
    assert_eq!(d.active_set_names, vec!["a0:j1:upper".to_string()]);
    assert!(d.multipliers.torque_limits.as_ref().unwrap()[0][0] > 0.0);
}

/// Three identical arms J = 2 I_6, w = 3 e_x: unconstrained F_k = e_x, P_k = 4. Cap arm 0 at
/// 1: |F_0| = 1/2 along e_x, the others carry 1.25 each. nu = -2 A F_1 = -10 e_x and
/// 2 (1 + lambda_0) A F_0 + nu = 0 gives lambda_0 = 1.5.
#[test]
fn binding_cap_identical_arms_by_hand() {
    let w = e(6, 0, 3.0);
    let mut arms = identical(3, 6, 2.0);
    arms[0] = arms[0].clone().with_power_cap(1.0);
    arms[1] = arms[1].clone().with_power_cap(100.0);
    let p = Problem::new(w, arms).unwrap();
    let d = solve(&p, Method::Socp);
    kkt(&p, &d, 1e-7);
    let expect = [0.5, 1.25, 1.25];
    for k in 0..3 {
        assert!(
            (d.wrench(k) - e(6, 0, expect[k])).norm() < 1e-8,
            "F_{k} = {}",
            d.wrench(k)
        );
    }
    assert_relative_eq!(d.powers[0], 1.0, epsilon = 1e-8);
    assert_relative_eq!(d.multipliers.power_caps[0], 1.5, epsilon = 1e-7);
    assert!(d.multipliers.power_caps[1].abs() < 1e-8);
    assert!((DVector::from_column_slice(&d.multipliers.equality) - e(6, 0, -10.0)).norm() < 1e-7);
    assert_eq!(d.active_set_names, vec!["a0:power".to_string()]);
}

/// For given multipliers the optimum has the closed form of THEORY.md case 2,
/// `f_i = A_i^-1 M(lambda)^-1 alpha / (1 + lambda_i)`, `nu = -2 M(lambda)^-1 alpha`: the
/// reported lambda (converted from Clarabel's SOC duals, then polished) must reproduce the
/// reported f and nu, and the binding caps must hold with equality. (The raw conversion
/// `lambda = z0 / (2 sqrt(cap))` is checked by a unit test in conic/solve.rs.)
#[test]
fn cap_multipliers_reproduce_the_closed_form_for_given_lambda() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let arms: Vec<Arm> = (0..4)
        .map(|k| random_arm(&mut rng, format!("a{k}"), 6, 6, true))
        .collect();
    let w = random_wrench(&mut rng, 6);
    let u = solve(&Problem::new(w.clone(), arms.clone()).unwrap(), Method::Unconstrained);
    for frac in [0.9, 0.6, 0.3] {
        let arms: Vec<Arm> = arms
            .iter()
            .enumerate()
            .map(|(k, a)| {
                if k < 2 {
                    a.clone().with_power_cap(frac * u.powers[k])
                } else {
                    a.clone()
                }
            })
            .collect();
        let p = Problem::new(w.clone(), arms).unwrap();
        let r = Reduced::<U6>::new(&p, 1e6).unwrap();
        let s = socp(&p, &r, &settings());
        assert_eq!(s.status, Status::Optimal, "{:?}", s.notes);
        let nu = s.equality_multiplier.unwrap();
        let z = r.m_of(&s.cap_multipliers).try_inverse().unwrap() * r.alpha;
        assert!((nu + z * 2.0).norm() <= 1e-10 * nu.norm(), "nu = -2 M(lambda)^-1 alpha");
        for k in 0..4 {
            let fk = r.a_inv[k] * z / (1.0 + s.cap_multipliers[k]);
            let err = (fk - s.f[k]).norm();
            assert!(err <= 1e-10 * fk.norm(), "frac {frac} arm {k}: {err}");
        }
        for k in 0..2 {
            assert!(s.cap_multipliers[k] > 1e-3, "cap {k} should bind at frac {frac}");
            assert_relative_eq!(r.load(k, &s.f[k]), r.cap[k].unwrap(), max_relative = 1e-12);
        }
        assert_eq!(&s.cap_multipliers[2..], &[0.0, 0.0]);
    }
}

/// An arm with cap 0 (and no bias) must carry nothing.
#[test]
fn zero_cap_forces_zero_load() {
    let w = e(3, 1, 3.0);
    let mut arms = identical(3, 3, 1.0);
    arms[0] = arms[0].clone().with_power_cap(0.0);
    let p = Problem::new(w, arms).unwrap();
    let d = solve(&p, Method::Socp);
    assert_eq!(d.status, Status::Optimal);
    finite(&d);
    assert!(d.wrench(0).norm() < 1e-9);
    assert!((d.wrench(1) - e(3, 1, 1.5)).norm() < 1e-8);
    assert!(d.notes.iter().any(|n| n.contains("cap 0")), "{:?}", d.notes);
}
