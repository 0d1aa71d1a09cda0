//! `s*` whatever the method (issue 9, section 4): every method reports it on a capped
//! problem, from the linear-in-N path of `src/distributor/cap_scale.rs` (uncapped arms, zero
//! caps, redundant and weighted arms, `alpha = 0` included). Oracles: the dense N x N
//! balanced solve (`balanced`, an independent algorithm) and Clarabel's SOCP
//! `min t s.t. sum f = alpha, f_k^T A_k f_k + r_k <= t P_k,max` (`cap_scale_socp`);
//! a bracket check on the returned distribution.

use crate::common;

use coload::distributor::{Arm, Method, Problem, Reduced, Settings, balanced, cap_scale_socp, distribute};
use common::{solve, well_conditioned_jacobian};
use nalgebra::{DVector, U3, U6};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The kinds of team the linear path must cover.
#[derive(Debug, Clone, Copy)]
enum Kind {
    AllCapped,
    SomeUncapped,
    Redundant,
    ZeroCap,
    ZeroCapWithResidual,
}

/// A random team of `n` arms of kind `kind` with task dimension `m`; caps at `frac` of each
/// arm's unconstrained power (`frac` around 1 gives s* around 1).
fn team(seed: u64, kind: Kind, m: usize, n: usize, frac: f64) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let joints = |rng: &mut ChaCha8Rng| match kind {
        Kind::Redundant | Kind::ZeroCapWithResidual => m + rng.random_range(1..3),
        _ => m,
    };
    let arms: Vec<Arm> = (0..n)
        .map(|k| {
            let nk = joints(&mut rng);
            let mut a = Arm::new(format!("a{k}"), well_conditioned_jacobian(&mut rng, m, nk), DVector::from_fn(nk, |_, _| 3.0 * rng.random_range(-1.0..1.0)));
            if nk > m {
                a = a.with_weight(DVector::from_fn(nk, |_, _| rng.random_range(0.5..2.0)));
            }
            a
        })
        .collect();
    let w = DVector::from_fn(m, |_, _| rng.random_range(-10.0..10.0));
    let free = solve(&Problem::new(w.clone(), arms.clone()).unwrap(), Method::Unconstrained);
    let arms = arms
        .into_iter()
        .enumerate()
        .map(|(k, a)| {
            let cap = frac * free.powers[k] * rng.random_range(0.5..2.0);
            match (kind, k) {
                (Kind::SomeUncapped, 1) => a,
                (Kind::ZeroCap | Kind::ZeroCapWithResidual, 0) => a.with_power_cap(0.0),
                _ => a.with_power_cap(cap),
            }
        })
        .collect();
    Problem::new(w, arms).unwrap()
}

/// Relative difference.
fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs().max(1e-300)
}

/// `s*` of every method (from `distribute`) against the dense balanced solve and the SOCP,
/// on random teams of every kind, m = 6 and 3, N = 2..12, feasible and infeasible.
#[test]
fn every_method_reports_the_balanced_s_star_on_every_kind_of_team() {
    let s = Settings::default();
    let kinds = [Kind::AllCapped, Kind::SomeUncapped, Kind::Redundant, Kind::ZeroCap, Kind::ZeroCapWithResidual];
    let (mut worst, mut worst_socp, mut cases) = (0.0f64, 0.0f64, 0);
    for (ki, &kind) in kinds.iter().enumerate() {
        for seed in 0..6u64 {
            for &(m, n) in &[(6usize, 2usize), (6, 5), (3, 4), (3, 12)] {
                let frac = [0.3, 0.9, 1.0, 1.5, 4.0][(seed % 5) as usize];
                let p = team(1000 * ki as u64 + seed, kind, m, n, frac);
                let (oracle, socp) = if m == 6 {
                    let r = Reduced::<U6>::new(&p, 1e8).unwrap();
                    (balanced(&r, &s).cap_scale_needed, cap_scale_socp(&r, &s).map(|x| x.0))
                } else {
                    let r = Reduced::<U3>::new(&p, 1e8).unwrap();
                    (balanced(&r, &s).cap_scale_needed, cap_scale_socp(&r, &s).map(|x| x.0))
                };
                for method in Method::ALL.into_iter().filter(|&x| x != Method::Paper || n <= 7) {
                    let d = distribute(&p, method, &s).unwrap();
                    match (d.cap_scale_needed, oracle) {
                        (Some(got), Some(want)) => worst = worst.max(rel(got, want)),
                        (None, None) => {}
                        (got, want) => panic!("{kind:?} seed {seed} m {m} n {n} {method}: s* {got:?}, oracle {want:?}"),
                    }
                    cases += 1;
                }
                // (The SOCP oracle models the capped arms only: compared where all are capped
                // and have positive caps.)
                if let (Kind::AllCapped | Kind::Redundant, Some(o), Some(c)) = (kind, oracle, socp) {
                    worst_socp = worst_socp.max(rel(o, c));
                }
            }
        }
    }
    assert!(cases == 5 * 6 * (4 * 6 - 1));
    assert!(worst <= 1e-8, "largest relative difference from the balanced solve {worst:e}");
    // Clarabel's own accuracy (~1e-8 relative): the oracles agree with each other too.
    assert!(worst_socp <= 1e-6, "balanced vs SOCP {worst_socp:e}");
}

