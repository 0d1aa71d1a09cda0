//! Load an MJCF scene and resolve its naming convention (see `models/README.md`) into a
//! [`Scene`]: arm count, per-arm joint ids and qpos/dof addresses, end-effector body and site,
//! actuator and weld ids, the object body and its joints, and the task space.
//!
//! Naming convention, arm `k = 0, 1, ..` (contiguous), joint `j = 1..n_k`: bodies `a{k}_base`
//! (fixed) and `a{k}_l1`..`a{k}_l{n}` (a chain), one hinge or slide joint `a{k}_j{j}` on each
//! link, site `a{k}_ee` on `a{k}_l{n}`, joint-transmission actuators `a{k}_m{j}`, weld equality
//! `a{k}_weld` (body1 `a{k}_l{n}`, body2 `object`); body `object` with either one free joint
//! (task m = 6) or slides `object_x`, `object_z` and hinge `object_ry` (planar, m = 3,
//! `[x, z, ry]`); keyframe `grasp`. The object reference point `O` is the object body's origin.

use std::fmt;
use std::path::{Path, PathBuf};

use mujoco_rs::mujoco_c::{mjtEq, mjtJoint, mjtTrn};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

use super::bridge::{self, TaskSpace};

pub mod body_order;
mod keyframe;
mod limits;
mod options;
pub(crate) mod size;
pub use body_order::BodyOrderWarning;
pub use keyframe::{WELD_TOLERANCE_M, WELD_TOLERANCE_ROT, condition_number};
pub use size::{MAX_BODIES, compiled_sha256};

/// Default limit on the condition number of an arm's task Jacobian at the `grasp` keyframe
/// (columns mix m/rad and rad/rad, so the number depends on the unit of length: SI here).
pub const DEFAULT_MAX_CONDITION: f64 = 1e6;

/// A list of model names, shown in error messages (at most 40, then a count).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Names(pub Vec<String>);

impl fmt::Display for Names {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if self.0.is_empty() {
            return write!(f, "(none)");
        }
        let shown: Vec<&str> = self.0.iter().take(40).map(String::as_str).collect();
        write!(f, "{}", shown.join(", "))?;
        if self.0.len() > 40 {
            write!(f, ", ... ({} more)", self.0.len() - 40)?;
        }
        Ok(())
    }
}

/// Everything that can go wrong loading, resolving or generating a scene. `file` is the path
/// given (or the generated scene's name).
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    #[error("{file}: scene file does not exist")]
    NotFound { file: String },
    #[error("{file}: cannot read the scene file: {reason}")]
    Unreadable { file: String, reason: String },
    #[error("{file}: MuJoCo could not load the model: {message}")]
    Parse { file: String, message: String },
    #[error("{file}: no arms: no body named `a0_base` (bodies in the model: {bodies})")]
    NoArms { file: String, bodies: Names },
    #[error("{file}: missing {what} `{name}` (the model's {kind} names: {available})")]
    Missing { file: String, what: &'static str, name: String, kind: &'static str, available: Names },
    #[error("{file}: {element} `{name}`: {reason}")]
    Invalid { file: String, element: &'static str, name: String, reason: String },
    #[error("{file}: arm `{arm}` has {joints} joints, fewer than the task dimension {task_dim}")]
    Underactuated { file: String, arm: String, joints: usize, task_dim: usize },
    /// `hint`: empty, or what else is wrong with the keyframe (a broken weld: often the cause).
    #[error("{file}: arm `{arm}` is singular at keyframe `grasp`: Jacobian condition number {condition:.3e} exceeds {limit:.6e} (the limit is `distributor.settings.max_condition`, default 1e6){hint}")]
    SingularKeyframe { file: String, arm: String, condition: f64, limit: f64, hint: String },
    #[error("scene generation: {reason}")]
    BadRequest { reason: String },
    #[error("{file}: inverse kinematics for arm `{arm}` did not converge (position error {pos_err:.3e} m, orientation error {rot_err:.3e} rad)")]
    IkFailed { file: String, arm: String, pos_err: f64, rot_err: f64 },
    #[error("{file}: {reason}")]
    Generated { file: String, reason: String },
}

