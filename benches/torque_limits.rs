//! Torque limits (issue 13): `dual` against `socp` (Clarabel) and, on problems with torque
//! limits only, against OSQP, m = 6, N = 3, 16, 64, one core, side by side in one run:
//! `taskset -c 1 cargo bench --bench torque_limits --features bench-osqp` (without the feature
//! the OSQP cases are left out, and the bench says so; the feature builds OSQP's C sources,
//! which needs `cmake`).
//!
//! Problems: `coload::distributor::random::limited_problem` (random well-conditioned 6 x 6
//! Jacobians; torque limits on every third arm, k = 1, 4, 7, ..., at `max(0.8 |tau_j|, 0.3
//! max |tau|)` of that arm's torques in the optimum without limits, so they bind on a third of
//! the arms), moved along a smooth closed trajectory of `STEPS` control steps (the object
//! wrench, every Jacobian entry and every bias vary by a few per cent, periodically, so the
//! last step leads smoothly back to the first). The setup takes the first seed whose every
//! step is optimal and whose limits bind on at least 80 % of the (step, limited arm) pairs,
//! and prints it with that share, before anything is timed.
//!
//! Cases (each iteration solves the next step of the trajectory):
//! - `capped/dual_cold/N`: caps (binding on every third arm, k = 0, 3, ...) and limits;
//!   [`distribute`], the one-shot call (its workspace holds no active set: cold);
//! - `capped/dual_warm/N`: the same, one [`Distributor`] kept across steps (the previous
//!   step's active set is the warm start), the control-loop usage;
//! - `capped/dual_warm_loop/N`: the same with the settings `coload run` uses between
//!   recorded ticks (`report_cap_scale` and `report_internal_wrench` false: no s* report,
//!   which `dual_warm` pays for on every call with the default settings, and no internal
//!   wrenches);
//! - `capped/socp/N`: `socp` on the same steps (one `Distributor`; Clarabel starts cold);
//! - `capped/dual_no_limits/N`: the same steps without the limits (the cap-only `dual`,
//!   warm), the reference for what the limits cost;
//! - `box/dual_cold/N`, `box/dual_warm/N`, `box/dual_warm_loop/N`, `box/dual_no_limits/N`: limits only (a
//!   box-constrained QP; without them the closed form (36)), as above;
//! - `box/osqp_warm/N` (feature `bench-osqp`): OSQP on the same QP in the wrenches
//!   `F = [F_0; ..; F_N-1]` (6N variables: `P = 2 blockdiag(J_k W_k J_k^T)`, `q_k = 2 J_k W_k
//!   C_k`, the balance as m equality rows and `-t - C_k <= J_k^T F_k <= t - C_k` per limited
//!   arm), one solver kept across steps: `P`, `A`, `q` and the bounds updated in place, warm
//!   started from the previous step's primal and dual solution (OSQP's default). Settings:
//!   `eps_abs = eps_rel = OSQP_EPS`, polishing off, everything else OSQP's default. The setup
//!   checks every step's OSQP wrenches against `dual`'s and panics when they differ by more
//!   than `OSQP_AGREE` of the largest wrench entry.

use std::hint::black_box;
use std::time::Duration;

use coload::distributor::random::limited_problem;
use coload::distributor::{Distributor, Method, Problem, Settings, Status, distribute};
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};

const SIZES: [usize; 3] = [3, 16, 64];
/// Control steps of the closed trajectory.
const STEPS: usize = 64;

/// The trajectory of `p0` at phase `t` (radians; period 2 pi).
fn at(p0: &Problem, t: f64) -> Problem {
    let mut q = p0.clone();
    let w: Vec<f64> = p0.object_wrench().iter().enumerate().map(|(i, x)| x * (1.0 + 0.05 * (t + i as f64).sin())).collect();
    q.update_terms(&w, |k, j, c, _| {
        for (i, x) in j.iter_mut().enumerate() {
            *x += 0.02 * (t + (k * 7 + i) as f64).cos();
        }
        for (i, x) in c.iter_mut().enumerate() {
            *x *= 1.0 + 0.03 * (t + (k + i) as f64).sin();
        }
    })
    .expect("finite trajectory");
    q
}

