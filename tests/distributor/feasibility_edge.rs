//! The feasibility decision at `s*` near 1 (issue 9, section 4): every capped method calls a
//! problem infeasible exactly when `s* > 1 + tolerance`, and when it says `optimal` the caps
//! hold to the tolerance. Problems with a known `s*`: a random team (n_k = m, so `r_k = 0`
//! and `s*` scales as 1 / cap) whose caps are all scaled by `s*_0 / target`, `s*_0` from the
//! dense balanced solve (the oracle).

use crate::common;

use coload::distributor::{Method, Problem, Reduced, Settings, Status, balanced, distribute};
use nalgebra::U6;

/// A random capped team with `s* = target` (to the oracle's accuracy, ~1e-15 relative).
fn with_s_star(seed: u64, n: usize, target: f64) -> Problem {
    let p = common::random_problem(seed, n, 6, 6);
    let free = common::solve(&p, Method::Unconstrained);
    let arms: Vec<_> = p.arms().iter().enumerate().map(|(k, a)| a.clone().with_power_cap(free.powers[k] * (0.3 + 0.2 * k as f64))).collect();
    let q = Problem::new(p.object_wrench().clone(), arms).unwrap();
    let s0 = balanced(&Reduced::<U6>::new(&q, 1e8).unwrap(), &Settings::default()).cap_scale_needed.unwrap();
    let arms: Vec<_> = q.arms().iter().map(|a| a.clone().with_power_cap(a.power_cap.unwrap() * s0 / target)).collect();
    Problem::new(q.object_wrench().clone(), arms).unwrap()
}

/// Largest `P_k / P_k,max - 1` of a result.
fn worst_excess(p: &Problem, d: &coload::distributor::Distribution) -> f64 {
    (0..p.n_arms()).map(|k| d.powers[k] / p.arms()[k].power_cap.unwrap() - 1.0).fold(f64::NEG_INFINITY, f64::max)
}

#[test]
fn every_capped_method_decides_as_s_star_says() {
    let s = Settings::default();
    for seed in 0..4u64 {
        for &target in &[1.0 + 2e-6, 1.0 + 1e-8, 1.0 - 1e-8, 1.0 - 1e-6] {
            let p = with_s_star(seed, 4, target);
            for method in [Method::Paper, Method::Dual, Method::Socp, Method::Balanced] {
                let d = distribute(&p, method, &s).unwrap();
                let star = d.cap_scale_needed.expect("s* reported");
                assert!((star - target).abs() <= 1e-9, "{method} seed {seed}: s* {star} vs {target}");
                let excess = worst_excess(&p, &d);
                if method == Method::Balanced {
                    // balanced is optimal whatever s*; its largest ratio is s*.
                    assert_eq!(d.status, Status::Optimal, "{method}");
                    assert!((excess + 1.0 - target).abs() <= 1e-9, "{method}: {excess:e}");
                } else if target > 1.0 + s.tolerance {
                    assert_eq!(d.status, Status::Infeasible, "{method} seed {seed} s* {target}: {:?}", d.notes);
                } else {
                    assert_eq!(d.status, Status::Optimal, "{method} seed {seed} s* {target}: {:?}", d.notes);
                    assert!(excess <= 1e-9, "{method} seed {seed} s* {target}: caps exceeded by {excess:e}");
                }
            }
        }
    }
}
