//! The reusable [`Distributor`] against the one-shot [`distribute`]: bit-for-bit the same
//! distribution over a sequence of different problems (N, m, joint counts, caps, weights,
//! grasp points, singular and infeasible cases) and methods, with one solver (and one
//! caller-owned result) kept across the whole sequence; its error behaviour; and that the
//! closed-form methods allocate nothing once warm (counted by a per-thread allocator shim).

use crate::common;

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use coload::distributor::{
    Arm, Distribution, Distributor, InputError, Method, Problem, Settings, Status, distribute,
};
use common::random_problem;
use nalgebra::{DMatrix, DVector};

/// The system allocator, counting allocations made by the current thread.
struct Counting;

thread_local! {
    static ALLOCATIONS: Cell<usize> = const { Cell::new(0) };
}

fn count() {
    let _ = ALLOCATIONS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every call is forwarded unchanged to `System`; the counter is a const-initialised
// thread-local `Cell` (no allocation, no reentrancy).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static ALLOCATOR: Counting = Counting;

/// Allocations made by this thread while running `f`.
fn allocations(f: impl FnOnce()) -> usize {
    let before = ALLOCATIONS.with(Cell::get);
    f();
    ALLOCATIONS.with(Cell::get) - before
}

/// Every field of two distributions, floats compared bit for bit (`solve_time_ns` excepted).
fn assert_same(a: &Distribution, b: &Distribution, what: &str) {
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
    let obits = |v: Option<f64>| v.map(f64::to_bits);
    assert_eq!(a.method, b.method, "{what}: method");
    assert_eq!(a.status, b.status, "{what}: status");
    assert_eq!(a.arms, b.arms, "{what}: arms");
    assert_eq!(a.wrenches.shape(), b.wrenches.shape(), "{what}: wrenches shape");
    assert_eq!(bits(a.wrenches.as_slice()), bits(b.wrenches.as_slice()), "{what}: wrenches");
    assert_eq!(a.torques.len(), b.torques.len(), "{what}: torques");
    for (x, y) in a.torques.iter().zip(&b.torques) {
        assert_eq!(bits(x.as_slice()), bits(y.as_slice()), "{what}: torques");
    }
    assert_eq!(bits(&a.powers), bits(&b.powers), "{what}: powers");
    assert_eq!(a.total_power.to_bits(), b.total_power.to_bits(), "{what}: total power");
    assert_eq!(a.power_caps, b.power_caps, "{what}: caps");
    assert_eq!(bits(&a.multipliers.equality), bits(&b.multipliers.equality), "{what}: nu");
    assert_eq!(bits(&a.multipliers.power_caps), bits(&b.multipliers.power_caps), "{what}: lambda");
    assert_eq!(
        a.multipliers.torque_limits.as_ref().map(|t| t.iter().map(|v| bits(v)).collect::<Vec<_>>()),
        b.multipliers.torque_limits.as_ref().map(|t| t.iter().map(|v| bits(v)).collect::<Vec<_>>()),
        "{what}: torque multipliers"
    );
    assert_eq!(a.active_set, b.active_set, "{what}: active set");
    assert_eq!(a.active_set_names, b.active_set_names, "{what}: active set names");
    assert_eq!(obits(a.cap_scale_needed), obits(b.cap_scale_needed), "{what}: s*");
    assert_eq!(a.internal_wrench.shape(), b.internal_wrench.shape(), "{what}: internal shape");
    assert_eq!(bits(a.internal_wrench.as_slice()), bits(b.internal_wrench.as_slice()), "{what}: internal");
    assert_eq!(bits(&a.internal_wrench_norm), bits(&b.internal_wrench_norm), "{what}: internal norm");
    let util = |d: &Distribution| d.torque_utilisation.iter().map(|u| obits(*u)).collect::<Vec<_>>();
    assert_eq!(util(a), util(b), "{what}: torque utilisation");
    assert_eq!(
        a.singular_arm.map(|(k, c)| (k, c.to_bits())),
        b.singular_arm.map(|(k, c)| (k, c.to_bits())),
        "{what}: singular arm"
    );
    assert_eq!(a.iterations, b.iterations, "{what}: iterations");
    assert_eq!(a.notes, b.notes, "{what}: notes");
}

/// `p` with power caps `factor_k x` its unconstrained per-arm powers.
fn with_caps(p: &Problem, factor: impl Fn(usize) -> f64) -> Problem {
    let d = distribute(p, Method::Unconstrained, &Settings::default()).unwrap();
    let arms = p.arms().iter().enumerate().map(|(k, a)| a.clone().with_power_cap(factor(k) * d.powers[k])).collect();
    Problem::new(p.object_wrench().clone(), arms).unwrap()
}

/// A varied sequence: different N, m and joint counts back to back, singular and
/// infeasible problems in between.
fn problems() -> Vec<(&'static str, Problem)> {
    let mut out = Vec::new();
    let base = random_problem(1, 3, 6, 6);
    out.push(("N3 m6", base.clone()));
    out.push(("N3 m6 capped", with_caps(&base, |k| if k == 0 { 0.8 } else { 3.0 })));
    out.push(("N3 m6 infeasible", with_caps(&base, |_| 0.3)));
    out.push(("N8 m6 capped", with_caps(&random_problem(2, 8, 6, 6), |k| if k % 3 == 0 { 0.8 } else { 3.0 })));
    out.push(("N1 m6", random_problem(3, 1, 6, 6)));
    // Redundant arms with weights, torque limits and grasp points (m = 6).
    let p = random_problem(4, 4, 6, 7);
    let arms = p
        .arms()
        .iter()
        .enumerate()
        .map(|(k, a)| {
            a.clone()
                .with_weight(DVector::from_fn(7, |j, _| 1.0 + 0.1 * (j + k) as f64))
                .with_torque_limit(DVector::from_element(7, 40.0))
                .with_grasp_point(DVector::from_vec(vec![0.3 * k as f64, -0.2, 0.1]))
        })
        .collect();
    out.push(("N4 m6 n7 weighted", Problem::new(p.object_wrench().clone(), arms).unwrap()));
    // Singular: an arm past the condition limit, then an exactly rank-deficient one.
    let mut j = DMatrix::identity(6, 6);
    j[(5, 5)] = 1e-9;
    let arms = vec![
        Arm::new("good", DMatrix::identity(6, 6), DVector::zeros(6)),
        Arm::new("bad", j, DVector::zeros(6)),
    ];
    out.push(("singular", Problem::new(DVector::from_element(6, 1.0), arms).unwrap()));
    out.push(("N3 m6 again", base));
    out.push(("N5 m3 planar capped", with_caps(&random_problem(5, 5, 3, 4), |k| if k == 1 { 0.7 } else { 2.0 })));
    let mut j = DMatrix::identity(3, 3);
    j[(2, 2)] = 0.0;
    let arms = vec![Arm::new("a0", DMatrix::identity(3, 3), DVector::zeros(3)), Arm::new("a1", j, DVector::zeros(3))];
    out.push(("rank deficient m3", Problem::new(DVector::from_element(3, 1.0), arms).unwrap()));
    // Planar with grasp points, and the small task dimensions.
    let p = random_problem(6, 3, 3, 3);
    let arms = p
        .arms()
        .iter()
        .enumerate()
        .map(|(k, a)| a.clone().with_grasp_point(DVector::from_vec(vec![k as f64 - 1.0, 0.5])))
        .collect();
    out.push(("N3 m3 grasp", Problem::new(p.object_wrench().clone(), arms).unwrap()));
    out.push(("N4 m2", random_problem(7, 4, 2, 3)));
    out.push(("N6 m1 capped", with_caps(&random_problem(8, 6, 1, 2), |k| if k == 0 { 0.5 } else { 4.0 })));
    out.push(("N3 m6 infeasible again", with_caps(&random_problem(9, 3, 6, 6), |_| 0.2)));
    out
}

#[test]
fn reused_distributor_matches_distribute_bit_for_bit() {
    let settings = Settings::default();
    let mut solver = Distributor::new(settings.clone()).unwrap();
    let mut owned = distribute(&random_problem(99, 2, 6, 6), Method::Unconstrained, &settings).unwrap();
    let mut statuses = Vec::new();
    // Twice through the sequence, methods interleaved, so every buffer is reused across
    // shape changes in both directions.
    for round in 0..2 {
        for (name, p) in problems() {
            for method in Method::ALL {
                let what = format!("round {round}, {name}, {method}");
                let fresh = distribute(&p, method, &settings).unwrap();
                let reused = solver.solve(&p, method).unwrap();
                assert_same(&fresh, reused, &what);
                assert_same(&fresh, solver.last(), &what);
                solver.solve_into(&p, method, &mut owned).unwrap();
                assert_same(&fresh, &owned, &format!("{what} (solve_into)"));
                statuses.push(fresh.status);
            }
        }
    }
    // The sequence covers the interesting outcomes.
    for s in [Status::Optimal, Status::Infeasible, Status::Singular] {
        assert!(statuses.contains(&s), "no {s} case in the sequence");
    }
}

#[test]
fn errors_leave_the_last_result_alone() {
    assert!(matches!(
        Distributor::new(Settings { tolerance: 0.5, ..Settings::default() }),
        Err(InputError::Setting { field: "tolerance", .. })
    ));
    let mut solver = Distributor::new(Settings { paper_max_arms: 4, ..Settings::default() }).unwrap();
    let p = random_problem(10, 3, 6, 6);
    let before = solver.solve(&p, Method::Unconstrained).unwrap().clone();
    let big = random_problem(11, 5, 6, 6);
    assert!(matches!(solver.solve(&big, Method::Paper), Err(InputError::TooManyArms { .. })));
    assert_same(&before, solver.last(), "after an error");
    // Settings can be replaced (and are checked) without losing the buffers.
    assert!(solver.set_settings(Settings { max_condition: 0.5, ..Settings::default() }).is_err());
    assert_eq!(solver.settings().paper_max_arms, 4);
    solver.set_settings(Settings::default()).unwrap();
    let d = solver.solve(&big, Method::Paper).unwrap();
    assert_same(&distribute(&big, Method::Paper, &Settings::default()).unwrap(), d, "paper after new settings");
}

#[test]
fn distributor_is_send() {
    fn send<T: Send>() {}
    send::<Distributor>();
}

/// `dual` on infeasible caps returns the balanced distribution it computed for the
/// feasibility test: status infeasible, `s* > 1`, every arm's wrench, and the same
/// distribution as `balanced` (to the solver tolerance: the two start Newton differently).
#[test]
fn dual_infeasible_returns_the_balanced_distribution() {
    let settings = Settings::default();
    for seed in 20..26 {
        let p = with_caps(&random_problem(seed, 4, 6, 6), |k| if k % 2 == 0 { 0.2 } else { 0.4 });
        let d = distribute(&p, Method::Dual, &settings).unwrap();
        assert_eq!(d.status, Status::Infeasible, "seed {seed}: {:?}", d.notes);
        assert!(d.cap_scale_needed.is_some_and(|s| s > 1.0));
        assert_eq!(d.wrenches.ncols(), 4);
        assert!(d.notes.iter().any(|n| n.contains("balanced distribution")), "{:?}", d.notes);
        let b = distribute(&p, Method::Balanced, &settings).unwrap();
        let scale = b.wrenches.norm();
        assert!((&d.wrenches - &b.wrenches).norm() <= 1e-6 * scale, "seed {seed}");
        let (sd, sb) = (d.cap_scale_needed.unwrap(), b.cap_scale_needed.unwrap());
        assert!((sd - sb).abs() <= 1e-8 * sb, "seed {seed}: s* {sd} vs {sb}");
    }
}

/// Once a `Distributor` has solved a problem of the same shape (N, m, joint counts), the
/// closed-form methods allocate nothing, with or without caps, when `report_cap_scale` is
/// false (the run loop between recorded ticks; with it true, a capped problem's s* is
/// computed, whose O(N) scratch is allocated per solve).
#[test]
fn warm_closed_form_solves_do_not_allocate() {
    let mut solver = Distributor::new(Settings { report_cap_scale: false, ..Settings::default() }).unwrap();
    let shapes = [random_problem(30, 3, 6, 6), random_problem(31, 64, 6, 6), random_problem(32, 5, 3, 4)];
    for p in &shapes {
        let other = random_problem(33, p.n_arms(), p.m(), p.arms()[0].joints());
        let capped = with_caps(p, |_| 2.0);
        for method in [Method::Unconstrained, Method::Equal] {
            // Warm up: this shape, this method, and the notes list (capped problems carry the
            // note that these methods ignore caps; its `Vec` grows once).
            for q in [p, &capped] {
                solver.solve(q, method).unwrap();
            }
            let n = allocations(|| {
                for q in [p, &other, &capped, p] {
                    let d = solver.solve(q, method).unwrap();
                    assert_eq!(d.status, Status::Optimal);
                }
            });
            assert_eq!(n, 0, "{method} at N = {}, m = {}", p.n_arms(), p.m());
        }
    }
}

/// `report_cap_scale: false` leaves s* out where the caps do not bind (and only there), with
/// the same distribution.
#[test]
fn report_cap_scale_false_skips_s_star_only_when_caps_do_not_bind() {
    use coload::distributor::{Arm, Method, Problem, Settings};
    use nalgebra::{DMatrix, DVector};
    let arm = |name: &str, cap: f64| {
        Arm::new(name, DMatrix::identity(3, 3) * 1.5, DVector::from_vec(vec![0.1, -0.2, 0.3])).with_power_cap(cap)
    };
    let w = DVector::from_vec(vec![1.0, 2.0, -1.0]);
    let loose = Problem::new(w.clone(), vec![arm("a0", 100.0), arm("a1", 100.0), arm("a2", 100.0)]).unwrap();
    let tight = Problem::new(w, vec![arm("a0", 100.0), arm("a1", 0.3), arm("a2", 100.0)]).unwrap();
    let mut on = Distributor::new(Settings::default()).unwrap();
    let mut off = Distributor::new(Settings { report_cap_scale: false, ..Settings::default() }).unwrap();
    for m in [Method::Dual, Method::Socp] {
        let a = on.solve(&loose, m).unwrap().clone();
        let b = off.solve(&loose, m).unwrap().clone();
        assert!(a.cap_scale_needed.is_some(), "{m}: s* reported by default");
        assert!(b.cap_scale_needed.is_none(), "{m}: s* skipped when not needed");
        assert!((&a.wrenches - &b.wrenches).amax() < 1e-9, "{m}: same distribution");
    }
    // Binding caps: dual needs s* for feasibility and reports it either way.
    let a = on.solve(&tight, Method::Dual).unwrap().clone();
    let b = off.solve(&tight, Method::Dual).unwrap().clone();
    assert!(a.powers[1] <= 0.3 * (1.0 + 1e-6), "cap binds: {}", a.powers[1]);
    assert_eq!(a.cap_scale_needed.is_some(), b.cap_scale_needed.is_some());
    assert!((&a.wrenches - &b.wrenches).amax() < 1e-9);
}

/// `report_internal_wrench: false` leaves the internal wrenches out (m x 0, no norms) with the
/// same distribution; a distributor that reports them again gives the default's values.
#[test]
fn report_internal_wrench_false_skips_only_the_internal_split() {
    use coload::distributor::{Method, Settings};
    let p = random_problem(77, 4, 6, 6);
    let mut on = Distributor::new(Settings::default()).unwrap();
    let mut off = Distributor::new(Settings { report_internal_wrench: false, ..Settings::default() }).unwrap();
    for m in [Method::Unconstrained, Method::Dual, Method::Equal] {
        let a = on.solve(&p, m).unwrap().clone();
        let b = off.solve(&p, m).unwrap().clone();
        assert_eq!(a.internal_wrench.shape(), (6, 4), "{m}");
        assert_eq!(a.internal_wrench_norm.len(), 4, "{m}");
        // `equal` has none by construction (without grasp points F_int = F_k - w_obj / N).
        assert_eq!(a.internal_wrench.amax() > 1e-9, m != Method::Equal, "{m}: internal part");
        assert_eq!(b.internal_wrench.shape(), (6, 0), "{m}");
        assert!(b.internal_wrench_norm.is_empty(), "{m}");
        assert_eq!(a.wrenches, b.wrenches, "{m}: same distribution");
        assert_eq!(a.powers, b.powers, "{m}");
    }
}

/// Warm torque-limited `dual` solves along a smooth trajectory (Newton from the previous
/// answer on its active set) allocate nothing once warm, with and without caps, beyond one
/// string per name the result's `active_set_names` recreates (it keeps no spare strings when
/// the active set shrinks; counted from the answers). Limits bind on most steps, so the
/// Newton path (not only the fast path of a cap-only optimum that meets the limits) is what
/// is counted.
#[test]
fn warm_torque_limited_dual_does_not_allocate() {
    use crate::dual_limits::warm::drift;
    use coload::distributor::random::limited_problem;
    let settings = Settings { report_cap_scale: false, ..Settings::default() };
    for (n, caps, seed) in [(3, false, 43), (16, false, 56), (3, true, 1), (8, true, 3)] {
        let p0 = limited_problem(n, seed, caps, true).unwrap();
        let steps: Vec<Problem> = (0..30).map(|i| drift(&p0, i as f64 * 0.05)).collect();
        let unlimited: Vec<Problem> = steps
            .iter()
            .map(|p| {
                let arms = p.arms().iter().map(|a| Arm { torque_limit: None, ..a.clone() }).collect();
                Problem::new(p.object_wrench().clone(), arms).unwrap()
            })
            .collect();
        // (allocations in the counted lap, new active-set names, steps with a limit bound)
        let count = |steps: &[Problem]| {
            let mut solver = Distributor::new(settings.clone()).unwrap();
            // Two laps to warm up: the second lap's first step starts from the last step's
            // active set, as the counted lap's does.
            for p in steps.iter().chain(steps) {
                solver.solve(p, Method::Dual).unwrap();
            }
            let (mut bound, mut names) = (0, 0);
            let mut last = solver.last().active_set.len();
            let n_alloc = allocations(|| {
                for p in steps {
                    let d = solver.solve(p, Method::Dual).unwrap();
                    assert_eq!(d.status, Status::Optimal, "{:?}", d.notes);
                    if d.multipliers.torque_limits.as_ref().is_some_and(|t| t.iter().flatten().any(|x| *x != 0.0)) {
                        bound += 1;
                    }
                    names += d.active_set.len().saturating_sub(last);
                    last = d.active_set.len();
                }
            });
            (n_alloc, names, bound)
        };
        let (limited, limited_names, bound) = count(&steps);
        assert!(bound >= steps.len() / 2, "N = {n} caps {caps}: limits bind on only {bound} steps");
        let (free, free_names, _) = count(&unlimited);
        println!("N = {n} caps {caps}: allocations {limited} ({limited_names} names) with limits, {free} ({free_names} names) without");
        // Warm steps start from the previous answer and never run the cap-only dual, so with
        // caps too nothing is allocated (the same steps without limits go through the
        // cap-only dual, which allocates its scratch: counted, not asserted).
        assert_eq!(limited, limited_names, "N = {n} caps {caps}: warm torque-limited dual allocated");
        if !caps {
            assert_eq!(free, free_names, "N = {n}: dual without caps or limits");
        }
    }
}
