//! The summary of one run (`DIR/summary.json`, and the same as a table), and the accumulators
//! the control loop feeds step by step. Pure: the loop (`sim/run.rs`) supplies the numbers.
//!
//! Definitions (all over the steps of the run unless said otherwise):
//! - `tracking`: position error `|p_d - p|` of `O` (m) and orientation error
//!   `|log(R_d R^T)|` (rad) at the start of every step; RMS and maximum.
//! - `wrench_agreement`: at every recorded tick, `|F_transmitted - F_planned| / |F_planned|`
//!   with both stacked over all arms (2-norm of the N m-vectors, forces and moments as they
//!   are); `F_transmitted` is what each weld actually transmitted in that step (from MuJoCo's
//!   constraint forces). RMS and maximum over ticks.
//! - `model_agreement`: at every recorded tick, the controller's `J_k`, `C_k` and `w_obj`
//!   against MuJoCo's (`mj_jac`, `mj_inverse` with equality constraints off) at the same
//!   state and commanded acceleration, entrywise `max |a - b| / max(max |b|, 1)`; maximum.
//! - `arms[k]`: `power` is `tau^T W tau` (the capped quantity, (N m)^2 with unit weights);
//!   `energy` is its time integral (rectangle rule over steps); `time_over_cap_s` the time
//!   with power above the cap by more than the relative tolerance [`CAP_TOLERANCE`] on steps
//!   whose caps were feasible; `torque_utilisation_peak` the largest `|tau_j| / limit_j`.
//! - `solver`: wall time of the distributor call per step (ns): median, 99th percentile,
//!   maximum; `infeasible_steps` counts steps whose caps no distribution could meet (handled by
//!   the experiment's `on_infeasible` policy).

use std::fmt::Write as _;

use serde::Serialize;

/// Relative tolerance on a cap before a step counts as over it.
pub const CAP_TOLERANCE: f64 = 1e-6;

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Ran for the whole duration.
    Completed,
    /// The simulation blew up (non-finite state, MuJoCo's bad-acceleration warning, or the
    /// tracking error past the divergence thresholds).
    Diverged,
    /// The controller could not continue (singular arm, distributor failure, infeasible caps
    /// with `on_infeasible: stop`, a recording error).
    Failed,
    /// Stopped by the user (Ctrl-C).
    Interrupted,
}

impl RunStatus {
    /// The lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::Diverged => "diverged",
            RunStatus::Failed => "failed",
            RunStatus::Interrupted => "interrupted",
        }
    }
}

/// RMS and maximum of a stream of non-negative numbers.
#[derive(Debug, Clone, Copy, Default)]
pub struct RmsMax {
    sum_sq: f64,
    max: f64,
    n: usize,
}

impl RmsMax {
    /// Add one value (NaN counts as infinite).
    pub fn push(&mut self, v: f64) {
        let v = if v.is_nan() { f64::INFINITY } else { v.abs() };
        self.sum_sq += v * v;
        self.max = self.max.max(v);
        self.n += 1;
    }
    /// Root mean square (0 when empty).
    pub fn rms(&self) -> f64 {
        if self.n == 0 { 0.0 } else { (self.sum_sq / self.n as f64).sqrt() }
    }
    /// Maximum (0 when empty).
    pub fn max(&self) -> f64 {
        self.max
    }
    /// Number of values.
    pub fn count(&self) -> usize {
        self.n
    }
}

/// Per-arm accumulator.
#[derive(Debug, Clone)]
pub struct ArmAccumulator {
    name: String,
    power_cap: Option<f64>,
    peak: f64,
    sum: f64,
    energy: f64,
    over_cap_s: f64,
    utilisation_peak: Option<f64>,
    steps: usize,
}

impl ArmAccumulator {
    /// An arm with an optional cap; `has_limits` when it has torque limits.
    pub fn new(name: &str, power_cap: Option<f64>, has_limits: bool) -> Self {
        ArmAccumulator {
            name: name.to_owned(),
            power_cap,
            peak: 0.0,
            sum: 0.0,
            energy: 0.0,
            over_cap_s: 0.0,
            utilisation_peak: has_limits.then_some(0.0),
            steps: 0,
        }
    }

    /// One step of `dt` seconds with this power and torque utilisation; `caps_feasible` when the
    /// step's caps could be met (only then does exceeding a cap count).
    pub fn push(&mut self, power: f64, utilisation: Option<f64>, dt: f64, caps_feasible: bool) {
        self.peak = self.peak.max(power);
        self.sum += power;
        self.energy += power * dt;
        self.steps += 1;
        if caps_feasible && let Some(cap) = self.power_cap && power > cap * (1.0 + CAP_TOLERANCE) + 1e-12 {
            self.over_cap_s += dt;
        }
        if let (Some(p), Some(u)) = (self.utilisation_peak.as_mut(), utilisation) {
            *p = p.max(u);
        }
    }

