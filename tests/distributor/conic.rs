//! Tests of the `socp` method (src/distributor/conic.rs) and of `cap_scale_socp`, against
//! independent oracles: the KKT conditions built from the raw problem data (A_k = J_k W_k
//! J_k^T computed here), the closed form, and hand-solved cases.

#![allow(clippy::needless_range_loop)]

use approx::assert_relative_eq;
use coload::distributor::{Arm, Distribution, Method, Problem, Reduced, Settings, Status, conic, distribute};
use nalgebra::{DMatrix, DVector, DefaultAllocator, DimName, U1, U2, U3, U4, U5, U6, allocator::Allocator};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

// ---------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------

fn settings() -> Settings {
    Settings::default()
}

fn solve(p: &Problem, method: Method) -> Distribution {
    distribute(p, method, &settings()).expect("valid settings")
}

/// Random arm with `n >= m` joints: a well-conditioned Jacobian, a bias, optional weights.
fn random_arm(rng: &mut ChaCha8Rng, name: String, m: usize, n: usize, weighted: bool) -> Arm {
    let mut j = DMatrix::<f64>::from_fn(m, n, |_, _| rng.random_range(-0.5..0.5));
    let scale = rng.random_range(0.5..2.0);
    for i in 0..m {
        j[(i, i)] += 1.5;
    }
    j *= scale;
    let c = DVector::<f64>::from_fn(n, |_, _| rng.random_range(-1.0..1.0));
    let mut arm = Arm::new(name, j, c);
    if weighted {
        arm = arm.with_weight(DVector::from_fn(n, |_, _| rng.random_range(0.5..2.0)));
    }
    arm
}

fn random_wrench(rng: &mut ChaCha8Rng, m: usize) -> DVector<f64> {
    DVector::from_fn(m, |_, _| rng.random_range(-3.0..3.0))
}

/// What `kkt` measured.
struct Kkt {
    total_power: f64,
}

/// Check the KKT conditions of
/// `min sum tau_k^T W_k tau_k` s.t. `sum F_k = w`, `tau_k^T W_k tau_k <= P_k,max`,
/// `|tau_k,j| <= limit_k,j`, with `tau_k = C_k + J_k^T F_k`, from the raw problem data only.
///
/// Stationarity in the crate's convention, `2 (1 + lambda_k) A_k f_k + nu + J_k mu_k = 0`,
/// is written in joint space: `A_k f_k = J_k W_k tau_k` (as `f_k = F_k + A_k^-1 J_k W_k C_k`),
/// so the check needs neither `o_k` nor `f_k`.
fn kkt(p: &Problem, d: &Distribution, tol: f64) -> Kkt {
    assert_eq!(d.status, Status::Optimal, "notes: {:?}", d.notes);
    let m = p.m();
    let n_arms = p.n_arms();
    assert_eq!(d.wrenches.ncols(), n_arms);
    let nu = DVector::from_column_slice(&d.multipliers.equality);
    assert_eq!(nu.len(), m);
    let lambda = &d.multipliers.power_caps;
    let mu = d
        .multipliers
        .torque_limits
        .as_ref()
        .expect("socp reports torque multipliers");
    // Primal feasibility: (22).
    let sum: DVector<f64> = d.wrenches.column_sum();
    let w = p.object_wrench();
    assert!(
        (&sum - w).norm() <= 1e-7 * (1.0 + w.norm() + d.wrenches.norm()),
        "sum F = {sum}, w_obj = {w}"
    );
    let mut total_power = 0.0;
    let mut taus = Vec::new();
    for (k, arm) in p.arms().iter().enumerate() {
        let f = d.wrench(k);
        let tau = &arm.bias + arm.jacobian.transpose() * &f;
        assert!((&tau - &d.torques[k]).norm() <= 1e-9 * (1.0 + tau.norm()));
        let power = arm.power(tau.as_slice());
        total_power += power;
        taus.push(tau);
    }
    let scale = total_power.max(1e-12);
    let mut stat_scale = nu.norm();
    let mut residuals = Vec::new();
    for (k, arm) in p.arms().iter().enumerate() {
        let tau = &taus[k];
        let power = arm.power(tau.as_slice());
        let lam = lambda[k];
        assert!(lam >= 0.0 && lam.is_finite(), "lambda_{k} = {lam}");
        match arm.power_cap {
            Some(cap) => {
                assert!(
                    power <= cap * (1.0 + tol) + tol * scale,
                    "arm {k}: P = {power} > cap {cap}"
                );
                // Complementary slackness, in units of the total power.
                assert!(
                    lam * (cap - power).abs() <= tol * scale,
                    "arm {k}: lambda {lam}, slack {}",
                    cap - power
                );
            }
            None => assert!(lam == 0.0, "uncapped arm {k} has lambda {lam}"),
        }
        let mu_k = DVector::from_column_slice(&mu[k]);
        assert_eq!(mu_k.len(), arm.joints());
        match &arm.torque_limit {
            Some(lim) => {
                for j in 0..arm.joints() {
                    let (t, l, u) = (tau[j], lim[j], mu_k[j]);
                    assert!(
                        t.abs() <= l * (1.0 + tol) + 1e-12,
                        "arm {k} joint {j}: |tau| = {} > {l}",
                        t.abs()
                    );
                    // Sign: + upper bound, - lower bound (mu tau >= 0 up to tolerance).
                    assert!(u * t >= -tol * scale, "arm {k} joint {j}: mu {u} tau {t}");
                    assert!(
                        u.abs() * (l - t.abs()) <= tol * scale,
                        "arm {k} joint {j}: mu {u}, slack {}",
                        l - t.abs()
                    );
                }
            }
            None => assert!(mu_k.iter().all(|x| *x == 0.0)),
        }
        // Stationarity: 2 (1 + lambda) J W tau + nu + J mu = 0.
        let wt = DVector::from_fn(arm.joints(), |j, _| arm.weight_of(j) * tau[j]);
        let a = &arm.jacobian * wt * (2.0 * (1.0 + lam));
        let b = &arm.jacobian * &mu_k;
        stat_scale = stat_scale.max(a.norm()).max(b.norm());
        residuals.push(a + &nu + b);
    }
    for (k, res) in residuals.iter().enumerate() {
        assert!(
            res.norm() <= tol * stat_scale.max(1e-12),
            "arm {k}: stationarity residual {} (scale {stat_scale})",
            res.norm()
        );
    }
    Kkt { total_power }
}

