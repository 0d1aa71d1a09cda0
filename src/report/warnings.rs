//! The `warnings` of a run's summary: what a reader of a `completed` run must know before
//! trusting its figures. One entry per kind, with the steps it concerns; the run builds them
//! from its accumulators at the end (`sim/run/tally/warnings.rs`).
//!
//! A script can rely on the kinds (`kind` in the JSON, snake case) and on `coload run
//! --strict`, which exits 7 when a `completed` run has any warning.

use serde::Serialize;

/// What a warning is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WarningKind {
    /// Steps on which no distribution could meet the caps (`s* > 1`).
    CapsInfeasible,
    /// Steps on which no distribution could hold the torque limits with the caps as given
    /// (the distribution reported `torque_scale_needed > 1`; the caps alone were feasible).
    TorqueLimitsInfeasible,
    /// Arms over their cap on steps whose caps could have been met (the method ignores caps,
    /// or stopped short of them).
    OverCap,
    /// Arms over a joint torque limit (any reason: a method that ignores the limits, or the
    /// fallback of an infeasible step).
    OverTorqueLimit,
    /// An actuator's control or force range clamped the torque the distributor asked for:
    /// the distribution was not applied as planned.
    ActuatorClamped,
    /// The solver stopped at its iteration limit (its last iterate was applied).
    IterationLimit,
    /// MuJoCo's joint-limit constraint was active on an arm joint: a force the distributor
    /// does not know about acted on the arm, so planned and transmitted wrenches differ.
    JointLimit,
    /// An arm's `torque_limit` exceeds what its motor delivers (the scene's force or control
    /// range): MuJoCo saturates the motor below the distributor's limit (not about steps).
    TorqueLimitAboveMotor,
    /// The settle phase is shorter than the welds need to take up the load: under 10 weld
    /// time constants, or the planned-vs-transmitted wrench error of the first
    /// `START_WINDOW_S` of the run above `START_WRENCH_LIMIT`.
    ShortSettle,
    /// The planned-vs-transmitted wrench error of the first `START_WINDOW_S` of the run above
    /// `START_WRENCH_LIMIT` although the welds had settled (the first tick's error under
    /// `SETTLED_START_LIMIT`): the soft welds lag a fast start of the trajectory.
    FastStart,
    /// The feedback's gains are unstable at the timestep (`kp dt^2` or `kd dt` too large; not
    /// about steps): the run diverges, or, if too short to, completes with meaningless figures.
    UnstableGains,
}

/// One warning.
#[derive(Debug, Clone, Serialize)]
pub struct Warning {
    pub kind: WarningKind,
    /// Steps concerned (0 when the warning is not about steps).
    pub steps: usize,
    /// For people: what happened, where, and what to do.
    pub message: String,
}

/// Settle time (s) below which a run is warned: ten time constants of the stiffest weld.
#[cfg_attr(not(feature = "sim"), allow(dead_code))] // used by the run's tally
pub fn short_settle_limit(weld_time_constant_s: f64) -> f64 {
    10.0 * weld_time_constant_s
}

/// The start of a run (s) over which the wrench error is checked for an unsettled start.
#[cfg_attr(not(feature = "sim"), allow(dead_code))] // used by the run's tally
pub const START_WINDOW_S: f64 = 0.1;

/// Planned-vs-transmitted wrench error (relative) in the first [`START_WINDOW_S`] of a run
/// above which the settle phase was too short. Measured on generated rings holding still
/// (`coload scene ring`, default settle 0.05 s, ticks at 100 Hz): 16 arms 4.4e-6, 32 arms
/// 3.4e-4, 64 arms 0.42 (0.0013 with a 0.5 s settle); every shipped experiment stays below 1e-4.
#[cfg_attr(not(feature = "sim"), allow(dead_code))] // used by the run's tally
pub const START_WRENCH_LIMIT: f64 = 0.01;

/// Wrench error (relative) of the first recorded tick (t = 0) under which the welds had taken
/// up the load, so that a larger error later in [`START_WINDOW_S`] is the motion's, not the
/// settle's. Measured: a 64-arm ring after the default 0.05 s settle 0.025 at t = 0 (0.42 at
/// 0.01 s); `tests/data/experiments/set_waypoints.yaml` (1 mm in 20 ms) 6.8e-11 at t = 0, 0.33
/// at 0.01 s with a 1 s settle.
#[cfg_attr(not(feature = "sim"), allow(dead_code))] // used by the run's tally
pub const SETTLED_START_LIMIT: f64 = START_WRENCH_LIMIT / 10.0;
