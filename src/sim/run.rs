//! `coload run`: MuJoCo steps the scene while the distributor supplies every joint torque.
//!
//! Each step (`mj_step1`, the controller, `mj_step2`):
//! 1. read the state: `qpos`, `qvel`, the object's pose and twist ([`super::controller::object_state`]);
//! 2. the desired motion from the trajectory, and the commanded object acceleration from the
//!    SE(3) feedback (`experiment::control`);
//! 3. each arm's `qddot_k`, `J_k`, `C_k` and `w_obj` from the chosen model ([`Controller`]);
//! 4. the distributor (the experiment's method); infeasible caps follow `on_infeasible`
//!    (`balanced`: apply the balanced distribution the distributor returns and count the step;
//!    `stop`: end with status `failed`);
//! 5. `tau_k` to the actuators (`ctrl = tau / (gear gain)`, clamped to a limited control or
//!    force range), then `mj_step2` integrates.
//!
//! At every recorded tick (`record.rate_hz`) the step is measured against MuJoCo: the
//! controller's `J_k`, `C_k`, `w_obj` against the oracle at the same state and commanded
//! acceleration; the planned `F_k` against the wrench each weld transmitted in that step. The
//! run stops cleanly as `diverged` on a non-finite state, MuJoCo's bad-acceleration warning
//! (auto-reset is disabled so the state is not silently wiped) or a tracking error past the
//! thresholds; as `failed` when the controller cannot go on; as `interrupted` on Ctrl-C. In
//! every case the summary (and the observer's files) are finished.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

use mujoco_rs::mujoco_c::{mjMAXVAL, mjtDisableBit, mjtWarning};
use mujoco_rs::prelude::*;
use nalgebra::{DVector, Vector6};

use super::controller::{Controller, object_state};
use super::measure::measure;
use super::oracle::Oracle;
use super::run_setup::{RunPlan, SetupError};
use crate::distributor::{Distribution, Distributor, Problem, Status};
use crate::experiment::control::commanded_acceleration;
use crate::experiment::spec::{InfeasiblePolicy, ModelChoice};
use crate::report::summary::{Accumulators, ArmAccumulator, RunStatus, RunSummary, Total};
use crate::robot::math::pose_error;
use crate::robot::{Pose, RigidMotion};

/// One arm at a recorded tick.
#[derive(Debug, Clone, Default)]
pub struct ArmTick {
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    /// Torques sent (N m or N), before any actuator clamping.
    pub tau: Vec<f64>,
    /// `tau^T W tau`.
    pub power: f64,
    pub power_cap: Option<f64>,
    /// `power / power_cap`.
    pub utilisation: Option<f64>,
    /// Planned `F_k` (m) and the wrench the weld transmitted (m), at `O`, world frame.
    pub planned: Vec<f64>,
    pub transmitted: Vec<f64>,
    /// Controller's `C_k` against MuJoCo's, entrywise relative (see `report::summary`).
    pub bias_rel_error: f64,
    pub jacobian_rel_error: f64,
}

/// What an [`Observer`] sees at a recorded tick. State at the start of the step.
#[derive(Debug)]
pub struct Tick<'a> {
    pub step: usize,
    /// Sim time (s).
    pub time: f64,
    pub qpos: &'a [f64],
    pub qvel: &'a [f64],
    /// MuJoCo's acceleration in this step.
    pub qacc: &'a [f64],
    /// The constraint solver's warm start of this step (with `qpos`, `qvel`, `ctrl` and
    /// `time` it makes `mj_forward` reproduce `qacc` exactly).
    pub qacc_warmstart: &'a [f64],
    /// MuJoCo's acceleration the controller commanded (nv; from each arm's `qddot` and the
    /// object's commanded acceleration).
    pub qacc_cmd: &'a [f64],
    /// The distribution problem of this step (`J_k`, `C_k`, caps, weights, grasp points).
    pub problem: &'a Problem,
    pub ctrl: &'a [f64],
    pub arms: &'a [ArmTick],
    pub distribution: &'a Distribution,
    pub desired: &'a RigidMotion,
    pub pose: &'a Pose,
    pub twist: &'a Vector6<f64>,
    /// Commanded object acceleration (world, at `O`).
    pub accel: &'a Vector6<f64>,
    /// `[p_d - p; log(R_d R^T)]`.
    pub pose_error: &'a Vector6<f64>,
    /// Stacked planned-vs-transmitted relative error.
    pub wrench_rel_error: f64,
    /// Controller's `w_obj` against MuJoCo's.
    pub object_wrench_rel_error: f64,
    /// The MuJoCo data after the step (kinematics at the step's start state).
    pub data: &'a MjData<Box<MjModel>>,
}