/// One arm's resolved indices (MuJoCo ids and addresses; all `usize`).
#[derive(Debug, Clone, PartialEq)]
pub struct ArmLayout {
    /// `a{k}`.
    pub name: String,
    /// Body id of `a{k}_base`.
    pub base_body: usize,
    /// Body ids of `a{k}_l1..a{k}_l{n}`.
    pub links: Vec<usize>,
    /// Joint ids of `a{k}_j1..`, in order.
    pub joints: Vec<usize>,
    /// Joint names, in order.
    pub joint_names: Vec<String>,
    /// `qpos` addresses of the joints.
    pub qpos_adr: Vec<usize>,
    /// `qvel` / dof addresses of the joints (the Jacobian columns).
    pub dof_adr: Vec<usize>,
    /// End-effector body (`a{k}_l{n}`).
    pub ee_body: usize,
    /// Site `a{k}_ee` (the grasp frame).
    pub ee_site: usize,
    /// Actuator ids of `a{k}_m1..`, in joint order.
    pub actuators: Vec<usize>,
    /// Equality id of `a{k}_weld`.
    pub weld: usize,
    /// Each joint's position range `(lower, upper)` (rad for hinges, m for slides), in joint
    /// order, when the scene limits it (MuJoCo's `jnt_limited`, `jnt_range`: `range=".."` with
    /// `limited="true"` or `autolimits`); `None` for an unlimited joint. MuJoCo enforces these
    /// with its joint-limit constraint rows (`mjCNSTR_LIMIT_JOINT`), which the distributor
    /// does not model: `coload run` detects them (`sim::run::limits`).
    pub ranges: Vec<Option<(f64, f64)>>,
}

impl ArmLayout {
    /// Number of joints `n_k`.
    pub fn n_joints(&self) -> usize {
        self.joints.len()
    }
}

/// How the object moves.
#[derive(Debug, Clone, PartialEq)]
pub enum ObjectJoints {
    /// One free joint: `qpos` `[x, y, z, qw, qx, qy, qz]`, `qvel` `[v (world); w (body)]`.
    Free { joint: usize, name: String, qpos_adr: usize, dof_adr: usize },
    /// Slides `object_x`, `object_z`, hinge `object_ry`, in that (task) order.
    Planar { joints: [usize; 3], qpos_adr: [usize; 3], dof_adr: [usize; 3] },
}

/// The object's resolved indices.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectLayout {
    /// Body id of `object`; `O` is its origin.
    pub body: usize,
    /// Its joints.
    pub joints: ObjectJoints,
    /// Its mass (kg).
    pub mass: f64,
}

impl ObjectLayout {
    /// The object's dof addresses in task order (6 for free, 3 for planar).
    pub fn dof_adr(&self) -> Vec<usize> {
        match &self.joints {
            ObjectJoints::Free { dof_adr, .. } => (*dof_adr..*dof_adr + 6).collect(),
            ObjectJoints::Planar { dof_adr, .. } => dof_adr.to_vec(),
        }
    }
}

/// The resolved naming convention of a scene (cheap to clone; no MuJoCo memory).
#[derive(Debug, Clone, PartialEq)]
pub struct Layout {
    /// The arms, `a0`, `a1`, ...
    pub arms: Vec<ArmLayout>,
    /// The object.
    pub object: ObjectLayout,
    /// Spatial (m = 6) or planar (m = 3).
    pub task: TaskSpace,
    /// Keyframe id of `grasp`.
    pub grasp_key: usize,
    /// `nq`, `nv`, `nu`, `neq`, `nbody` of the model, for consistency checks.
    pub nq: usize,
    pub nv: usize,
    pub nu: usize,
    pub neq: usize,
    pub nbody: usize,
}

