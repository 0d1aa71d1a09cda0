//! The `warnings` of a run's summary: what a reader of a `completed` run must know before
//! trusting its figures. One entry per kind, with the steps it concerns; built from the
//! accumulators at the end of the run ([`collect`]).
//!
//! A script can rely on the kinds (`kind` in the JSON, snake case) and on `coload run
//! --strict`, which exits 7 when a `completed` run has any warning.

use serde::Serialize;

use super::accumulate::{Accumulators, ArmAccumulator, steps_to_time};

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
pub fn short_settle_limit(weld_time_constant_s: f64) -> f64 {
    10.0 * weld_time_constant_s
}

/// The warnings of a run of `acc` with steps of `dt`; `settle` the settle time (s) and
/// `weld_time_constant` the largest weld time constant of the scene (s), when known.
pub fn collect(acc: &Accumulators, dt: f64, settle: f64, weld_time_constant: Option<f64>) -> Vec<Warning> {
    let mut w = Vec::new();
    let t = |n: usize| steps_to_time(n, dt);
    if acc.infeasible_steps > 0 {
        let s = acc.cap_scale_max.map_or_else(String::new, |(s, k)| format!("; largest s* {s:.4} at t = {} s (the caps would have to grow by that factor)", t(k)));
        w.push(Warning {
            kind: WarningKind::CapsInfeasible,
            steps: acc.infeasible_steps,
            message: format!("caps infeasible on {} steps ({} s): no distribution could meet them{s}", acc.infeasible_steps, t(acc.infeasible_steps)),
        });
    }
    // Per-arm step counts as one warning: "a0 0.454 s, a1 0.2 s", with the largest count.
    let per_arm = |steps_of: fn(&ArmAccumulator) -> usize| -> Option<(usize, String)> {
        let over: Vec<String> = acc.arms.iter().filter(|a| steps_of(a) > 0).map(|a| format!("{} {} s", a.name(), t(steps_of(a)))).collect();
        (!over.is_empty()).then(|| (acc.arms.iter().map(steps_of).max().unwrap_or(0), over.join(", ")))
    };
    if let Some((steps, arms)) = per_arm(ArmAccumulator::over_cap_steps) {
        w.push(Warning { kind: WarningKind::OverCap, steps, message: format!("power over its cap: {arms}") });
    }
    if let Some((steps, arms)) = per_arm(ArmAccumulator::over_limit_steps) {
        w.push(Warning {
            kind: WarningKind::OverTorqueLimit,
            steps,
            message: format!("torque over a joint limit: {arms} (only `socp` enforces torque limits)"),
        });
    }
    if acc.clamped_steps > 0 {
        let arms: Vec<String> = acc.arms.iter().filter(|a| a.clamped_steps() > 0).map(|a| format!("{} {}", a.name(), a.clamped_steps())).collect();
        w.push(Warning {
            kind: WarningKind::ActuatorClamped,
            steps: acc.clamped_steps,
            message: format!(
                "actuator ranges clamped the commanded torque on {} steps (steps per arm: {}); the distribution was not applied as planned",
                acc.clamped_steps,
                arms.join(", ")
            ),
        });
    }
    if acc.iteration_limit_steps > 0 {
        w.push(Warning {
            kind: WarningKind::IterationLimit,
            steps: acc.iteration_limit_steps,
            message: format!(
                "the solver stopped at its iteration limit on {} steps (its last iterate was applied); raise distributor.settings.max_iterations",
                acc.iteration_limit_steps
            ),
        });
    }
    if let Some(tc) = weld_time_constant
        && settle < short_settle_limit(tc)
    {
        w.push(Warning {
            kind: WarningKind::ShortSettle,
            steps: 0,
            message: format!(
                "control.settle = {settle} s is shorter than 10 weld time constants ({} s): expect a transient in the transmitted wrenches at the start",
                short_settle_limit(tc)
            ),
        });
    }
    w
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::report::accumulate::{ArmAccumulator, ArmStep};

    #[test]
    fn a_clean_run_has_none_and_each_kind_is_reported() {
        let mut acc = Accumulators { arms: vec![ArmAccumulator::new("a0", Some(1.0), true)], ..Accumulators::default() };
        acc.arms[0].push(0, ArmStep { power: 0.5, torque_utilisation: Some(0.5), clamped: false }, false);
        assert!(collect(&acc, 0.001, 0.05, Some(0.002)).is_empty());
        acc.arms[0].push(1, ArmStep { power: 2.0, torque_utilisation: Some(1.5), clamped: true }, true);
        acc.infeasible_steps = 1;
        acc.clamped_steps = 1;
        acc.iteration_limit_steps = 3;
        acc.push_cap_scale(2.0, 1);
        let kinds: Vec<WarningKind> = collect(&acc, 0.001, 0.0, Some(0.002)).iter().map(|w| w.kind).collect();
        assert_eq!(
            kinds,
            [
                WarningKind::CapsInfeasible,
                WarningKind::OverCap,
                WarningKind::OverTorqueLimit,
                WarningKind::ActuatorClamped,
                WarningKind::IterationLimit,
                WarningKind::ShortSettle
            ]
        );
    }
}