/// Error type of observers.
pub type ObserverError = Box<dyn std::error::Error + Send + Sync>;

/// Receives the run as it happens (the MCAP recorder is one).
pub trait Observer {
    /// Before the first step.
    fn start(&mut self, plan: &RunPlan, data: &MjData<Box<MjModel>>) -> Result<(), ObserverError>;
    /// At every recorded tick.
    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), ObserverError>;
    /// At the visual rate: `data` holds the kinematics of time `time`.
    fn visual(&mut self, time: f64, data: &MjData<Box<MjModel>>) -> Result<(), ObserverError>;
    /// After the last step (also after a failure); returns the files written.
    fn finish(&mut self, summary: &RunSummary) -> Result<Vec<String>, ObserverError>;
}

/// Options of [`run`] that are not in the experiment.
#[derive(Default)]
pub struct RunOptions {
    /// Set by a Ctrl-C handler: stop after the current step.
    pub stop: Option<Arc<AtomicBool>>,
    /// Called with (step, total) about every 1 % of the run.
    pub progress: Option<Box<dyn FnMut(usize, usize)>>,
}

struct Stop {
    status: RunStatus,
    reason: String,
}

/// Run a planned experiment.
///
/// # Errors
/// [`SetupError`] when MuJoCo cannot allocate; everything after the first step is a status
/// in the summary instead.
pub fn run(plan: &RunPlan, mut observer: Option<&mut dyn Observer>, mut opts: RunOptions) -> Result<RunSummary, SetupError> {
    let spec = &plan.experiment.spec;
    let scene = &plan.scene;
    let lay = scene.layout();
    let file = scene.file.clone();
    let alloc = |e: String| SetupError::Allocation { file: file.clone(), reason: e };
    let mut model = Box::new(scene.model().clone());
    model.opt_mut().disableflags |= mjtDisableBit::mjDSBL_AUTORESET as i32;
    let mut data = MjData::try_new(model).map_err(|e| alloc(e.to_string()))?;
    data.reset_keyframe(lay.grasp_key).map_err(|e| alloc(e.to_string()))?;
    let mut oracle = Oracle::new(scene).map_err(|e| alloc(e.to_string()))?;
    let mut ctl = Controller::new(spec.control.model, plan.native.clone(), lay, spec.control.null_space_damping);
    // Two distributors: between recorded ticks s* is only computed when the method needs it
    // (`report_cap_scale: false`) and the internal wrenches are skipped (they are recorded
    // only); at ticks both are reported (same solution otherwise).
    let mut distributor = Distributor::new(spec.distributor.settings.clone()).map_err(|e| alloc(e.to_string()))?;
    let quiet_settings = crate::distributor::Settings {
        report_cap_scale: false,
        report_internal_wrench: false,
        ..spec.distributor.settings.clone()
    };
    let mut quiet = Distributor::new(quiet_settings).map_err(|e| alloc(e.to_string()))?;
    let method = spec.distributor.method;
    let (nq, nv) = (lay.nq, lay.nv);
    let mut qacc_cmd = vec![0.0; nv];
    let mut scratch = vec![0.0; nv];
    let (mut qpos0, mut qvel0, mut warm0) = (vec![0.0; nq], vec![0.0; nv], vec![0.0; nv]);
    let mut acc = Accumulators {
        arms: plan.arms.iter().map(|a| ArmAccumulator::new(&a.name, a.power_cap, a.torque_limit.is_some())).collect(),
        // Grows with the run past 2^20 steps (8 bytes a step).
        solve_ns: Vec::with_capacity(plan.steps.min(1 << 20)),
        ..Accumulators::default()
    };
    let mut ticks: Vec<ArmTick> = vec![ArmTick::default(); lay.arms.len()];
    let dt = plan.dt;
    let div = spec.control.divergence;
    let mut stop: Option<Stop> = None;
    let mut steps_done = 0;
    let mut clamped_steps = 0usize;
    let mut stopped_at = None;
    if let Some(obs) = observer.as_deref_mut()
        && let Err(e) = obs.start(plan, &data)
    {
        stop = Some(Stop { status: RunStatus::Failed, reason: format!("recording could not start: {e}") });
    }
    let settle_steps = (spec.control.settle / plan.dt).round() as usize;
    if stop.is_none()
        && let Err(why) = settle(plan, &mut data, &mut ctl, &mut oracle, &mut distributor, &mut scratch, settle_steps)
    {
        stop = Some(why);
        stopped_at = Some(0.0);
    }
    let progress_every = (plan.steps / 100).max(1);
    let reference_is_origin = plan.reference.pos == nalgebra::Vector3::zeros();
    let to_origin = plan.reference.inverse();
    let wall = Instant::now();
    for step in 0..plan.steps {
        if stop.is_some() {
            break;
        }
        if opts.stop.as_ref().is_some_and(|s| s.load(Ordering::Relaxed)) {
            stop = Some(Stop { status: RunStatus::Interrupted, reason: "interrupted (Ctrl-C)".into() });
            stopped_at = Some(data.time());
            break;
        }
        data.step1();
        let t = data.time();
        let record = plan.record_rate.is_tick(step);
        let (pose, twist) = object_state(lay, data.xpos(), data.xquat(), data.qvel());
        // The trajectory moves the reference point's frame P; the controller works at the body
        // origin O, whose desired motion follows rigidly. Tracking is measured at P.
        let desired_p = plan.trajectory.sample(t);
        let desired = if reference_is_origin { desired_p } else { desired_p.of_attached_frame(&to_origin) };
        let (accel, err_o) = commanded_acceleration(&desired, &pose, &twist, &spec.control.feedback);
        let err = if reference_is_origin { err_o } else { pose_error(&desired_p.pose, &pose.compose(&plan.reference)) };
        let (pos_err, rot_err) = (err.fixed_rows::<3>(0).norm(), err.fixed_rows::<3>(3).norm());
        acc.position.push(pos_err);
        acc.orientation.push(rot_err);
        if !(pos_err <= div.position_error_m && rot_err <= div.orientation_error_rad) {
            stop = Some(Stop {
                status: RunStatus::Diverged,
                reason: format!("tracking error {pos_err:.3e} m / {rot_err:.3e} rad past the divergence thresholds ({} m, {} rad)", div.position_error_m, div.orientation_error_rad),
            });
            stopped_at = Some(t);
            break;
        }
        if record {
            qpos0.copy_from_slice(data.qpos());
            qvel0.copy_from_slice(data.qvel());
            warm0.copy_from_slice(data.qacc_warmstart());
        }
        // Controller terms, the problem and the distribution.
        match ctl.compute(lay, &plan.arms, data.qpos(), data.qvel(), &pose, &twist, &accel, &mut oracle, &mut scratch) {
            Ok(()) => {}
            Err(e) => {
                stop = Some(Stop { status: RunStatus::Failed, reason: format!("controller at t = {t:.4} s: {e}") });
                stopped_at = Some(t);
                break;
            }
        };
        let problem = ctl.problem();
        let t0 = Instant::now();
        let solved = if record { distributor.solve(problem, method) } else { quiet.solve(problem, method) };
        let ns = t0.elapsed().as_nanos() as u64;
        let d = match solved {
            Ok(d) => d,
            Err(e) => {
                stop = Some(Stop { status: RunStatus::Failed, reason: format!("distributor at t = {t:.4} s: {e}") });
                stopped_at = Some(t);
                break;
            }
        };
        acc.solve_ns.push(ns);
        let feasible = match d.status {
            Status::Optimal => true,
            Status::IterationLimit => {
                acc.iteration_limit_steps += 1;
                true
            }
            Status::Infeasible => {
                acc.infeasible_steps += 1;
                false
            }
            Status::Singular => {
                let arm = d.singular_arm.map_or_else(String::new, |(k, c)| format!(": arm `{}` condition {c:.3e}", plan.arms[k].name));
                stop = Some(Stop { status: RunStatus::Failed, reason: format!("distributor singular at t = {t:.4} s{arm}") });
                stopped_at = Some(t);
                break;
            }
        };
        if !feasible && spec.distributor.on_infeasible == InfeasiblePolicy::Stop {
            let s = d.cap_scale_needed.map_or_else(String::new, |s| format!(" (cap scale needed {s:.4})"));
            stop = Some(Stop { status: RunStatus::Failed, reason: format!("caps infeasible at t = {t:.4} s{s}; on_infeasible: stop") });
            stopped_at = Some(t);
            break;
        }
        // Torques to the actuators.
        let clamped = match write_ctrl(plan, &mut data, &d.torques) {
            Ok(c) => c,
            Err(why) => {
                stop = Some(Stop { status: RunStatus::Diverged, reason: format!("at t = {t:.4} s, {why}") });
                stopped_at = Some(t);
                break;
            }
        };
        clamped_steps += usize::from(clamped);
        let total: f64 = d.powers.iter().sum();
        acc.push_total(total, dt);
        for (k, a) in acc.arms.iter_mut().enumerate() {
            a.push(d.powers[k], d.torque_utilisation[k], dt, feasible);
        }
        data.step2();
        steps_done = step + 1;
        if let Some(why) = mujoco_divergence(&data) {
            stop = Some(Stop { status: RunStatus::Diverged, reason: why.into() });
            stopped_at = Some(t);
            break;
        }
        if record {
            match measure(plan, &data, &mut oracle, &ctl, d, &qpos0, &qvel0, &accel, &pose, &mut qacc_cmd, &mut ticks, &mut acc) {
                Ok((wrench_err, obj_err)) => {
                    if let Some(obs) = observer.as_deref_mut() {
                        let tick = Tick {
                            step,
                            time: t,
                            qpos: &qpos0,
                            qvel: &qvel0,
                            qacc: data.qacc(),
                            qacc_warmstart: &warm0,
                            qacc_cmd: &qacc_cmd,
                            problem,
                            ctrl: data.ctrl(),
                            arms: &ticks,
                            distribution: d,
                            desired: &desired,
                            pose: &pose,
                            twist: &twist,
                            accel: &accel,
                            pose_error: &err,
                            wrench_rel_error: wrench_err,
                            object_wrench_rel_error: obj_err,
                            data: &data,
                        };
                        if let Err(e) = obs.tick(&tick) {
                            stop = Some(Stop { status: RunStatus::Failed, reason: format!("recording failed at t = {t:.4} s: {e}") });
                            stopped_at = Some(t);
                        }
                    }
                }
                Err(e) => {
                    stop = Some(Stop { status: RunStatus::Failed, reason: format!("measurement at t = {t:.4} s: {e}") });
                    stopped_at = Some(t);
                }
            }
        }
        if plan.visual_rate.is_tick(step)
            && let Some(obs) = observer.as_deref_mut()
            && let Err(e) = obs.visual(t, &data)
        {
            stop = Some(Stop { status: RunStatus::Failed, reason: format!("recording failed at t = {t:.4} s: {e}") });
            stopped_at = Some(t);
        }
        if step % progress_every == 0
            && let Some(p) = opts.progress.as_mut()
        {
            p(step, plan.steps);
        }
    }
    if let Some(p) = opts.progress.as_mut() {
        p(steps_done, plan.steps);
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let sim_time = steps_done as f64 * dt;
    let (status, reason) = match stop {
        Some(s) => (s.status, Some(s.reason)),
        None => (RunStatus::Completed, None),
    };
    let reason = match (reason, clamped_steps) {
        (r, 0) => r,
        (Some(r), n) => Some(format!("{r}; actuator limits clamped the torque on {n} steps")),
        (None, n) => Some(format!("completed; actuator limits clamped the torque on {n} steps")),
    };
    let mut summary = RunSummary {
        name: spec.name.clone(),
        experiment: plan.experiment.file.display().to_string(),
        scene: file,
        status,
        reason,
        stopped_at_s: stopped_at,
        steps: steps_done,
        timestep_s: dt,
        sim_time_s: sim_time,
        wall_time_s: wall_s,
        realtime_factor: if wall_s > 0.0 { sim_time / wall_s } else { 0.0 },
        model: match spec.control.model {
            ModelChoice::Native => "native".into(),
            ModelChoice::Mujoco => "mujoco".into(),
        },
        seed: spec.seed,
        tracking: acc.tracking(),
        wrench_agreement: acc.wrench_agreement(),
        model_agreement: acc.model_agreement(),
        arms: acc.arm_summaries(),
        total: Total { energy: acc.total_energy, power_peak: acc.total_peak },
        solver: acc.solver(method.as_str()),
        files: vec!["summary.json".into()],
    };
    if let Some(obs) = observer {
        match obs.finish(&summary) {
            Ok(files) => summary.files.extend(files),
            Err(e) => {
                summary.status = RunStatus::Failed;
                summary.reason = Some(format!("recording could not be finished: {e}"));
            }
        }
    }
    Ok(summary)
}

/// `ctrl = tau / (gear gain)` for every arm joint, clamped to a limited range; true when a
/// value was clamped.
///
/// # Errors
/// A control that is not finite or beyond MuJoCo's `mjMAXVAL` (1e10), which MuJoCo would
/// silently replace by zero (`mjWARN_BADCTRL`): nothing is written then, and the run stops.
fn write_ctrl(plan: &RunPlan, data: &mut MjData<Box<MjModel>>, torques: &[DVector<f64>]) -> Result<bool, String> {
    for (p, tau) in plan.arms.iter().zip(torques) {
        for (j, (drv, &x)) in p.drives.iter().zip(tau.iter()).enumerate() {
            let u = x / drv.scale;
            if u.is_nan() || u.abs() > mjMAXVAL {
                return Err(format!(
                    "arm `{}` joint {j}: torque {x:.3e} is not finite or beyond what MuJoCo accepts ({mjMAXVAL:e}); \
                     the control diverged (lower the feedback gains, or check the trajectory and the object)",
                    p.name
                ));
            }
        }
    }
    let mut clamped = false;
    let ctrl = data.ctrl_mut();
    for (p, tau) in plan.arms.iter().zip(torques) {
        for (drv, &x) in p.drives.iter().zip(tau.iter()) {
            let mut u = x / drv.scale;
            if let Some((lo, hi)) = drv.range {
                let c = u.clamp(lo, hi);
                clamped |= c != u;
                u = c;
            }
            ctrl[drv.ctrl] = u;
        }
    }
    Ok(clamped)
}

/// Why the state after `mj_step2` has diverged, if it has: a non-finite `qpos`/`qvel`, or
/// MuJoCo's bad-acceleration warning (auto-reset is off, so the state is kept as it is).
fn mujoco_divergence(data: &MjData<Box<MjModel>>) -> Option<&'static str> {
    if !data.qpos().iter().chain(data.qvel()).all(|v| v.is_finite()) {
        Some("non-finite state")
    } else if data.warning()[mjtWarning::mjWARN_BADQACC as usize].number > 0 {
        Some("MuJoCo reported a bad acceleration (mjWARN_BADQACC)")
    } else {
        None
    }
}

