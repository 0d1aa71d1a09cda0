//! `coload run`: MuJoCo steps the scene while the distributor supplies every joint torque.
//!
//! Each step (`mj_step1`, the controller, `mj_step2`):
//! 1. read the state: `qpos`, `qvel`, the object's pose and twist (`super::controller::object_state`);
//! 2. the desired motion from the trajectory, and the commanded object acceleration from the
//!    SE(3) feedback (`robot::control`);
//! 3. each arm's `qddot_k`, `J_k`, `C_k` and `w_obj` from the chosen model (`Controller`);
//! 4. the distributor (the experiment's method); infeasible caps follow `on_infeasible`
//!    (`balanced`: apply the balanced distribution the distributor returns and count the step;
//!    `stop`: end with status `failed`);
//! 5. `tau_k` to the actuators (`ctrl = tau / (gear gain)`, clamped to a limited control or
//!    force range), then `mj_step2` integrates;
//! 6. MuJoCo's joint-limit constraint rows of the step (`limits`): an arm joint at a limit is
//!    counted (`arms[k].time_at_joint_limit_s`, `first_joint_limit`, warning `joint_limit`,
//!    `/distribution.joints_at_limit`) and, with `control.on_joint_limit: stop`, ends the run
//!    as `failed`.
//!
//! At every recorded tick (`record.rate_hz`) the step is measured against MuJoCo: the
//! controller's `J_k`, `C_k`, `w_obj` against the oracle at the same state and commanded
//! acceleration; the planned `F_k` against the wrench each weld transmitted in that step. The
//! run stops cleanly as `diverged` on a non-finite state, MuJoCo's bad-acceleration warning
//! (auto-reset is disabled so the state is not silently wiped) or a tracking error past the
//! thresholds (also while settling), or when the arms are driven singular by a feedback that
//! is unstable at the timestep; as `failed` when the controller cannot go on; as `interrupted`
//! on a signal (Ctrl-C, SIGTERM, SIGHUP; see [`RunOptions::interrupt`]); as `disk_full` when the
//! recording runs out of disk. In every case the summary (and the observer's files) are
//! finished.
//!
//! Stages, one file each: `schedule` (which streams are due at a step), `step` (one step, and the settle phase: the same step driven by
//! the at-rest motion), `actuate` (torques to `ctrl`, the state check), `account` (whether the
//! caps could be met, whatever the method), `limits` (MuJoCo's joint-limit rows of the arms),
//! `measure` (a recorded tick against MuJoCo), `tally`
//! (the accumulators the steps feed, and the warnings they give), `finish` (the summary).

mod account;
mod actuate;
mod finish;
mod folder;
mod limits;
mod measure;
pub(crate) mod output;
pub(crate) mod plan;
mod record;
mod schedule;
pub mod sections;
pub mod schemas;
pub(crate) mod series;
mod setup_cache;
mod step;
mod tally;
mod viz;

pub use folder::{FolderRun, FolderRunError, run_in_folder};
pub use record::{McapObserver, time_ns};
pub use schedule::{Due, SCENE_RESEND_S, Schedule, StreamClock, Streams};
pub use series::{SERIES_FILE, SeriesError, SeriesObserver, header as series_header};

pub use finish::is_disk_full;

use std::sync::Arc;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use mujoco_rs::mujoco_c::mjtDisableBit;
use mujoco_rs::prelude::*;
use nalgebra::Vector6;

use super::controller::Controller;
use super::oracle::Oracle;
pub use output::{LOCK_FILE, OutputDir, OutputError, write_atomic};
pub use plan::{ArmPlan, Drive, MAX_SETTLE_STEPS, MAX_STEPS, RunPlan, SetupError, plan, plan_cached};
pub use setup_cache::{SetupCache, SetupStats};
use crate::distributor::{Distribution, Distributor, Problem};
use crate::report::summary::{RunStatus, RunSummary};
use crate::robot::{Pose, RigidMotion};
use step::{Phase, Stepper};
use tally::{Accumulators, ArmAccumulator};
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
    /// The streams due at this step (`record` is always true here).
    pub due: Due,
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
    /// The arm joints whose MuJoCo joint-limit constraint was active in this step (names, in
    /// MuJoCo's row order; empty when none; `sim::run::limits`).
    pub joints_at_limit: &'a [String],
    /// The MuJoCo data after the step (kinematics at the step's start state).
    pub data: &'a MjData<Box<MjModel>>,
}

/// Error type of observers.
pub type ObserverError = Box<dyn std::error::Error + Send + Sync>;