/// The `STEPS` problems of one trajectory, checked (module docs): the first seed from
/// `1000 + 100 N` whose every step is optimal and whose limits bind on at least 80 % of the
/// (step, limited arm) pairs (tighter random limits and caps are sometimes infeasible).
fn trajectory(n: usize, caps: bool) -> Vec<Problem> {
    for seed in 1000 + 100 * n as u64..1020 + 100 * n as u64 {
        if let Some(steps) = checked(n, caps, seed) {
            return steps;
        }
    }
    panic!("N = {n}: no seed in 20 gives an optimal trajectory with binding limits");
}

fn checked(n: usize, caps: bool, seed: u64) -> Option<Vec<Problem>> {
    let p0 = limited_problem(n, seed, caps, true).expect("random problem");
    let steps: Vec<Problem> = (0..STEPS).map(|i| at(&p0, std::f64::consts::TAU * i as f64 / STEPS as f64)).collect();
    let limited: Vec<usize> = (0..n).filter(|&k| p0.arms()[k].torque_limit.is_some()).collect();
    assert_eq!(limited.len(), n.div_ceil(3) - usize::from(n % 3 == 1), "a third of the arms limited");
    let mut bound = 0;
    for p in &steps {
        let d = distribute(p, Method::Dual, &Settings::default()).unwrap();
        if d.status != Status::Optimal {
            return None;
        }
        for &k in &limited {
            let lim = p.arms()[k].torque_limit.as_ref().unwrap();
            let ratio = d.torques[k].iter().zip(lim.iter()).map(|(t, l)| t.abs() / l).fold(0.0, f64::max);
            if ratio >= 1.0 - 1e-9 {
                bound += 1;
            }
        }
    }
    let share = bound as f64 / (STEPS * limited.len()) as f64;
    if share < 0.8 {
        return None;
    }
    // Mean iterations (cap-only Newton steps + active-set Newton steps) cold and warm.
    let mut warm = Distributor::new(Settings::default()).unwrap();
    let (mut it_cold, mut it_warm) = (0, 0);
    for p in steps.iter().chain(&steps) {
        it_cold += distribute(p, Method::Dual, &Settings::default()).unwrap().iterations;
        it_warm += warm.solve(p, Method::Dual).unwrap().iterations;
    }
    println!(
        "setup: N = {n} {}: mean iterations cold {:.2}, warm {:.2}",
        if caps { "caps+limits" } else { "limits only" },
        it_cold as f64 / (2 * STEPS) as f64,
        it_warm as f64 / (2 * STEPS) as f64
    );
    println!(
        "setup: N = {n} {} (seed {seed}): limits on {} of {n} arms, binding on {:.0} % of (step, limited arm) pairs",
        if caps { "caps+limits" } else { "limits only" },
        limited.len(),
        100.0 * share
    );
    Some(steps)
}

/// `p` without its torque limits.
fn without_limits(p: &Problem) -> Problem {
    let arms = p.arms().iter().map(|a| coload::distributor::Arm { torque_limit: None, ..a.clone() }).collect();
    Problem::new(p.object_wrench().clone(), arms).expect("same problem")
}

/// Time `solve` over the trajectory, one step per iteration.
fn cycle(b: &mut criterion::Bencher, steps: &[Problem], mut solve: impl FnMut(&Problem) -> f64) {
    let mut i = 0;
    b.iter(|| {
        let p = &steps[i];
        i = (i + 1) % steps.len();
        black_box(solve(black_box(p)))
    })
}

fn bench(c: &mut Criterion) {
    let settings = Settings::default();
    // What `coload run` uses between recorded ticks (no s* report, no internal wrenches).
    let loop_settings = Settings { report_cap_scale: false, report_internal_wrench: false, ..Settings::default() };
    let mut g = c.benchmark_group("torque_limits");
    // `COLOAD_BENCH_SIZES=3,16` restricts the sizes (and their setup, which runs before any
    // filter applies), e.g. for a profiler.
    let sizes: Vec<usize> = match std::env::var("COLOAD_BENCH_SIZES") {
        Ok(v) => v.split(',').map(|x| x.trim().parse().expect("COLOAD_BENCH_SIZES: comma-separated N")).collect(),
        Err(_) => SIZES.to_vec(),
    };
    for n in sizes {
        let steps = trajectory(n, true);
        dual_cases(&mut g, "capped", n, &steps, &settings, &loop_settings);
        let mut socp = Distributor::new(settings.clone()).unwrap();
        g.bench_with_input(BenchmarkId::new("capped/socp", n), &steps, |b, s| {
            cycle(b, s, |p| socp.solve(p, Method::Socp).unwrap().total_power)
        });
        let boxed = trajectory(n, false);
        dual_cases(&mut g, "box", n, &boxed, &settings, &loop_settings);
        osqp_case(&mut g, n, &boxed);
    }
    g.finish();
}

