//! Infeasible problems (caps, a cap below the bias power, torque limits) and the
//! feasibility oracle `cap_scale_socp` (its `s*` against hand-solved values and against the
//! `socp` method's verdict).

use approx::assert_relative_eq;
use coload::distributor::{Arm, Method, Problem, Reduced, Status, cap_scale_socp, socp};
use nalgebra::{DMatrix, DVector, U1, U3, U6};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::helpers::{e, finite, identical, random_arm, random_wrench, settings, solve, torque_scale_in_notes};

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
    let s = socp(&p, &r, &settings());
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
    let s = socp(&p, &r, &settings());
    assert_eq!(s.status, Status::Infeasible);
    assert!(s.f.is_empty());
    assert!(
        s.notes.iter().any(|n| n.contains("caps are infeasible by themselves")),
        "{:?}",
        s.notes
    );
    let (s_star, _) = cap_scale_socp(&r, &settings()).unwrap();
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
    let s = socp(&p, &r, &settings());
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
    let (s_star, f) = cap_scale_socp(&r, &settings()).unwrap();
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
    let s = socp(&p, &r, &settings());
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
        let (s_star, f) = cap_scale_socp(&r, &settings()).unwrap();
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
        let (s_star, f) = cap_scale_socp(&r, &settings()).unwrap();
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
    assert!(cap_scale_socp(&r, &settings()).is_none());
    let mut capped = arms;
    capped[0] = capped[0].clone().with_power_cap(1.0);
    capped[1] = capped[1].clone().with_power_cap(0.0);
    let p = Problem::new(w, capped).unwrap();
    let r = Reduced::<U3>::new(&p, 1e6).unwrap();
    let (s_star, f) = cap_scale_socp(&r, &settings()).unwrap();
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
    let (s_star, _) = cap_scale_socp(&r, &settings()).unwrap();
    // Caps P_k,max = s P_k,max(base): feasible iff s >= s*.
    for (s, feasible) in [(s_star * 1.01, true), (s_star * 0.99, false)] {
        let arms: Vec<Arm> = arms.iter().map(|a| a.clone().with_power_cap(s)).collect();
        let p = Problem::new(w.clone(), arms).unwrap();
        let r = Reduced::<U6>::new(&p, 1e6).unwrap();
        let sol = socp(&p, &r, &settings());
        assert_eq!(
            sol.status == Status::Optimal,
            feasible,
            "s = {s}, s* = {s_star}: {:?}",
            sol.notes
        );
        let (s2, _) = cap_scale_socp(&r, &settings()).unwrap();
        assert_relative_eq!(s2, s_star / s, max_relative = 1e-6);
    }
}