fn finite(d: &Distribution) {
    assert!(d.wrenches.iter().all(|x| x.is_finite()));
    assert!(d.torques.iter().all(|t| t.iter().all(|x| x.is_finite())));
    assert!(d.powers.iter().all(|x| x.is_finite()));
    assert!(d.multipliers.equality.iter().all(|x| x.is_finite()));
    assert!(d.multipliers.power_caps.iter().all(|x| x.is_finite()));
    if let Some(t) = &d.multipliers.torque_limits {
        assert!(t.iter().flatten().all(|x| x.is_finite()));
    }
}

/// Identical-arm team: `N` arms with `J = c I_m`, zero bias.
fn identical(n_arms: usize, m: usize, c: f64) -> Vec<Arm> {
    (0..n_arms)
        .map(|k| Arm::new(format!("a{k}"), DMatrix::identity(m, m) * c, DVector::zeros(m)))
        .collect()
}

fn e(m: usize, i: usize, v: f64) -> DVector<f64> {
    let mut x = DVector::zeros(m);
    x[i] = v;
    x
}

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
        let name = if sign > 0.0 { "a0:j0:upper" } else { "a0:j0:lower" };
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
    assert_eq!(d.active_set_names, vec!["a0:j0:upper".to_string()]);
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
/// `lambda = z0 / (2 sqrt(cap))` is checked by a unit test in conic.rs.)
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
        let s = conic::socp(&p, &r, &settings());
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

// ---------------------------------------------------------------------------------------
// Infeasible problems
// ---------------------------------------------------------------------------------------