/// The exact cases: an uncapped arm gives s* = max_k r_k / P_k,max (0 for n_k = m); a zero
/// cap with uncancellable bias power gives no finite s* (None); alpha = 0 gives rho.
#[test]
fn exact_cases() {
    let s = Settings::default();
    let p = team(5, Kind::SomeUncapped, 6, 4, 0.5);
    let d = distribute(&p, Method::Unconstrained, &s).unwrap();
    assert_eq!(d.cap_scale_needed, Some(0.0));
    let p = team(6, Kind::ZeroCapWithResidual, 6, 4, 2.0);
    for method in [Method::Unconstrained, Method::Equal, Method::Dual] {
        assert_eq!(distribute(&p, method, &s).unwrap().cap_scale_needed, None, "{method}");
    }
    // Redundant team with an uncapped arm: s* = rho exactly.
    let mut arms = team(7, Kind::Redundant, 6, 4, 0.5).arms().to_vec();
    arms[2].power_cap = None;
    let q = Problem::new(DVector::from_element(6, 1.0), arms.clone()).unwrap();
    let r = Reduced::<U6>::new(&q, 1e8).unwrap();
    let rho = (0..4)
        .filter_map(|k| arms[k].power_cap.map(|c| r.residual[k] / c))
        .fold(0.0, f64::max);
    assert!(rho > 0.0);
    let got = distribute(&q, Method::Equal, &s).unwrap().cap_scale_needed.unwrap();
    assert!(rel(got, rho) <= 1e-14, "{got} vs {rho}");
    assert!(rel(got, balanced(&r, &s).cap_scale_needed.unwrap()) <= 1e-12);
}

/// `report_cap_scale: false` skips s* for the methods that do not compute it anyway.
#[test]
fn report_cap_scale_false_skips_it_for_uncapped_methods() {
    let s = Settings { report_cap_scale: false, ..Settings::default() };
    let p = team(8, Kind::AllCapped, 6, 5, 0.5);
    for method in [Method::Unconstrained, Method::Equal] {
        assert_eq!(distribute(&p, method, &s).unwrap().cap_scale_needed, None, "{method}");
        assert!(distribute(&p, method, &Settings::default()).unwrap().cap_scale_needed.is_some(), "{method}");
    }
}

/// Linear in N: at N = 4096 arms (past the dense limit of `dual` and `balanced`), every
/// kind of team gets s* from `unconstrained` and `equal`, and it brackets the returned
/// distribution's s* from below (the balanced distribution of `socp`'s oracle is too slow
/// here; the bracket is the check: s* <= max_k P_k / P_k,max of any distribution, and
/// s* at the uniform scaling of the equal split).
#[test]
fn large_teams_get_s_star_without_the_dense_solve() {
    let s = Settings::default();
    for kind in [Kind::AllCapped, Kind::SomeUncapped, Kind::Redundant, Kind::ZeroCap] {
        let p = team(9, kind, 6, 4096, 1.0);
        let d = distribute(&p, Method::Unconstrained, &s).unwrap();
        let e = distribute(&p, Method::Equal, &s).unwrap();
        let got = d.cap_scale_needed.expect("s* reported");
        assert_eq!(e.cap_scale_needed, Some(got));
        // Every distribution has max ratio >= s*.
        for x in [&d, &e] {
            let ratio = (0..p.n_arms())
                .filter_map(|k| p.arms()[k].power_cap.filter(|&c| c > 0.0).map(|c| x.powers[k] / c))
                .fold(0.0, f64::max);
            assert!(ratio >= got * (1.0 - 1e-9), "{kind:?}: ratio {ratio} below s* {got}");
        }
    }
}
