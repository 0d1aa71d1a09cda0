//! What every method returns: the reduced solution a solver produces, and the full
//! [`Distribution`] (wrenches, torques, powers, multipliers, active set, internal wrench) that
//! the common code builds from it.

use std::borrow::Cow;
use std::sync::Arc;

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
            notes: Vec::new(),
        }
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
    /// The same, named as `a0:power`, `a1:j3:upper`, `a2:j0:lower` (arm name, joint index).
    #[serde(rename = "active_set")]
    pub active_set_names: Vec<String>,
    /// `s*`: smallest common scale of the caps that makes the problem feasible (> 1:
    /// infeasible); present for capped problems.
    pub cap_scale_needed: Option<f64>,
    /// Internal (squeezing) part of each `F_k`, at `O`, world frame (see `internal.rs`);
    /// the columns sum to zero.
    #[serde(serialize_with = "columns")]
    pub internal_wrench: DMatrix<f64>,
    /// Norm of each arm's internal wrench (force and moment parts together).
    pub internal_wrench_norm: Vec<f64>,
    /// Largest `|tau_k,j| / limit_k,j` per arm (`None`: no limits).
    pub torque_utilisation: Vec<Option<f64>>,
    /// Index of the singular arm and its condition number, when the status is `singular`.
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

fn active_name(arms: &[String], a: &Active) -> String {
    match a {
        Active::PowerCap { arm } => format!("{}:power", arms[*arm]),
        Active::TorqueUpper { arm, joint } => format!("{}:j{joint}:upper", arms[*arm]),
        Active::TorqueLower { arm, joint } => format!("{}:j{joint}:lower", arms[*arm]),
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

/// Build the full distribution from a reduced solution.
pub(crate) fn finish<D: DimName>(
    problem: &Problem,
    reduced: &Reduced<D>,
    method: Method,
    sol: ReducedSolution<D>,
    internal_length: f64,
) -> Distribution
where
    DefaultAllocator: Allocator<D, D> + Allocator<D>,
{
    let m = D::DIM;
    let n_arms = problem.n_arms();
    let arms = problem.arms();
    let mut wrenches = DMatrix::zeros(m, n_arms);
    let mut torques = Vec::with_capacity(n_arms);
    let mut powers = Vec::with_capacity(n_arms);
    let mut active = Vec::new();
    let mut torque_utilisation = Vec::with_capacity(n_arms);
    for (k, arm) in arms.iter().enumerate() {
        // F_k = f_k - o_k (see reduced.rs); tau_k = C_k + J_k^T F_k (21).
        let mut fk = sol.f[k].clone();
        fk -= &reduced.offset[k];
        let mut tau = arm.bias.clone();
        tau.gemv_tr(1.0, &arm.jacobian, &fk, 1.0);
        wrenches.column_mut(k).copy_from_slice(fk.as_slice());
        let p = arm.power(tau.as_slice());
        if let Some(cap) = arm.power_cap {
            if method.enforces_caps()
                && p >= cap * (1.0 - ACTIVE_TOL) - 1e-12
                && sol.status != Status::Infeasible
            {
                active.push(Active::PowerCap { arm: k });
            }
        }
        torque_utilisation.push(arm.torque_limit.as_ref().map(|lim| {
            let mut u: f64 = 0.0;
            for (j, (t, l)) in tau.iter().zip(lim.iter()).enumerate() {
                u = u.max(t.abs() / l);
                if method.enforces_torque_limits() && t.abs() >= l * (1.0 - ACTIVE_TOL) {
                    active.push(if *t > 0.0 {
                        Active::TorqueUpper { arm: k, joint: j }
                    } else {
                        Active::TorqueLower { arm: k, joint: j }
                    });
                }
            }
            u
        }));
        powers.push(p);
        torques.push(tau);
    }
    let equality = match (&sol.equality_multiplier, method) {
        (Some(nu), _) => nu.iter().copied().collect(),
        (None, Method::Equal) => Vec::new(),
        (None, _) => {
            // Stationarity 2 (1 + lambda_k) A_k f_k + nu = 0 holds for every arm at an optimum;
            // average over arms for a symmetric estimate.
            let mut nu = OVector::<f64, D>::zeros();
            for k in 0..n_arms {
                let s = -2.0 * (1.0 + sol.cap_multipliers[k]) / n_arms as f64;
                nu += (&reduced.a[k] * &sol.f[k]) * s;
            }
            nu.iter().copied().collect()
        }
    };
    let internal = super::internal::internal_wrenches(problem, &wrenches, internal_length);
    let internal_wrench_norm = internal.column_iter().map(|c| c.norm()).collect();
    let mut notes: Vec<Cow<'static, str>> = sol.notes.into_iter().map(Cow::Owned).collect();
    if problem.has_caps() && !method.enforces_caps() {
        notes.push(Cow::Borrowed("this method ignores power caps"));
    }
    if problem.has_torque_limits() && !method.enforces_torque_limits() {
        notes.push(Cow::Borrowed("this method ignores torque limits (use `socp` to enforce them)"));
    }
    if sol.cap_scale_needed.is_some_and(|s| !s.is_finite()) {
        notes.push(Cow::Borrowed("no common cap scale makes the caps feasible (s* is infinite)"));
    }
    let names = problem.names();
    Distribution {
        method,
        status: sol.status,
        arms: names.clone(),
        total_power: powers.iter().sum(),
        power_caps: arms.iter().map(|a| a.power_cap).collect(),
        wrenches,
        torques,
        powers,
        multipliers: Multipliers {
            equality,
            power_caps: sol.cap_multipliers,
            torque_limits: sol
                .torque_multipliers
                .map(|t| t.iter().map(|v| v.iter().copied().collect()).collect()),
        },
        active_set_names: active.iter().map(|a| active_name(names, a)).collect(),
        active_set: active,
        // s* = infinity (no scale helps) is reported as absent, with a note (JSON has no inf).
        cap_scale_needed: sol.cap_scale_needed.filter(|s| s.is_finite()),
        internal_wrench: internal,
        internal_wrench_norm,
        torque_utilisation,
        singular_arm: None,
        iterations: sol.iterations,
        solve_time_ns: 0,
        notes,
    }
}

/// The distribution reported when an arm is singular: no wrenches, status `singular`.
pub(crate) fn singular(problem: &Problem, method: Method, arm: usize, condition: f64) -> Distribution {
    let note = format!(
        "arm `{}` is singular: condition number of J W^1/2 about {condition:.3e} exceeds the limit \
         (setting max_condition)",
        problem.arms()[arm].name
    );
    let mut d = no_answer(problem, method, Status::Singular, 0, vec![note]);
    d.singular_arm = Some((arm, condition));
    d
}

/// A distribution without wrenches (a solver that produced no iterate).
pub(crate) fn no_answer(
    problem: &Problem,
    method: Method,
    status: Status,
    iterations: usize,
    notes: Vec<String>,
) -> Distribution {
    let n = problem.n_arms();
    Distribution {
        method,
        status,
        arms: problem.names().clone(),
        wrenches: DMatrix::zeros(problem.m(), 0),
        torques: Vec::new(),
        powers: Vec::new(),
        total_power: 0.0,
        power_caps: problem.arms().iter().map(|a| a.power_cap).collect(),
        multipliers: Multipliers::default(),
        active_set: Vec::new(),
        active_set_names: Vec::new(),
        cap_scale_needed: None,
        internal_wrench: DMatrix::zeros(problem.m(), 0),
        internal_wrench_norm: Vec::new(),
        torque_utilisation: vec![None; n],
        singular_arm: None,
        iterations,
        solve_time_ns: 0,
        notes: notes.into_iter().map(Cow::Owned).collect(),
    }
}
