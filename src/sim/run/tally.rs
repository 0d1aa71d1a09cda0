//! The accumulators the run loop (`step.rs`, `account.rs`, `measure.rs`) feeds step by step,
//! and the summary parts they produce at the end (`finish.rs`; the types are those of
//! `report::summary`, what `summary.json` holds). Pure: the loop supplies the numbers.
//!
//! Times are counted in **steps** and multiplied by the timestep once, at the end
//! ([`steps_to_time`]: a sum of `dt` over 8000 steps of 1 ms reads 8.000000000001 s;
//! `8000 * 0.001` reads 8).
//!
//! Cap and torque-limit accounting does not depend on the method: an arm is over its cap on a
//! step when the power of the torques the method commanded, `tau^T W tau`, exceeds the cap by
//! more than [`crate::report::summary::CAP_TOLERANCE`] (relative), whatever the method and
//! whatever the reason (an `unconstrained` method that ignores caps, a balanced fallback on
//! infeasible caps). Those steps are split into steps whose caps some distribution could have
//! met (`s* <= 1`) and steps on which no distribution could (infeasible, `s* > 1`).
//!
//! Torque limits are accounted apart ([`Accumulators::push_feasibility`]): a step whose
//! distribution reports `torque_scale_needed` (the limits cannot hold with the caps as given;
//! its `s*` is then `<= 1`) is a torque-limit infeasibility, never a caps infeasibility.
//!
//! Joint limits (MuJoCo's joint-limit constraint, `limits.rs`) are counted per arm: the steps
//! on which any of its joints had an active limit row ([`ArmAccumulator::push_joint_limit`]),
//! and the first such step with its joint.

mod warnings;

use crate::norms::{RmsMax, worse};
use crate::report::summary::{ArmSummary, CapsSummary, FirstJointLimit, ModelAgreement, SolverSummary, TorqueLimitsSummary, Tracking, WrenchAgreement, over, steps_to_time};

/// What one arm did in one step, as the loop hands it to [`ArmAccumulator::push`].
#[derive(Debug, Clone, Copy)]
pub struct ArmStep {
    /// `tau^T W tau` of the commanded torques.
    pub power: f64,
    /// `max_j |tau_j| / limit_j` of the commanded torques, when the arm has limits.
    pub torque_utilisation: Option<f64>,
    /// Whether an actuator clamped one of this arm's torques.
    pub clamped: bool,
}

/// Per-arm accumulator.
#[derive(Debug, Clone)]
pub struct ArmAccumulator {
    name: String,
    power_cap: Option<f64>,
    peak: f64,
    peak_step: usize,
    sum: f64,
    steps: usize,
    over_cap_steps: usize,
    over_cap_infeasible_steps: usize,
    utilisation_peak: Option<f64>,
    over_limit_steps: usize,
    clamped_steps: usize,
    /// Whether the arm has a limited joint (else its joint-limit figures are `null`).
    has_ranges: bool,
    joint_limit_steps: usize,
    /// The first step with an active joint limit: step, joint name, side, limit.
    first_joint_limit: Option<(usize, String, &'static str, f64)>,
}

impl ArmAccumulator {
    /// An arm with an optional cap; `has_limits` when it has torque limits.
    pub fn new(name: &str, power_cap: Option<f64>, has_limits: bool) -> Self {
        ArmAccumulator {
            name: name.to_owned(),
            power_cap,
            peak: 0.0,
            peak_step: 0,
            sum: 0.0,
            steps: 0,
            over_cap_steps: 0,
            over_cap_infeasible_steps: 0,
            utilisation_peak: has_limits.then_some(0.0),
            over_limit_steps: 0,
            clamped_steps: 0,
            has_ranges: false,
            joint_limit_steps: 0,
            first_joint_limit: None,
        }
    }

