//! Optimal load distribution among N cooperating arms: pure mathematics on nalgebra, no
//! MuJoCo (builds and tests with `--no-default-features`).
//!
//! Entry points: [`distribute`] (one call, allocates its result; scratch space kept per thread) and
//! [`Distributor`] (the same solve with scratch space and result buffers kept between calls,
//! for control loops). Every method works on the reduced problem of `reduced.rs` (the change
//! of variables (23)-(27)) and returns a [`Distribution`].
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

pub(crate) mod balanced;
pub(crate) mod cap_scale;
pub(crate) mod closed_form;
pub(crate) mod conic;
pub(crate) mod dual;
pub(crate) mod dual_limits;
pub mod ellipsoid;
pub(crate) mod error;
pub(crate) mod internal;
pub(crate) mod limits;
pub(crate) mod paper_active_set;
pub(crate) mod problem;
pub mod random;
pub(crate) mod reduced;
pub(crate) mod solution;
pub mod spec;
pub(crate) mod spd;
pub(crate) mod status;
mod workspace;

use std::cell::RefCell;
use std::time::Instant;

use nalgebra::{DefaultAllocator, U1, U2, U3, U4, U5, U6, allocator::Allocator};
use workspace::{Scratch, TaskDim, Workspace};

pub use ellipsoid::{Ellipsoid, EllipsoidError, EllipsoidReport, ellipsoids, ellipsoids_with_limit};
pub use error::{InputError, MAX_MAGNITUDE};
pub use problem::{Arm, Problem};
pub use reduced::{Reduced, SingularArm};
pub use solution::{ACTIVE_TOL, Active, Distribution, Multipliers, ReducedSolution};
pub use status::{Method, Settings, Status};
pub use balanced::balanced;
pub use conic::{cap_scale_socp, socp};
pub use limits::{DENSE_MAX_ARMS, MAX_ARMS, MAX_JOINTS, MAX_WEIGHT_SPREAD};
pub use paper_active_set::paper;

/// Solve `problem` with `method`.
///
/// Allocates a fresh result each call; the scratch space (the reduced problem and the solver
/// buffers, as in [`Distributor`]) is kept per thread and reused by the next call on that
/// thread (grown to the largest N seen; the buffers carry no state between solves). For
/// repeated solves (a control loop) [`Distributor::solve`] gives the same result, bit for
/// bit, without allocating the result either.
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
    let mut out = Distribution::blank();
    SCRATCH.with(|cell| match cell.try_borrow_mut() {
        Ok(mut scratch) => solve_with(&mut scratch, problem, method, settings, false, &mut out),
        // A nested call on the same thread (not made by this crate): its own scratch space.
        Err(_) => solve_with(&mut Scratch::default(), problem, method, settings, false, &mut out),
    })?;
    Ok(out)
}

thread_local! {
    /// The scratch space of [`distribute`] on this thread (one workspace per task dimension),
    /// reused between calls.
    static SCRATCH: RefCell<Scratch> = RefCell::new(Scratch::default());
}

/// A reusable solver: validated [`Settings`] (the immutable model) plus scratch space and a
/// result that are allocated by the first solve and reused by the next ones (the mutable
/// data), in the style of MuJoCo's `mjModel` / `mjData`.
///
/// [`Distributor::solve`] returns exactly what [`distribute`] returns for the same problem,
/// method and settings (same code path; the buffers carry no state between solves). What is
/// reused:
/// - the reduced problem (`A_k`, `A_k^-1`, `L_k`, `o_k`, ... of `reduced.rs`, N entries each),
///   the reduced solution of the closed-form methods and the dual-function evaluator of
///   `dual` and `balanced` (N-sized Hessian and Newton scratch), one set per task dimension m
///   solved so far (`workspace.rs`: a typed slot per m = 1..=6, kept between solves);
/// - every vector and matrix of the returned [`Distribution`], resized only when N, m or an
///   arm's joint count changes.
///
/// With the same N, m and joint counts as the previous call, `unconstrained` and `equal`
/// allocate nothing (apart from active-set names and notes that did not exist before; on a
/// capped problem with [`Settings::report_cap_scale`] true, the O(N) scratch of `s*`);
/// `dual` and `balanced` still allocate their small per-solve vectors, `paper` and `socp`
/// their whole solver state, all reusing the reduction and the result. Memory is kept at the
/// largest N seen. `Send`, not `Sync`: one per thread.
pub struct Distributor {
    settings: Settings,
    /// One workspace per task dimension solved so far.
    workspace: Scratch,
    out: Distribution,
}