    fn summary(&self) -> ArmSummary {
        ArmSummary {
            name: self.name.clone(),
            power_peak: self.peak,
            power_mean: if self.steps == 0 { 0.0 } else { self.sum / self.steps as f64 },
            energy: self.energy,
            power_cap: self.power_cap,
            time_over_cap_s: self.over_cap_s,
            torque_utilisation_peak: self.utilisation_peak,
        }
    }
}

/// `tracking` of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct Tracking {
    pub position_rms_m: f64,
    pub position_max_m: f64,
    pub orientation_rms_rad: f64,
    pub orientation_max_rad: f64,
}

/// `wrench_agreement` of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct WrenchAgreement {
    pub rms_rel_error: f64,
    pub max_rel_error: f64,
    /// Recorded ticks compared.
    pub ticks: usize,
}

/// `model_agreement` of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct ModelAgreement {
    /// Maximum over ticks, arms and the three quantities.
    pub max_rel_error: f64,
    pub jacobian: f64,
    pub bias: f64,
    pub object_wrench: f64,
    /// Recorded ticks compared.
    pub ticks: usize,
}

/// One arm in the summary.
#[derive(Debug, Clone, Serialize)]
pub struct ArmSummary {
    pub name: String,
    pub power_peak: f64,
    pub power_mean: f64,
    pub energy: f64,
    pub power_cap: Option<f64>,
    pub time_over_cap_s: f64,
    pub torque_utilisation_peak: Option<f64>,
}

/// `total` of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct Total {
    pub energy: f64,
    pub power_peak: f64,
}

/// `solver` of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct SolverSummary {
    pub method: String,
    pub median_ns: u64,
    pub p99_ns: u64,
    pub max_ns: u64,
    pub infeasible_steps: usize,
    /// Steps that hit the iteration limit (their distribution was still applied).
    pub iteration_limit_steps: usize,
}

/// The whole `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub name: String,
    pub experiment: String,
    pub scene: String,
    pub status: RunStatus,
    /// Why the run stopped early, or a remark on a completed run (actuator clamping); absent
    /// when there is nothing to say.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Sim time (s) at which it stopped early.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped_at_s: Option<f64>,
    pub steps: usize,
    pub timestep_s: f64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub realtime_factor: f64,
    pub model: String,
    pub seed: u64,
    pub tracking: Tracking,
    pub wrench_agreement: WrenchAgreement,
    pub model_agreement: ModelAgreement,
    pub arms: Vec<ArmSummary>,
    pub total: Total,
    pub solver: SolverSummary,
    /// Files written next to the summary (relative names).
    pub files: Vec<String>,
}

/// Everything the loop accumulates.
#[derive(Debug, Clone, Default)]
pub struct Accumulators {
    pub position: RmsMax,
    pub orientation: RmsMax,
    pub wrench: RmsMax,
    pub model_jacobian: f64,
    pub model_bias: f64,
    pub model_object: f64,
    pub model_ticks: usize,
    pub arms: Vec<ArmAccumulator>,
    pub total_peak: f64,
    pub total_energy: f64,
    pub solve_ns: Vec<u64>,
    pub infeasible_steps: usize,
    pub iteration_limit_steps: usize,
}

/// The larger of two errors, NaN counting as infinite.
pub fn worse(a: f64, b: f64) -> f64 {
    let f = |x: f64| if x.is_nan() { f64::INFINITY } else { x };
    f(a).max(f(b))
}

impl Accumulators {
    /// Record one step's total power.
    pub fn push_total(&mut self, power: f64, dt: f64) {
        self.total_peak = self.total_peak.max(power);
        self.total_energy += power * dt;
    }

    /// Record one tick's model agreement.
    pub fn push_model(&mut self, jacobian: f64, bias: f64, object: f64) {
        self.model_jacobian = worse(self.model_jacobian, jacobian);
        self.model_bias = worse(self.model_bias, bias);
        self.model_object = worse(self.model_object, object);
        self.model_ticks += 1;
    }

    /// The summary's statistics parts.
    pub fn tracking(&self) -> Tracking {
        Tracking {
            position_rms_m: self.position.rms(),
            position_max_m: self.position.max(),
            orientation_rms_rad: self.orientation.rms(),
            orientation_max_rad: self.orientation.max(),
        }
    }

    /// `wrench_agreement`.
    pub fn wrench_agreement(&self) -> WrenchAgreement {
        WrenchAgreement { rms_rel_error: self.wrench.rms(), max_rel_error: self.wrench.max(), ticks: self.wrench.count() }
    }

    /// `model_agreement`.
    pub fn model_agreement(&self) -> ModelAgreement {
        ModelAgreement {
            max_rel_error: worse(worse(self.model_jacobian, self.model_bias), self.model_object),
            jacobian: self.model_jacobian,
            bias: self.model_bias,
            object_wrench: self.model_object,
            ticks: self.model_ticks,
        }
    }