    /// The same arm, with `has_ranges` when it has a limited joint (its summary then gives
    /// `time_at_joint_limit_s`, 0 when no limit was ever active).
    pub fn with_ranges(mut self, has_ranges: bool) -> Self {
        self.has_ranges = has_ranges;
        self
    }

    /// Step `step` had an active joint limit on this arm (call once per step); `joint`,
    /// `side` (`lower` or `upper`) and `limit` (rad or m) describe the first of its active
    /// limits, kept when this is the first such step.
    pub fn push_joint_limit(&mut self, step: usize, joint: &str, side: &'static str, limit: f64) {
        self.joint_limit_steps += 1;
        if self.first_joint_limit.is_none() {
            self.first_joint_limit = Some((step, joint.to_owned(), side, limit));
        }
    }

    /// Steps with an active joint limit.
    pub fn joint_limit_steps(&self) -> usize {
        self.joint_limit_steps
    }

    /// The first step with an active joint limit: step, joint, side, limit.
    pub fn first_joint_limit(&self) -> Option<&(usize, String, &'static str, f64)> {
        self.first_joint_limit.as_ref()
    }

    /// Step `step` of the run; `infeasible` when no distribution could meet the step's caps.
    pub fn push(&mut self, step: usize, s: ArmStep, infeasible: bool) {
        if s.power > self.peak || self.steps == 0 {
            self.peak = s.power;
            self.peak_step = step;
        }
        self.sum += s.power;
        self.steps += 1;
        if let Some(cap) = self.power_cap
            && over(s.power, cap)
        {
            self.over_cap_steps += 1;
            self.over_cap_infeasible_steps += usize::from(infeasible);
        }
        if let (Some(p), Some(u)) = (self.utilisation_peak.as_mut(), s.torque_utilisation) {
            *p = p.max(u);
            self.over_limit_steps += usize::from(over(u, 1.0));
        }
        self.clamped_steps += usize::from(s.clamped);
    }

    /// Steps over the cap (any reason).
    pub fn over_cap_steps(&self) -> usize {
        self.over_cap_steps
    }

    /// Steps over a torque limit.
    pub fn over_limit_steps(&self) -> usize {
        self.over_limit_steps
    }

    /// Steps on which an actuator clamped a torque.
    pub fn clamped_steps(&self) -> usize {
        self.clamped_steps
    }

    /// Name of the arm.
    pub fn name(&self) -> &str {
        &self.name
    }

    fn summary(&self, dt: f64) -> ArmSummary {
        let measured = self.steps > 0;
        let t = |n: usize| steps_to_time(n, dt);
        ArmSummary {
            name: self.name.clone(),
            power_peak: measured.then_some(self.peak),
            power_peak_at_s: measured.then(|| t(self.peak_step)),
            power_mean: measured.then(|| self.sum / self.steps as f64),
            energy: measured.then_some(self.sum * dt),
            power_cap: self.power_cap,
            peak_over_cap: self.power_cap.filter(|c| *c > 0.0 && measured).map(|c| self.peak / c),
            time_over_cap_s: self.power_cap.map(|_| t(self.over_cap_steps)),
            time_over_cap_feasible_s: self.power_cap.map(|_| t(self.over_cap_steps - self.over_cap_infeasible_steps)),
            time_over_cap_infeasible_s: self.power_cap.map(|_| t(self.over_cap_infeasible_steps)),
            torque_utilisation_peak: self.utilisation_peak.filter(|_| measured),
            time_over_torque_limit_s: self.utilisation_peak.map(|_| t(self.over_limit_steps)),
            clamped_steps: self.clamped_steps,
            time_at_joint_limit_s: self.has_ranges.then(|| t(self.joint_limit_steps)),
            first_joint_limit: self.first_joint_limit.as_ref().map(|(k, joint, side, limit)| FirstJointLimit {
                t_s: t(*k),
                joint: joint.clone(),
                side: (*side).to_owned(),
                limit: *limit,
            }),
        }
    }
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
    pub total_sum: f64,
    pub solve_ns: Vec<u64>,
    /// Steps whose caps no distribution could meet (`s* > 1`), whatever the method.
    pub infeasible_steps: usize,
    /// Steps the method reported as infeasible (its status).
    pub method_infeasible_steps: usize,
    pub iteration_limit_steps: usize,
    /// Steps on which any actuator clamped a torque.
    pub clamped_steps: usize,
    /// Largest s* seen and its step, over the steps on which it was computed.
    pub cap_scale_max: Option<(f64, usize)>,
    /// Steps on which s* was computed.
    pub cap_scale_steps: usize,
    /// Steps whose torque limits could not hold with the caps as given (the distribution
    /// reported `torque_scale_needed > 1`).
    pub torque_infeasible_steps: usize,
    /// Largest `torque_scale_needed` seen and its step.
    pub torque_scale_max: Option<(f64, usize)>,
    /// Largest planned-vs-transmitted wrench error over the recorded ticks of the first
    /// `report::warnings::START_WINDOW_S` of the run, and its step (the `short_settle` check).
    pub start_wrench: Option<(f64, usize)>,
    /// The wrench error of the run's first recorded tick (t = 0: the settled state, before the
    /// trajectory has moved), which tells an unsettled start from a fast one.
    pub first_wrench: Option<f64>,
    /// Steps on which any arm had an active joint limit.
    pub joint_limit_steps: usize,
}

impl Accumulators {
    /// Record one step's total power.
    pub fn push_total(&mut self, power: f64) {
        self.total_peak = self.total_peak.max(power);
        self.total_sum += power;
    }

