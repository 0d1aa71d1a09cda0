//! One step of the run, and of the settle phase before it (the same step driven by the
//! at-rest motion, unrecorded and uncounted): `mj_step1`, the desired motion, the feedback,
//! the controller, the distributor, the torques, `mj_step2`, the checks, the accounting and,
//! at recorded ticks, the measurement and the observer. Every reason to stop is an [`EarlyStop`]
//! returned from here.

use mujoco_rs::prelude::*;

use super::account::cap_feasibility;
use super::actuate::{gains_hint, mujoco_divergence, solver_hint, write_ctrl};
use super::schedule::StreamClock;
use super::{ArmTick, Due, EarlyStop, Observer, Tick};
use crate::distributor::{Distributor, Status};
use crate::experiment::spec::{InfeasiblePolicy, JointLimitPolicy};
use super::tally::{Accumulators, ArmStep};
use crate::report::summary::RunStatus;
use crate::robot::{Pose, RigidMotion};
use crate::robot::control::commanded_acceleration;
use crate::robot::math::pose_error;
use crate::sim::controller::{Controller, object_state};
use super::measure::{compares_models, measure, oracle_terms};
use super::limits::{ActiveLimit, LimitMonitor};
use super::sections::{self, Section};
use crate::sim::oracle::Oracle;
use crate::sim::run::plan::RunPlan;

/// Which phase a step belongs to.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Phase {
    /// Holding the start pose at rest before the run (not recorded, not counted).
    Settle,
    /// Step `i` of the run.
    Run(usize),
}

/// The loop's state and buffers, allocated once.
pub(super) struct Stepper<'p> {
    pub plan: &'p RunPlan,
    pub data: MjData<Box<MjModel>>,
    pub oracle: Oracle,
    pub ctl: Controller,
    /// The distributor at recorded ticks (s* reported, and the internal wrenches when an
    /// observer records them).
    pub at_tick: Distributor,
    /// The distributor between ticks (neither reported unless the method needs them).
    pub between_ticks: Distributor,
    /// The balanced solve that gives s* on steps where the method did not.
    pub cap_scale_solver: Distributor,
    pub tally: Accumulators,
    pub ticks: Vec<ArmTick>,
    pub clamped: Vec<bool>,
    pub qacc_cmd: Vec<f64>,
    pub scratch: Vec<f64>,
    pub qpos0: Vec<f64>,
    pub qvel0: Vec<f64>,
    pub warm0: Vec<f64>,
    /// Steps of the run completed (`mj_step2` done).
    pub steps_done: usize,
    /// Which streams are due at each step of the run (the plan's schedule).
    pub clock: StreamClock,
    /// The body origin's frame seen from the reference point's (`plan.reference` inverted),
    /// `None` when the reference point is the origin.
    pub to_origin: Option<Pose>,
    /// MuJoCo's joint-limit rows of the arms (`limits.rs`).
    pub limits: LimitMonitor,
    /// Per arm: whether it had an active joint limit in this step (scratch).
    pub limit_seen: Vec<bool>,
    /// The names of the joints at a limit in this step, for the recorded tick (scratch).
    pub limit_names: Vec<String>,
}

