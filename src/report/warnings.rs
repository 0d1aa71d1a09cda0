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
    /// Arms over their cap on steps whose caps could have been met (the method ignores caps,
    /// or stopped short of them).
    OverCap,
    /// Arms over a joint torque limit.
    OverTorqueLimit,
    /// An actuator's control or force range clamped the torque the distributor asked for:
    /// the distribution was not applied as planned.
    ActuatorClamped,
    /// The solver stopped at its iteration limit (its last iterate was applied).
    IterationLimit,
    /// The settle phase is shorter than the welds need to take up the load.
    ShortSettle,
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