    /// Record the s* of step `step`.
    pub fn push_cap_scale(&mut self, s: f64, step: usize) {
        self.cap_scale_steps += 1;
        if self.cap_scale_max.is_none_or(|(m, _)| s > m) {
            self.cap_scale_max = Some((s, step));
        }
    }

    /// Classify step `step`: `method_infeasible` when the method's status was infeasible,
    /// `cap_scale` the step's `s*` when known, `torque_scale` the distribution's
    /// `torque_scale_needed`. A step is torque-limit infeasible when `torque_scale > 1`
    /// (counted in `torque_infeasible_steps`, its scale recorded); it is caps infeasible when
    /// `s* > 1 + CAP_TOLERANCE`, or when the method said infeasible without a torque scale
    /// (counted in `infeasible_steps`). Records `s*`; returns whether the caps were infeasible.
    pub fn push_feasibility(&mut self, step: usize, method_infeasible: bool, cap_scale: Option<f64>, torque_scale: Option<f64>) -> bool {
        if let Some(s) = cap_scale {
            self.push_cap_scale(s, step);
        }
        let torque = torque_scale.filter(|s| s.is_finite() && *s > 1.0);
        if let Some(s) = torque {
            self.torque_infeasible_steps += 1;
            if self.torque_scale_max.is_none_or(|(m, _)| s > m) {
                self.torque_scale_max = Some((s, step));
            }
        }
        let caps = cap_scale.is_some_and(|s| over(s, 1.0)) || (method_infeasible && torque.is_none());
        self.infeasible_steps += usize::from(caps);
        caps
    }

    /// Record the wrench error of a tick at `step` in the start window.
    pub fn push_start_wrench(&mut self, err: f64, step: usize) {
        if self.first_wrench.is_none() {
            self.first_wrench = Some(err);
        }
        if self.start_wrench.is_none_or(|(m, _)| err > m) {
            self.start_wrench = Some((err, step));
        }
    }

    /// Record one tick's model agreement.
    pub fn push_model(&mut self, jacobian: f64, bias: f64, object: f64) {
        self.model_jacobian = worse(self.model_jacobian, jacobian);
        self.model_bias = worse(self.model_bias, bias);
        self.model_object = worse(self.model_object, object);
        self.model_ticks += 1;
    }

