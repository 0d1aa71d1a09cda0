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

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;

use super::bridge::{self, TaskSpace};

pub mod body_order;
mod keyframe;
mod limits;
mod options;
mod resolve;
pub(crate) mod size;
pub use body_order::BodyOrderWarning;
pub use keyframe::{WELD_TOLERANCE_M, WELD_TOLERANCE_ROT, condition_number};
pub use size::{MAX_BODIES, compiled_sha256};
use resolve::resolve;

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
        let text = std::fs::read_to_string(&path).map_err(|e| unreadable(e.to_string()))?;
        // MJCF is XML: its first character is `<` (a declaration, a comment or the element).
        // Anything else (most often an experiment file given where a scene goes) is said so
        // rather than as tinyxml2's parse error on line 1.
        let start = text.trim_start_matches('\u{feff}').trim_start();
        if !start.is_empty() && !start.starts_with('<') {
            let first: String = start.lines().next().unwrap_or_default().chars().take(40).collect();
            return Err(unreadable(format!(
                "it is not MJCF (XML): it starts with `{first}`; a scene is an MJCF file such as models/tri_arm.xml (an experiment file, YAML, is run with `coload run`)"
            )));
        }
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
