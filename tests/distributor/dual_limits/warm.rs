//! Warm start: a `Distributor` solving a slowly changing sequence (a trajectory) starts
//! Newton from the previous answer on its active set, and gives the one-shot (cold) answer,
//! the same unique optimum from another start, to round-off (a KKT point on its own check).

use coload::distributor::random::limited_problem;
use coload::distributor::{Distributor, Method, Problem, Settings, Status, distribute};

use super::check::kkt;

pub(crate) fn drift(p: &Problem, t: f64) -> Problem {
    let mut q = p.clone();
    let w: Vec<f64> = p.object_wrench().iter().enumerate().map(|(i, x)| x * (1.0 + 0.05 * (t + i as f64).sin())).collect();
    q.update_terms(&w, |k, j, c, _| {
        for (i, x) in j.iter_mut().enumerate() {
            *x += 0.002 * ((t * 0.7 + (k * 7 + i) as f64).cos());
        }
        for x in c.iter_mut() {
            *x *= 1.0 + 0.01 * (t + k as f64).sin();
        }
    })
    .unwrap();
    q
}

/// Largest entry of `a - b` relative to the largest of `b` (0 when both are zero).
fn rel(a: &[f64], b: &[f64]) -> f64 {
    let scale = b.iter().fold(0.0_f64, |s, x| s.max(x.abs()));
    let diff = a.iter().zip(b).fold(0.0_f64, |s, (x, y)| s.max((x - y).abs()));
    if scale > 0.0 { diff / scale } else { diff }
}

#[test]
fn warm_agrees_with_cold_along_a_trajectory() {
    let st = Settings::default();
    let (mut warm_work, mut cold_work) = (0, 0);
    let (mut worst_f, mut worst_mu) = (0.0_f64, 0.0_f64);
    for (seed, caps) in [(1, true), (2, false), (3, true)] {
        let p0 = limited_problem(5, seed, caps, true).unwrap();
        let mut solver = Distributor::new(st.clone()).unwrap();
        for step in 0..40 {
            let p = drift(&p0, step as f64 * 0.05);
            let cold = distribute(&p, Method::Dual, &st).unwrap();
            let warm = solver.solve(&p, Method::Dual).unwrap();
            assert_eq!(warm.status, cold.status);
            if cold.status == Status::Optimal {
                kkt(&p, warm, 1e-9);
            }
            let df = rel(warm.wrenches.as_slice(), cold.wrenches.as_slice());
            assert!(df <= 1e-12, "seed {seed} step {step}: wrenches differ by {df:.3e} relative");
            let flat = |d: &coload::distributor::Distribution| -> Vec<f64> {
                d.multipliers.torque_limits.iter().flatten().flat_map(|v| v.iter().copied()).collect()
            };
            let dmu = rel(&flat(warm), &flat(&cold));
            assert!(dmu <= 1e-10, "seed {seed} step {step}: torque multipliers differ by {dmu:.3e} relative");
            assert_eq!(warm.active_set, cold.active_set, "seed {seed} step {step}");
            worst_f = worst_f.max(df);
            worst_mu = worst_mu.max(dmu);
            warm_work += warm.iterations;
            cold_work += cold.iterations;
        }
    }
    println!("warm against cold: wrenches {worst_f:.2e}, torque multipliers {worst_mu:.2e} (relative)");
    // The previous answer saves Newton steps along the trajectories.
    assert!(warm_work < cold_work, "warm {warm_work} vs cold {cold_work} steps");
}

/// A warm start from an unrelated answer (two different problems of one shape, alternated,
/// and a jump along a trajectory) still ends at the cold answer: the warm set fails to
/// verify or Newton fails, and the cold route runs; or it verifies, and the optimum is the
/// same unique point.
#[test]
fn warm_start_from_an_unrelated_answer_gives_the_cold_answer() {
    let st = Settings::default();
    for caps in [true, false] {
        let a = limited_problem(4, 11, caps, true).unwrap();
        let b = limited_problem(4, 12, caps, true).unwrap();
        let mut solver = Distributor::new(st.clone()).unwrap();
        let mut bound = 0;
        for step in 0..12 {
            let p = match step % 3 {
                0 => drift(&a, step as f64),
                1 => drift(&b, step as f64),
                _ => drift(&a, 3.0 * step as f64),
            };
            let cold = distribute(&p, Method::Dual, &st).unwrap();
            let warm = solver.solve(&p, Method::Dual).unwrap();
            assert_eq!(warm.status, cold.status, "caps {caps} step {step}");
            if cold.status != Status::Optimal {
                continue;
            }
            kkt(&p, warm, 1e-9);
            let df = rel(warm.wrenches.as_slice(), cold.wrenches.as_slice());
            assert!(df <= 1e-12, "caps {caps} step {step}: wrenches differ by {df:.3e} relative");
            bound += usize::from(warm.active_set.iter().any(|x| !matches!(x, coload::distributor::Active::PowerCap { .. })));
        }
        assert!(bound >= 6, "caps {caps}: limits bound on only {bound} of 12 steps");
    }
}