/// Identical arms J = I_3, w = 3 e_x: the reachable set at cap P is the ball of radius
/// 3 sqrt(P), so P = 0.81 is infeasible (s* = 1 / 0.81).
#[test]
fn infeasible_caps() {
    let w = e(3, 0, 3.0);
    let arms: Vec<Arm> = identical(3, 3, 1.0)
        .into_iter()
        .map(|a| a.with_power_cap(0.81))
        .collect();
    let p = Problem::new(w.clone(), arms.clone()).unwrap();
    let r = Reduced::<U3>::new(&p, 1e6).unwrap();
    let s = conic::socp(&p, &r, &settings());
    assert_eq!(s.status, Status::Infeasible);
    assert!(
        s.f.is_empty(),
        "caps-infeasible: the dispatcher fills in the balanced distribution"
    );
    assert!(
        s.notes.iter().any(|n| n.contains("caps are infeasible")),
        "{:?}",
        s.notes
    );
    // With torque limits too, the second solve attributes it to the caps.
    let arms: Vec<Arm> = arms
        .into_iter()
        .map(|a| a.with_torque_limit(DVector::from_element(3, 5.0)))
        .collect();
    let p = Problem::new(w, arms).unwrap();
    let r = Reduced::<U3>::new(&p, 1e6).unwrap();
    let s = conic::socp(&p, &r, &settings());
    assert_eq!(s.status, Status::Infeasible);
    assert!(s.f.is_empty());
    assert!(
        s.notes.iter().any(|n| n.contains("caps are infeasible by themselves")),
        "{:?}",
        s.notes
    );
    let (s_star, _) = conic::cap_scale_socp(&r, &settings()).unwrap();
    assert_relative_eq!(s_star, 1.0 / 0.81, max_relative = 1e-7);
}

/// A redundant arm whose bias lies where no grasp wrench reaches (J = [1 0], C = [0 1]:
/// r = 1) with P_max = 0.5 < r: infeasible without a solve.
#[test]
fn cap_below_residual_is_infeasible() {
    let arms = vec![
        Arm::new(
            "a0",
            DMatrix::from_row_slice(1, 2, &[1.0, 0.0]),
            DVector::from_vec(vec![0.0, 1.0]),
        )
        .with_power_cap(0.5),
        Arm::new("a1", DMatrix::from_element(1, 1, 1.0), DVector::zeros(1)),
    ];
    let p = Problem::new(DVector::from_element(1, 1.0), arms).unwrap();
    let r = Reduced::<U1>::new(&p, 1e6).unwrap();
    assert_relative_eq!(r.residual[0], 1.0, epsilon = 1e-12);
    let s = conic::socp(&p, &r, &settings());
    assert_eq!(s.status, Status::Infeasible);
    assert!(s.f.is_empty());
    assert_eq!(s.iterations, 0);
    assert!(
        s.notes.iter().any(|n| n.contains("below the bias power")),
        "{:?}",
        s.notes
    );
    // Arm 0's power is at least r_0 = 1, so its ratio is at least r_0 / P_0,max = 2; the
    // uncapped arm 1 carries everything (f_0 = 0), so s* = 2 exactly.
    let (s_star, f) = conic::cap_scale_socp(&r, &settings()).unwrap();
    assert_relative_eq!(s_star, 2.0, max_relative = 1e-7);
    assert!(f[0][0].abs() < 1e-6 && (f[1][0] - 1.0).abs() < 1e-6);
}

/// m = 1, three arms J = 1 limited to |tau| <= 0.5 cannot carry w = 3: the limits would have
/// to double. Without caps the dispatcher does not substitute anything, so socp returns the
/// min-max-torque distribution (each arm at tau = 1, twice its limit).
#[test]
fn infeasible_torque_limits() {
    let arms: Vec<Arm> = (0..3)
        .map(|k| {
            Arm::new(format!("a{k}"), DMatrix::from_element(1, 1, 1.0), DVector::zeros(1))
                .with_torque_limit(DVector::from_element(1, 0.5))
        })
        .collect();
    let p = Problem::new(DVector::from_element(1, 3.0), arms.clone()).unwrap();
    let d = solve(&p, Method::Socp);
    assert_eq!(d.status, Status::Infeasible, "{:?}", d.notes);
    finite(&d);
    assert_eq!(d.wrenches.ncols(), 3, "{:?}", d.notes);
    for k in 0..3 {
        assert_relative_eq!(d.torque_utilisation[k].unwrap(), 2.0, max_relative = 1e-7);
    }
    assert_relative_eq!(torque_scale_in_notes(&d.notes).unwrap(), 2.0, max_relative = 1e-6);

    // Ample caps: the caps alone are feasible, the torque limits are not.
    let capped: Vec<Arm> = arms.into_iter().map(|a| a.with_power_cap(100.0)).collect();
    let p = Problem::new(DVector::from_element(1, 3.0), capped).unwrap();
    let r = Reduced::<U1>::new(&p, 1e6).unwrap();
    let s = conic::socp(&p, &r, &settings());
    assert_eq!(s.status, Status::Infeasible);
    assert_eq!(
        s.f.len(),
        3,
        "torque-caused infeasibility returns the min-max torque distribution"
    );
    assert!(
        s.notes.iter().any(|n| n.contains("caps alone are feasible")),
        "{:?}",
        s.notes
    );
    for f in &s.f {
        assert_relative_eq!(f[0], 1.0, max_relative = 1e-6);
    }
}