impl std::fmt::Debug for Distributor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Distributor").field("settings", &self.settings).finish_non_exhaustive()
    }
}

impl Distributor {
    /// A distributor with `settings`. Allocates only an empty result.
    ///
    /// # Errors
    /// [`InputError::Setting`] for settings out of range (as [`distribute`]).
    pub fn new(settings: Settings) -> Result<Self, InputError> {
        check_settings(&settings)?;
        Ok(Distributor { settings, workspace: Scratch::default(), out: Distribution::blank() })
    }

    /// The settings every solve uses.
    pub fn settings(&self) -> &Settings {
        &self.settings
    }

    /// Replace the settings (buffers are kept).
    ///
    /// # Errors
    /// [`InputError::Setting`] for settings out of range; the old settings are then kept.
    pub fn set_settings(&mut self, settings: Settings) -> Result<(), InputError> {
        check_settings(&settings)?;
        self.settings = settings;
        Ok(())
    }

    /// Solve `problem` with `method` into the distributor's own result and return it
    /// (valid until the next solve). Equal to [`distribute`]`(problem, method, settings)`.
    ///
    /// # Errors
    /// As [`distribute`]; the previous result is then left unchanged.
    pub fn solve(&mut self, problem: &Problem, method: Method) -> Result<&Distribution, InputError> {
        solve_with(&mut self.workspace, problem, method, &self.settings, true, &mut self.out)?;
        Ok(&self.out)
    }

    /// Solve into `out`, a caller-owned result whose buffers are reused (e.g. the previous
    /// result of [`distribute`] or of this method); every field is overwritten. Use it to keep
    /// several results alive; otherwise [`Distributor::solve`] is simpler.
    ///
    /// # Errors
    /// As [`distribute`]; `out` is then left unchanged.
    pub fn solve_into(&mut self, problem: &Problem, method: Method, out: &mut Distribution) -> Result<(), InputError> {
        solve_with(&mut self.workspace, problem, method, &self.settings, true, out)
    }

    /// The result of the last successful [`Distributor::solve`] (a placeholder with no arms
    /// and status `singular` before the first one).
    pub fn last(&self) -> &Distribution {
        &self.out
    }
}

/// The shared body of [`distribute`] and [`Distributor`]: `settings` already checked.
fn solve_with(
    workspace: &mut Scratch,
    problem: &Problem,
    method: Method,
    settings: &Settings,
    warm: bool,
    out: &mut Distribution,
) -> Result<(), InputError> {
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
    if matches!(method, Method::Socp | Method::Paper)
        && let Some((hi, lo, ratio)) = limits::weight_spread(problem)
    {
        let name = |k: usize| problem.arms()[k].name.clone();
        return Err(InputError::WeightSpread { method: method.as_str(), high: name(hi), low: name(lo), ratio, limit: limits::MAX_WEIGHT_SPREAD });
    }
    if matches!(method, Method::Dual | Method::Balanced) && problem.n_arms() > limits::DENSE_MAX_ARMS {
        return Err(InputError::TooManyArms {
            method: method.as_str(),
            arms: problem.n_arms(),
            reason: format!(
                "its Newton solves an N x N system ({:.1} GB for N = {}, O(N^3) time per step); \
                 the limit is N <= {} (distributor::limits::DENSE_MAX_ARMS). Use `socp` (sparse), \
                 or `unconstrained` / `equal`, which report s* in linear time as well",
                16.0 * (problem.n_arms() as f64).powi(2) / 1e9,
                problem.n_arms(),
                limits::DENSE_MAX_ARMS
            ),
        });
    }
    let start = Instant::now();
    match problem.m() {
        1 => run::<U1>(workspace, problem, method, settings, warm, out),
        2 => run::<U2>(workspace, problem, method, settings, warm, out),
        3 => run::<U3>(workspace, problem, method, settings, warm, out),
        4 => run::<U4>(workspace, problem, method, settings, warm, out),
        5 => run::<U5>(workspace, problem, method, settings, warm, out),
        6 => run::<U6>(workspace, problem, method, settings, warm, out),
        m => return Err(InputError::TaskDimension { got: m }),
    };
    let t = start.elapsed(); // in u64 arithmetic (`as_nanos` goes through u128)
    out.solve_time_ns = t.as_secs().saturating_mul(1_000_000_000).saturating_add(u64::from(t.subsec_nanos()));
    Ok(())
}

