//! `socp` at the documented magnitude bounds (issue 9, section 4; `distributor::MAX_MAGNITUDE`):
//! a team scaled as a whole is the same problem in other units, so the scaled answer must be
//! the unit-scale answer mapped back (the oracle), meet the KKT conditions from the raw data
//! (`helpers::kkt`), give `sum F_k = w_obj` to 1e-9 relative, and agree with `dual` on the
//! caps-only team. Forces and powers are scaled separately (`conic/assembly.rs`, `Scales`):
//! with one scale for both the Jacobian case misses the object wrench entirely and the weight
//! case stops at the iteration limit.

use coload::distributor::{Arm, Distribution, Method, Problem, Status};
use nalgebra::{DMatrix, DVector};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::helpers::{kkt, random_arm, random_wrench, solve};

/// A unit-scale team (m = 6, n_k = 7, weights, biases) where caps bind on a1 and a2 and a
/// torque limit binds on a0 (`limits`: with a0's limits; `caps`: with the caps).
fn unit(limits: bool, caps: bool) -> Problem {
    let mut rng = ChaCha8Rng::seed_from_u64(909);
    let arms: Vec<Arm> = (0..3).map(|k| random_arm(&mut rng, format!("a{k}"), 6, 7, true)).collect();
    let w = random_wrench(&mut rng, 6);
    let free = solve(&Problem::new(w.clone(), arms.clone()).unwrap(), Method::Unconstrained);
    let arms = arms
        .into_iter()
        .enumerate()
        .map(|(k, a)| match k {
            0 if limits => {
                let t = free.torques[0].map(|x| x.abs());
                let mut lim = t.map(|x| 1.5 * x + 0.5);
                lim[0] = 0.9 * t[0];
                a.with_torque_limit(lim)
            }
            1 | 2 if caps => a.with_power_cap(0.9 * free.powers[k]),
            _ => a,
        })
        .collect();
    Problem::new(w, arms).unwrap()
}

/// `p` with every number mapped: wrench by `w`, Jacobians by `j`, biases and torque limits by
/// `t`, weights by `wt`, caps by `c`.
fn scaled(p: &Problem, w: f64, j: f64, t: f64, wt: f64, c: f64) -> Problem {
    let arms = p
        .arms()
        .iter()
        .map(|a| Arm {
            jacobian: &a.jacobian * j,
            bias: &a.bias * t,
            torque_limit: a.torque_limit.as_ref().map(|l| l * t),
            weight: a.weight.as_ref().map(|x| x * wt),
            power_cap: a.power_cap.map(|x| x * c),
            ..a.clone()
        })
        .collect();
    Problem::new(p.object_wrench() * w, arms).unwrap()
}

/// The checks of the module documentation: `got` on `p` against `want` (the unit answer)
/// with wrenches mapped by `fw` and powers by `pw`.
fn check(tag: &str, p: &Problem, got: &Distribution, want: &Distribution, fw: f64, pw: f64) {
    assert_eq!(got.status, Status::Optimal, "{tag}: {:?}", got.notes);
    let sum: DVector<f64> = got.wrenches.column_sum();
    let w = p.object_wrench();
    assert!((&sum - w).norm() <= 1e-9 * w.norm(), "{tag}: sum F misses w_obj by {:e} relative", (&sum - w).norm() / w.norm());
    let mapped: DMatrix<f64> = &want.wrenches * fw;
    let err = (&got.wrenches - &mapped).norm() / mapped.norm();
    assert!(err <= 1e-7, "{tag}: wrenches {err:e} off the unit answer");
    let perr = (got.total_power - want.total_power * pw).abs() / (want.total_power * pw);
    assert!(perr <= 1e-9, "{tag}: total power {perr:e} off");
    if got.method == Method::Socp {
        kkt(p, got, 1e-7);
    }
}

/// `(tag, wrench, jacobian, torque, weight, cap, F map, P map)` factors.
type Transform = (&'static str, f64, f64, f64, f64, f64, f64, f64);

/// Every transform of the unit team that stays inside the bounds, with the maps of wrenches
/// and powers it implies: `(tag, wrench, jacobian, torque, weight, cap, F map, P map)`.
fn transforms() -> Vec<Transform> {
    let s = 1e14; // |w_obj| up to 3e14, biases and limits to 1e14 * (1.5 t + 0.5)
    let j = 1e14; // Jacobian entries up to 4e14 (random_arm: |J| <= 4)
    let c = 2e-15; // weights in [1e-15, 4e-15]
    vec![
        ("wrench and torques x 1e14", s, 1.0, s, 1.0, s * s, s, s * s),
        ("Jacobian x 1e14, wrench x 1e-14", 1.0 / j, j, 1.0, 1.0, 1.0, 1.0 / j, 1.0),
        ("weights and caps x 2e-15", 1.0, 1.0, 1.0, c, c, 1.0, c),
    ]
}

#[test]
fn socp_solves_a_team_scaled_to_the_bounds_as_its_unit_original() {
    for (tag, w, j, t, wt, c, fw, pw) in transforms() {
        // Caps scale by s^2 past the cap bound in the first transform: limits only there.
        let caps = c <= 1.0;
        let u = unit(true, caps);
        let want = solve(&u, Method::Socp);
        assert_eq!(want.status, Status::Optimal, "{tag}: unit {:?}", want.notes);
        assert!(want.active_set_names.iter().any(|a| a.contains(":j")), "{tag}: a torque limit binds: {:?}", want.active_set_names);
        if caps {
            assert!(want.active_set_names.iter().any(|a| a.contains("power")), "{tag}: a cap binds: {:?}", want.active_set_names);
        }
        kkt(&u, &want, 1e-7);
        let p = scaled(&u, w, j, t, wt, c);
        check(tag, &p, &solve(&p, Method::Socp), &want, fw, pw);
    }
}

/// Caps only (what `dual` and `paper` solve): `socp`, `dual` and `paper` on the scaled team
/// against the unit `dual` answer (the first transform has no caps within the bound: there
/// the unconstrained optimum).
#[test]
fn socp_dual_and_paper_agree_on_the_scaled_caps_only_team() {
    for (tag, w, j, t, wt, c, fw, pw) in transforms() {
        let caps = c <= 1.0;
        let u = unit(false, caps);
        let want = solve(&u, Method::Dual);
        assert_eq!(want.status, Status::Optimal, "{tag}: unit {:?}", want.notes);
        let p = scaled(&u, w, j, t, wt, c);
        for m in [Method::Socp, Method::Dual, Method::Paper] {
            check(&format!("{tag}, {m}"), &p, &solve(&p, m), &want, fw, pw);
        }
    }
}
