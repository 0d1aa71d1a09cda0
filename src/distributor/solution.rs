//! What every method returns: the reduced solution a solver produces, and the full
//! [`Distribution`] (wrenches, torques, powers, multipliers, active set, internal wrench) that
//! the common code builds from it.

use std::borrow::Cow;
use std::sync::Arc;

mod names;
use names::{active_name, write_active_name};

use nalgebra::{DMatrix, DVector, DefaultAllocator, DimName, OVector, allocator::Allocator};
use serde::{Serialize, Serializer};

use super::problem::Problem;
use super::reduced::Reduced;
use super::status::{Method, Status};

/// A solver's answer in the paper's variables (see `reduced.rs`).
#[derive(Debug, Clone)]
pub struct ReducedSolution<D: DimName>
where
    DefaultAllocator: Allocator<D>,
{
    /// How the solve ended.
    pub status: Status,
    /// Equivalent Cartesian forces `f_k = F_k + o_k` (m each), one per arm; empty when the
    /// status is `singular`.
    pub f: Vec<OVector<f64, D>>,
    /// Cap multipliers `lambda_k >= 0` (N; zero for arms without a cap or with a slack cap),
    /// in the normalisation of THEORY.md: stationarity `2 (1 + lambda_k) A_k f_k + nu = 0`.
    /// For `balanced`: the multipliers `mu_k` of its own problem (`sum mu_k P_k,max = 1`).
    pub cap_multipliers: Vec<f64>,
    /// Multiplier `nu` of `sum f_k = alpha` (m); `None` lets the common code derive it from
    /// stationarity (power-minimising methods) or leave it out (`equal`).
    pub equality_multiplier: Option<OVector<f64, D>>,
    /// Torque-limit multipliers per arm and joint (positive: upper bound active, negative:
    /// lower bound active); `None` when the method does not handle torque limits.
    pub torque_multipliers: Option<Vec<DVector<f64>>>,
    /// Iterations (Newton steps, interior-point iterations, subsets tried, ...; 0 for closed
    /// forms).
    pub iterations: usize,
    /// `s*` (THEORY.md, feasibility) when the method computed it.
    pub cap_scale_needed: Option<f64>,
    /// Smallest common scale of the torque limits that makes the problem feasible with the
    /// caps as given, when the limits are the cause of infeasibility.
    pub torque_scale_needed: Option<f64>,
    /// Human-readable remarks (which subset was accepted, why a solve stopped, ...).
    pub notes: Vec<String>,
}

impl<D: DimName> ReducedSolution<D>
where
    DefaultAllocator: Allocator<D>,
{
    /// An optimal solution with the given forces and nothing else set.
    pub fn optimal(f: Vec<OVector<f64, D>>) -> Self {
        let n = f.len();
        ReducedSolution {
            status: Status::Optimal,
            f,
            cap_multipliers: vec![0.0; n],
            equality_multiplier: None,
            torque_multipliers: None,
            iterations: 0,
            cap_scale_needed: None,
            torque_scale_needed: None,
            notes: Vec::new(),
        }
    }

    /// Make `self` what [`ReducedSolution::optimal`] gives for `n` forces, in place: status
    /// `optimal`, `f` resized to `n` (contents unspecified: the caller overwrites them),
    /// `cap_multipliers` `n` zeros, everything else unset. Keeps the `f`, `cap_multipliers`
    /// and `notes` buffers (no allocation once they have held `n` entries).
    pub fn reset(&mut self, n: usize) {
        self.status = Status::Optimal;
        self.f.resize(n, OVector::<f64, D>::zeros());
        self.cap_multipliers.clear();
        self.cap_multipliers.resize(n, 0.0);
        self.equality_multiplier = None;
        self.torque_multipliers = None;
        self.iterations = 0;
        self.cap_scale_needed = None;
        self.torque_scale_needed = None;
        self.notes.clear();
    }
}

/// One constraint that binds at the returned distribution.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Active {
    /// Arm `arm`'s power cap: `P_k = P_k,max`.
    PowerCap { arm: usize },
    /// `tau_k,j = +limit`.
    TorqueUpper { arm: usize, joint: usize },
    /// `tau_k,j = -limit`.
    TorqueLower { arm: usize, joint: usize },
}

