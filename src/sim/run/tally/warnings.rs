//! The `warnings` of a run's summary (`report::warnings`: what a reader of a `completed` run
//! must know), built from the accumulators at the end of the run.

use super::{Accumulators, ArmAccumulator};
use crate::report::summary::steps_to_time;
use crate::report::warnings::{SETTLED_START_LIMIT, START_WINDOW_S, START_WRENCH_LIMIT, Warning, WarningKind, short_settle_limit};

/// `x` (relative) as a percentage with two significant digits (`42 %`, `1.3 %`, `0.0013 %`).
fn percent(x: f64) -> String {
    format!("{} %", crate::report::table::significant(100.0 * x, 2, 0))
}

impl Accumulators {
    /// The `warnings` of the run accumulated here, with steps of `dt`; `settle` the settle time
    /// (s) and `weld_time_constant` the largest weld time constant of the scene (s), when known.
    pub fn warnings(&self, dt: f64, settle: f64, weld_time_constant: Option<f64>) -> Vec<Warning> {
        let mut w = Vec::new();
        let t = |n: usize| steps_to_time(n, dt);
        if self.infeasible_steps > 0 {
            let s = self
                .cap_scale_max
                .map_or_else(String::new, |(s, k)| format!("; largest s* {s:.4} at t = {} s (the caps would have to grow by that factor)", t(k)));
            w.push(Warning {
                kind: WarningKind::CapsInfeasible,
                steps: self.infeasible_steps,
                message: format!("caps infeasible on {} steps ({} s): no distribution could meet them{s}", self.infeasible_steps, t(self.infeasible_steps)),
            });
        }
        if self.torque_infeasible_steps > 0 {
            let s = self.torque_scale_max.map_or_else(String::new, |(s, k)| {
                format!("; largest torque scale {s:.4} at t = {} s (the limits would have to grow by that factor)", t(k))
            });
            w.push(Warning {
                kind: WarningKind::TorqueLimitsInfeasible,
                steps: self.torque_infeasible_steps,
                message: format!(
                    "torque limits infeasible on {} steps ({} s): no distribution could hold them with the caps as given{s}; raise the limits (or the caps), lighten the payload or slow the trajectory",
                    self.torque_infeasible_steps,
                    t(self.torque_infeasible_steps)
                ),
            });
        }
        // Per-arm step counts as one warning: "a0 0.454 s, a1 0.2 s", with the largest count.
        let per_arm = |steps_of: fn(&ArmAccumulator) -> usize| -> Option<(usize, String)> {
            let over: Vec<String> = self.arms.iter().filter(|a| steps_of(a) > 0).map(|a| format!("{} {} s", a.name(), t(steps_of(a)))).collect();
            (!over.is_empty()).then(|| (self.arms.iter().map(steps_of).max().unwrap_or(0), over.join(", ")))
        };
        if let Some((steps, arms)) = per_arm(ArmAccumulator::over_cap_steps) {
            w.push(Warning { kind: WarningKind::OverCap, steps, message: format!("power over its cap: {arms}") });
        }
        if let Some((steps, arms)) = per_arm(ArmAccumulator::over_limit_steps) {
            w.push(Warning {
                kind: WarningKind::OverTorqueLimit,
                steps,
                message: format!("torque over a joint limit: {arms} (`dual` and `socp` enforce torque limits; `paper` and `unconstrained` ignore them)"),
            });
        }
        if self.joint_limit_steps > 0 {
            let arms: Vec<String> = self
                .arms
                .iter()
                .filter(|a| a.joint_limit_steps() > 0)
                .map(|a| {
                    let first = a.first_joint_limit().map_or_else(String::new, |(k, joint, side, limit)| {
                        format!(" (first at t = {} s: `{joint}` at its {side} limit {limit})", t(*k))
                    });
                    format!("{} {} s{first}", a.name(), t(a.joint_limit_steps()))
                })
                .collect();
            w.push(Warning {
                kind: WarningKind::JointLimit,
                steps: self.joint_limit_steps,
                message: format!(
                    "MuJoCo's joint-limit constraint was active on {} steps ({} s): {}; the distributor does not know about this constraint, \
                     so while it pushes, the wrenches the welds transmit differ from the planned ones (the planned vs transmitted wrench \
                     errors follow from it) and the tracking suffers; keep the motion inside the joint ranges (move the arms or the start \
                     pose, slow or shorten the trajectory, widen the joint's `range` in the scene, or, for redundant arms, raise \
                     control.joint_limit_gain), or stop such runs with control.on_joint_limit: stop",
                    self.joint_limit_steps,
                    t(self.joint_limit_steps),
                    arms.join(", ")
                ),
            });
        }
        if self.clamped_steps > 0 {
            let arms: Vec<String> = self.arms.iter().filter(|a| a.clamped_steps() > 0).map(|a| format!("{} {}", a.name(), a.clamped_steps())).collect();
            w.push(Warning {
                kind: WarningKind::ActuatorClamped,
                steps: self.clamped_steps,
                message: format!(
                    "actuator ranges clamped the commanded torque on {} steps (steps per arm: {}); the distribution was not applied as planned",
                    self.clamped_steps,
                    arms.join(", ")
                ),
            });
        }
        if self.iteration_limit_steps > 0 {
            w.push(Warning {
                kind: WarningKind::IterationLimit,
                steps: self.iteration_limit_steps,
                message: format!(
                    "the solver stopped at its iteration limit on {} steps (its last iterate was applied); raise distributor.settings.max_iterations",
                    self.iteration_limit_steps
                ),
            });
        }
        let mut short = Vec::new();
        // The settle runs whole steps (`run.rs`: settle / dt, rounded): what it ran is checked,
        // and said when the rounding changed it (0.004 s of 0.01 s steps is no settle at all).
        let settle_steps = (settle / dt).round() as usize;
        let settled = steps_to_time(settle_steps, dt);
        let as_run = if settled == settle { String::new() } else { format!(" ({settle_steps} steps of {dt} s: {settled} s)") };
        if let Some(tc) = weld_time_constant
            && settled < short_settle_limit(tc)
        {
            short.push(format!(
                "control.settle = {settle} s{as_run} is shorter than 10 weld time constants ({} s): expect a transient in the transmitted wrenches at the start",
                short_settle_limit(tc)
            ));
        }
        let mut fast = None;
        // (With clamped actuators the plan was not applied, which alone makes the transmitted
        // wrench differ from it: `actuator_clamped` says so instead.)
        if let Some((e, k)) = self.start_wrench
            && e > START_WRENCH_LIMIT
            && self.clamped_steps == 0
        {
            // `push_start_wrench` sets the first tick's error with the largest.
            let first = self.first_wrench.unwrap_or(e);
            if first < SETTLED_START_LIMIT {
                // Settled at t = 0, then off: the motion's doing, which no settle helps.
                fast = Some(Warning {
                    kind: WarningKind::FastStart,
                    steps: 0,
                    message: format!(
                        "the planned-vs-transmitted wrench error reached {} in the first {START_WINDOW_S} s (at t = {} s), above {}, although the welds had taken up the load (at t = 0 it was {}): MuJoCo's soft welds lag the trajectory's fast start, which a longer control.settle does not help; start more gently (a later first waypoint, a ramp) or stiffen the welds (their solref)",
                        percent(e),
                        t(k),
                        percent(START_WRENCH_LIMIT),
                        percent(first)
                    ),
                });
            } else {
                short.push(format!(
                    "the welds had not taken up the load when the run started: the planned-vs-transmitted wrench error reached {} in the first {START_WINDOW_S} s (at t = {} s), above {}; raise control.settle (now {settle} s; a 64-arm ring needs about 0.5 s: its start transient decays with a time constant of about 75 ms)",
                    percent(e),
                    t(k),
                    percent(START_WRENCH_LIMIT)
                ));
            }
        }
        if !short.is_empty() {
            w.push(Warning { kind: WarningKind::ShortSettle, steps: 0, message: short.join("; ") });
        }
        w.extend(fast);
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::run::tally::ArmStep;

    #[test]
    fn a_clean_run_has_none_and_each_kind_is_reported() {
        let mut tally = Accumulators { arms: vec![ArmAccumulator::new("a0", Some(1.0), true)], ..Accumulators::default() };
        tally.arms[0].push(0, ArmStep { power: 0.5, torque_utilisation: Some(0.5), clamped: false }, false);
        assert!(tally.warnings(0.001, 0.05, Some(0.002)).is_empty());
        tally.arms[0].push(1, ArmStep { power: 2.0, torque_utilisation: Some(1.5), clamped: true }, true);
        tally.infeasible_steps = 1;
        tally.clamped_steps = 1;
        tally.iteration_limit_steps = 3;
        tally.push_cap_scale(2.0, 1);
        assert!(!tally.push_feasibility(1, true, Some(0.9), Some(1.25)));
        let kinds: Vec<WarningKind> = tally.warnings(0.001, 0.0, Some(0.002)).iter().map(|w| w.kind).collect();
        tally.push_start_wrench(0.5, 10);
        let warnings = tally.warnings(0.001, 0.0, Some(0.002));
        let settle = &warnings.last().unwrap().message;
        // The actuators clamped: the start's wrench error is theirs, not the welds'.
        assert!(settle.contains("10 weld time constants") && !settle.contains("reached 50 %"), "{settle}");
        assert_eq!(
            kinds,
            [
                WarningKind::CapsInfeasible,
                WarningKind::TorqueLimitsInfeasible,
                WarningKind::OverCap,
                WarningKind::OverTorqueLimit,
                WarningKind::ActuatorClamped,
                WarningKind::IterationLimit,
                WarningKind::ShortSettle
            ]
        );
    }

    #[test]
    fn an_active_joint_limit_is_warned_with_the_arm_time_and_first_joint() {
        let mut tally = Accumulators {
            arms: vec![ArmAccumulator::new("a0", None, false).with_ranges(true), ArmAccumulator::new("a1", None, false).with_ranges(true)],
            ..Accumulators::default()
        };
        assert!(tally.warnings(0.001, 0.05, Some(0.002)).is_empty());
        for step in [1200, 1201, 1205] {
            tally.arms[0].push_joint_limit(step, "a0_j5", "upper", 0.012);
            tally.joint_limit_steps += 1;
        }
        let w = tally.warnings(0.001, 0.05, Some(0.002));
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!((w[0].kind, w[0].steps), (WarningKind::JointLimit, 3));
        let m = &w[0].message;
        assert!(m.contains("a0 0.003 s (first at t = 1.2 s: `a0_j5` at its upper limit 0.012)") && !m.contains("a1 "), "{m}");
        assert!(m.contains("the distributor does not know about this constraint") && m.contains("planned vs transmitted wrench"), "{m}");
        let s = tally.arm_summaries(0.001);
        assert_eq!((s[0].time_at_joint_limit_s, s[1].time_at_joint_limit_s), (Some(0.003), Some(0.0)));
        let f = s[0].first_joint_limit.as_ref().unwrap();
        assert_eq!((f.t_s, f.joint.as_str(), f.side.as_str(), f.limit), (1.2, "a0_j5", "upper", 0.012));
        assert!(s[1].first_joint_limit.is_none());
        // An arm without ranges has no figure at all.
        assert_eq!(ArmAccumulator::new("a2", None, false).summary(0.001).time_at_joint_limit_s, None);
    }

    #[test]
    fn torque_limits_infeasible_is_its_own_warning() {
        let mut tally = Accumulators { arms: vec![ArmAccumulator::new("a0", Some(1.0), true)], ..Accumulators::default() };
        tally.push_feasibility(0, true, Some(0.7), Some(1.5));
        tally.push_feasibility(1, true, Some(0.7), Some(1.75));
        let w = tally.warnings(0.001, 0.05, Some(0.002));
        assert_eq!(w.len(), 1, "{w:?}");
        assert_eq!((w[0].kind, w[0].steps), (WarningKind::TorqueLimitsInfeasible, 2));
        assert!(w[0].message.contains("largest torque scale 1.7500 at t = 0.001 s") && w[0].message.contains("raise the limits"), "{}", w[0].message);
    }

    #[test]
    fn an_unsettled_start_is_warned_above_the_limit_only() {
        let mut tally = Accumulators::default();
        tally.push_start_wrench(0.004, 0);
        tally.push_start_wrench(START_WRENCH_LIMIT, 3);
        assert!(tally.warnings(0.001, 0.05, Some(0.002)).is_empty());
        tally.push_start_wrench(0.416, 10);
        tally.push_start_wrench(0.2, 20);
        let w = tally.warnings(0.001, 0.05, Some(0.002));
        assert_eq!(w.len(), 1);
        assert_eq!(w[0].kind, WarningKind::ShortSettle);
        assert!(w[0].message.contains("reached 42 %") && w[0].message.contains("at t = 0.01 s") && w[0].message.contains("raise control.settle (now 0.05 s"), "{}", w[0].message);
        assert_eq!(percent(1.3e-5), "0.0013 %");
        // A clamped actuator explains the error instead (its own warning), so no settle advice.
        tally.clamped_steps = 1;
        assert!(tally.warnings(0.001, 0.05, Some(0.002)).iter().all(|w| w.kind != WarningKind::ShortSettle));
        // Settled at t = 0 (the first tick's error under SETTLED_START_LIMIT), off later: the
        // motion's fast start, not the settle.
        let mut fast = Accumulators::default();
        fast.push_start_wrench(6.8e-11, 0);
        fast.push_start_wrench(0.33, 10);
        let w = fast.warnings(0.001, 1.0, Some(0.002));
        assert_eq!(w.iter().map(|w| w.kind).collect::<Vec<_>>(), [WarningKind::FastStart], "{w:?}");
        let m = &w[0].message;
        assert!(m.contains("reached 33 %") && m.contains("at t = 0.01 s") && m.contains("soft welds lag the trajectory's fast start"), "{m}");
        assert!(!m.contains("raise control.settle"), "{m}");
        // At the limit the start still counts as unsettled.
        let mut edge = Accumulators::default();
        edge.push_start_wrench(SETTLED_START_LIMIT, 0);
        edge.push_start_wrench(0.33, 10);
        assert_eq!(edge.warnings(0.001, 1.0, Some(0.002)).iter().map(|w| w.kind).collect::<Vec<_>>(), [WarningKind::ShortSettle]);
        // A settle that rounds to no step at all says so.
        let w = tally.warnings(0.01, 0.004, Some(0.002));
        let short = w.iter().find(|w| w.kind == WarningKind::ShortSettle).expect("warned");
        assert!(short.message.contains("control.settle = 0.004 s (0 steps of 0.01 s: 0 s)"), "{}", short.message);
    }
}
