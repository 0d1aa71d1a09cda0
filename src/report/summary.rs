//! The summary of one run (`DIR/summary.json`, and the same as a table): its types, the
//! definitions of its figures, and the table. Pure: the run loop's accumulators
//! (`sim/run/tally.rs`) produce these parts.
//!
//! Definitions (all over the steps of the run unless said otherwise). A figure that was not
//! measured (a run that stopped before its first step or tick, `control.model: mujoco`
//! compared with itself) is `null` in the JSON and `-` in the table, never 0.
//! - `tracking`: position error `|p_d - p|` of the reference point (m) and orientation error
//!   `|log(R_d R^T)|` (rad) at the start of every step; RMS and maximum.
//! - `wrench_agreement`: at every recorded tick, `|F_transmitted - F_planned| / |F_planned|`
//!   with both stacked over all arms (2-norm of the N m-vectors, forces and moments as they
//!   are); `F_transmitted` is what each weld actually transmitted in that step (from MuJoCo's
//!   constraint forces). RMS and maximum over ticks.
//! - `model_agreement`: at every recorded tick, the controller's `J_k`, `C_k` and `w_obj`
//!   against MuJoCo's (`mj_jac`'s formula on each arm's dof chain, the same numbers as
//!   `mj_jac`; `mj_inverse` with equality constraints off) at the same state and commanded
//!   acceleration, entrywise `max |a - b| / max(max |b|, 1)`; maximum.
//!   `null` with `control.model: mujoco` (MuJoCo against itself is not a measurement).
//! - `caps` (when any arm has a cap): steps whose caps no distribution could meet
//!   (`s* > 1 + 1e-6`, whatever the method), and the largest `s*` seen and when, over the
//!   steps on which it was computed (every recorded tick, and every step on which a cap binds
//!   or is exceeded). Steps on which the torque limits, not the caps, could not hold are not
//!   counted here but in `torque_limits`.
//! - `torque_limits` (when any arm has torque limits): steps whose distribution reported
//!   `torque_scale_needed > 1` (the limits cannot hold with the caps as given), and the
//!   largest such scale and when.
//! - `arms[k]`: `power` is `tau^T W tau` of the commanded torques (the capped quantity,
//!   (N m)^2 with unit weights); `energy` its time integral (rectangle rule over steps);
//!   `time_over_cap_s` the time with power above the cap by more than the relative tolerance
//!   [`CAP_TOLERANCE`] on **every** step, whatever the method and the reason, split into
//!   `time_over_cap_feasible_s` (some distribution could have met the caps) and
//!   `time_over_cap_infeasible_s` (none could); `torque_utilisation_peak` the largest
//!   `|tau_j| / limit_j` and `time_over_torque_limit_s` the time above 1 + 1e-6;
//!   `clamped_steps` the steps on which an actuator's range clamped one of its torques;
//!   `time_at_joint_limit_s` the time on which MuJoCo's joint-limit constraint was active on
//!   any of its joints (a row `mjCNSTR_LIMIT_JOINT` with a force > 0; `null` when the arm has
//!   no limited joint) and `first_joint_limit` the first such step `{t_s, joint, side,
//!   limit}` (`null` when none). The distributor does not model that constraint: while it
//!   acts, the planned and transmitted wrenches differ by what it pushes.
//! - `solver`: wall time of the distributor call per step (ns): median, 99th percentile,
//!   maximum; `infeasible_steps` counts the steps the method itself reported infeasible.
//! - `mujoco`: MuJoCo's options as the run used them (`experiment::mujoco::MujocoOptions`).
//! - `warnings`: what a reader of a `completed` run must know (infeasible caps, caps or
//!   limits exceeded, clamped actuators, iteration limits, a short settle phase), one entry
//!   per kind with its step count; `coload run --strict` exits 7 when there is any.

use std::fmt::Write as _;

use serde::Serialize;

use super::table::{Column, Table, fixed, or_dash, significant};
pub use super::warnings::{Warning, WarningKind};

/// Relative tolerance on a cap (and on a torque limit) before a step counts as over it.
pub const CAP_TOLERANCE: f64 = 1e-6;

/// `v` over `cap` by more than the relative tolerance [`CAP_TOLERANCE`] (and 1e-12 absolute).
pub fn over(v: f64, cap: f64) -> bool {
    v > cap * (1.0 + CAP_TOLERANCE) + 1e-12
}