/// A loaded, resolved scene. Cloning copies the compiled model (`mj_copyModel`, no
/// recompilation): a sweep compiles each distinct scene once and clones it per point
/// ([`crate::sim::run::SetupCache`]).
#[derive(Debug, Clone)]
pub struct Scene {
    /// The file it came from (or the generated scene's name), for error messages.
    pub file: String,
    model: MjModel,
    layout: Layout,
    /// SHA-256 of the model as MuJoCo compiled it ([`size::compiled_sha256`]), before any
    /// experiment setting (the timestep) is applied.
    sha256: String,
}

/// The name of object `id` of type `ty`, or `#id` when it has none.
pub(crate) fn obj_name(model: &MjModel, ty: MjtObjBase, id: usize) -> String {
    model.id_to_name(ty, id).map_or_else(|| format!("#{id}"), str::to_owned)
}

fn all_names(model: &MjModel, ty: MjtObjBase, count: usize) -> Names {
    Names((0..count).filter_map(|i| model.id_to_name(ty, i).map(str::to_owned)).collect())
}

impl Scene {
    /// Load and resolve a scene file with the default condition limit.
    ///
    /// # Errors
    /// [`SceneError`] naming the file and what is missing or wrong; never a MuJoCo abort.
    pub fn load(path: impl AsRef<Path>) -> Result<Scene, SceneError> {
        Self::load_with(path, DEFAULT_MAX_CONDITION)
    }

    /// Load and resolve a scene file; `max_condition` bounds each arm's Jacobian condition
    /// number at keyframe `grasp`.
    ///
    /// # Errors
    /// See [`Scene::load`].
    pub fn load_with(path: impl AsRef<Path>, max_condition: f64) -> Result<Scene, SceneError> {
        let path: PathBuf = path.as_ref().to_path_buf();
        let file = path.display().to_string();
        if !path.exists() {
            return Err(SceneError::NotFound { file });
        }
        let unreadable = |reason: String| SceneError::Unreadable { file: file.clone(), reason };
        if !path.is_file() {
            return Err(unreadable("not a regular file".into()));
        }
        std::fs::read_to_string(&path).map_err(|e| unreadable(e.to_string()))?;
        match path.to_str() {
            None => return Err(unreadable("the path is not valid UTF-8".into())),
            Some(s) if s.contains('\0') => return Err(unreadable("the path contains a NUL byte".into())),
            Some(_) => {}
        }
        size::check(&path)?;
        let model = MjModel::from_xml(&path).map_err(|e| SceneError::Parse {
            file: file.clone(),
            message: path.to_str().and_then(full_load_error).map_or_else(|| e.to_string(), |full| format!("model load failed: {full}")),
        })?;
        Self::from_model(model, file, max_condition)
    }

    /// Resolve an MJCF string (e.g. from [`super::scene_gen`]); `label` names it in errors.
    ///
    /// # Errors
    /// See [`Scene::load`].
    pub fn from_xml(xml: &str, label: &str, max_condition: f64) -> Result<Scene, SceneError> {
        size::check_xml(xml, label)?;
        let model = MjModel::from_xml_string(xml)
            .map_err(|e| SceneError::Parse { file: label.to_owned(), message: e.to_string() })?;
        Self::from_model(model, label.to_owned(), max_condition)
    }

    /// Resolve an already compiled model.
    ///
    /// # Errors
    /// See [`Scene::load`].
    pub fn from_model(model: MjModel, file: String, max_condition: f64) -> Result<Scene, SceneError> {
        let layout = resolve(&model, &file)?;
        let sha256 = size::compiled_sha256(&model);
        let scene = Scene { file, model, layout, sha256 };
        keyframe::check(&scene, max_condition)?;
        Ok(scene)
    }

    /// SHA-256 (hex) of the scene as MuJoCo compiled it from every file it read.
    pub fn sha256(&self) -> &str {
        &self.sha256
    }