/// The `dual` cases of one group (`capped` or `box`) on `steps`: `dual_cold` (one-shot),
/// `dual_warm` (one `Distributor`, default settings), `dual_warm_loop` (the loop's settings)
/// and `dual_no_limits` (the same steps without limits, warm; the reference).
fn dual_cases(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, group: &str, n: usize, steps: &[Problem], settings: &Settings, loop_settings: &Settings) {
    let id = |case: &str| BenchmarkId::new(format!("{group}/{case}"), n);
    g.bench_with_input(id("dual_cold"), steps, |b, s| cycle(b, s, |p| distribute(p, Method::Dual, settings).unwrap().total_power));
    let free: Vec<Problem> = steps.iter().map(without_limits).collect();
    for (case, st, s) in [("dual_warm", settings, steps), ("dual_warm_loop", loop_settings, steps), ("dual_no_limits", settings, &free[..])] {
        let mut solver = Distributor::new(st.clone()).unwrap();
        g.bench_with_input(id(case), s, |b, s| cycle(b, s, |p| solver.solve(p, Method::Dual).unwrap().total_power));
    }
}

#[cfg(not(feature = "bench-osqp"))]
fn osqp_case(_: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, n: usize, _: &[Problem]) {
    println!("box/osqp_warm/{n}: NOT RUN (build with --features bench-osqp)");
}

#[cfg(feature = "bench-osqp")]
fn osqp_case(g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>, n: usize, steps: &[Problem]) {
    let mut qp = osqp_box::BoxQp::new(&steps[0]);
    // Two laps: the second starts warm from the last step, as the timed loop does.
    for lap in 0..2 {
        let mut worst: f64 = 0.0;
        for (i, p) in steps.iter().enumerate() {
            qp.solve(p).unwrap_or_else(|e| panic!("N = {n} step {i}: OSQP {e}"));
            let f = &qp.x;
            let d = distribute(p, Method::Dual, &Settings::default()).unwrap();
            let scale = d.wrenches.amax();
            let diff = f.iter().zip(d.wrenches.as_slice()).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            worst = worst.max(diff / scale);
            assert!(
                diff <= osqp_box::OSQP_AGREE * scale,
                "N = {n} step {i}: OSQP wrenches differ from dual's by {diff:.3e} > {} x {scale:.3e}",
                osqp_box::OSQP_AGREE
            );
        }
        if lap == 1 {
            println!(
                "setup: N = {n}: OSQP (eps_abs = eps_rel = {:e}) against dual: largest wrench difference {worst:.2e} of the largest entry (bound {:e})",
                osqp_box::OSQP_EPS,
                osqp_box::OSQP_AGREE
            );
        }
    }
    g.bench_with_input(BenchmarkId::new("box/osqp_warm", n), steps, |b, s| {
        cycle(b, s, |p| qp.solve(p).map(|()| qp.x[0]).unwrap_or(f64::NAN))
    });
}

#[cfg(feature = "bench-osqp")]
mod osqp_box {
    //! The box-constrained QP of a limits-only problem in OSQP's form (module docs above).

    use std::borrow::Cow;

    use coload::distributor::Problem;
    use osqp::{CscMatrix, Settings, Status};

    /// OSQP's absolute and relative tolerance.
    pub const OSQP_EPS: f64 = 1e-6;
    /// Largest accepted difference between OSQP's and dual's wrenches, relative to the
    /// largest wrench entry.
    pub const OSQP_AGREE: f64 = 1e-3;

    /// One OSQP solver kept across the steps of a trajectory (same sparsity throughout) and
    /// its data buffers, refilled in place at every step.
    pub struct BoxQp {
        solver: osqp::Problem,
        d: Data,
        /// The last solution's wrenches, arm after arm (6N).
        pub x: Vec<f64>,
    }

    /// Dense-block CSC data, every entry stored (zeros too) so that the structure never
    /// changes between steps: `P` (upper triangle of the per-arm m x m blocks), `A` (balance
    /// rows, then `J_k^T` rows of the limited arms), `q`, `l`, `u`.
    #[derive(Default)]
    struct Data {
        nv: usize,
        nc: usize,
        pp: Vec<usize>,
        pi: Vec<usize>,
        px: Vec<f64>,
        ap: Vec<usize>,
        ai: Vec<usize>,
        ax: Vec<f64>,
        q: Vec<f64>,
        l: Vec<f64>,
        u: Vec<f64>,
    }

