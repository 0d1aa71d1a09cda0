//! Agreement with the other capped methods: `socp` against `dual` (caps only) and
//! `cap_scale_socp` against `balanced` (`s*` and, where unique, the distribution), at solver
//! tolerance.

use approx::assert_relative_eq;
use coload::distributor::{Arm, Method, Problem, Reduced, Status, cap_scale_socp};
use nalgebra::{DVector, DefaultAllocator, DimName, U3, U6, allocator::Allocator};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::helpers::{cap_scale_of, random_arm, random_wrench, settings, solve};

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
    let (_, f) = cap_scale_socp(&r, &settings()).unwrap();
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
