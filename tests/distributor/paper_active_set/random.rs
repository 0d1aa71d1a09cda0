//! Random problems: KKT with binding caps (N up to 6, m = 3 and 6, weighted and redundant
//! arms), ill conditioning and scaling, and the property tests (KKT; never a NaN).

use coload::distributor::{Arm, Method, Problem, Status};
use nalgebra::{DMatrix, DVector};
use proptest::prelude::*;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::oracle::Oracle;
use super::problems::{
    arm, check_kkt, feasible_binding_caps, random_arms, unconstrained_powers, with_caps,
};
use super::{paper, paper_raw, solve};

// ---------------------------------------------------------------------------------------------
// KKT on random problems, N up to 6, m = 6 and m = 3, with binding caps
// ---------------------------------------------------------------------------------------------

#[test]
fn kkt_random_binding_caps() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut binding = 0;
    for &m in &[3usize, 6] {
        for n in 2..=6 {
            for rep in 0..4 {
                let extra = if rep == 3 { 1 } else { 0 }; // redundant arms too
                let (w, mut arms) = random_arms(&mut rng, n, m, extra);
                if rep == 2 {
                    for a in &mut arms {
                        a.weight = Some(DVector::from_fn(a.joints(), |_, _| rng.random_range(0.5..2.0)));
                    }
                }
                let base = Problem::new(w.clone(), arms.clone()).unwrap();
                let caps = feasible_binding_caps(&mut rng, &base);
                let p = with_caps(&w, &arms, &caps);
                let d = paper(&p);
                check_kkt(&p, &d, 1e-7);
                binding += d.active_set.len();
                assert!(d.total_power >= solve(&base, Method::Unconstrained).total_power * (1.0 - 1e-12));
            }
        }
    }
    assert!(binding >= 20, "too few binding caps ({binding}) to exercise the search");
}

/// Badly conditioned arms (cond(J_k) about 1e3, so cond(A_k) about 1e6) and extreme units
/// (object wrench 1e5, Jacobians 1e-2): KKT still holds to a relative 1e-6, and scaling
/// the whole problem does not change the multipliers.
#[test]
fn ill_conditioned_and_scaled() {
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    for n in [3usize, 5] {
        let m = 6;
        let (w, mut arms) = random_arms(&mut rng, n, m, 0);
        for (k, a) in arms.iter_mut().enumerate() {
            let d = DMatrix::from_diagonal(&DVector::from_fn(m, |i, _| if i == k % m { 1e-3 } else { 1.0 }));
            a.jacobian = &a.jacobian * d;
        }
        let base = Problem::new(w.clone(), arms.clone()).unwrap();
        let caps = feasible_binding_caps(&mut rng, &base);
        let p = with_caps(&w, &arms, &caps);
        let d = paper(&p);
        check_kkt(&p, &d, 1e-6);
        // scaled copy: F -> 1e5 F, J -> 1e-2 J, C -> 1e3 C: tau -> 1e3 tau, P -> 1e6 P
        let (sw, sj, sc) = (1e5, 1e-2, 1e3);
        let arms_s: Vec<Arm> = arms
            .iter()
            .zip(&caps)
            .map(|(a, c)| arm(&a.name, &a.jacobian * sj, &a.bias * sc, c.map(|c| c * sc * sc)))
            .collect();
        let ps = Problem::new(&w * sw, arms_s).unwrap();
        let ds = paper(&ps);
        check_kkt(&ps, &ds, 1e-6);
        for k in 0..n {
            let (a, b) = (d.multipliers.power_caps[k], ds.multipliers.power_caps[k]);
            assert!((a - b).abs() <= 1e-6 * (1.0 + a), "lambda_{k}: {a} vs {b}");
        }
        assert!((&ds.wrenches / sw - &d.wrenches).norm() <= 1e-8 * d.wrenches.norm());
    }
}

// ---------------------------------------------------------------------------------------------
// Property test
// ---------------------------------------------------------------------------------------------

proptest! {
    // The saved failure seeds sit beside this file (`random.proptest-regressions`) and are
    // replayed first; proptest's default location is relative to the test binary's main.rs.
    #![proptest_config(ProptestConfig {
        cases: 48,
        failure_persistence: Some(Box::new(proptest::test_runner::FileFailurePersistence::WithSource("proptest-regressions"))),
        ..ProptestConfig::default()
    })]

    /// Random problems with caps set to random fractions of the unconstrained per-arm powers
    /// (kept strictly feasible, see `feasible_binding_caps`): the output satisfies KKT.
    #[test]
    fn prop_kkt(seed in any::<u64>(), n in 2usize..=6, m in prop::sample::select(vec![1usize, 2, 3, 6])) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (w, arms) = random_arms(&mut rng, n, m, 0);
        let base = Problem::new(w.clone(), arms.clone()).unwrap();
        let caps = feasible_binding_caps(&mut rng, &base);
        let p = with_caps(&w, &arms, &caps);
        let d = paper(&p);
        check_kkt(&p, &d, 1e-7);
        prop_assert!(d.iterations >= 1);
    }

    /// Arbitrary caps (often infeasible): never a panic, never a NaN, and an `optimal`
    /// answer always satisfies KKT.
    #[test]
    fn prop_no_nan(seed in any::<u64>(), n in 1usize..=5, m in 1usize..=6) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let (w, arms) = random_arms(&mut rng, n, m, 0);
        let base = Problem::new(w.clone(), arms.clone()).unwrap();
        let unc = unconstrained_powers(&base);
        let caps: Vec<Option<f64>> = unc.iter().map(|u| {
            let r: f64 = rng.random_range(0.0..1.0);
            if r < 0.2 { None } else if r < 0.3 { Some(0.0) } else { Some(u * rng.random_range(0.0..2.0)) }
        }).collect();
        let p = with_caps(&w, &arms, &caps);
        let (status, _, notes) = paper_raw(&p);
        prop_assert!(matches!(status, Status::Optimal | Status::Infeasible), "{status}: {notes:?}");
        if status == Status::Infeasible {
            // independent check: with an uncapped arm (and caps >= 0, r_k = 0) the problem is
            // feasible; otherwise weak duality must certify infeasibility
            let any_zero = caps.contains(&Some(0.0));
            prop_assert!(caps.iter().all(|c| c.is_some()), "infeasible with an uncapped arm: {notes:?}");
            prop_assert!(any_zero || Oracle::new(&p).certifies_infeasible(), "no certificate: {notes:?}");
        }
        let d = paper(&p);
        prop_assert!(d.powers.iter().chain(&d.multipliers.power_caps).all(|x| x.is_finite()));
        prop_assert!(d.wrenches.iter().all(|x| x.is_finite()));
        match d.status {
            Status::Optimal => {
                if caps.iter().all(|c| c.is_none_or(|c| c > 0.0)) {
                    check_kkt(&p, &d, 1e-6);
                }
            }
            Status::Infeasible => {}
            s => prop_assert!(false, "unexpected status {s}: {:?}", d.notes),
        }
    }
}