/// Sim time (s) of `steps` steps of `dt`, rounded to 1 ns so that it prints as it reads
/// (`14615 * 0.001` is 14.615, not 14.614999999999998). Every time in the summary is a step
/// count through this.
pub fn steps_to_time(steps: usize, dt: f64) -> f64 {
    let t = steps as f64 * dt;
    let r = (t * 1e9).round() / 1e9;
    if r.is_finite() { r } else { t }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RunStatus {
    /// Ran for the whole duration.
    Completed,
    /// The simulation blew up (non-finite state, MuJoCo's bad-acceleration warning, the
    /// tracking error past the divergence thresholds, or the arms driven into a singular
    /// configuration by an unstable controller).
    Diverged,
    /// The controller could not continue (singular arm, distributor failure, infeasible caps
    /// with `on_infeasible: stop`, a recording error).
    Failed,
    /// Stopped by a signal (Ctrl-C, SIGTERM, SIGHUP).
    Interrupted,
    /// The disk filled up while recording: the figures are printed, the recording is cut
    /// where the reason says.
    DiskFull,
}

impl RunStatus {
    /// The lower-case name.
    pub fn as_str(self) -> &'static str {
        match self {
            RunStatus::Completed => "completed",
            RunStatus::Diverged => "diverged",
            RunStatus::Failed => "failed",
            RunStatus::Interrupted => "interrupted",
            RunStatus::DiskFull => "disk_full",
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
    /// Steps measured.
    pub steps: usize,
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

/// `caps` of the summary (present when any arm has a power cap).
#[derive(Debug, Clone, Serialize)]
pub struct CapsSummary {
    /// Steps whose caps no distribution could meet (`s* > 1 + 1e-6`), whatever the method.
    pub infeasible_steps: usize,
    /// Their time (s).
    pub infeasible_time_s: f64,
    /// Largest s* (the smallest common scale of the caps that would make them feasible).
    pub cap_scale_max: Option<f64>,
    /// Sim time (s) of that step.
    pub cap_scale_max_at_s: Option<f64>,
    /// Steps on which s* was computed.
    pub cap_scale_steps: usize,
}

/// `torque_limits` of the summary (present when any arm has torque limits).
#[derive(Debug, Clone, Serialize)]
pub struct TorqueLimitsSummary {
    /// Steps whose limits could not hold with the caps as given (the distribution reported
    /// `torque_scale_needed > 1`); not counted in `caps.infeasible_steps`.
    pub infeasible_steps: usize,
    /// Their time (s).
    pub infeasible_time_s: f64,
    /// Largest `torque_scale_needed` (the smallest common scale of the limits that would
    /// make the step feasible); `null` when no step reported one.
    pub torque_scale_max: Option<f64>,
    /// Sim time (s) of that step.
    pub torque_scale_max_at_s: Option<f64>,
}

/// One arm in the summary.
#[derive(Debug, Clone, Serialize)]
pub struct ArmSummary {
    pub name: String,
    pub power_peak: Option<f64>,
    pub power_peak_at_s: Option<f64>,
    pub power_mean: Option<f64>,
    pub energy: Option<f64>,
    pub power_cap: Option<f64>,
    /// `power_peak / power_cap`.
    pub peak_over_cap: Option<f64>,
    pub time_over_cap_s: Option<f64>,
    pub time_over_cap_feasible_s: Option<f64>,
    pub time_over_cap_infeasible_s: Option<f64>,
    pub torque_utilisation_peak: Option<f64>,
    pub time_over_torque_limit_s: Option<f64>,
    pub clamped_steps: usize,
    /// Time (s) with MuJoCo's joint-limit constraint active on any of the arm's joints;
    /// `null` when the arm has no limited joint.
    pub time_at_joint_limit_s: Option<f64>,
    /// The first step with an active joint limit; `null` when none.
    pub first_joint_limit: Option<FirstJointLimit>,
}

/// `arms[k].first_joint_limit` of the summary.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FirstJointLimit {
    /// Sim time (s) of the step.
    pub t_s: f64,
    /// The joint (e.g. `a0_j5`; the first active one of the arm at that step).
    pub joint: String,
    /// `lower` or `upper`: the end of the range it reached.
    pub side: String,
    /// That end of the range (rad or m).
    pub limit: f64,
}

/// `total` of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct Total {
    pub energy: Option<f64>,
    pub power_peak: Option<f64>,
}

/// `solver` of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct SolverSummary {
    pub method: String,
    /// Steps solved.
    pub steps: usize,
    pub median_ns: Option<u64>,
    pub p99_ns: Option<u64>,
    pub max_ns: Option<u64>,
    /// Steps the method reported as infeasible.
    pub infeasible_steps: usize,
    /// Steps that hit the iteration limit (their distribution was still applied).
    pub iteration_limit_steps: usize,
}