/// Receives the run as it happens (the MCAP recorder is one).
pub trait Observer {
    /// Before the first step.
    fn start(&mut self, plan: &RunPlan, data: &MjData<Box<MjModel>>) -> Result<(), ObserverError>;
    /// At every recorded tick; `tick.due` says which other streams are due at this step.
    fn tick(&mut self, tick: &Tick<'_>) -> Result<(), ObserverError>;
    /// At the visual rate: `data` holds the kinematics of time `time`; `due` says which
    /// streams are due at this step (the plan's [`Streams`] decide).
    fn visual(&mut self, time: f64, data: &MjData<Box<MjModel>>, due: Due) -> Result<(), ObserverError>;
    /// After the last step (also after a failure); returns the files written.
    fn finish(&mut self, summary: &RunSummary) -> Result<Vec<String>, ObserverError>;
}

/// A [`RunOptions::on_step`] hook: sees the simulation's data after each step.
pub type StepHook = Box<dyn FnMut(&MjData<Box<MjModel>>) + Send>;

/// Options of [`run`] that are not in the experiment.
#[derive(Default)]
pub struct RunOptions {
    /// Set to a signal number (2 SIGINT, 15 SIGTERM, 1 SIGHUP; any nonzero value) by a
    /// signal handler: the run stops after the current step as `interrupted`, naming it.
    pub interrupt: Option<Arc<AtomicUsize>>,
    /// Called with (step, total) about every 1 % of the run.
    pub progress: Option<Box<dyn FnMut(usize, usize) + Send>>,
    /// Called after every step that did not stop the run, settle steps included, with the
    /// simulation's data after `mj_step2` (`ctrl` holds the step's controls, `qpos`/`qvel` the
    /// next state): for probes and replays, e.g. `benches/ring.rs` replays a run's controls in a
    /// bare `mj_step` loop. Not called for the step that stopped a run.
    pub on_step: Option<StepHook>,
}

/// The stop for a signal that `opts.interrupt` holds (none when it holds 0), at `step` of the
/// run or in the settle.
fn interrupted(opts: &RunOptions, step: usize, settling: bool) -> Option<EarlyStop> {
    let sig = opts.interrupt.as_ref().map_or(0, |f| f.load(Ordering::Relaxed));
    let when = if settling { " while settling" } else { "" };
    (sig != 0).then(|| EarlyStop { status: RunStatus::Interrupted, reason: format!("interrupted by {}{when}", signal_name(sig)), step, settling, recording: false })
}

/// The name of signal `sig` for a message.
pub fn signal_name(sig: usize) -> String {
    match sig {
        1 => "SIGHUP".into(),
        2 => "SIGINT (Ctrl-C)".into(),
        15 => "SIGTERM".into(),
        n => format!("signal {n}"),
    }
}

/// Why and where the run stopped early.
#[derive(Debug)]
pub(crate) struct EarlyStop {
    status: RunStatus,
    reason: String,
    /// The step (of the run) during which it stopped; 0 while settling.
    step: usize,
    /// Whether it stopped in the settle phase.
    settling: bool,
    /// Whether the recording failed (the observer cannot be finished properly then).
    recording: bool,
}

/// Run a planned experiment.
///
/// # Errors
/// [`SetupError`] when MuJoCo cannot allocate; everything after the first step is a status
/// in the summary instead.
pub fn run(plan: &RunPlan, mut observer: Option<&mut dyn Observer>, mut opts: RunOptions) -> Result<RunSummary, SetupError> {
    let setup = Instant::now();
    let spec = &plan.experiment.spec;
    let scene = &plan.scene;
    let lay = scene.layout();
    let file = scene.file.clone();
    let alloc = |e: String| SetupError::Allocation { file: file.clone(), reason: e };
    let mut model = Box::new(scene.model().clone());
    model.opt_mut().disableflags |= mjtDisableBit::mjDSBL_AUTORESET as i32;
    let mut data = MjData::try_new(model).map_err(|e| alloc(e.to_string()))?;
    data.reset_keyframe(lay.grasp_key).map_err(|e| alloc(e.to_string()))?;
    let oracle = Oracle::new(scene).map_err(|e| alloc(e.to_string()))?;
    let ctl = Controller::new(spec.control.model, plan.native.clone(), lay, spec.control.null_space_damping, spec.control.joint_limit_gain);
    // Three distributors: at recorded ticks s* and (with an observer) the internal wrenches are reported; between
    // ticks s* is only computed when the method needs it (`report_cap_scale: false`) and the
    // internal wrenches are skipped (they are recorded only); the third gives s* where the
    // method did not and a cap was exceeded (`account.rs`).
    let settings = &spec.distributor.settings;
    let between_ticks_settings = crate::distributor::Settings { report_cap_scale: false, report_internal_wrench: false, ..settings.clone() };
    let scale_settings = crate::distributor::Settings { report_cap_scale: true, report_internal_wrench: false, ..settings.clone() };
    // Without an observer nothing records the internal wrenches, at ticks either.
    let tick_settings = crate::distributor::Settings { report_internal_wrench: settings.report_internal_wrench && observer.is_some(), ..settings.clone() };
    let new = |s: crate::distributor::Settings| Distributor::new(s).map_err(|e| alloc(e.to_string()));
    let (nq, nv) = (lay.nq, lay.nv);
    let tally = Accumulators {
        arms: plan
            .arms
            .iter()
            .zip(&lay.arms)
            .map(|(a, la)| ArmAccumulator::new(&a.name, a.power_cap, a.torque_limit.is_some()).with_ranges(la.ranges.iter().any(Option::is_some)))
            .collect(),
        // Grows with the run past 2^20 steps (8 bytes a step).
        solve_ns: Vec::with_capacity(plan.steps.min(1 << 20)),
        ..Accumulators::default()
    };
    let mut s = Stepper {
        plan,
        data,
        oracle,
        ctl,
        at_tick: new(tick_settings)?,
        between_ticks: new(between_ticks_settings)?,
        cap_scale_solver: new(scale_settings)?,
        tally,
        ticks: vec![ArmTick::default(); lay.arms.len()],
        clamped: vec![false; lay.arms.len()],
        qacc_cmd: vec![0.0; nv],
        scratch: vec![0.0; nv],
        qpos0: vec![0.0; nq],
        qvel0: vec![0.0; nv],
        warm0: vec![0.0; nv],
        steps_done: 0,
        clock: plan.streams.clock(),
        to_origin: (plan.reference.pos != nalgebra::Vector3::zeros()).then(|| plan.reference.inverse()),
        limits: limits::LimitMonitor::new(lay),
        limit_seen: vec![false; lay.arms.len()],
        limit_names: Vec::new(),
    };
    let weld_tc = actuate::weld_time_constant(scene);
    let mut early_stop: Option<EarlyStop> = None;
    if let Some(obs) = observer.as_deref_mut()
        && let Err(e) = obs.start(plan, &s.data)
    {
        early_stop = Some(finish::recording_stop(&*e, 0, "recording could not start".into()));
    }
    // Settle: the welds take up the load before the run (see `step.rs`); then the clock
    // restarts at zero.
    let settle_steps = (spec.control.settle / plan.dt).round() as usize;
    for _ in 0..settle_steps {
        if early_stop.is_some() {
            break;
        }
        // A signal stops the settle too (a long `control.settle` is many steps).
        if let Some(stop) = interrupted(&opts, 0, true) {
            early_stop = Some(stop);
            break;
        }
        if let Err(why) = s.step(Phase::Settle, None) {
            early_stop = Some(why);
        } else if let Some(f) = opts.on_step.as_mut() {
            f(&s.data);
        }
    }
    s.data.set_time(0.0);
    let progress_every = (plan.steps / 100).max(1);
    let setup_s = setup.elapsed().as_secs_f64();
    let wall = Instant::now();
    for step in 0..plan.steps {
        if early_stop.is_some() {
            break;
        }
        if let Some(stop) = interrupted(&opts, step, false) {
            early_stop = Some(stop);
            break;
        }
        if let Err(why) = s.step(Phase::Run(step), observer.as_deref_mut()) {
            early_stop = Some(why);
            break;
        }
        if let Some(f) = opts.on_step.as_mut() {
            f(&s.data);
        }
        if step % progress_every == 0
            && let Some(p) = opts.progress.as_mut()
        {
            p(step, plan.steps);
        }
    }
    if let Some(p) = opts.progress.as_mut() {
        p(s.steps_done, plan.steps);
    }
    let wall_s = wall.elapsed().as_secs_f64();
    let recording_failed = early_stop.as_ref().is_some_and(|e| e.recording);
    // A run that stopped before its first step (in the settle, say) has recorded no message:
    // one visual frame at t = 0, the scene and every body where the stop left them, so that
    // the recording shows where it stopped (and holds no chunk without messages).
    let mut first_frame = Ok(());
    if s.steps_done == 0
        && !recording_failed
        && let Some(obs) = observer.as_deref_mut()
    {
        first_frame = obs.visual(0.0, &s.data, schedule::Due { record: false, visual: true, viz: false, scene: true });
    }
    let mut summary = finish::summarise(&s, early_stop, (setup_s, wall_s), weld_tc);
    if let Some(obs) = observer {
        // Finished even when the first frame failed (its error is then the one reported).
        let finished = obs.finish(&summary);
        match first_frame.and(finished) {
            Ok(files) => summary.files.extend(files),
            // The reason already says where the recording stopped; closing it cannot do more.
            Err(_) if recording_failed => {}
            Err(e) => {
                let full = is_disk_full(&*e);
                summary.status = if full { RunStatus::DiskFull } else { RunStatus::Failed };
                let before = summary.reason.take().map_or_else(String::new, |r| format!("{r}; then "));
                summary.reason = Some(format!("{before}the recording could not be finished: {e}"));
            }
        }
    }
    Ok(summary)
}