    /// The compiled model (equality constraints enabled).
    pub fn model(&self) -> &MjModel {
        &self.model
    }

    /// Set the integration step (s, > 0; the caller validates it).
    pub fn set_timestep(&mut self, dt: f64) {
        self.model.opt_mut().timestep = dt;
    }

    /// A warning when the body order makes MuJoCo's constraint solve dense across arms, for
    /// the model as it is now (its options included); see [`body_order`].
    pub fn body_order_warning(&self) -> Option<BodyOrderWarning> {
        body_order::check(&self.model, &self.layout, &self.file)
    }

    /// The resolved naming convention.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// Number of arms N.
    pub fn n_arms(&self) -> usize {
        self.layout.arms.len()
    }

    /// Task dimension m (6 or 3).
    pub fn task_dim(&self) -> usize {
        self.layout.task.dim()
    }

    /// New data at keyframe `grasp`, with position-dependent quantities computed
    /// (`mj_kinematics` + `mj_comPos`).
    ///
    /// # Errors
    /// [`SceneError::Generated`] when MuJoCo cannot allocate the data.
    pub fn grasp_data(&self) -> Result<MjData<&MjModel>, SceneError> {
        let mut data = self.model.try_make_data().map_err(|e| SceneError::Generated { file: self.file.clone(), reason: e.to_string() })?;
        data.reset_keyframe(self.layout.grasp_key)
            .map_err(|e| SceneError::Generated { file: self.file.clone(), reason: e.to_string() })?;
        if let Some(i) = data.qpos().iter().position(|v| !v.is_finite()) {
            return Err(SceneError::Invalid {
                file: self.file.clone(),
                element: "keyframe",
                name: "grasp".into(),
                reason: format!("qpos[{i}] is {}: every value must be finite", data.qpos()[i]),
            });
        }
        data.kinematics();
        data.com_pos();
        Ok(data)
    }

    /// The `qpos` of keyframe `grasp` (nq).
    ///
    /// # Errors
    /// See [`Scene::grasp_data`].
    pub fn grasp_qpos(&self) -> Result<Vec<f64>, SceneError> {
        Ok(self.grasp_data()?.qpos().to_vec())
    }

    /// Each arm's task Jacobian at `O` (m x n_k, see [`super::oracle`]) at keyframe `grasp`,
    /// and its condition number (largest over smallest singular value; infinite if rank-deficient).
    ///
    /// # Errors
    /// See [`Scene::grasp_data`].
    pub fn keyframe_conditions(&self) -> Result<Vec<f64>, SceneError> {
        Ok(self.conditions_at(&self.grasp_data()?))
    }

    /// [`Scene::keyframe_conditions`] in `data` (after `mj_kinematics` + `mj_comPos`).
    fn conditions_at<M: ModelType>(&self, data: &MjData<M>) -> Vec<f64> {
        let o = data.xpos()[self.layout.object.body];
        let nv = self.layout.nv;
        self.layout.arms.iter().map(|arm| {
            let (jp, jr) = data.jac(true, true, &o, arm.ee_body);
            condition_number(&bridge::task_jacobian(&jp, &jr, nv, &arm.dof_adr, self.layout.task))
        }).collect()
    }

    /// Each weld's residual `(position m, orientation)` in `data` (after `mj_kinematics`), as
    /// MuJoCo measures it (see `bridge::weld_residual`).
    pub fn weld_residuals<M: ModelType>(&self, data: &MjData<M>) -> Vec<(f64, f64)> {
        let (xpos, xquat) = (data.xpos(), data.xquat());
        let ob = self.layout.object.body;
        self.layout.arms.iter().map(|arm| {
            let eq = &self.model.eq_data()[arm.weld];
            bridge::weld_residual(&xpos[arm.ee_body], &xquat[arm.ee_body], &xpos[ob], &xquat[ob], eq)
        }).collect()
    }
}