    /// `tracking`: `None` when no step was measured.
    pub fn tracking(&self) -> Option<Tracking> {
        Some(Tracking {
            position_rms_m: self.position.rms()?,
            position_max_m: self.position.max()?,
            orientation_rms_rad: self.orientation.rms()?,
            orientation_max_rad: self.orientation.max()?,
            steps: self.position.count(),
        })
    }

    /// `wrench_agreement`: `None` when no tick was measured.
    pub fn wrench_agreement(&self) -> Option<WrenchAgreement> {
        Some(WrenchAgreement { rms_rel_error: self.wrench.rms()?, max_rel_error: self.wrench.max()?, ticks: self.wrench.count() })
    }

    /// `model_agreement`: `None` when no tick was measured.
    pub fn model_agreement(&self) -> Option<ModelAgreement> {
        (self.model_ticks > 0).then(|| ModelAgreement {
            max_rel_error: worse(worse(self.model_jacobian, self.model_bias), self.model_object),
            jacobian: self.model_jacobian,
            bias: self.model_bias,
            object_wrench: self.model_object,
            ticks: self.model_ticks,
        })
    }

    /// `caps`: `None` when no arm has a cap.
    pub fn caps(&self, dt: f64) -> Option<CapsSummary> {
        self.arms.iter().any(|a| a.power_cap.is_some()).then(|| CapsSummary {
            infeasible_steps: self.infeasible_steps,
            infeasible_time_s: steps_to_time(self.infeasible_steps, dt),
            cap_scale_max: self.cap_scale_max.map(|(s, _)| s),
            cap_scale_max_at_s: self.cap_scale_max.map(|(_, k)| steps_to_time(k, dt)),
            cap_scale_steps: self.cap_scale_steps,
        })
    }

    /// `torque_limits`: `None` when no arm has torque limits.
    pub fn torque_limits(&self, dt: f64) -> Option<TorqueLimitsSummary> {
        self.arms.iter().any(|a| a.utilisation_peak.is_some()).then(|| TorqueLimitsSummary {
            infeasible_steps: self.torque_infeasible_steps,
            infeasible_time_s: steps_to_time(self.torque_infeasible_steps, dt),
            torque_scale_max: self.torque_scale_max.map(|(s, _)| s),
            torque_scale_max_at_s: self.torque_scale_max.map(|(_, k)| steps_to_time(k, dt)),
        })
    }

    /// `arms`.
    pub fn arm_summaries(&self, dt: f64) -> Vec<ArmSummary> {
        self.arms.iter().map(|a| a.summary(dt)).collect()
    }

    /// Total energy (power times seconds), `None` before the first step.
    pub fn total_energy(&self, dt: f64) -> Option<f64> {
        (!self.solve_ns.is_empty()).then_some(self.total_sum * dt)
    }

