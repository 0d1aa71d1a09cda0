//! Random problems (redundant arms with weights, every task dimension, larger teams, badly
//! scaled data, proptest): KKT to 1e-9 when optimal, and infeasible verdicts checked against
//! `s*` (caps) or by rescaling the torque limits by the reported `s_tau`.

use approx::assert_relative_eq;
use coload::distributor::{Arm, Method, Problem, Status};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::helpers::{
    Kkt, cap_scale_of, finite, kkt, random_arm, random_wrench, solve, torque_scale_in_notes, with_limits_scaled,
};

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