/// A payload: mass (kg), centre of mass (m, body frame) and inertia about it (kg m^2, body
/// frame, `[ixx, iyy, izz, ixy, ixz, iyz]`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PayloadSummary {
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [f64; 6],
}

impl PayloadSummary {
    /// From a mass, a centre of mass and a (symmetric) inertia matrix.
    pub fn new(mass: f64, com: &nalgebra::Vector3<f64>, i: &nalgebra::Matrix3<f64>) -> PayloadSummary {
        PayloadSummary { mass, com: [com.x, com.y, com.z], inertia: [i[(0, 0)], i[(1, 1)], i[(2, 2)], i[(0, 1)], i[(0, 2)], i[(1, 2)]] }
    }
}

/// `belief` of the summary: the payload the native controller used (`object` beliefs and
/// `object.perturb` applied) and the scene's, which MuJoCo simulated.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Belief {
    pub mass: f64,
    pub com: [f64; 3],
    pub inertia: [f64; 6],
    /// The scene's payload.
    pub scene: PayloadSummary,
}

/// The whole `summary.json`.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    pub name: String,
    pub experiment: String,
    pub scene: String,
    /// SHA-256 of the scene as MuJoCo compiled it (every file it read).
    pub scene_sha256: String,
    pub status: RunStatus,
    /// Why the run stopped early; absent when it completed.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reason: Option<String>,
    /// Sim time (s) at which it stopped early (from the step count: it reads as it prints).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stopped_at_s: Option<f64>,
    /// Whether it stopped while settling (before the first step of the run).
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub stopped_while_settling: bool,
    pub steps: usize,
    pub timestep_s: f64,
    pub sim_time_s: f64,
    /// Wall-clock time (s) of the stepping loop: `steps` steps, without the setup before it.
    pub wall_time_s: f64,
    /// Wall-clock time (s) of the run's setup before the loop: MuJoCo's data at keyframe
    /// `grasp`, the oracle, the distributors, the recorders' start and the settle phase
    /// (`control.settle`). Not the plan (scene compile, reach check, done before the run).
    pub setup_time_s: f64,
    pub realtime_factor: Option<f64>,
    pub model: String,
    /// MuJoCo's solver and integrator options the run used (the scene's, with the
    /// experiment's `mujoco:` applied, read back from the compiled model).
    pub mujoco: crate::experiment::mujoco::MujocoOptions,
    pub seed: u64,
    /// The values given outside the experiment file (`--duration`, `--method`, `--set`), in
    /// the order applied, each `{key, value, origin}`; empty when none.
    pub overrides: Vec<crate::experiment::Override>,
    /// The waypoints a `random_waypoints` trajectory drew from `seed`, in the `waypoints`
    /// format (`{time, position, rotation_deg}`: s, m and deg, world frame, from the start
    /// pose); absent for the other trajectories.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub drawn_waypoints: Option<Vec<crate::experiment::trajectory::WaypointSpec>>,
    /// The payload the controller believed and the scene's; `null` with `control.model: mujoco`
    /// (the controller then uses MuJoCo's model, the scene's payload).
    pub belief: Option<Belief>,
    /// What a reader of the figures must know; empty when nothing.
    pub warnings: Vec<Warning>,
    pub tracking: Option<Tracking>,
    pub wrench_agreement: Option<WrenchAgreement>,
    /// `null` when not measured (see `model_agreement_note`).
    pub model_agreement: Option<ModelAgreement>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub model_agreement_note: Option<String>,
    pub caps: Option<CapsSummary>,
    /// `null` when no arm has torque limits.
    pub torque_limits: Option<TorqueLimitsSummary>,
    pub arms: Vec<ArmSummary>,
    pub total: Total,
    pub solver: SolverSummary,
    /// Files written next to the summary (relative names).
    pub files: Vec<String>,
}