// ---------------------------------------------------------------------------------------
// Random problems: redundant arms with weights, m = 3, proptest
// ---------------------------------------------------------------------------------------

/// Caps at `cap_frac` of the unconstrained powers on some arms and torque limits at
/// `lim_frac` of the unconstrained |tau| on some joints.
fn constrained_problem(
    seed: u64,
    n_arms: usize,
    m: usize,
    extra: usize,
    cap_frac: (f64, f64),
    lim_frac: (f64, f64),
) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let arms: Vec<Arm> = (0..n_arms)
        .map(|k| random_arm(&mut rng, format!("a{k}"), m, m + extra, true))
        .collect();
    let w = random_wrench(&mut rng, m);
    let u = solve(&Problem::new(w.clone(), arms.clone()).unwrap(), Method::Unconstrained);
    let arms = arms
        .into_iter()
        .enumerate()
        .map(|(k, mut a)| {
            if rng.random_range(0.0..1.0) < 0.6 {
                a = a.with_power_cap(u.powers[k] * rng.random_range(cap_frac.0..cap_frac.1));
            }
            if rng.random_range(0.0..1.0) < 0.5 {
                let lim = u.torques[k].map(|t| (t.abs() * rng.random_range(lim_frac.0..lim_frac.1)).max(1e-3));
                a = a.with_torque_limit(lim);
            }
            a
        })
        .collect();
    Problem::new(w, arms).unwrap()
}

/// Solve with `socp` and verify the answer: KKT when optimal; when infeasible, either
/// `s* > 1` from the independent SOCP (caps), or the reported torque-limit scale `s_tau`
/// brackets feasibility (limits x 1.001 s_tau feasible, x 0.999 s_tau not). Returns the KKT
/// measurements of an optimal answer.
fn check(p: &Problem) -> Option<Kkt> {
    let d = solve(p, Method::Socp);
    finite(&d);
    match d.status {
        Status::Optimal => {
            assert!(!d.notes.iter().any(|n| n.contains("not polished")), "{:?}", d.notes);
            Some(kkt(p, &d, 1e-9))
        }
        Status::Infeasible => {
            match torque_scale_in_notes(&d.notes) {
                Some(s_tau) => {
                    assert!(s_tau > 1.0);
                    if p.has_caps() {
                        assert!(cap_scale_of(p).unwrap() <= 1.0 + 1e-7);
                    }
                    let up = with_limits_scaled(p, s_tau * 1.001);
                    let du = solve(&up, Method::Socp);
                    assert_eq!(du.status, Status::Optimal, "{:?}", du.notes);
                    kkt(&up, &du, 1e-9);
                    let down = solve(&with_limits_scaled(p, s_tau * 0.999), Method::Socp);
                    assert_eq!(down.status, Status::Infeasible);
                }
                None => {
                    let s_star = cap_scale_of(p).unwrap();
                    assert!(s_star > 1.0 - 1e-7, "s* = {s_star}, notes {:?}", d.notes);
                    assert!(
                        d.notes.iter().any(|n| n.contains("caps are infeasible")),
                        "{:?}",
                        d.notes
                    );
                    // The dispatcher's substitute: the balanced distribution, with s*.
                    assert_eq!(d.wrenches.ncols(), p.n_arms());
                    assert_relative_eq!(d.cap_scale_needed.unwrap(), s_star, max_relative = 1e-6);
                }
            }
            None
        }
        s => panic!("status {s}: {:?}", d.notes),
    }
}