/// The full answer of one method on one problem. Frames and units as in [`Problem`].
#[derive(Debug, Clone, Serialize)]
pub struct Distribution {
    /// The method that produced it.
    pub method: Method,
    /// How the solve ended.
    pub status: Status,
    /// Arm names, in input order.
    pub arms: Arc<[String]>,
    /// `F_k`: wrench arm k applies to the object, `[force (N); moment (N m)]` at `O`, world
    /// frame; one m-vector per arm (empty when singular).
    #[serde(serialize_with = "columns")]
    pub wrenches: DMatrix<f64>,
    /// `tau_k = C_k + J_k^T F_k` (21), n_k per arm.
    #[serde(serialize_with = "vectors")]
    pub torques: Vec<DVector<f64>>,
    /// `P_k = tau_k^T W_k tau_k` per arm.
    pub powers: Vec<f64>,
    /// `sum_k P_k`.
    pub total_power: f64,
    /// Power caps as given (`None`: uncapped).
    pub power_caps: Vec<Option<f64>>,
    /// Multipliers (see [`Multipliers`]).
    pub multipliers: Multipliers,
    /// Constraints that bind at the returned distribution.
    #[serde(skip)]
    pub active_set: Vec<Active>,
    /// The same, named as `a0:power`, `a1:j3:upper`, `a2:j1:lower` (arm name, joint number from 1
    /// in the arm's order, as the scenes' `a{k}_j{j}`).
    #[serde(rename = "active_set")]
    pub active_set_names: Vec<String>,
    /// `s*`: smallest common scale of the caps that makes the problem feasible (> 1:
    /// infeasible); present for capped problems.
    pub cap_scale_needed: Option<f64>,
    /// `s_tau`: smallest common scale of the torque limits that makes the problem feasible
    /// with the caps as given (> 1); present only when the status is `infeasible` because of
    /// the torque limits (`dual` and `socp`). Absent when the caps alone are infeasible
    /// (`cap_scale_needed` says by how much) or the limits hold.
    pub torque_scale_needed: Option<f64>,
    /// Internal (squeezing) part of each `F_k`, at `O`, world frame (see `internal.rs`);
    /// the columns sum to zero.
    #[serde(serialize_with = "columns")]
    pub internal_wrench: DMatrix<f64>,
    /// Norm of each arm's internal wrench (force and moment parts together).
    pub internal_wrench_norm: Vec<f64>,
    /// Largest `|tau_k,j| / limit_k,j` per arm (`None`: no limits).
    pub torque_utilisation: Vec<Option<f64>>,
    /// Index of the singular arm and its condition number, when the status is `singular`
    /// because of one arm; `None` when the team as a whole is singular (the note says so).
    pub singular_arm: Option<(usize, f64)>,
    /// Iteration count of the method.
    pub iterations: usize,
    /// Wall time of the solve, including the reduction (23)-(27), in nanoseconds.
    pub solve_time_ns: u64,
    /// Remarks: constraints the method ignores, accepted subset, ...
    pub notes: Vec<Cow<'static, str>>,
}

/// Lagrange multipliers of the returned distribution.
#[derive(Debug, Clone, Default, Serialize)]
pub struct Multipliers {
    /// `nu` of `sum_k f_k = alpha` (m); empty for `equal`.
    pub equality: Vec<f64>,
    /// `lambda_k` of the power caps (N).
    pub power_caps: Vec<f64>,
    /// Torque-limit multipliers per arm and joint (signed: + upper, - lower), when handled.
    pub torque_limits: Option<Vec<Vec<f64>>>,
}

impl Distribution {
    /// Arm k's wrench `F_k` (m).
    pub fn wrench(&self, k: usize) -> DVector<f64> {
        self.wrenches.column(k).into_owned()
    }

    /// Largest `P_k / P_k,max` over capped arms (`None` without caps).
    pub fn max_cap_utilisation(&self) -> Option<f64> {
        self.powers
            .iter()
            .zip(&self.power_caps)
            .filter_map(|(p, c)| c.map(|c| if c > 0.0 { p / c } else if *p > 0.0 { f64::INFINITY } else { 0.0 }))
            .reduce(f64::max)
    }

    /// The name of an active constraint, as in JSON.
    pub fn active_name(&self, a: &Active) -> String {
        active_name(&self.arms, a)
    }
}

fn columns<S: Serializer>(m: &DMatrix<f64>, s: S) -> Result<S::Ok, S::Error> {
    let cols: Vec<Vec<f64>> = m.column_iter().map(|c| c.iter().copied().collect()).collect();
    cols.serialize(s)
}

