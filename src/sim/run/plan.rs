//! Resolving an experiment against its scene before anything runs: arm names, per-joint
//! settings, actuators, the object the controller believes in, the trajectory and the step
//! counts. Every problem is an error that names the experiment file, line and column (or the
//! scene file and the MuJoCo element) and the fix; MuJoCo never sees an invalid input.

use std::path::{Path, PathBuf};

use mujoco_rs::mujoco_c::{mjtBias, mjtDyn, mjtGain, mjtTrn};
use mujoco_rs::prelude::*;
use nalgebra::Vector3;

pub use super::schedule::Streams;
use super::setup_cache::SetupCache;
use crate::sim::native::{self, NativeBuildError, NativeScene};
use crate::sim::scene::{Names, ObjectJoints, Scene, SceneError};
use crate::experiment::load::{Experiment, ExperimentError, inertia_matrix};
use crate::experiment::perturb::{Payload, perturb};
use crate::experiment::spec::ArmSettings;
use crate::experiment::trajectory::{Trajectory, TrajectoryError};
use crate::robot::{Pose, RigidObject};

/// Why a run could not start.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SetupError {
    /// The experiment file is wrong (names file, line, column, field).
    #[error(transparent)]
    Experiment(#[from] ExperimentError),
    /// The scene could not be loaded or does not follow the naming convention.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The native model could not be built from the scene.
    #[error("{file}: {source}")]
    Native { file: String, source: NativeBuildError },
    /// An actuator the controller drives is not a plain joint motor.
    #[error("{file}: actuator `{actuator}` {reason}; coload drives arms through motors `<motor joint=.. gear=..>` without dynamics, bias or delay")]
    Actuator { file: String, actuator: String, reason: String },
    /// MuJoCo could not allocate the simulation data.
    #[error("{file}: MuJoCo could not allocate data: {reason}")]
    Allocation { file: String, reason: String },
}

/// `x` for a message: plain in [1e-4, 1e6), else in scientific notation.
fn num(x: f64) -> String {
    if (1e-4..1e6).contains(&x.abs()) { format!("{x}") } else { format!("{x:.3e}") }
}

/// Most steps one run may take (`duration / timestep`): 1e8, 28 hours of simulated time at 1 ms.
pub const MAX_STEPS: usize = 100_000_000;

/// Most steps the settle phase may take (`control.settle / timestep`).
pub const MAX_SETTLE_STEPS: usize = 1_000_000;

/// How the controller's torque of one joint reaches MuJoCo.
#[derive(Debug, Clone, PartialEq)]
pub struct Drive {
    /// Index into `ctrl`.
    pub ctrl: usize,
    /// Joint torque per unit control: `gear * gain` (N m or N).
    pub scale: f64,
    /// Control range after the force range is folded in, when limited.
    pub range: Option<(f64, f64)>,
}

/// One arm, resolved.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmPlan {
    /// `a{k}`.
    pub name: String,
    /// `P_k,max`.
    pub power_cap: Option<f64>,
    /// Symmetric torque limits (n_k): the experiment's `torque_limit`, else the force ranges of
    /// the arm's motors in the scene (`Scene::actuator_torque_limits`), else none.
    pub torque_limit: Option<Vec<f64>>,
    /// Joint weights (n_k).
    pub weight: Option<Vec<f64>>,
    /// One drive per joint.
    pub drives: Vec<Drive>,
    /// Joints whose `torque_limit` exceeds what their motor delivers (`MotorShortfall`).
    pub motor_shortfall: Vec<MotorShortfall>,
}

/// A joint whose experiment `torque_limit` exceeds the symmetric torque its motor delivers
/// (`Drive::symmetric_torque`): MuJoCo saturates the motor below the distributor's limit, so
/// the planned torque may not be applied (the run warns, `torque_limit_above_motor`).
#[derive(Debug, Clone, PartialEq)]
pub struct MotorShortfall {
    /// The joint's name in the scene.
    pub joint: String,
    /// The distributor's limit (N m or N).
    pub limit: f64,
    /// What the motor delivers both ways (N m or N).
    pub motor: f64,
}

impl Drive {
    /// The largest joint torque the motor delivers in both directions (N m or N):
    /// `min(-lo, hi)` of `scale * range` (0 when the range does not contain 0 inside it);
    /// `None` when unlimited.
    pub fn symmetric_torque(&self) -> Option<f64> {
        self.range.map(|(lo, hi)| {
            let (a, b) = (self.scale * lo, self.scale * hi);
            (-a.min(b)).min(a.max(b)).max(0.0)
        })
    }
}