#[test]
fn redundant_weighted_arms_n7_m6() {
    let mut optimal = 0;
    for seed in 0..12 {
        let p = constrained_problem(100 + seed, 4, 6, 1, (0.6, 1.2), (0.8, 1.5));
        assert!(p.arms().iter().all(|a| a.joints() == 7));
        if let Some(k) = check(&p) {
            optimal += 1;
            // The optimum costs at least the unconstrained power.
            let mut bare = p.clone();
            bare = Problem::new(
                bare.object_wrench().clone(),
                bare.arms()
                    .iter()
                    .map(|a| Arm {
                        power_cap: None,
                        torque_limit: None,
                        ..a.clone()
                    })
                    .collect(),
            )
            .unwrap();
            let u = solve(&bare, Method::Unconstrained);
            assert!(k.total_power >= u.total_power * (1.0 - 1e-9));
        }
    }
    assert!(optimal >= 4, "only {optimal} of 12 feasible");
}

#[test]
fn planar_m3() {
    let mut optimal = 0;
    for seed in 0..12 {
        let p = constrained_problem(
            200 + seed,
            3 + (seed as usize % 3),
            3,
            seed as usize % 2,
            (0.5, 1.2),
            (0.8, 1.5),
        );
        optimal += check(&p).is_some() as usize;
    }
    assert!(optimal >= 4, "only {optimal} of 12 feasible");
}

#[test]
fn every_task_dimension() {
    for m in 1..=6 {
        let mut optimal = 0;
        for seed in 0..6 {
            let p = constrained_problem(
                300 + 10 * m as u64 + seed,
                3 + seed as usize % 2,
                m,
                seed as usize % 2,
                (0.6, 1.2),
                (0.8, 1.5),
            );
            optimal += check(&p).is_some() as usize;
        }
        assert!(optimal >= 2, "m = {m}: only {optimal} of 6 feasible");
    }
}

/// Larger teams (N = 16, 32) with caps and limits: still KKT to 1e-9.
#[test]
fn larger_teams() {
    for (seed, n_arms) in [(400, 16), (401, 32)] {
        let p = constrained_problem(seed, n_arms, 6, 1, (0.8, 1.3), (0.95, 1.5));
        let d = solve(&p, Method::Socp);
        finite(&d);
        if d.status == Status::Optimal {
            kkt(&p, &d, 1e-9);
        } else {
            check(&p);
        }
    }
}

/// Identity Jacobians of very different scales and a large object wrench: the scaling by
/// sqrt(P_min) keeps the relative accuracy.
#[test]
fn badly_scaled_data() {
    for (c, wscale) in [(1e-3, 1e4), (1e3, 1e-3), (1.0, 1e6)] {
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let arms: Vec<Arm> = (0..4)
            .map(|k| random_arm(&mut rng, format!("a{k}"), 6, 6, false))
            .collect();
        let arms: Vec<Arm> = arms
            .into_iter()
            .map(|a| Arm {
                jacobian: a.jacobian * c,
                ..a
            })
            .collect();
        let w = random_wrench(&mut rng, 6) * wscale;
        let u = solve(&Problem::new(w.clone(), arms.clone()).unwrap(), Method::Unconstrained);
        let arms: Vec<Arm> = arms
            .into_iter()
            .enumerate()
            .map(|(k, a)| {
                if k % 2 == 0 {
                    a.with_power_cap(0.7 * u.powers[k])
                } else {
                    a
                }
            })
            .collect();
        let p = Problem::new(w, arms).unwrap();
        let d = solve(&p, Method::Socp);
        kkt(&p, &d, 1e-6);
    }
}

/// The torque-limit scale `s_tau` reported by a torque-caused infeasibility note.
fn torque_scale_in_notes<S: AsRef<str>>(notes: &[S]) -> Option<f64> {
    let n = notes
        .iter()
        .map(AsRef::as_ref)
        .find(|n: &&str| n.contains("would have to be scaled by"))?;
    let rest = n.split("scaled by ").nth(1)?;
    rest.split([' ', ',']).next()?.parse().ok()
}