fn vectors<S: Serializer>(v: &[DVector<f64>], s: S) -> Result<S::Ok, S::Error> {
    let rows: Vec<&[f64]> = v.iter().map(|x| x.as_slice()).collect();
    rows.serialize(s)
}

/// Relative tolerance for calling a constraint active.
pub const ACTIVE_TOL: f64 = 1e-6;

/// Note added when a capped method's infeasible answer carries the balanced distribution.
pub(crate) const BALANCED_FALLBACK_NOTE: &str = "caps infeasible: wrenches are the balanced distribution";

impl Distribution {
    /// A placeholder with no arms (status `singular`, every vector empty), to be overwritten
    /// by the `*_into` builders below. Allocates only the empty `arms` list.
    pub(crate) fn blank() -> Self {
        Distribution {
            method: Method::Unconstrained,
            status: Status::Singular,
            arms: Arc::from(Vec::<String>::new()),
            wrenches: DMatrix::zeros(0, 0),
            torques: Vec::new(),
            powers: Vec::new(),
            total_power: 0.0,
            power_caps: Vec::new(),
            multipliers: Multipliers::default(),
            active_set: Vec::new(),
            active_set_names: Vec::new(),
            cap_scale_needed: None,
            torque_scale_needed: None,
            internal_wrench: DMatrix::zeros(0, 0),
            internal_wrench_norm: Vec::new(),
            torque_utilisation: Vec::new(),
            singular_arm: None,
            iterations: 0,
            solve_time_ns: 0,
            notes: Vec::new(),
        }
    }
}

/// `a . b` summed in two interleaved lanes (vectorises; equal lengths).
#[inline(always)]
fn dot2(a: &[f64], b: &[f64]) -> f64 {
    let (mut s0, mut s1) = (0.0, 0.0);
    let (ca, cb) = (a.chunks_exact(2), b.chunks_exact(2));
    let rest: f64 = ca.remainder().iter().zip(cb.remainder()).map(|(x, y)| x * y).sum();
    for (x, y) in ca.zip(cb) {
        s0 += x[0] * y[0];
        s1 += x[1] * y[1];
    }
    s0 + s1 + rest
}

/// Resize `m` to `rows x cols` (contents unspecified), reallocating only on a shape change.
fn reshape(m: &mut DMatrix<f64>, rows: usize, cols: usize) {
    if m.shape() != (rows, cols) {
        *m = DMatrix::zeros(rows, cols);
    }
}