/// Resolve the naming convention of `model` (see the module documentation).
fn resolve(model: &MjModel, file: &str) -> Result<Layout, SceneError> {
    let f = || file.to_owned();
    let body = MjtObjBase::mjOBJ_BODY;
    let nbody = model.nbody() as usize;
    let missing = |what: &'static str, name: String, ty: MjtObjBase, kind: &'static str, n: usize| {
        SceneError::Missing { file: f(), what, name, kind, available: all_names(model, ty, n) }
    };
    let invalid = |element: &'static str, name: &str, reason: String| SceneError::Invalid { file: f(), element, name: name.to_owned(), reason };

    // Arm count: a0_base, a1_base, ... contiguous.
    let mut n_arms = 0;
    while model.name_to_id(body, &format!("a{n_arms}_base")).is_some() {
        n_arms += 1;
    }
    if n_arms == 0 {
        return Err(SceneError::NoArms { file: f(), bodies: all_names(model, body, nbody) });
    }
    for b in 0..nbody {
        let k = model.id_to_name(body, b).and_then(|s| s.strip_prefix('a')?.strip_suffix("_base")?.parse::<usize>().ok());
        if k.is_some_and(|k| k >= n_arms) {
            return Err(missing("arm base body", format!("a{n_arms}_base"), body, "body", nbody));
        }
    }

    let obj = model.name_to_id(body, "object").ok_or_else(|| missing("object body", "object".into(), body, "body", nbody))?;
    let (object_joints, task) = resolve_object(model, obj, file)?;
    let ob_parent = model.body_parentid()[obj];
    if ob_parent != 0 {
        return Err(invalid("body", "object", "must be a child of the world body".into()));
    }

    let mut arms = Vec::with_capacity(n_arms);
    for k in 0..n_arms {
        arms.push(resolve_arm(model, k, obj, task.dim(), file)?);
    }
    let grasp_key = model.name_to_id(MjtObjBase::mjOBJ_KEY, "grasp")
        .ok_or_else(|| missing("keyframe", "grasp".into(), MjtObjBase::mjOBJ_KEY, "keyframe", model.nkey() as usize))?;
    Ok(Layout {
        arms,
        object: ObjectLayout { body: obj, joints: object_joints, mass: model.body_mass()[obj] },
        task,
        grasp_key,
        nq: model.nq() as usize,
        nv: model.nv() as usize,
        nu: model.nu() as usize,
        neq: model.neq() as usize,
        nbody,
    })
}

fn resolve_object(model: &MjModel, obj: usize, file: &str) -> Result<(ObjectJoints, TaskSpace), SceneError> {
    let joint = MjtObjBase::mjOBJ_JOINT;
    let adr = model.body_jntadr()[obj];
    let num = model.body_jntnum()[obj] as usize;
    let ids: Vec<usize> = if adr < 0 { vec![] } else { (adr as usize..adr as usize + num).collect() };
    let names = Names(ids.iter().map(|&j| obj_name(model, joint, j)).collect());
    let bad = |reason: &str| SceneError::Invalid {
        file: file.to_owned(), element: "body", name: "object".into(),
        reason: format!("{reason} (its joints: {names})"),
    };
    let ty = |j: usize| model.jnt_type()[j];
    if ids.len() == 1 && ty(ids[0]) == mjtJoint::mjJNT_FREE {
        let j = ids[0];
        return Ok((ObjectJoints::Free {
            joint: j,
            name: obj_name(model, joint, j),
            qpos_adr: model.jnt_qposadr()[j] as usize,
            dof_adr: model.jnt_dofadr()[j] as usize,
        }, TaskSpace::Spatial));
    }
    let expect = [
        ("object_x", mjtJoint::mjJNT_SLIDE, "slide", [1.0, 0.0, 0.0]),
        ("object_z", mjtJoint::mjJNT_SLIDE, "slide", [0.0, 0.0, 1.0]),
        ("object_ry", mjtJoint::mjJNT_HINGE, "hinge", [0.0, 1.0, 0.0]),
    ];
    if ids.len() != 3 {
        return Err(bad("needs one free joint, or slides `object_x`, `object_z` and hinge `object_ry`"));
    }
    let mut out = [0usize; 3];
    for (i, (name, t, kind, axis)) in expect.iter().enumerate() {
        let j = *ids.iter().find(|&&j| model.id_to_name(joint, j) == Some(*name)).ok_or_else(|| bad(&format!("planar object: no joint `{name}`")))?;
        let a = model.jnt_axis()[j];
        let axis_ok = (0..3).all(|c| (a[c] - axis[c]).abs() < 1e-9);
        if ty(j) != *t || !axis_ok || model.jnt_pos()[j].iter().any(|p| p.abs() > 1e-12) {
            return Err(bad(&format!("planar object: joint `{name}` must be a {kind} along {axis:?} at the body origin")));
        }
        out[i] = j;
    }
    if model.body_quat()[obj] != [1.0, 0.0, 0.0, 0.0] {
        return Err(bad("planar object: the body must not be rotated relative to the world"));
    }
    Ok((ObjectJoints::Planar {
        joints: out,
        qpos_adr: out.map(|j| model.jnt_qposadr()[j] as usize),
        dof_adr: out.map(|j| model.jnt_dofadr()[j] as usize),
    }, TaskSpace::Planar))
}

