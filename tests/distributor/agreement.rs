//! The four exact methods agree: `unconstrained`, `paper`, `dual` and `socp` give the same
//! wrenches to 1e-8 relative where caps do not bind, and to solver tolerance where they do;
//! `balanced`'s `s*` is the same whichever capped method reports it.

use crate::common;

use coload::distributor::{Arm, Distribution, Method, Problem, Status};
use common::{solve, random_problem, rng};
use nalgebra::DVector;
use proptest::prelude::*;
use rand::RngExt;

/// Largest relative difference between the wrenches of two distributions.
fn wrench_gap(a: &Distribution, b: &Distribution) -> f64 {
    let scale = b.wrenches.norm().max(1.0);
    (&a.wrenches - &b.wrenches).norm() / scale
}

/// A problem with caps at the given fractions of the unconstrained per-arm powers.
fn with_caps(p: &Problem, fractions: &[f64]) -> Problem {
    let d = solve(p, Method::Unconstrained);
    let arms: Vec<Arm> = p
        .arms()
        .iter()
        .enumerate()
        .map(|(k, a)| a.clone().with_power_cap(fractions[k % fractions.len()] * d.powers[k]))
        .collect();
    Problem::new(p.object_wrench().clone(), arms).unwrap()
}

#[test]
fn slack_caps_all_methods_equal_the_closed_form() {
    for seed in 0..25 {
        let p = with_caps(&random_problem(seed, 3 + (seed as usize % 4), 6, 6), &[1.5, 2.0, 3.0]);
        let u = solve(&p, Method::Unconstrained);
        for m in [Method::Paper, Method::Dual, Method::Socp] {
            let d = solve(&p, m);
            assert_eq!(d.status, Status::Optimal, "seed {seed} {m}");
            let tol = if m == Method::Socp { 1e-6 } else { 1e-8 };
            assert!(wrench_gap(&d, &u) < tol, "seed {seed} {m}: {:.3e}", wrench_gap(&d, &u));
            assert!(d.active_set.is_empty(), "seed {seed} {m}: {:?}", d.active_set_names);
        }
    }
}

#[test]
fn binding_caps_paper_dual_and_socp_agree() {
    for seed in 0..25 {
        let n = 3 + (seed as usize % 4);
        let p = with_caps(&random_problem(1000 + seed, n, 6, 6), &[0.7, 1.3, 0.9, 2.0]);
        let dual = solve(&p, Method::Dual);
        if dual.status != Status::Optimal {
            assert_eq!(dual.status, Status::Infeasible, "seed {seed}");
            assert!(dual.cap_scale_needed.unwrap() > 1.0);
            for m in [Method::Paper, Method::Socp] {
                assert_eq!(solve(&p, m).status, Status::Infeasible, "seed {seed} {m}");
            }
            continue;
        }
        assert!(!dual.active_set.is_empty(), "seed {seed}: no cap binds");
        let paper = solve(&p, Method::Paper);
        let socp = solve(&p, Method::Socp);
        assert_eq!(paper.status, Status::Optimal, "seed {seed}");
        assert_eq!(socp.status, Status::Optimal, "seed {seed}");
        assert!(wrench_gap(&paper, &dual) < 1e-7, "seed {seed}: paper {:.3e}", wrench_gap(&paper, &dual));
        assert!(wrench_gap(&socp, &dual) < 1e-5, "seed {seed}: socp {:.3e}", wrench_gap(&socp, &dual));
        assert!((paper.total_power - dual.total_power).abs() < 1e-8 * dual.total_power);
        assert!((socp.total_power - dual.total_power).abs() < 1e-6 * dual.total_power);
        assert_eq!(paper.active_set, dual.active_set, "seed {seed}");
        // The capped optimum costs at least the unconstrained one and respects every cap.
        let u = solve(&p, Method::Unconstrained);
        assert!(dual.total_power >= u.total_power * (1.0 - 1e-12));
        for (k, pk) in dual.powers.iter().enumerate() {
            assert!(*pk <= p.arms()[k].power_cap.unwrap() * (1.0 + 1e-8), "seed {seed} arm {k}");
        }
    }
}

#[test]
fn cap_scale_is_the_same_for_every_method() {
    for seed in 0..10 {
        let p = with_caps(&random_problem(2000 + seed, 4, 6, 6), &[0.3, 0.5]);
        let s: Vec<f64> = [Method::Unconstrained, Method::Paper, Method::Dual, Method::Socp, Method::Balanced]
            .iter()
            .filter_map(|m| {
                let d = solve(&p, *m);
                // The library reports s* for capped methods; the CLI adds it for the others.
                d.cap_scale_needed
            })
            .collect();
        assert!(s.len() >= 4, "seed {seed}: {s:?}");
        for x in &s {
            assert!((x - s[0]).abs() < 1e-6 * s[0], "seed {seed}: {s:?}");
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    /// Random teams (N = 2..6, m in {3, 6}, some redundant arms), caps at random fractions of
    /// the unconstrained powers: dual and socp agree to solver tolerance, paper to 1e-7.
    #[test]
    fn random_capped_problems_agree(seed in 0u64..1_000_000, n in 2usize..7, planar in any::<bool>(), extra in 0usize..2) {
        let m = if planar { 3 } else { 6 };
        let base = random_problem(seed, n, m, m + extra);
        let mut r = rng(seed ^ 0x5eed);
        let fr: Vec<f64> = (0..n).map(|_| r.random_range(0.5..2.5)).collect();
        let p = with_caps(&base, &fr);
        let dual = solve(&p, Method::Dual);
        let socp = solve(&p, Method::Socp);
        prop_assert_eq!(dual.status, socp.status);
        if dual.status == Status::Optimal {
            prop_assert!(wrench_gap(&socp, &dual) < 1e-5, "socp gap {:.3e}", wrench_gap(&socp, &dual));
            let paper = solve(&p, Method::Paper);
            prop_assert_eq!(paper.status, Status::Optimal);
            prop_assert!(wrench_gap(&paper, &dual) < 1e-7, "paper gap {:.3e}", wrench_gap(&paper, &dual));
        } else {
            let a = dual.cap_scale_needed.unwrap();
            let b = socp.cap_scale_needed.unwrap();
            prop_assert!((a - b).abs() < 1e-6 * a);
        }
        let _ = DVector::<f64>::zeros(1);
    }
}