fn with_limits_scaled(p: &Problem, s: f64) -> Problem {
    let arms = p
        .arms()
        .iter()
        .map(|a| Arm {
            torque_limit: a.torque_limit.as_ref().map(|l| l * s),
            ..a.clone()
        })
        .collect();
    Problem::new(p.object_wrench().clone(), arms).unwrap()
}

fn cap_scale_of(p: &Problem) -> Option<f64> {
    let st = settings();
    match p.m() {
        1 => conic::cap_scale_socp(&Reduced::<U1>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        2 => conic::cap_scale_socp(&Reduced::<U2>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        3 => conic::cap_scale_socp(&Reduced::<U3>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        4 => conic::cap_scale_socp(&Reduced::<U4>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        5 => conic::cap_scale_socp(&Reduced::<U5>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        6 => conic::cap_scale_socp(&Reduced::<U6>::new(p, 1e6).unwrap(), &st).map(|x| x.0),
        _ => unreachable!(),
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, failure_persistence: None, .. ProptestConfig::default() })]

    /// Random teams (N = 3..6, m = 3 or 6, n_k = m or m + 1, weights), caps at random
    /// fractions of the unconstrained powers, torque limits at random fractions of the
    /// unconstrained torques. Optimal answers must satisfy KKT; infeasible verdicts are
    /// checked against `s*` (caps) or by rescaling the limits by the reported `s_tau`.
    #[test]
    fn random_problems(
        seed in any::<u64>(),
        n_arms in 3usize..7,
        planar in any::<bool>(),
        extra in 0usize..2,
        lo in 0.2f64..1.0,
    ) {
        let m = if planar { 3 } else { 6 };
        let p = constrained_problem(seed, n_arms, m, extra, (lo, lo + 0.8), (0.7, 1.5));
        check(&p);
    }
}

// ---------------------------------------------------------------------------------------
// cap_scale_socp
// ---------------------------------------------------------------------------------------

/// Identical arms J = c I_6, caps P: by symmetry f_k = alpha / N, so
/// s* = c^2 |alpha|^2 / (N^2 P).
#[test]
fn cap_scale_identical_arms() {
    let w = DVector::from_vec(vec![1.0, -2.0, 0.5, 0.3, 0.0, 0.2]);
    for (n_arms, c, cap) in [(3, 1.0, 1.0), (4, 2.0, 0.3), (5, 0.5, 10.0)] {
        let arms: Vec<Arm> = identical(n_arms, 6, c)
            .into_iter()
            .map(|a| a.with_power_cap(cap))
            .collect();
        let p = Problem::new(w.clone(), arms).unwrap();
        let r = Reduced::<U6>::new(&p, 1e6).unwrap();
        let (s_star, f) = conic::cap_scale_socp(&r, &settings()).unwrap();
        let n = n_arms as f64;
        assert_relative_eq!(s_star, c * c * w.norm_squared() / (n * n * cap), max_relative = 1e-7);
        for fk in &f {
            assert!((DVector::from_column_slice(fk.as_slice()) - &w / n).norm() < 1e-6 * w.norm());
        }
    }
}

/// Arms J_k = c_k I_m with caps P_k: the ball radii are sqrt(t P_k) / c_k, all aligned with
/// alpha, so s* = |alpha|^2 / (sum_k sqrt(P_k) / c_k)^2 and f_k = alpha (sqrt(P_k)/c_k) / sum.
/// Scaling every Jacobian by a scales s* by a^2.
#[test]
fn cap_scale_scaled_arms() {
    let w = DVector::from_vec(vec![0.5, 2.0, -1.0]);
    let c = [1.0, 2.0, 0.5, 1.5];
    let caps = [1.0, 4.0, 0.25, 2.0];
    for a in [1.0, 3.0] {
        let arms: Vec<Arm> = (0..4)
            .map(|k| {
                Arm::new(format!("a{k}"), DMatrix::identity(3, 3) * (a * c[k]), DVector::zeros(3))
                    .with_power_cap(caps[k])
            })
            .collect();
        let p = Problem::new(w.clone(), arms).unwrap();
        let r = Reduced::<U3>::new(&p, 1e6).unwrap();
        let (s_star, f) = conic::cap_scale_socp(&r, &settings()).unwrap();
        let radii: Vec<f64> = (0..4).map(|k| caps[k].sqrt() / (a * c[k])).collect();
        let sum: f64 = radii.iter().sum();
        assert_relative_eq!(s_star, w.norm_squared() / (sum * sum), max_relative = 1e-7);
        for k in 0..4 {
            let expect = &w * (radii[k] / sum);
            assert!(
                (DVector::from_column_slice(f[k].as_slice()) - expect).norm() < 1e-6 * w.norm(),
                "arm {k}"
            );
        }
    }
}

#[test]
fn cap_scale_none_without_caps_and_zero_with_an_uncapped_arm() {
    let w = e(3, 2, 1.0);
    let arms = identical(3, 3, 1.0);
    let p = Problem::new(w.clone(), arms.clone()).unwrap();
    let r = Reduced::<U3>::new(&p, 1e6).unwrap();
    assert!(conic::cap_scale_socp(&r, &settings()).is_none());
    let mut capped = arms;
    capped[0] = capped[0].clone().with_power_cap(1.0);
    capped[1] = capped[1].clone().with_power_cap(0.0);
    let p = Problem::new(w, capped).unwrap();
    let r = Reduced::<U3>::new(&p, 1e6).unwrap();
    let (s_star, f) = conic::cap_scale_socp(&r, &settings()).unwrap();
    assert!(s_star.abs() < 1e-8, "s* = {s_star}");
    assert!(f[1].norm() < 1e-9);
}

/// s* from the SOCP agrees with the socp method's feasibility verdict around s* = 1.
#[test]
fn cap_scale_brackets_feasibility() {
    let mut rng = ChaCha8Rng::seed_from_u64(31);
    let arms: Vec<Arm> = (0..5)
        .map(|k| random_arm(&mut rng, format!("a{k}"), 6, 7, true))
        .collect();
    let w = random_wrench(&mut rng, 6);
    let base: Vec<Arm> = arms.iter().map(|a| a.clone().with_power_cap(1.0)).collect();
    let p = Problem::new(w.clone(), base).unwrap();
    let r = Reduced::<U6>::new(&p, 1e6).unwrap();
    let (s_star, _) = conic::cap_scale_socp(&r, &settings()).unwrap();
    // Caps P_k,max = s P_k,max(base): feasible iff s >= s*.
    for (s, feasible) in [(s_star * 1.01, true), (s_star * 0.99, false)] {
        let arms: Vec<Arm> = arms.iter().map(|a| a.clone().with_power_cap(s)).collect();
        let p = Problem::new(w.clone(), arms).unwrap();
        let r = Reduced::<U6>::new(&p, 1e6).unwrap();
        let sol = conic::socp(&p, &r, &settings());
        assert_eq!(
            sol.status == Status::Optimal,
            feasible,
            "s = {s}, s* = {s_star}: {:?}",
            sol.notes
        );
        let (s2, _) = conic::cap_scale_socp(&r, &settings()).unwrap();
        assert_relative_eq!(s2, s_star / s, max_relative = 1e-6);
    }
}

// ---------------------------------------------------------------------------------------
// Agreement with the other capped methods (dual.rs, balanced.rs), at solver tolerance
// ---------------------------------------------------------------------------------------

/// Caps only (the problem `dual` solves): same wrenches, multipliers and power.
#[test]
fn agrees_with_dual_on_caps_only() {
    let mut compared = 0;
    for seed in 0..16u64 {
        let m = if seed % 2 == 0 { 6 } else { 3 };
        let mut rng = ChaCha8Rng::seed_from_u64(500 + seed);
        let arms: Vec<Arm> = (0..3 + seed as usize % 4)
            .map(|k| random_arm(&mut rng, format!("a{k}"), m, m + (seed as usize / 2) % 2, true))
            .collect();
        let w = random_wrench(&mut rng, m);
        let u = solve(&Problem::new(w.clone(), arms.clone()).unwrap(), Method::Unconstrained);
        let arms: Vec<Arm> = arms
            .into_iter()
            .enumerate()
            .map(|(k, a)| {
                if rng.random_range(0.0..1.0) < 0.7 {
                    a.with_power_cap(u.powers[k] * rng.random_range(0.5..1.3))
                } else {
                    a
                }
            })
            .collect();
        let p = Problem::new(w, arms).unwrap();
        let s = solve(&p, Method::Socp);
        let d = solve(&p, Method::Dual);
        assert_eq!(
            s.status, d.status,
            "seed {seed}: socp {:?} / dual {:?}",
            s.notes, d.notes
        );
        if s.status != Status::Optimal {
            assert_relative_eq!(
                s.cap_scale_needed.unwrap(),
                d.cap_scale_needed.unwrap(),
                max_relative = 1e-6
            );
            continue;
        }
        compared += 1;
        let scale = s.wrenches.norm();
        assert!(
            (&s.wrenches - &d.wrenches).norm() <= 1e-8 * scale,
            "seed {seed}: {:e}",
            (&s.wrenches - &d.wrenches).norm() / scale
        );
        assert_relative_eq!(s.total_power, d.total_power, max_relative = 1e-10);
        for k in 0..p.n_arms() {
            let (a, b) = (s.multipliers.power_caps[k], d.multipliers.power_caps[k]);
            assert!(
                (a - b).abs() <= 1e-7 * (1.0 + a.abs()),
                "seed {seed} arm {k}: lambda {a} vs {b}"
            );
        }
        let nu_s = DVector::from_column_slice(&s.multipliers.equality);
        let nu_d = DVector::from_column_slice(&d.multipliers.equality);
        assert!(
            (&nu_s - &nu_d).norm() <= 1e-7 * nu_s.norm(),
            "seed {seed}: nu {nu_s} vs {nu_d}"
        );
    }
    assert!(compared >= 6, "only {compared} feasible");
}

/// The wrenches `F_k = f_k - o_k` of `cap_scale_socp`'s minimiser.
fn scale_wrenches<D: DimName>(p: &Problem) -> Vec<DVector<f64>>
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let r = Reduced::<D>::new(p, 1e6).unwrap();
    let (_, f) = conic::cap_scale_socp(&r, &settings()).unwrap();
    f.iter()
        .zip(&r.offset)
        .map(|(f, o)| DVector::from_column_slice((f - o).as_slice()))
        .collect()
}

/// `cap_scale_socp` against `balanced` (its `s*`; and its distribution where the minimiser
/// is unique: every arm capped, no residuals, regime (a) of balanced.rs).
#[test]
fn cap_scale_agrees_with_balanced() {
    for seed in 0..12u64 {
        let m = if seed % 2 == 0 { 6 } else { 3 };
        let mut rng = ChaCha8Rng::seed_from_u64(600 + seed);
        let redundant = seed % 3 == 0;
        let all_capped = seed % 4 != 3;
        let arms: Vec<Arm> = (0..3 + seed as usize % 3)
            .map(|k| {
                let a = random_arm(&mut rng, format!("a{k}"), m, m + usize::from(redundant), true);
                if all_capped || k > 0 {
                    a.with_power_cap(rng.random_range(0.5..5.0))
                } else {
                    a
                }
            })
            .collect();
        let p = Problem::new(random_wrench(&mut rng, m), arms).unwrap();
        let s_star = cap_scale_of(&p).unwrap();
        let b = solve(&p, Method::Balanced);
        assert_eq!(b.status, Status::Optimal, "{:?}", b.notes);
        assert_relative_eq!(
            b.cap_scale_needed.unwrap(),
            s_star,
            max_relative = 1e-7,
            epsilon = 1e-12
        );
        if all_capped && !redundant {
            // Unique minimiser: every arm at ratio s*, same wrenches.
            let wrenches = match m {
                6 => scale_wrenches::<U6>(&p),
                _ => scale_wrenches::<U3>(&p),
            };
            for k in 0..p.n_arms() {
                let ratio = b.powers[k] / p.arms()[k].power_cap.unwrap();
                assert_relative_eq!(ratio, s_star, max_relative = 1e-6);
                let diff = (&wrenches[k] - b.wrench(k)).norm();
                // cap_scale_socp's f is not polished: ~sqrt(tolerance) accurate (conic.rs).
                assert!(diff <= 3e-5 * b.wrenches.norm(), "seed {seed} arm {k}: {diff:e}");
            }
        }
    }
}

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
                        .with_power_cap(1e-19)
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
            assert_eq!(d.active_set_names, vec!["a0:j0:upper".to_string()]);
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