fn resolve_arm(model: &MjModel, k: usize, obj: usize, task_dim: usize, file: &str) -> Result<ArmLayout, SceneError> {
    let (body, joint, site, act, eq) = (MjtObjBase::mjOBJ_BODY, MjtObjBase::mjOBJ_JOINT, MjtObjBase::mjOBJ_SITE, MjtObjBase::mjOBJ_ACTUATOR, MjtObjBase::mjOBJ_EQUALITY);
    let missing = |what: &'static str, name: String, ty: MjtObjBase, kind: &'static str, n: i64| SceneError::Missing {
        file: file.to_owned(), what, name, kind, available: all_names(model, ty, n as usize),
    };
    let invalid = |element: &'static str, name: &str, reason: String| SceneError::Invalid { file: file.to_owned(), element, name: name.to_owned(), reason };
    let arm = format!("a{k}");
    let base = model.name_to_id(body, &format!("{arm}_base")).expect("counted");
    if model.body_jntnum()[base] != 0 || model.body_dofnum()[base] != 0 || model.body_weldid()[base] != 0 {
        return Err(invalid("body", &format!("{arm}_base"), "an arm base must be fixed to the world (no joints on it or its parents)".into()));
    }
    let mut links = Vec::new();
    while let Some(b) = model.name_to_id(body, &format!("{arm}_l{}", links.len() + 1)) {
        links.push(b);
    }
    if links.is_empty() {
        return Err(missing("arm link body", format!("{arm}_l1"), body, "body", model.nbody()));
    }
    let (mut joints, mut joint_names, mut qpos_adr, mut dof_adr, mut actuators, mut ranges) = (vec![], vec![], vec![], vec![], vec![], vec![]);
    for (i, &b) in links.iter().enumerate() {
        let lname = format!("{arm}_l{}", i + 1);
        let parent = if i == 0 { base } else { links[i - 1] };
        if model.body_parentid()[b] as usize != parent {
            return Err(invalid("body", &lname, format!("its parent must be `{}`", obj_name(model, body, parent))));
        }
        let jname = format!("{arm}_j{}", i + 1);
        let j = model.name_to_id(joint, &jname).ok_or_else(|| missing("arm joint", jname.clone(), joint, "joint", model.njnt()))?;
        let t = model.jnt_type()[j];
        if model.jnt_bodyid()[j] as usize != b || model.body_jntnum()[b] != 1 || !(t == mjtJoint::mjJNT_HINGE || t == mjtJoint::mjJNT_SLIDE) {
            return Err(invalid("joint", &jname, format!("must be the only joint of body `{lname}` and a hinge or slide")));
        }
        let mname = format!("{arm}_m{}", i + 1);
        let a = model.name_to_id(act, &mname).ok_or_else(|| missing("actuator", mname.clone(), act, "actuator", model.nu()))?;
        if model.actuator_trntype()[a] != mjtTrn::mjTRN_JOINT || model.actuator_trnid()[a][0] as usize != j {
            return Err(invalid("actuator", &mname, format!("must drive joint `{jname}` through a joint transmission")));
        }
        let r = model.jnt_range()[j];
        if model.jnt_limited()[j] && !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
            return Err(invalid("joint", &jname, format!("its range [{}, {}] must be finite with lower <= upper", r[0], r[1])));
        }
        ranges.push(model.jnt_limited()[j].then_some((r[0], r[1])));
        joints.push(j);
        joint_names.push(jname);
        qpos_adr.push(model.jnt_qposadr()[j] as usize);
        dof_adr.push(model.jnt_dofadr()[j] as usize);
        actuators.push(a);
    }
    if links.len() < task_dim {
        return Err(SceneError::Underactuated { file: file.to_owned(), arm, joints: links.len(), task_dim });
    }
    let ee_body = *links.last().expect("non-empty");
    let ee_name = obj_name(model, body, ee_body);
    let sname = format!("{arm}_ee");
    let ee_site = model.name_to_id(site, &sname).ok_or_else(|| missing("end-effector site", sname.clone(), site, "site", model.nsite()))?;
    if model.site_bodyid()[ee_site] as usize != ee_body {
        return Err(invalid("site", &sname, format!("must be on body `{ee_name}`")));
    }
    let wname = format!("{arm}_weld");
    let weld = model.name_to_id(eq, &wname).ok_or_else(|| missing("weld equality", wname.clone(), eq, "equality", model.neq()))?;
    let ok = model.eq_type()[weld] == mjtEq::mjEQ_WELD
        && model.eq_objtype()[weld] == MjtObjBase::mjOBJ_BODY
        && model.eq_obj1id()[weld] as usize == ee_body
        && model.eq_obj2id()[weld] as usize == obj;
    if !ok {
        return Err(invalid("equality", &wname, format!("must be a weld with body1 = `{ee_name}` and body2 = `object`")));
    }
    Ok(ArmLayout { name: arm, base_body: base, links, joints, joint_names, qpos_adr, dof_adr, ee_body, ee_site, actuators, weld, ranges })
}