    /// `arms`.
    pub fn arm_summaries(&self) -> Vec<ArmSummary> {
        self.arms.iter().map(ArmAccumulator::summary).collect()
    }

    /// `solver` for `method`.
    pub fn solver(&self, method: &str) -> SolverSummary {
        let mut t = self.solve_ns.clone();
        t.sort_unstable();
        let pick = |q: f64| if t.is_empty() { 0 } else { t[((t.len() - 1) as f64 * q).round() as usize] };
        SolverSummary {
            method: method.to_owned(),
            median_ns: pick(0.5),
            p99_ns: pick(0.99),
            max_ns: t.last().copied().unwrap_or(0),
            infeasible_steps: self.infeasible_steps,
            iteration_limit_steps: self.iteration_limit_steps,
        }
    }
}

fn opt(v: Option<f64>, prec: usize) -> String {
    v.map_or_else(|| "-".to_owned(), |x| format!("{x:.prec$}"))
}

/// The summary as a table for people.
pub fn render_table(s: &RunSummary) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "run {}   scene {}   model {}   method {}", s.name, s.scene, s.model, s.solver.method);
    let _ = write!(o, "status {}   steps {}   sim {:.3} s   wall {:.3} s   realtime x{:.1}", s.status.as_str(), s.steps, s.sim_time_s, s.wall_time_s, s.realtime_factor);
    if let Some(t) = s.stopped_at_s {
        let _ = write!(o, "   stopped at {t:.4} s");
    }
    o.push('\n');
    if let Some(r) = &s.reason {
        let _ = writeln!(o, "reason: {r}");
    }
    let t = &s.tracking;
    let _ = writeln!(
        o,
        "tracking      position rms {:.3e} m  max {:.3e} m   orientation rms {:.3e} rad  max {:.3e} rad",
        t.position_rms_m, t.position_max_m, t.orientation_rms_rad, t.orientation_max_rad
    );
    let w = &s.wrench_agreement;
    let _ = writeln!(o, "wrenches      planned vs transmitted: rms {:.3e}  max {:.3e} (relative, {} ticks)", w.rms_rel_error, w.max_rel_error, w.ticks);
    let m = &s.model_agreement;
    let _ = writeln!(
        o,
        "model         vs MuJoCo: max {:.3e} (J {:.1e}, C {:.1e}, w_obj {:.1e}; {} ticks)",
        m.max_rel_error, m.jacobian, m.bias, m.object_wrench, m.ticks
    );
    let v = &s.solver;
    let _ = writeln!(
        o,
        "solver        median {:.2} us  p99 {:.2} us  max {:.2} us   infeasible steps {}   iteration-limit steps {}",
        v.median_ns as f64 / 1e3,
        v.p99_ns as f64 / 1e3,
        v.max_ns as f64 / 1e3,
        v.infeasible_steps,
        v.iteration_limit_steps
    );
    let _ = writeln!(o, "{:<8} {:>12} {:>12} {:>12} {:>10} {:>8} {:>12} {:>10}", "arm", "power peak", "power mean", "energy", "cap", "peak/cap", "over cap s", "tau/limit");
    for a in &s.arms {
        let ratio = a.power_cap.filter(|c| *c > 0.0).map(|c| a.power_peak / c);
        let _ = writeln!(
            o,
            "{:<8} {:>12.4} {:>12.4} {:>12.4} {:>10} {:>8} {:>12.4} {:>10}",
            a.name,
            a.power_peak,
            a.power_mean,
            a.energy,
            opt(a.power_cap, 2),
            opt(ratio, 3),
            a.time_over_cap_s,
            opt(a.torque_utilisation_peak, 3)
        );
    }
    let _ = writeln!(o, "{:<8} {:>12.4} {:>12} {:>12.4}", "total", s.total.power_peak, "", s.total.energy);
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rms_max_and_percentiles() {
        let mut r = RmsMax::default();
        for v in [3.0, -4.0] {
            r.push(v);
        }
        assert!((r.rms() - (12.5f64).sqrt()).abs() < 1e-15);
        assert_eq!(r.max(), 4.0);
        let a = Accumulators { solve_ns: (1..=100).rev().collect(), ..Accumulators::default() };
        let s = a.solver("dual");
        assert_eq!((s.median_ns, s.p99_ns, s.max_ns), (51, 99, 100));
    }

    #[test]
    fn over_cap_counts_only_feasible_steps() {
        let mut a = ArmAccumulator::new("a0", Some(10.0), true);
        a.push(10.0, Some(0.5), 0.001, true);
        a.push(11.0, Some(0.9), 0.001, true);
        a.push(12.0, Some(0.7), 0.001, false);
        let s = a.summary();
        assert!((s.time_over_cap_s - 0.001).abs() < 1e-15);
        assert_eq!(s.power_peak, 12.0);
        assert_eq!(s.torque_utilisation_peak, Some(0.9));
        assert!((s.energy - 0.033).abs() < 1e-12);
    }
}