/// Build the full distribution from a reduced solution, writing every field of `out` (its
/// vectors and matrices are reused: no allocation when N, every `n_k` and m are those of the
/// previous call, apart from new active-set names and solver notes). `sol.notes` is drained
/// into `out.notes`; the rest of `sol` is left as it was. `internal_length` is rho of the
/// internal-wrench split (`internal.rs`), or `None` to skip it (`internal_wrench` m x 0).
pub(crate) fn finish_into<D: DimName>(
    problem: &Problem,
    reduced: &Reduced<D>,
    method: Method,
    sol: &mut ReducedSolution<D>,
    internal_length: Option<f64>,
    out: &mut Distribution,
) where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let n_arms = problem.n_arms();
    let arms = problem.arms();
    out.method = method;
    out.status = sol.status;
    if !Arc::ptr_eq(&out.arms, problem.names()) {
        out.arms = problem.names().clone();
    }
    // Everything that does not depend on the forces first (it can overlap with the end of
    // the solve), then the per-arm loop.
    out.notes.clear();
    if !sol.notes.is_empty() {
        out.notes.extend(sol.notes.drain(..).map(Cow::Owned));
    }
    if problem.has_caps() && !method.enforces_caps() {
        out.notes.push(Cow::Borrowed("this method ignores power caps"));
    }
    if problem.has_torque_limits() && !method.enforces_torque_limits() {
        out.notes.push(Cow::Borrowed("this method ignores torque limits (use `dual` or `socp` to enforce them)"));
    }
    if sol.cap_scale_needed.is_some_and(|s| !s.is_finite()) {
        out.notes.push(Cow::Borrowed("no common cap scale makes the caps feasible (s* is infinite)"));
    }
    // (Assignments into a resized vector: cheaper than a generic `extend` for a few arms.)
    out.power_caps.resize(n_arms, None);
    for (c, a) in out.power_caps.iter_mut().zip(arms) {
        *c = a.power_cap;
    }
    out.multipliers.power_caps.clear();
    out.multipliers.power_caps.extend_from_slice(&sol.cap_multipliers);
    // (In place when `out` already holds multipliers of this shape: no allocation.)
    match (&sol.torque_multipliers, &mut out.multipliers.torque_limits) {
        (Some(t), Some(o)) => {
            o.truncate(t.len());
            for (k, v) in t.iter().enumerate() {
                if k == o.len() {
                    o.push(Vec::new());
                }
                o[k].clear();
                o[k].extend_from_slice(v.as_slice());
            }
        }
        (Some(t), o) => *o = Some(t.iter().map(|v| v.as_slice().to_vec()).collect()),
        (None, o) => *o = None,
    }
    // s* = infinity (no scale helps) is reported as absent, with a note (JSON has no inf).
    out.cap_scale_needed = sol.cap_scale_needed.filter(|s| s.is_finite());
    out.torque_scale_needed = sol.torque_scale_needed.filter(|s| s.is_finite());
    out.singular_arm = None;
    out.iterations = sol.iterations;
    out.solve_time_ns = 0;
    reshape(&mut out.wrenches, m, n_arms);
    out.torques.truncate(n_arms);
    out.torques.reserve(n_arms - out.torques.len());
    out.powers.clear();
    out.powers.reserve(n_arms);
    out.active_set.clear();
    out.torque_utilisation.clear();
    out.torque_utilisation.reserve(n_arms);
    for (k, arm) in arms.iter().enumerate() {
        // F_k = f_k - o_k (see reduced.rs); tau_k = C_k + J_k^T F_k (21).
        let mut fk = sol.f[k].clone();
        fk -= &reduced.offset[k];
        let n_k = arm.bias.len();
        if k == out.torques.len() {
            out.torques.push(DVector::zeros(n_k));
        } else if out.torques[k].len() != n_k {
            out.torques[k] = DVector::zeros(n_k);
        }
        let tau = out.torques[k].as_mut_slice();
        // tau_j = C_j + J[.., j] . F_k, column by column of J (contiguous), and
        // P_k = tau^T W_k tau (as `Arm::power`).
        let fs = &fk.as_slice()[..m];
        let cols = arm.jacobian.as_slice().chunks_exact(m);
        let mut p = 0.0;
        match &arm.weight {
            None => {
                for ((t, c), col) in tau.iter_mut().zip(arm.bias.as_slice()).zip(cols) {
                    *t = c + dot2(&col[..m], fs);
                    p += *t * *t;
                }
            }
            Some(w) => {
                let ws = w.as_slice().iter();
                for (((t, c), col), w) in tau.iter_mut().zip(arm.bias.as_slice()).zip(cols).zip(ws) {
                    *t = c + dot2(&col[..m], fs);
                    p += w * *t * *t;
                }
            }
        }
        out.wrenches.as_mut_slice()[k * m..(k + 1) * m].copy_from_slice(fs);
        if let Some(cap) = arm.power_cap
            && method.enforces_caps()
            && p >= cap * (1.0 - ACTIVE_TOL) - 1e-12
            && sol.status != Status::Infeasible
        {
            out.active_set.push(Active::PowerCap { arm: k });
        }
        let utilisation = arm.torque_limit.as_ref().map(|lim| {
            let mut u: f64 = 0.0;
            for (j, (t, l)) in tau.iter().zip(lim.as_slice()).enumerate() {
                u = u.max(t.abs() / l);
                if method.enforces_torque_limits() && t.abs() >= l * (1.0 - ACTIVE_TOL) {
                    out.active_set.push(if *t > 0.0 {
                        Active::TorqueUpper { arm: k, joint: j }
                    } else {
                        Active::TorqueLower { arm: k, joint: j }
                    });
                }
            }
            u
        });
        out.torque_utilisation.push(utilisation);
        out.powers.push(p);
    }
    let equality = &mut out.multipliers.equality;
    equality.clear();
    match (&sol.equality_multiplier, method) {
        (Some(nu), _) => equality.extend_from_slice(nu.as_slice()),
        (None, Method::Equal) => {}
        (None, _) => {
            // Stationarity 2 (1 + lambda_k) A_k f_k + nu = 0 holds for every arm at an optimum;
            // average over arms for a symmetric estimate.
            let mut nu = OVector::<f64, D>::zeros();
            for k in 0..n_arms {
                let s = -2.0 * (1.0 + sol.cap_multipliers[k]) / n_arms as f64;
                nu += (&reduced.a[k] * &sol.f[k]) * s;
            }
            equality.extend_from_slice(nu.as_slice());
        }
    }
    out.internal_wrench_norm.clear();
    match internal_length {
        Some(rho) => super::internal::internal_wrenches_into(problem, &out.wrenches, rho, &mut out.internal_wrench),
        None => reshape(&mut out.internal_wrench, m, 0),
    }
    if out.internal_wrench.ncols() > 0 {
        let norm = |c: &[f64]| c.iter().map(|x| x * x).sum::<f64>().sqrt();
        out.internal_wrench_norm.extend(out.internal_wrench.as_slice().chunks_exact(m).map(norm));
    }
    out.total_power = out.powers.iter().sum();
    // Names of the active constraints, reusing the strings of the previous call.
    out.active_set_names.truncate(out.active_set.len());
    for (i, a) in out.active_set.iter().enumerate() {
        if i == out.active_set_names.len() {
            // One allocation per new name (names of arms up to 20 characters fit).
            out.active_set_names.push(String::with_capacity(32));
        }
        let name = &mut out.active_set_names[i];
        name.clear();
        write_active_name(&out.arms, a, name);
    }
}