/// Everything the loop needs that comes from the experiment and the scene together.
#[derive(Debug)]
pub struct RunPlan {
    /// The experiment.
    pub experiment: Experiment,
    /// The scene, with the experiment's timestep applied.
    pub scene: Scene,
    /// The native model, with the object beliefs applied.
    pub native: NativeScene,
    /// The object as the scene models it (what MuJoCo simulates), before the beliefs.
    pub scene_object: RigidObject,
    /// Arms in scene order.
    pub arms: Vec<ArmPlan>,
    /// The desired object motion.
    pub trajectory: Trajectory,
    /// Object (body origin) pose at keyframe `grasp`.
    pub start: Pose,
    /// The reference point's frame in the body frame (`object.reference_point`, identity
    /// rotation); the trajectory moves `start * reference` .
    pub reference: Pose,
    /// Integration step (s).
    pub dt: f64,
    /// MuJoCo's options as the run uses them (the scene's, `mujoco:` applied; read back from
    /// the model).
    pub mujoco: crate::experiment::mujoco::MujocoOptions,
    /// Number of steps.
    pub steps: usize,
    /// When each output stream is due: recorded ticks (measured against MuJoCo,
    /// `record.rate_hz`), transforms (`record.visual_rate_hz`), ellipsoids and arrows, and
    /// the scene resend (`schedule.rs`).
    pub streams: Streams,
    /// Output folder.
    pub out_dir: PathBuf,
}

/// Resolve `exp` against its scene. `out` overrides the experiment's output folder.
///
/// # Errors
/// [`SetupError`], naming the file and the field or element.
pub fn plan(exp: Experiment, out: Option<&Path>) -> Result<RunPlan, SetupError> {
    plan_cached(exp, out, None)
}

