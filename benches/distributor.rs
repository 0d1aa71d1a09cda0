//! Each distribution method for N in {3, 4, 8, 16, 32, 64} arms, m = 6, seeded inputs, one
//! core, side by side in one run: `cargo bench --bench distributor` (add
//! `--no-default-features` to build without MuJoCo; filter with e.g.
//! `-- 'distribute/unconstrained/'`).
//!
//! Every case is measured twice, next to each other:
//! - `distribute/{method}/fresh/{N}`: [`distribute`], which allocates its workspace and result
//!   on every call;
//! - `distribute/{method}/reused/{N}`: [`Distributor::solve`] on one `Distributor` kept across
//!   iterations, the control-loop usage (no allocation for `unconstrained` and `equal` once
//!   warm). Both return the same distribution.
//!
//! Problems: `coload::distributor::random::capped_problem` (random well-conditioned 6 x 6
//! Jacobians, biases and object wrench; caps at 0.8 x the unconstrained per-arm power for
//! every third arm, so caps bind, and 3 x for the rest), the problems `coload scaling` times. `paper` is exponential in
//! N: it runs up to N = 8 (N = 16 would visit up to 65,536 subsets). About 70 cases at
//! ~2 s each: under 5 minutes in all (`-- --measurement-time 3` for steadier medians: ~5 min).

use std::hint::black_box;
use std::time::Duration;

use coload::distributor::random::capped_problem;
use coload::distributor::{Distributor, Method, Settings, distribute};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

const SIZES: [usize; 6] = [3, 4, 8, 16, 32, 64];

fn methods(c: &mut Criterion) {
    let settings = Settings::default();
    let mut g = c.benchmark_group("distribute");
    for n in SIZES {
        let p = capped_problem(n, 42 + n as u64).unwrap();
        for m in Method::ALL {
            if m == Method::Paper && n > 8 {
                continue;
            }
            g.bench_with_input(BenchmarkId::new(format!("{}/fresh", m.as_str()), n), &p, |b, p| {
                b.iter(|| distribute(black_box(p), m, &settings).unwrap())
            });
            let mut solver = Distributor::new(settings.clone()).unwrap();
            g.bench_with_input(BenchmarkId::new(format!("{}/reused", m.as_str()), n), &p, |b, p| {
                b.iter(|| solver.solve(black_box(p), m).unwrap().total_power)
            });
            // As the run loop calls it between recorded ticks: s* only where the method needs it.
            let mut quiet = Distributor::new(Settings { report_cap_scale: false, report_internal_wrench: false, ..settings.clone() }).unwrap();
            g.bench_with_input(BenchmarkId::new(format!("{}/loop", m.as_str()), n), &p, |b, p| {
                b.iter(|| quiet.solve(black_box(p), m).unwrap().total_power)
            });
        }
    }
    g.finish();
}

// Timing defaults here (not on the group) so that the command line overrides them, e.g.
// `-- --measurement-time 5` for steadier medians.
criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1500))
        .sample_size(40);
    targets = methods
}
criterion_main!(benches);
