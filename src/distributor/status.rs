//! Solver outcomes, methods and settings: values, not errors.

use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;

/// How a solve ended. Only `Optimal` means the returned distribution satisfies every
/// constraint the method enforces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The method's optimum (for `equal`, the baseline itself).
    Optimal,
    /// No distribution meets the caps (and, for `socp`, the torque limits).
    /// `cap_scale_needed` = `s* > 1` says how much larger the caps would have to be; the
    /// returned wrenches are the balanced distribution (the least-overloaded one) for
    /// reference.
    Infeasible,
    /// An arm's Jacobian is past the condition-number limit ([`Settings::max_condition`]);
    /// no wrenches are returned.
    Singular,
    /// The iteration limit was reached before the tolerance; the wrenches are the last iterate.
    IterationLimit,
}

impl Status {
    /// The lower-case name used in JSON (`optimal`, `infeasible`, ...).
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Optimal => "optimal",
            Status::Infeasible => "infeasible",
            Status::Singular => "singular",
            Status::IterationLimit => "iteration_limit",
        }
    }
}

impl fmt::Display for Status {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

/// The load-distribution methods.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Closed-form minimum power, no caps (29)-(38) and its general form.
    Unconstrained,
    /// The paper's active-set algorithm (40)-(49), faithfully: exponential in N.
    Paper,
    /// Exact power-capped optimum by Newton on the concave dual (THEORY.md, case 2); with
    /// torque limits, the exact optimum under caps and limits together (`dual_limits.rs`).
    Dual,
    /// Conic (SOCP) formulation solved by Clarabel: power caps and torque limits together.
    Socp,
    /// Smallest common cap scale `s*` and its (min-max load ratio) distribution.
    Balanced,
    /// Baseline `F_k = w_obj / N`.
    Equal,
}

impl Method {
    /// Every method, in documentation order.
    pub const ALL: [Method; 6] =
        [Method::Unconstrained, Method::Paper, Method::Dual, Method::Socp, Method::Balanced, Method::Equal];

    /// The lower-case name used on the command line and in JSON.
    pub fn as_str(self) -> &'static str {
        match self {
            Method::Unconstrained => "unconstrained",
            Method::Paper => "paper",
            Method::Dual => "dual",
            Method::Socp => "socp",
            Method::Balanced => "balanced",
            Method::Equal => "equal",
        }
    }

    /// True for the methods that enforce power caps.
    pub fn enforces_caps(self) -> bool {
        matches!(self, Method::Paper | Method::Dual | Method::Socp | Method::Balanced)
    }

    /// True for the methods that enforce torque limits.
    pub fn enforces_torque_limits(self) -> bool {
        matches!(self, Method::Dual | Method::Socp)
    }
}

impl fmt::Display for Method {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.as_str())
    }
}

impl FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Method::ALL.iter().copied().find(|m| m.as_str() == s).ok_or_else(|| {
            let names: Vec<&str> = Method::ALL.iter().map(|m| m.as_str()).collect();
            format!("unknown method `{s}`; valid methods: {}", names.join(", "))
        })
    }
}

/// Solver settings: one struct, every field defaulted.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct Settings {
    /// Largest accepted condition number of `J_k W_k^{1/2}` (estimated as
    /// `sqrt(||A_k||_F ||A_k^-1||_F)`, within a factor `sqrt(m)` of the 2-norm one); past it
    /// the status is `singular`. Default 1e6.
    pub max_condition: f64,
    /// Relative optimality / feasibility tolerance of the iterative methods. Default 1e-10.
    pub tolerance: f64,
    /// Iteration limit of the iterative methods (Newton steps, root-find steps). Default 200.
    pub max_iterations: usize,
    /// Largest N the exponential `paper` method accepts (2^N subsets). Default 12.
    pub paper_max_arms: usize,
    /// Characteristic length rho (m) of the internal-wrench metric (see `internal.rs`):
    /// how moments are shared between force couples and pure moments. Default 1.
    pub internal_length: f64,
    /// Report `cap_scale_needed` (s*) on every capped result, whatever the method (also
    /// `unconstrained` and `equal`; O(N m^2) per Newton step, `cap_scale.rs`). Default true.
    /// With false, s* is reported only when the method computes it anyway (binding or
    /// infeasible caps on `dual`'s cap-only path; not on its warm-started torque-limited
    /// path), which saves a Newton solve per call; the control loop of `coload run` uses false
    /// between recorded ticks.
    pub report_cap_scale: bool,
    /// Report the internal (squeezing) wrenches (`internal.rs`) on every result. Default true.
    /// With false, `internal_wrench` is m x 0 and `internal_wrench_norm` empty, which saves the
    /// decomposition (a few hundred ns at N = 3); the control loop of `coload run` uses false
    /// between recorded ticks.
    pub report_internal_wrench: bool,
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            max_condition: 1e6,
            tolerance: 1e-10,
            max_iterations: 200,
            paper_max_arms: 12,
            internal_length: 1.0,
            report_cap_scale: true,
            report_internal_wrench: true,
        }
    }
}