/// The distribution reported when an arm is singular, written into `out`: no wrenches,
/// status `singular`, `singular_arm` set, a note naming the arm.
pub(crate) fn singular_into(problem: &Problem, method: Method, arm: usize, condition: f64, out: &mut Distribution) {
    // (Never NaN in a message: an A_k that underflows or overflows has no finite estimate.)
    let condition = if condition.is_finite() { condition } else { f64::INFINITY };
    let note = if condition.is_finite() {
        format!(
            "arm `{}` is singular: condition number of J W^1/2 about {condition:.3e} exceeds the limit \
             (setting max_condition)",
            problem.arms()[arm].name
        )
    } else {
        format!(
            "arm `{}` is singular: J W J^T is not positive definite in floating point (its condition \
             number is not finite: rank-deficient, or entries so small or large that it underflows \
             or overflows); rescale the units or move away from the singular pose",
            problem.arms()[arm].name
        )
    };
    no_answer_into(problem, method, Status::Singular, 0, &mut vec![note], out);
    out.singular_arm = Some((arm, condition));
}

/// Status `singular` from the solver itself, after every arm passed the reduction: the
/// team's combined matrix (`M = sum_k A_k^-1`, or `B^T Q B` of `paper`) is not positive
/// definite in floating point, which no single arm causes. `singular_arm` is `None`; the note
/// says so and keeps the solver's notes. Written into `out` (every field).
pub(crate) fn team_singular_into(
    problem: &Problem,
    method: Method,
    iterations: usize,
    notes: &mut Vec<String>,
    out: &mut Distribution,
) {
    notes.push(format!(
        "the team is singular for `{method}`: every arm's J W J^T is positive definite, but the \
         solver's matrix summed over the arms is not in floating point (arms whose J W J^T differ \
         in scale by many orders of magnitude); no single arm is to blame: rescale the units"
    ));
    no_answer_into(problem, method, Status::Singular, iterations, notes, out);
    out.singular_arm = None;
}

/// A distribution without wrenches (a solver that produced no iterate), written into `out`
/// (every field; `notes` is drained into `out.notes`).
pub(crate) fn no_answer_into(
    problem: &Problem,
    method: Method,
    status: Status,
    iterations: usize,
    notes: &mut Vec<String>,
    out: &mut Distribution,
) {
    let n = problem.n_arms();
    out.method = method;
    out.status = status;
    if !Arc::ptr_eq(&out.arms, problem.names()) {
        out.arms = problem.names().clone();
    }
    reshape(&mut out.wrenches, problem.m(), 0);
    out.torques.clear();
    out.powers.clear();
    out.total_power = 0.0;
    out.power_caps.clear();
    out.power_caps.extend(problem.arms().iter().map(|a| a.power_cap));
    out.multipliers.equality.clear();
    out.multipliers.power_caps.clear();
    out.multipliers.torque_limits = None;
    out.active_set.clear();
    out.active_set_names.clear();
    out.cap_scale_needed = None;
    out.torque_scale_needed = None;
    reshape(&mut out.internal_wrench, problem.m(), 0);
    out.internal_wrench_norm.clear();
    out.torque_utilisation.clear();
    out.torque_utilisation.resize(n, None);
    out.singular_arm = None;
    out.iterations = iterations;
    out.solve_time_ns = 0;
    out.notes.clear();
    out.notes.extend(notes.drain(..).map(Cow::Owned));
}
