//! Tests of the `paper` method (the paper's active-set algorithm (40)-(49)) through the public
//! API, against independent oracles only: the KKT conditions of the output computed here from
//! `J_k`, `C_k`, hand-derived analytic cases, `unconstrained` when the caps are slack, and a
//! separate dual coordinate-ascent oracle (closed form `f_i(lambda)` of THEORY.md, bisection
//! per multiplier) with a weak-duality sandwich for small problems.
//!
//! Shared helpers here; in `paper_active_set/`: `problems.rs` (test problems and the KKT
//! check), `oracle.rs` (the coordinate-ascent oracle, agreement with it and with `dual` and
//! `socp`), `analytic.rs` (slack caps and hand-derived cases), `edge_cases.rs` (infeasible,
//! zero caps, a single arm, the arm limit), `random.rs` (random problems and property tests).

// Index loops over arms read like the formulas they check.
#![allow(clippy::needless_range_loop)]

mod analytic;
mod edge_cases;
mod oracle;
mod problems;
mod random;

use coload::distributor::{
    Distribution, Method, Problem, Reduced, Settings, Status, distribute,
};

// ---------------------------------------------------------------------------------------------
// Helpers
// ---------------------------------------------------------------------------------------------

fn solve(p: &Problem, method: Method) -> Distribution {
    distribute(p, method, &Settings::default()).expect("distribute")
}

fn paper(p: &Problem) -> Distribution {
    solve(p, Method::Paper)
}

/// The `paper` solver called directly on the reduced problem (public module API), bypassing
/// the dispatcher's infeasible policy: (status, number of returned forces, notes).
fn paper_raw(p: &Problem) -> (Status, usize, Vec<String>) {
    fn go<D: nalgebra::DimName>(p: &Problem) -> (Status, usize, Vec<String>)
    where
        nalgebra::DefaultAllocator: nalgebra::allocator::Allocator<D, D> + nalgebra::allocator::Allocator<D>,
    {
        let r = Reduced::<D>::new(p, 1e6).expect("well-conditioned test arms");
        let s = coload::distributor::paper(&r, &Settings::default());
        (s.status, s.f.len(), s.notes)
    }
    use nalgebra::{U1, U2, U3, U4, U5, U6};
    match p.m() {
        1 => go::<U1>(p),
        2 => go::<U2>(p),
        3 => go::<U3>(p),
        4 => go::<U4>(p),
        5 => go::<U5>(p),
        _ => go::<U6>(p),
    }
}

/// True once `balanced` (which the dispatcher uses to fill in an infeasible answer) is
/// implemented; while it is a stub, an infeasible `paper` result cannot go through
/// `distribute` (the dispatcher indexes the empty force list), so those checks are skipped.
/// Assert that `paper` reports `infeasible`, directly and through `distribute` (which
/// completes the answer with the balanced distribution); returns the notes.
fn assert_infeasible(p: &Problem) -> Vec<String> {
    let (status, nf, notes) = paper_raw(p);
    assert_eq!(status, Status::Infeasible, "{notes:?}");
    assert_eq!(nf, 0, "an infeasible answer carries no forces");
    let d = paper(p);
    assert_eq!(d.status, Status::Infeasible, "{:?}", d.notes);
    assert!(d.powers.iter().chain(&d.multipliers.power_caps).all(|x| x.is_finite()));
    assert!(d.cap_scale_needed.is_none_or(|s| s > 1.0));
    notes
}