/// [`plan`], taking the compiled scene and the reach check's outcome from `cache` when an
/// earlier plan of the same sweep computed them (see [`SetupCache`]); the plan is the one
/// [`plan`] makes.
///
/// # Errors
/// See [`plan`].
pub fn plan_cached(exp: Experiment, out: Option<&Path>, cache: Option<&SetupCache>) -> Result<RunPlan, SetupError> {
    let spec = &exp.spec;
    let scene_path = exp.scene_path();
    if scene_path.is_dir() {
        return Err(exp.invalid("scene", format!("{} is a folder, not an MJCF file; name the scene's .xml file in it", scene_path.display())).into());
    }
    if !scene_path.is_file() {
        return Err(exp
            .invalid("scene", format!("no scene file at {} (paths are relative to the experiment's folder)", scene_path.display()))
            .into());
    }
    let max_condition = spec.distributor.settings.max_condition;
    let scene = match cache {
        Some(c) => c.scene(&scene_path, max_condition)?,
        None => Scene::load_with(&scene_path, max_condition)?,
    };
    let file = scene.file.clone();
    let lay = scene.layout().clone();
    let model = scene.model();
    let dt = spec.timestep.unwrap_or(model.opt().timestep);
    if !(dt > 0.0 && dt.is_finite()) {
        return Err(exp.invalid("timestep", format!("the scene's timestep {dt} s is unusable; set `timestep`")).into());
    }
    let steps_f = (spec.duration / dt).round();
    if steps_f.is_nan() || steps_f > MAX_STEPS as f64 {
        return Err(exp
            .invalid("duration", format!("{} s in steps of {} s is {steps_f:.3e} steps, more than the {MAX_STEPS:.0e} a run may take; shorten `duration` or lengthen `timestep`", num(spec.duration), num(dt)))
            .into());
    }
    let steps = steps_f as usize;
    if steps == 0 {
        return Err(exp.invalid("duration", format!("{} s is shorter than one step of {dt} s", crate::experiment::overrides::as_typed(spec.duration))).into());
    }
    let settle_steps = (spec.control.settle / dt).round();
    if settle_steps.is_nan() || settle_steps > MAX_SETTLE_STEPS as f64 {
        return Err(exp
            .invalid("control.settle", format!("{} s in steps of {} s is {settle_steps:.3e} steps, more than {MAX_SETTLE_STEPS:.0e}; the default 0.05 s is enough for stiff welds", num(spec.control.settle), num(dt)))
            .into());
    }
    if let Some(body) = &spec.object.body
        && body != "object"
    {
        let bodies = Names((0..model.nbody() as usize).filter_map(|b| model.id_to_name(MjtObjBase::mjOBJ_BODY, b).map(str::to_owned)).collect());
        return Err(exp.invalid("object.body", format!("scene {file} holds body `object` (the naming convention of models/README.md); `{body}` is not it. Bodies: {bodies}")).into());
    }
    // Arm settings: names must exist.
    let names: Vec<String> = lay.arms.iter().map(|a| a.name.clone()).collect();
    for key in spec.arms.keys() {
        if key != "all" && !names.contains(key) {
            return Err(exp
                .invalid(format!("arms.{key}"), format!("scene {file} has no arm `{key}`; its arms are {} (or use `all`)", Names(names.clone())))
                .into());
        }
    }
    let all = spec.arms.get("all").cloned().unwrap_or_default();
    let settings = &spec.distributor.settings;
    if spec.distributor.method == crate::distributor::Method::Paper && lay.arms.len() > settings.paper_max_arms {
        return Err(exp
            .invalid(
                "distributor.method",
                format!(
                    "`paper` visits up to 2^N subsets and refuses the scene's N = {} arms (distributor.settings.paper_max_arms = {}); use `dual` or `socp`, which give the same optimum",
                    lay.arms.len(),
                    settings.paper_max_arms
                ),
            )
            .into());
    }
    // An arm's default torque limits: its motors' force ranges (`Scene::actuator_torque_limits`).
    let scene_limits = scene.actuator_torque_limits();
    let mut arms = Vec::with_capacity(lay.arms.len());
    for (a, scene_limit) in lay.arms.iter().zip(scene_limits) {
        let n = a.n_joints();
        let own = spec.arms.get(&a.name);
        let s: ArmSettings = own.map_or_else(|| all.clone(), |own| own.over(&all));
        let expand = |what: &str, v: &Option<crate::experiment::spec::PerJoint>| -> Result<Option<Vec<f64>>, SetupError> {
            // Blame the block the value came from: the arm's own, else `all`.
            let set_here = own.is_some_and(|o| match what {
                "torque_limit" => o.torque_limit.is_some(),
                _ => o.weight.is_some(),
            });
            let key = if set_here { a.name.as_str() } else { "all" };
            match v {
                None => Ok(None),
                Some(p) => p.expand(n).map(Some).ok_or_else(|| {
                    exp.invalid(format!("arms.{key}.{what}"), format!("arm `{}` has {n} joints; give one number or a list of {n}", a.name)).into()
                }),
            }
        };
        let torque_limit = expand("torque_limit", &s.torque_limit)?.or(scene_limit);
        let weight = expand("weight", &s.weight)?;
        let drives = a.actuators.iter().map(|&id| drive(model, &file, id)).collect::<Result<Vec<_>, _>>()?;
        let motor_shortfall = torque_limit.as_ref().map_or_else(Vec::new, |lim| {
            lim.iter()
                .zip(&drives)
                .zip(&a.joint_names)
                .filter_map(|((&limit, d), joint)| {
                    d.symmetric_torque().filter(|&motor| limit > motor * (1.0 + 1e-9)).map(|motor| MotorShortfall { joint: joint.clone(), limit, motor })
                })
                .collect()
        });
        arms.push(ArmPlan { name: a.name.clone(), power_cap: s.power_cap, torque_limit, weight, drives, motor_shortfall });
    }
    // The native model and the object beliefs.
    let mut native = native::build_scene(model).map_err(|source| SetupError::Native { file: file.clone(), source })?;
    let o = &spec.object;
    if spec.control.model == crate::experiment::spec::ModelChoice::Mujoco
        && let Some(key) = [("mass", o.mass.is_some()), ("com", o.com.is_some()), ("inertia", o.inertia.is_some()), ("perturb", o.perturb.is_some())].iter().find(|k| k.1).map(|k| k.0)
    {
        return Err(exp
            .invalid(
                format!("object.{key}"),
                "is a belief of the native controller; with control.model: mujoco the controller uses MuJoCo's model of the scene, which holds the scene's object. Remove the object belief, or use control.model: native to study a wrong belief".to_owned(),
            )
            .into());
    }
    let scene_object = native.object.clone();
    if o.mass.is_some() || o.com.is_some() || o.inertia.is_some() || o.perturb.is_some() {
        let b = &native.object;
        let mut belief = Payload {
            mass: o.mass.unwrap_or(b.mass),
            com: o.com.map_or(b.com, Vector3::from),
            inertia: o.inertia.map_or(b.inertia, |i| inertia_matrix(&i)),
        };
        // `object.perturb`: the belief drawn from the seed around the stated (or scene) values.
        if let Some(p) = &o.perturb {
            belief = perturb(&belief, p, spec.seed).map_err(|e| exp.invalid("object.perturb.inertia", e.to_string()))?;
        }
        let obj = RigidObject::new(b.name.clone(), belief.mass, belief.com, belief.inertia, b.kind)
            .map_err(|e| exp.invalid("object", e.to_string()))?;
        native.object = obj;
    }
    // Start pose and trajectory.
    let data = scene.grasp_data()?;
    let ob = lay.object.body;
    let start = Pose::from_pos_quat(data.xpos()[ob], data.xquat()[ob]);
    drop(data);
    let traj_spec = spec.trajectory.clone().unwrap_or_default();
    let reference = Pose::new(nalgebra::Matrix3::identity(), Vector3::from(spec.object.reference_point.unwrap_or([0.0; 3])));
    if matches!(lay.object.joints, ObjectJoints::Planar { .. }) && reference.pos.y != 0.0 {
        return Err(exp.invalid("object.reference_point", format!("scene {file} is planar: the reference point must lie in the x-z plane of the body (y = 0)")).into());
    }
    let trajectory = Trajectory::new(&traj_spec, &start.compose(&reference)).map_err(|e| trajectory_error(&exp, &e))?;
    if matches!(lay.object.joints, ObjectJoints::Planar { .. }) && !trajectory.is_planar() {
        return Err(exp
            .invalid("trajectory", format!("scene {file} is planar (x-z plane, rotation about y): the trajectory must move only in x and z and rotate only about y"))
            .into());
    }
    let out_dir = match (out, &spec.record.out) {
        (Some(o), _) => o.to_owned(),
        (None, Some(o)) => PathBuf::from(o),
        (None, None) => PathBuf::from("runs").join(&spec.name),
    };
    let streams = Streams::new(spec.record.rate_hz, spec.record.visual_rate_hz, dt);
    let mut scene = scene;
    scene.set_timestep(dt);
    let mujoco = scene.apply_mujoco(&spec.mujoco)?;
    let plan = RunPlan { experiment: exp, scene, native, scene_object, arms, trajectory, start, reference, dt, mujoco, steps, streams, out_dir };
    // Every arm must follow the whole trajectory (reach, joint ranges, conditioning).
    let reach = || crate::sim::reach::check(&plan);
    if plan.experiment.spec.control.reach_check
        && let Err(f) = cache.map_or_else(reach, |c| c.reach(crate::sim::reach::inputs_key(&plan), reach))
    {
        return Err(plan.experiment.invalid("trajectory", f.to_string()).into());
    }
    Ok(plan)
}