/// Let the welds take up the load before the run: `steps` steps holding the start pose at
/// rest (same controller and distributor), then the clock is reset to zero. The soft welds
/// of MuJoCo transmit a static load only once they have deflected slightly (by about
/// `R f / k`); starting the run from the keyframe instead shows a transient of a few weld time
/// constants in which the transmitted wrenches differ from the planned ones by tens of percent.
#[allow(clippy::too_many_arguments)]
fn settle(
    plan: &RunPlan,
    data: &mut MjData<Box<MjModel>>,
    ctl: &mut Controller,
    oracle: &mut Oracle,
    distributor: &mut Distributor,
    scratch: &mut [f64],
    steps: usize,
) -> Result<(), Stop> {
    let spec = &plan.experiment.spec;
    let lay = plan.scene.layout();
    let rest = RigidMotion::at_rest(plan.start);
    let failed = |reason: String| Stop { status: RunStatus::Failed, reason };
    let diverged = |reason: String| Stop { status: RunStatus::Diverged, reason };
    for _ in 0..steps {
        data.step1();
        let (pose, twist) = object_state(lay, data.xpos(), data.xquat(), data.qvel());
        let (accel, _) = commanded_acceleration(&rest, &pose, &twist, &spec.control.feedback);
        ctl.compute(lay, &plan.arms, data.qpos(), data.qvel(), &pose, &twist, &accel, oracle, scratch)
            .map_err(|e| failed(format!("controller while settling: {e}")))?;
        let d = distributor
            .solve(ctl.problem(), spec.distributor.method)
            .map_err(|e| failed(format!("distributor while settling: {e}")))?;
        if d.status == Status::Singular {
            return Err(failed("distributor singular while settling".into()));
        }
        write_ctrl(plan, data, &d.torques).map_err(|why| diverged(format!("while settling, {why}")))?;
        data.step2();
        if let Some(why) = mujoco_divergence(data) {
            return Err(diverged(format!("{why} while settling")));
        }
    }
    data.set_time(0.0);
    Ok(())
}