fn opt_us(v: Option<u64>) -> String {
    or_dash(v, |x| format!("{:.2}", x as f64 / 1e3))
}

/// A real-time factor as the table prints it: `x` and two significant digits, at least one
/// decimal (`x12.3`, `x1.4`, `x0.046`; never `x0.0`).
pub fn realtime(r: f64) -> String {
    format!("x{}", significant(r, 2, 1))
}

/// A tolerance in exponent form (`1e-8`), and 0 as `0` (not `0e0`, nor `-0e0` for a negative zero).
fn sci(x: f64) -> String {
    if x == 0.0 { "0".to_owned() } else { format!("{x:e}") }
}

/// The table's line of MuJoCo's options.
fn mujoco_line(m: &crate::experiment::mujoco::MujocoOptions) -> String {
    format!(
        "mujoco        {} {} iterations tol {}  ls {} tol {}  noslip {}  jacobian {}  {}  cone {}  impratio {}  dt {} s",
        name(&m.solver),
        m.iterations,
        sci(m.tolerance),
        m.ls_iterations,
        sci(m.ls_tolerance),
        m.noslip_iterations,
        name(&m.jacobian),
        name(&m.integrator),
        name(&m.cone),
        m.impratio,
        m.timestep_s
    )
}

/// The snake-case name a value has in the file and the JSON (`implicitfast`).
pub(crate) fn name<T: Serialize>(v: &T) -> String {
    serde_json::to_value(v).ok().and_then(|v| v.as_str().map(str::to_owned)).unwrap_or_default()
}