/// MuJoCo's whole load error for the MJCF file `path`: mujoco-rs reads it into a 100-byte
/// buffer, which cuts tinyxml2's messages before the element and attribute they name
/// (`... Line number=4: XMLElement nam`); a second load with a 4 KB buffer gets all of it.
/// `None` when that load succeeds or says nothing.
fn full_load_error(path: &str) -> Option<String> {
    use mujoco_rs::mujoco_c::{mj_deleteModel, mj_loadXML};
    use std::ffi::{CStr, CString, c_char, c_int};
    let c_path = CString::new(path).ok()?;
    let mut buf = vec![0 as c_char; 4096];
    // SAFETY: `c_path` is NUL-terminated; `buf` is writable for the length MuJoCo is given and
    // zeroed, so it holds a NUL-terminated string afterwards; no VFS; a returned model is
    // deleted at once and not used.
    let model = unsafe { mj_loadXML(c_path.as_ptr(), std::ptr::null(), buf.as_mut_ptr(), buf.len() as c_int) };
    if !model.is_null() {
        unsafe { mj_deleteModel(model) };
        return None;
    }
    let last = buf.len() - 1;
    buf[last] = 0;
    // SAFETY: `buf` ends with a NUL (set above).
    let text = unsafe { CStr::from_ptr(buf.as_ptr()) }.to_string_lossy().trim().to_owned();
    (!text.is_empty()).then_some(text)
}