fn trajectory_error(exp: &Experiment, e: &TrajectoryError) -> SetupError {
    // The message starts with the field in backquotes; the error prints the field already.
    let field = e.field().to_owned();
    let msg = e.to_string();
    let msg = msg.strip_prefix(&format!("`{field}` ")).map_or_else(|| msg.clone(), str::to_owned);
    exp.invalid(field, msg).into()
}

/// The drive of actuator `id`, or why it is not a plain motor.
fn drive(model: &MjModel, file: &str, id: usize) -> Result<Drive, SetupError> {
    let name = model.id_to_name(MjtObjBase::mjOBJ_ACTUATOR, id).map_or_else(|| format!("#{id}"), str::to_owned);
    let bad = |reason: String| SetupError::Actuator { file: file.to_owned(), actuator: name.clone(), reason };
    if model.actuator_trntype()[id] != mjtTrn::mjTRN_JOINT {
        return Err(bad("does not act on a joint".into()));
    }
    if model.actuator_dyntype()[id] != mjtDyn::mjDYN_NONE {
        return Err(bad("has activation dynamics".into()));
    }
    if model.actuator_gaintype()[id] != mjtGain::mjGAIN_FIXED || model.actuator_biastype()[id] != mjtBias::mjBIAS_NONE {
        return Err(bad("has a non-fixed gain or a bias (position/velocity servo)".into()));
    }
    if model.actuator_delay()[id] != 0.0 || model.actuator_ctrlnum()[id] != 1 {
        return Err(bad("has a delay or several controls".into()));
    }
    let out = model.actuator_outadr()[id].max(0) as usize;
    let scale = model.actuator_gear()[out][0] * model.actuator_gainprm()[id][0];
    if !(scale.is_finite() && scale != 0.0) {
        return Err(bad(format!("has gear * gain = {scale}")));
    }
    let ctrl = model.actuator_ctrladr()[id].max(0) as usize;
    let mut range: Option<(f64, f64)> = None;
    let mut meet = |lo: f64, hi: f64| {
        range = Some(range.map_or((lo, hi), |(a, b)| (a.max(lo), b.min(hi))));
    };
    if model.actuator_ctrllimited()[id] {
        let r = model.actuator_ctrlrange()[id];
        meet(r[0], r[1]);
    }
    if model.actuator_forcelimited()[id] {
        // force = gain * ctrl (no bias); fold the force range into the control range.
        let g = model.actuator_gainprm()[id][0];
        let r = model.actuator_forcerange()[id];
        let (a, b) = (r[0] / g, r[1] / g);
        meet(a.min(b), a.max(b));
    }
    Ok(Drive { ctrl, scale, range })
}