    impl Data {
        /// Refill every buffer from `p` (cleared first: no allocation once sized).
        fn fill(&mut self, p: &Problem) {
            let m = p.m();
            self.nv = m * p.n_arms();
            for v in [&mut self.pp, &mut self.pi, &mut self.ap, &mut self.ai] {
                v.clear();
            }
            for v in [&mut self.px, &mut self.ax, &mut self.q, &mut self.l, &mut self.u] {
                v.clear();
            }
            self.pp.push(0);
            self.ap.push(0);
            self.l.extend_from_slice(p.object_wrench().as_slice());
            self.u.extend_from_slice(p.object_wrench().as_slice());
            let mut row0 = m; // first constraint row of the next limited arm
            for (k, arm) in p.arms().iter().enumerate() {
                let j = &arm.jacobian; // m x n_k
                let w = |c: usize| arm.weight_of(c);
                for col in 0..m {
                    // P column (k, col): rows (k, 0..=col): 2 sum_c J[r, c] w_c J[col, c].
                    for r in 0..=col {
                        self.pi.push(k * m + r);
                        self.px.push(2.0 * (0..arm.joints()).map(|c| j[(r, c)] * w(c) * j[(col, c)]).sum::<f64>());
                    }
                    self.pp.push(self.pi.len());
                    self.q.push(2.0 * (0..arm.joints()).map(|c| j[(col, c)] * w(c) * arm.bias[c]).sum::<f64>());
                    // A column (k, col): the balance row col, then J_k^T's column col.
                    self.ai.push(col);
                    self.ax.push(1.0);
                    if arm.torque_limit.is_some() {
                        for c in 0..arm.joints() {
                            self.ai.push(row0 + c);
                            self.ax.push(j[(col, c)]);
                        }
                    }
                    self.ap.push(self.ai.len());
                }
                if let Some(t) = &arm.torque_limit {
                    for c in 0..arm.joints() {
                        self.l.push(-t[c] - arm.bias[c]);
                        self.u.push(t[c] - arm.bias[c]);
                    }
                    row0 += arm.joints();
                }
            }
            self.nc = row0;
        }

        fn p(&self) -> CscMatrix<'_> {
            CscMatrix {
                nrows: self.nv,
                ncols: self.nv,
                indptr: Cow::Borrowed(&self.pp),
                indices: Cow::Borrowed(&self.pi),
                data: Cow::Borrowed(&self.px),
            }
        }

        fn a(&self) -> CscMatrix<'_> {
            CscMatrix {
                nrows: self.nc,
                ncols: self.nv,
                indptr: Cow::Borrowed(&self.ap),
                indices: Cow::Borrowed(&self.ai),
                data: Cow::Borrowed(&self.ax),
            }
        }
    }

    impl BoxQp {
        pub fn new(p: &Problem) -> Self {
            let mut d = Data::default();
            d.fill(p);
            let settings = Settings::default().verbose(false).eps_abs(OSQP_EPS).eps_rel(OSQP_EPS).polishing(false);
            let solver = osqp::Problem::new(d.p(), &d.q, d.a(), &d.l, &d.u, &settings).expect("OSQP setup");
            let x = vec![0.0; d.nv];
            BoxQp { solver, d, x }
        }

        /// Update the data to `p` (same shape) and solve warm; the wrenches in `self.x`.
        pub fn solve(&mut self, p: &Problem) -> Result<(), String> {
            self.d.fill(p);
            self.solver.update_P(self.d.p());
            self.solver.update_A(self.d.a());
            self.solver.update_lin_cost(&self.d.q);
            self.solver.update_bounds(&self.d.l, &self.d.u);
            match self.solver.solve() {
                Status::Solved(s) => {
                    self.x.copy_from_slice(s.x());
                    Ok(())
                }
                other => Err(format!("did not solve: {other:?}")),
            }
        }
    }
}

// Timing defaults here (not on the group) so that the command line overrides them.
criterion_group! {
    name = benches;
    config = Criterion::default()
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(1500))
        .sample_size(40);
    targets = bench
}
criterion_main!(benches);