impl Settings {
    /// Check every setting's range (as every solve does first).
    ///
    /// # Errors
    /// [`InputError::Setting`] naming the setting.
    pub fn check(&self) -> Result<(), InputError> {
        check_settings(self)
    }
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

fn run<D: TaskDim>(
    slot: &mut Scratch,
    problem: &Problem,
    method: Method,
    settings: &Settings,
    warm: bool,
    out: &mut Distribution,
)
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let ws = D::workspace(slot);
    if let Err(s) = ws.reduced.rebuild(problem, settings.max_condition) {
        return solution::singular_into(problem, method, s.arm, s.condition, out);
    }
    let Workspace { reduced, sol, phi, warm: warm_state } = ws;
    let reduced = &*reduced;
    match method {
        Method::Unconstrained => closed_form::unconstrained_into(reduced, sol),
        Method::Equal => closed_form::equal_into(reduced, problem.object_wrench().as_slice(), sol),
        Method::Paper => *sol = paper_active_set::paper(reduced, settings),
        Method::Dual if problem.has_torque_limits() => {
            dual_limits::dual_limited(problem, reduced, settings, phi, warm_state, warm, sol);
        }
        // Without caps `dual_into` writes the closed form (36).
        Method::Dual if !problem.has_caps() => closed_form::unconstrained_into(reduced, sol),
        Method::Dual => dual::dual_into(reduced, settings, phi, sol),
        Method::Socp => *sol = conic::socp(problem, reduced, settings),
        Method::Balanced => *sol = balanced::balanced_with(reduced, settings, phi),
    }
    if sol.status == Status::Singular {
        // The reduction accepted every arm: the solver's own matrix (a sum over the team)
        // failed, which names no arm.
        return solution::team_singular_into(problem, method, sol.iterations, &mut sol.notes, out);
    }
    let fill_from_balanced = sol.status == Status::Infeasible
        && sol.f.is_empty()
        && problem.has_caps()
        && method.enforces_caps();
    if sol.f.len() != problem.n_arms() && !fill_from_balanced {
        solution::no_answer_into(problem, method, sol.status, sol.iterations, &mut sol.notes, out);
        out.cap_scale_needed = sol.cap_scale_needed.filter(|s| s.is_finite());
        return;
    }
    // Infeasible policy (shared by every capped method): report s* and return the balanced
    // distribution, the one that overloads the caps least. `dual` computes it on its own (it
    // needs s* anyway) and returns it with status infeasible; the others leave `f` empty.
    if problem.has_caps() && method.enforces_caps() && sol.status == Status::Infeasible && sol.f.is_empty() {
        if problem.n_arms() > limits::DENSE_MAX_ARMS {
            // The balanced distribution is a dense N x N solve: past the limit, s* only.
            sol.notes.push(format!(
                "infeasible; the balanced distribution is not computed for N > {} arms (dense N x N \
                 solve): s* only",
                limits::DENSE_MAX_ARMS
            ));
            let star = sol.cap_scale_needed.or_else(|| balanced::cap_scale_with(reduced, settings, phi));
            solution::no_answer_into(problem, method, Status::Infeasible, sol.iterations, &mut sol.notes, out);
            out.cap_scale_needed = star.filter(|s| s.is_finite());
            return;
        }
        {
            let b = balanced::balanced_with(reduced, settings, phi);
            if b.f.len() != problem.n_arms() {
                sol.notes.extend(b.notes);
                solution::no_answer_into(problem, method, Status::Infeasible, sol.iterations, &mut sol.notes, out);
                out.cap_scale_needed = sol.cap_scale_needed.or(b.cap_scale_needed);
                return;
            }
            sol.f = b.f;
            sol.cap_scale_needed = sol.cap_scale_needed.or(b.cap_scale_needed);
            sol.notes.push(solution::BALANCED_FALLBACK_NOTE.into());
        }
    }
    // Every method reports s* on a capped problem (linear in N: `cap_scale.rs`); skipped
    // when `report_cap_scale` is false, unless the method computed it anyway.
    if problem.has_caps() && sol.cap_scale_needed.is_none() && settings.report_cap_scale {
        sol.cap_scale_needed = balanced::cap_scale_with(reduced, settings, phi);
    }
    if sol.cap_multipliers.len() != problem.n_arms() {
        sol.cap_multipliers.resize(problem.n_arms(), 0.0);
    }
    let internal = settings.report_internal_wrench.then_some(settings.internal_length);
    solution::finish_into(problem, reduced, method, sol, internal, out)
}
