//! Optimal load distribution among N cooperating arms: pure mathematics on nalgebra, no
//! MuJoCo (builds and tests with `--no-default-features`).
//!
//! Entry point: [`distribute`]. Every method works on the reduced problem of `reduced.rs`
//! (the change of variables (23)-(27)) and returns a [`Distribution`].
//!
//! | method | file | what |
//! |---|---|---|
//! | `unconstrained` | `closed_form.rs` | closed form (29)-(38), general form |
//! | `paper` | `paper_active_set.rs` | the paper's active-set algorithm (40)-(49) |
//! | `dual` | `dual.rs` | Newton on the concave dual, polynomial in N |
//! | `socp` | `conic.rs` | Clarabel SOCP: caps and torque limits together |
//! | `balanced` | `balanced.rs` | smallest common cap scale `s*` and its distribution |
//! | `equal` | `closed_form.rs` | `F_k = w_obj / N` |
//!
//! Ellipsoids (1)-(20) and (28): `ellipsoid.rs`. Internal wrenches: `internal.rs`.

pub mod balanced;
pub mod closed_form;
pub mod conic;
pub mod dual;
pub mod ellipsoid;
pub mod error;
pub mod internal;
pub mod paper_active_set;
pub mod problem;
pub mod reduced;
pub mod solution;
pub mod spec;
pub mod spd;
pub mod status;

use std::time::Instant;

use nalgebra::{DefaultAllocator, DimName, U1, U2, U3, U4, U5, U6, allocator::Allocator};

pub use ellipsoid::{Ellipsoid, EllipsoidError, EllipsoidReport, ellipsoids, ellipsoids_with_limit};
pub use error::InputError;
pub use problem::{Arm, Problem};
pub use reduced::Reduced;
pub use solution::{Active, Distribution, Multipliers, ReducedSolution};
pub use status::{Method, Settings, Status};

/// Solve `problem` with `method`.
///
/// # Errors
/// [`InputError`] for settings out of range or a problem the method refuses (the `paper`
/// method above [`Settings::paper_max_arms`] arms). Solver outcomes (infeasible, singular,
/// iteration limit) are values in [`Distribution::status`].
pub fn distribute(
    problem: &Problem,
    method: Method,
    settings: &Settings,
) -> Result<Distribution, InputError> {
    check_settings(settings)?;
    if method == Method::Paper && problem.n_arms() > settings.paper_max_arms {
        return Err(InputError::TooManyArms {
            method: "paper",
            arms: problem.n_arms(),
            reason: format!(
                "its active-set search visits up to 2^N subsets (2^{} = {:.3e}); the limit is \
                 N <= {} (setting paper_max_arms). Use `dual` or `socp`, which give the same \
                 optimum in polynomial time",
                problem.n_arms(),
                2f64.powi(problem.n_arms() as i32),
                settings.paper_max_arms
            ),
        });
    }
    let start = Instant::now();
    let mut d = match problem.m() {
        1 => run::<U1>(problem, method, settings),
        2 => run::<U2>(problem, method, settings),
        3 => run::<U3>(problem, method, settings),
        4 => run::<U4>(problem, method, settings),
        5 => run::<U5>(problem, method, settings),
        6 => run::<U6>(problem, method, settings),
        m => return Err(InputError::TaskDimension { got: m }),
    };
    d.solve_time_ns = start.elapsed().as_nanos() as u64;
    Ok(d)
}

fn check_settings(s: &Settings) -> Result<(), InputError> {
    let bad = |field, value, reason| Err(InputError::Setting { field, value, reason });
    if !(s.max_condition > 1.0 && s.max_condition.is_finite()) {
        return bad("max_condition", s.max_condition, "must be finite and > 1");
    }
    if !(s.tolerance > 0.0 && s.tolerance < 1e-2) {
        return bad("tolerance", s.tolerance, "must be in (0, 1e-2)");
    }
    if s.max_iterations == 0 {
        return bad("max_iterations", 0.0, "must be >= 1");
    }
    if !(s.internal_length > 0.0 && s.internal_length.is_finite()) {
        return bad("internal_length", s.internal_length, "must be finite and > 0 (metres)");
    }
    Ok(())
}

fn run<D: DimName>(problem: &Problem, method: Method, settings: &Settings) -> Distribution
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let reduced = match Reduced::<D>::new(problem, settings.max_condition) {
        Ok(r) => r,
        Err(s) => return solution::singular(problem, method, s.arm, s.condition),
    };
    let mut sol = match method {
        Method::Unconstrained => closed_form::unconstrained(&reduced),
        Method::Equal => closed_form::equal(&reduced, problem.object_wrench().as_slice()),
        Method::Paper => paper_active_set::paper(&reduced, settings),
        Method::Dual => dual::dual(&reduced, settings),
        Method::Socp => conic::socp(problem, &reduced, settings),
        Method::Balanced => balanced::balanced(&reduced, settings),
    };
    if sol.status == Status::Singular {
        return solution::singular(problem, method, 0, f64::INFINITY);
    }
    let fill_from_balanced = sol.status == Status::Infeasible
        && sol.f.is_empty()
        && problem.has_caps()
        && method.enforces_caps();
    if sol.f.len() != problem.n_arms() && !fill_from_balanced {
        let mut d = solution::no_answer(problem, method, sol.status, sol.iterations, sol.notes);
        d.cap_scale_needed = sol.cap_scale_needed.filter(|s| s.is_finite());
        return d;
    }
    // Infeasible policy (shared by every capped method): report s* and return the balanced
    // distribution, the one that overloads the caps least.
    if problem.has_caps() && method.enforces_caps() {
        if sol.status == Status::Infeasible && sol.f.is_empty() {
            let b = balanced::balanced(&reduced, settings);
            if b.f.len() != problem.n_arms() {
                let mut notes = sol.notes;
                notes.extend(b.notes);
                let mut d =
                    solution::no_answer(problem, method, Status::Infeasible, sol.iterations, notes);
                d.cap_scale_needed = sol.cap_scale_needed.or(b.cap_scale_needed);
                return d;
            }
            sol.f = b.f;
            sol.cap_scale_needed = sol.cap_scale_needed.or(b.cap_scale_needed);
            sol.notes.push("caps infeasible: wrenches are the balanced distribution".into());
        }
        if sol.cap_scale_needed.is_none() {
            sol.cap_scale_needed = balanced::cap_scale(&reduced, settings);
        }
    }
    if sol.cap_multipliers.len() != problem.n_arms() {
        sol.cap_multipliers.resize(problem.n_arms(), 0.0);
    }
    solution::finish(problem, &reduced, method, sol, settings.internal_length)
}