impl Stepper<'_> {
    /// One step of `phase`.
    pub(super) fn step(&mut self, phase: Phase, mut observer: Option<&mut (dyn Observer + '_)>) -> Result<(), EarlyStop> {
        let Stepper {
            plan, data, oracle, ctl, at_tick, between_ticks, cap_scale_solver, tally, ticks, clamped, qacc_cmd, scratch, qpos0, qvel0, warm0, steps_done, clock, to_origin, limits, limit_seen, limit_names,
        } = self;
        let plan: &RunPlan = plan;
        let spec = &plan.experiment.spec;
        let lay = plan.scene.layout();
        let (settling, step) = match phase {
            Phase::Settle => (true, 0),
            Phase::Run(i) => (false, i),
        };
        let stop_as = |status: RunStatus, reason: String| EarlyStop { status, reason, step, settling, recording: false };
        sections::start();
        data.step1();
        sections::mark(Section::Step1);
        let t = data.time();
        // Where, for a message (built only when the step stops).
        let at = || if settling { "while settling".to_owned() } else { format!("at t = {} s", crate::report::summary::steps_to_time(step, plan.dt)) };
        let due = if settling { Due::default() } else { clock.due(step) };
        let record = due.record;
        let (pose, twist) = object_state(lay, data.xpos(), data.xquat(), data.qvel());
        // The trajectory moves the reference point's frame P; the controller works at the body
        // origin O, whose desired motion follows rigidly. Tracking is measured at P.
        let desired_p = if settling { RigidMotion::at_rest(plan.start.compose(&plan.reference)) } else { plan.trajectory.sample(t) };
        let desired = match to_origin {
            None => desired_p,
            Some(o) => desired_p.of_attached_frame(o),
        };
        sections::mark(Section::Trajectory);
        let (accel, err_o) = commanded_acceleration(&desired, &pose, &twist, spec.control.feedback.pose_gains());
        let err = if to_origin.is_none() { err_o } else { pose_error(&desired_p.pose, &pose.compose(&plan.reference)) };
        let (pos_err, rot_err) = (err.fixed_rows::<3>(0).norm(), err.fixed_rows::<3>(3).norm());
        if !settling {
            tally.position.push(pos_err);
            tally.orientation.push(rot_err);
        }
        let div = spec.control.divergence;
        let hint = || gains_hint(&spec.control.feedback, plan.dt) + &solver_hint(&spec.mujoco);
        if !(pos_err <= div.position_error_m && rot_err <= div.orientation_error_rad) {
            return Err(stop_as(
                RunStatus::Diverged,
                format!(
                    "tracking error {pos_err:.3e} m / {rot_err:.3e} rad {} past the divergence thresholds ({} m, {} rad){}",
                    at(),
                    div.position_error_m,
                    div.orientation_error_rad,
                    hint()
                ),
            ));
        }
        // A failure of the controller or a singular distribution after an unstable feedback
        // has thrown the arms about is a divergence, with its cause.
        // (The status follows the gains alone; the solver's hint only adds to the text.)
        let unstable = |what: String| {
            let gains = gains_hint(&spec.control.feedback, plan.dt);
            let status = if gains.is_empty() { RunStatus::Failed } else { RunStatus::Diverged };
            stop_as(status, format!("{what}{gains}{}", solver_hint(&spec.mujoco)))
        };
        // The state before the step, for the observer's tick only.
        if record && observer.is_some() {
            qpos0.copy_from_slice(data.qpos());
            qvel0.copy_from_slice(data.qvel());
            warm0.copy_from_slice(data.qacc_warmstart());
        }
        sections::mark(Section::Feedback);
        ctl.compute(lay, &plan.arms, data, &pose, &twist, &accel, oracle, scratch)
            .map_err(|e| unstable(format!("controller {}: {e}", at())))?;
        sections::mark(Section::Controller);
        if record {
            oracle_terms(plan, data, oracle, ctl, &accel, &pose, qacc_cmd).map_err(|e| stop_as(RunStatus::Failed, format!("measurement {}: {e}", at())))?;
        }
        sections::mark(Section::OracleTerms);
        let problem = ctl.problem();
        let method = spec.distributor.method;
        let solved = if record { at_tick.solve(problem, method) } else { between_ticks.solve(problem, method) };
        let d = solved.map_err(|e| stop_as(RunStatus::Failed, format!("distributor {}: {e}", at())))?;
        sections::mark(Section::Distributor);
        if d.status == Status::Singular {
            let arm = d.singular_arm.map_or_else(String::new, |(k, c)| format!(": arm `{}` condition {}", plan.arms[k].name, fmt_condition(c)));
            return Err(unstable(format!("distributor singular {}{arm}", at())));
        }
        if !settling {
            // The distributor's own clock: the summary and `/distribution` carry one number.
            tally.solve_ns.push(d.solve_time_ns);
            match d.status {
                Status::IterationLimit => tally.iteration_limit_steps += 1,
                Status::Infeasible => tally.method_infeasible_steps += 1,
                Status::Optimal | Status::Singular => {}
            }
            if d.status == Status::Infeasible && spec.distributor.on_infeasible == InfeasiblePolicy::Stop {
                let s = d.cap_scale_needed.map_or_else(String::new, |s| format!(" (cap scale needed {s:.4})"));
                return Err(stop_as(RunStatus::Failed, format!("caps infeasible {}{s}; on_infeasible: stop", at())));
            }
        }
        let any_clamped = write_ctrl(plan, data, &d.torques, clamped).map_err(|why| stop_as(RunStatus::Diverged, format!("{}, {why}", at())))?;
        if !settling {
            let infeasible = cap_feasibility(plan, problem, d, cap_scale_solver, step, tally);
            tally.clamped_steps += usize::from(any_clamped);
            tally.push_total(d.powers.iter().sum());
            for (k, a) in tally.arms.iter_mut().enumerate() {
                a.push(step, ArmStep { power: d.powers[k], torque_utilisation: d.torque_utilisation[k], clamped: clamped[k] }, infeasible);
            }
        }
        sections::mark(Section::Accounting);
        data.step2();
        sections::mark(Section::Step2);
        if !settling {
            *steps_done = step + 1;
        }
        if let Some(why) = mujoco_divergence(data) {
            return Err(stop_as(RunStatus::Diverged, format!("{why} {}{}", at(), hint())));
        }
        // MuJoCo's joint-limit rows of this step (the constraint pass of mj_step2).
        limit_names.clear();
        let mut limit_stop = None;
        if !settling && limits.watches_any() {
            let active = limits.scan(data, |k, j| ctl.arms[k].q[j]);
            if !active.is_empty() {
                tally.joint_limit_steps += 1;
                limit_seen.fill(false);
                for a in active {
                    let name = &lay.arms[a.arm].joint_names[a.joint];
                    if !limit_seen[a.arm] {
                        limit_seen[a.arm] = true;
                        tally.arms[a.arm].push_joint_limit(step, name, a.side.as_str(), a.limit);
                    }
                    if record {
                        limit_names.push(name.clone()); // for the recorded tick only
                    }
                }
                if spec.control.on_joint_limit == JointLimitPolicy::Stop {
                    limit_stop = Some(stop_as(RunStatus::Failed, limit_reason(plan, &active[0], &at())));
                }
            }
        }
        sections::mark(Section::Limits);
        if record {
            let (wrench_err, obj_err) = measure(plan, data, compares_models(plan).then(|| oracle.terms()), ctl, d, observer.is_some().then_some(&mut ticks[..]), tally)
                .map_err(|e| stop_as(RunStatus::Failed, format!("measurement {}: {e}", at())))?;
            if (step as f64) * plan.dt < crate::report::warnings::START_WINDOW_S {
                tally.push_start_wrench(wrench_err, step);
            }
            if let Some(obs) = observer.as_deref_mut() {
                let tick = Tick {
                    step,
                    time: t,
                    due,
                    qpos: qpos0,
                    qvel: qvel0,
                    qacc: data.qacc(),
                    qacc_warmstart: warm0,
                    qacc_cmd,
                    problem,
                    ctrl: data.ctrl(),
                    arms: ticks,
                    distribution: d,
                    desired: &desired,
                    pose: &pose,
                    twist: &twist,
                    accel: &accel,
                    pose_error: &err,
                    wrench_rel_error: wrench_err,
                    object_wrench_rel_error: obj_err,
                    joints_at_limit: limit_names,
                    data,
                };
                obs.tick(&tick).map_err(|e| super::finish::recording_stop(&*e, step, format!("recording failed {}", at())))?;
            }
        }
        if due.visual
            && let Some(obs) = observer
        {
            obs.visual(t, data, due).map_err(|e| super::finish::recording_stop(&*e, step, format!("recording failed {}", at())))?;
        }
        sections::mark(Section::Measure);
        limit_stop.map_or(Ok(()), Err)
    }
}

/// Why a run with `on_joint_limit: stop` stopped at the limit `a`, `at` the step's time.
fn limit_reason(plan: &RunPlan, a: &ActiveLimit, at: &str) -> String {
    let lay = plan.scene.layout();
    let unit = match plan.native.arms[a.arm].joint(a.joint).kind {
        crate::robot::JointKind::Hinge => "rad",
        crate::robot::JointKind::Slide => "m",
    };
    let force_unit = if unit == "rad" { "N m" } else { "N" };
    format!(
        "joint `{}` of arm `{}` reached its {} limit {} {unit} {at} (q = {:.6} {unit}; MuJoCo's joint-limit constraint pushed with {:.3e} {force_unit}, \
         which the distributor does not model); control.on_joint_limit: stop",
        lay.arms[a.arm].joint_names[a.joint],
        lay.arms[a.arm].name,
        a.side.as_str(),
        a.limit,
        a.q,
        a.force
    )
}

/// A condition number for a message: never "NaN" (a NaN estimate means the matrix is
/// numerically singular).
fn fmt_condition(c: f64) -> String {
    if c.is_finite() { format!("{c:.3e}") } else { "infinite (numerically singular)".to_owned() }
}