/// The summary as a table for people.
pub fn render_table(s: &RunSummary) -> String {
    let mut o = String::new();
    let _ = writeln!(o, "run {}   scene {}   model {}   method {}", s.name, s.scene, s.model, s.solver.method);
    let rt = or_dash(s.realtime_factor, realtime);
    let _ = write!(o, "status {}   steps {}   sim {:.3} s   wall {:.3} s   realtime {rt}", s.status.as_str(), s.steps, s.sim_time_s, s.wall_time_s);
    if let Some(t) = s.stopped_at_s {
        let _ = write!(o, "   stopped at {t} s{}", if s.stopped_while_settling { " (while settling)" } else { "" });
    }
    if !s.warnings.is_empty() {
        let _ = write!(o, "   WARNINGS {}", s.warnings.len());
    }
    o.push('\n');
    if !s.overrides.is_empty() {
        let _ = writeln!(o, "overrides: {}", s.overrides.iter().map(|v| v.origin.as_str()).collect::<Vec<_>>().join("  "));
    }
    if let Some(r) = &s.reason {
        let _ = writeln!(o, "reason: {r}");
    }
    for w in &s.warnings {
        let _ = writeln!(o, "warning: {}", w.message);
    }
    match &s.tracking {
        Some(t) => {
            let _ = writeln!(
                o,
                "tracking      position rms {:.3e} m  max {:.3e} m   orientation rms {:.3e} rad  max {:.3e} rad",
                t.position_rms_m, t.position_max_m, t.orientation_rms_rad, t.orientation_max_rad
            );
        }
        None => o.push_str("tracking      -   (no step was run)\n"),
    }
    match &s.wrench_agreement {
        Some(w) => {
            let _ = writeln!(o, "wrenches      planned vs transmitted: rms {:.3e}  max {:.3e} (relative, {} ticks)", w.rms_rel_error, w.max_rel_error, w.ticks);
        }
        None => o.push_str("wrenches      planned vs transmitted: -   (no tick was measured)\n"),
    }
    match (&s.model_agreement, &s.model_agreement_note) {
        (Some(m), _) => {
            let _ = writeln!(
                o,
                "model         vs MuJoCo: max {:.3e} (J {:.1e}, C {:.1e}, w_obj {:.1e}; {} ticks)",
                m.max_rel_error, m.jacobian, m.bias, m.object_wrench, m.ticks
            );
        }
        (None, Some(n)) => {
            let _ = writeln!(o, "model         vs MuJoCo: not measured ({n})");
        }
        (None, None) => o.push_str("model         vs MuJoCo: -   (no tick was measured)\n"),
    }
    let _ = writeln!(o, "{}", mujoco_line(&s.mujoco));
    let v = &s.solver;
    let _ = writeln!(
        o,
        "solver        median {} us  p99 {} us  max {} us   infeasible steps {}   iteration-limit steps {}",
        opt_us(v.median_ns),
        opt_us(v.p99_ns),
        opt_us(v.max_ns),
        v.infeasible_steps,
        v.iteration_limit_steps
    );
    if let Some(c) = &s.caps {
        let at = c.cap_scale_max_at_s.map_or_else(String::new, |t| format!(" at {t} s"));
        let _ = writeln!(
            o,
            "caps          infeasible on {} steps ({} s)   largest s* {}{at}",
            c.infeasible_steps,
            c.infeasible_time_s,
            fixed(c.cap_scale_max, 4)
        );
    }
    if let Some(l) = &s.torque_limits {
        let at = l.torque_scale_max_at_s.map_or_else(String::new, |t| format!(" at {t} s"));
        let _ = writeln!(
            o,
            "torque limits infeasible on {} steps ({} s)   largest scale {}{at}",
            l.infeasible_steps,
            l.infeasible_time_s,
            fixed(l.torque_scale_max, 4)
        );
    }
    let arms = Table::new([
        Column::left(8),
        Column::right(12),
        Column::right(12),
        Column::right(12),
        Column::right(10),
        Column::right(8),
        Column::right(10),
        Column::right(10),
        Column::right(9),
        Column::right(9),
        Column::right(10),
    ]);
    arms.row(
        &mut o,
        &[&"arm", &"power peak", &"power mean", &"energy", &"cap", &"peak/cap", &"over cap s", &"(infeas.)", &"tau/limit", &"over lim s", &"at q lim s"],
    );
    for a in &s.arms {
        arms.row(
            &mut o,
            &[
                &a.name,
                &fixed(a.power_peak, 4),
                &fixed(a.power_mean, 4),
                &fixed(a.energy, 4),
                &fixed(a.power_cap, 2),
                &fixed(a.peak_over_cap, 3),
                &fixed(a.time_over_cap_s, 3),
                &fixed(a.time_over_cap_infeasible_s, 3),
                &fixed(a.torque_utilisation_peak, 3),
                &fixed(a.time_over_torque_limit_s, 3),
                &fixed(a.time_at_joint_limit_s, 3),
            ],
        );
    }
    for a in &s.arms {
        if let Some(f) = &a.first_joint_limit {
            let _ = writeln!(o, "joint limit   {}: first at t = {} s, `{}` at its {} limit {}", a.name, f.t_s, f.joint, f.side, f.limit);
        }
    }
    arms.row(&mut o, &[&"total", &fixed(s.total.power_peak, 4), &"", &fixed(s.total.energy, 4)]);
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn small_realtime_factors_read_as_what_they_are() {
        // The 64-arm ring of issue 12 ran at 0.046 of real time; `x{:.1}` printed `x0.0`.
        assert_eq!(realtime(0.046), "x0.046");
        assert_eq!(realtime(0.30), "x0.30");
        assert_eq!(realtime(12.3), "x12.3");
    }

    #[test]
    fn the_mujoco_line_names_every_option_as_the_file_spells_it() {
        use crate::experiment::mujoco::{Cone, Integrator, Jacobian, MujocoOptions, Solver};
        let m = MujocoOptions {
            timestep_s: 0.001,
            solver: Solver::Pgs,
            iterations: 100,
            tolerance: 1e-8,
            ls_iterations: 50,
            ls_tolerance: 0.01,
            noslip_iterations: 0,
            noslip_tolerance: 1e-6,
            jacobian: Jacobian::Auto,
            integrator: Integrator::Implicitfast,
            cone: Cone::Pyramidal,
            impratio: 1.0,
        };
        assert_eq!(
            mujoco_line(&m),
            "mujoco        pgs 100 iterations tol 1e-8  ls 50 tol 1e-2  noslip 0  jacobian auto  implicitfast  cone pyramidal  impratio 1  dt 0.001 s"
        );
        // A zero tolerance (always run every iteration) reads 0, either sign, not `0e0`.
        for zero in [0.0, -0.0] {
            let line = mujoco_line(&MujocoOptions { tolerance: zero, ..m });
            assert!(line.contains("iterations tol 0  ls"), "{line}");
        }
    }
}