    /// `solver` for `method`: `None` percentiles when no step was solved.
    pub fn solver(&self, method: &str) -> SolverSummary {
        let mut t = self.solve_ns.clone();
        t.sort_unstable();
        let pick = |q: f64| (!t.is_empty()).then(|| t[((t.len() - 1) as f64 * q).round() as usize]);
        SolverSummary {
            method: method.to_owned(),
            steps: t.len(),
            median_ns: pick(0.5),
            p99_ns: pick(0.99),
            max_ns: t.last().copied(),
            infeasible_steps: self.method_infeasible_steps,
            iteration_limit_steps: self.iteration_limit_steps,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles() {
        let a = Accumulators { solve_ns: (1..=100).rev().collect(), ..Accumulators::default() };
        let s = a.solver("dual");
        assert_eq!((s.median_ns, s.p99_ns, s.max_ns), (Some(51), Some(99), Some(100)));
        assert_eq!(Accumulators::default().solver("dual").median_ns, None);
    }

    #[test]
    fn over_cap_counts_every_step_and_splits_infeasible() {
        let mut a = ArmAccumulator::new("a0", Some(10.0), true);
        let st = |power, u| ArmStep { power, torque_utilisation: Some(u), clamped: false };
        a.push(0, st(10.0, 0.5), false);
        a.push(1, st(11.0, 0.9), false);
        a.push(2, st(12.0, 1.2), true);
        let s = a.summary(0.001);
        assert_eq!(s.time_over_cap_s, Some(0.002));
        assert_eq!(s.time_over_cap_feasible_s, Some(0.001));
        assert_eq!(s.time_over_cap_infeasible_s, Some(0.001));
        assert_eq!((s.power_peak, s.power_peak_at_s), (Some(12.0), Some(0.002)));
        assert_eq!(s.torque_utilisation_peak, Some(1.2));
        assert_eq!(s.time_over_torque_limit_s, Some(0.001));
        assert!((s.energy.unwrap() - 0.033).abs() < 1e-12);
        assert!((s.peak_over_cap.unwrap() - 1.2).abs() < 1e-15);
    }

    #[test]
    fn times_come_from_step_counts() {
        // A sum of dt drifts (8000 x 0.001 summed is 8.000000000001 or so); a count does not.
        let summed: f64 = (0..8000).map(|_| 0.001).sum();
        assert_ne!(summed, 8.0, "the drift this guards against");
        let mut a = ArmAccumulator::new("a0", Some(1.0), false);
        for k in 0..8000 {
            a.push(k, ArmStep { power: 2.0, torque_utilisation: None, clamped: false }, false);
        }
        assert_eq!(a.summary(0.001).time_over_cap_s, Some(8.0));
        assert_eq!(steps_to_time(14615, 0.001).to_string(), "14.615");
    }

    #[test]
    fn torque_limit_infeasibility_is_not_a_caps_infeasibility() {
        // `dual` with limits that cannot hold under the caps as given: status infeasible,
        // `torque_scale_needed` 1.3, `s*` 0.8 (the caps alone were feasible).
        let mut a = Accumulators { arms: vec![ArmAccumulator::new("a0", Some(1.0), true)], ..Accumulators::default() };
        assert!(!a.push_feasibility(4, true, Some(0.8), Some(1.3)));
        assert!(!a.push_feasibility(5, true, Some(0.9), Some(1.1)));
        assert!(!a.push_feasibility(6, false, Some(0.5), None));
        // The caps alone infeasible: `s*` 1.2, no torque scale.
        assert!(a.push_feasibility(7, true, Some(1.2), None));
        let c = a.caps(0.001).unwrap();
        assert_eq!((c.infeasible_steps, c.cap_scale_max, c.cap_scale_max_at_s), (1, Some(1.2), Some(0.007)));
        let t = a.torque_limits(0.001).unwrap();
        assert_eq!((t.infeasible_steps, t.infeasible_time_s, t.torque_scale_max, t.torque_scale_max_at_s), (2, 0.002, Some(1.3), Some(0.004)));
        // A method infeasible without any scale is still a caps infeasibility (as before).
        assert!(a.push_feasibility(8, true, None, None));
        assert_eq!(a.infeasible_steps, 2);
        // No arm with limits: no block.
        let b = Accumulators { arms: vec![ArmAccumulator::new("a0", Some(1.0), false)], ..Accumulators::default() };
        assert!(b.torque_limits(0.001).is_none());
    }

    #[test]
    fn nothing_measured_is_none() {
        let tally = Accumulators { arms: vec![ArmAccumulator::new("a0", Some(1.0), true)], ..Accumulators::default() };
        assert!(tally.tracking().is_none() && tally.wrench_agreement().is_none() && tally.model_agreement().is_none());
        let s = tally.arm_summaries(0.001).remove(0);
        assert_eq!((s.power_peak, s.power_mean, s.energy, s.torque_utilisation_peak), (None, None, None, None));
        assert_eq!(s.time_over_cap_s, Some(0.0));
        assert_eq!(tally.total_energy(0.001), None);
    }
}
