//! `coload validate`: the native model (`src/robot/`, built by [`super::native`]) against
//! MuJoCo ([`super::oracle`]) at random, kinematically consistent states of a scene.
//!
//! **Sampled states.** Each of the `K` samples starts from keyframe `grasp` and draws, from a
//! seeded [`SplitMix64`] stream (sample `i` uses the stream's next draws, so a larger `K`
//! extends the set of a smaller one):
//! - the object pose: `O` moved by a vector uniform in a ball of radius
//!   [`MAX_POSITION_OFFSET`] (m) and the orientation turned by `exp([phi]) R_key`, `phi`
//!   uniform in a ball of radius [`MAX_ROTATION_OFFSET`] (rad), both in the world frame;
//! - the twist `[v_O; w]`, uniform in balls of radius [`MAX_LINEAR_VELOCITY`] (m/s) and
//!   [`MAX_ANGULAR_VELOCITY`] (rad/s), and the acceleration `[a_O; wdot]`, uniform in balls of
//!   radius [`MAX_LINEAR_ACCELERATION`] (m/s^2) and [`MAX_ANGULAR_ACCELERATION`] (rad/s^2).
//!
//! Planar scenes (m = 3) draw the same in the x-z plane (linear parts in a disk, the rotation
//! and angular rates about world y in an interval). The chain is then closed with the native
//! model ([`crate::robot::closed_chain::arm_motion`]): each arm's `q` by inverse kinematics
//! warm-started from the keyframe (tolerances [`IK_TOLERANCE`] m and rad), `qdot = J^+ V_k`,
//! `qddot = J^+ (A_k - Jdot qdot)`. The grasp each arm must hold is read from MuJoCo's weld
//! `a{k}_weld` (its `relpose` and anchor, `eq_data`), not from the native model, so the weld
//! residual of the sampled states (below) checks the native forward kinematics. A sample in
//! which any arm's inverse kinematics fails (or the arm is singular) is skipped and counted.
//!
//! **Compared quantities** (native vs MuJoCo at the same `qpos`, `qvel`, `qacc`; MuJoCo's
//! free-joint angular parts in the body frame via [`super::bridge`]); all world frame, at `O`:
//! - `jacobian`: `J_k` (m x n_k) of the end-effector point at `O` (`mj_jac`);
//! - `jdot_qdot`: `Jdot_k qdot_k` (m; m/s^2, rad/s^2; `mj_jacDot` times `qvel`);
//! - `bias`: `C_k = M_k qddot_k + c_k` (n_k; N m or N) with armature and damping
//!   (`mj_inverse`, equality constraints off);
//! - `object_wrench`: `w_obj = [m (a_c - g); I wdot + w x I w + c x f]` (m; N, N m);
//! - `mass_matrix`: `M_k(q)` with armature (n_k x n_k; CRBA vs `mj_fullM` on arm k's dof block).
//!
//! **Error norm.** For one quantity at one sample and arm the relative error is
//! `max_ij |native_ij - mujoco_ij| / max(max_ij |mujoco_ij|, 1)` (entrywise max-abs, i.e. the
//! infinity norm of the entries, relative to the largest MuJoCo entry but never divided by less
//! than 1, so near-zero quantities are compared absolutely). The reported error of a quantity
//! is the maximum over evaluated samples and arms. A non-finite native entry counts as an
//! infinite error.
//!
//! **Weld residual** (consistency of the sampled states): MuJoCo's own measure of each weld at
//! the sampled `qpos` ([`super::bridge::weld_residual`]: the distance (m) between the weld
//! points of `a{k}_l{n}` and `object`, and `|Im(q_obj^-1 q_link relpose)|`, the sine of half the
//! orientation error), maximum over samples and arms.
//!
//! [`ValidationReport::failures`] names every quantity (and `weld_residual`) above
//! [`THRESHOLD`].

use std::path::Path;

use nalgebra::{DMatrix, Matrix3, Vector3, Vector6};
use serde::Serialize;

use super::bridge::{self, TaskSpace};
use crate::report::summary::worse;
use super::native::{self, NativeBuildError, NativeScene};
use super::oracle::{Oracle, OracleError};
use super::scene::{ObjectJoints, Scene, SceneError};
use crate::robot::closed_chain::{ClosedChainOptions, arm_motion};
use crate::robot::ik::IkOptions;
use crate::robot::math::{Pose, matrix_to_quat, quat_to_matrix, so3_exp};
use crate::robot::{self as rb, RigidMotion, RobotError};

/// Largest acceptable error of every compared quantity (relative, see the module docs) and of
/// the weld residual (m and dimensionless).
pub const THRESHOLD: f64 = 1e-8;

/// Largest displacement of `O` from its keyframe position (m).
pub const MAX_POSITION_OFFSET: f64 = 0.03;
/// Largest rotation of the object from its keyframe orientation (rad).
pub const MAX_ROTATION_OFFSET: f64 = 0.1;
/// Largest speed of `O` (m/s).
pub const MAX_LINEAR_VELOCITY: f64 = 0.5;
/// Largest angular speed of the object (rad/s).
pub const MAX_ANGULAR_VELOCITY: f64 = 1.0;
/// Largest acceleration of `O` (m/s^2).
pub const MAX_LINEAR_ACCELERATION: f64 = 2.0;
/// Largest angular acceleration of the object (rad/s^2).
pub const MAX_ANGULAR_ACCELERATION: f64 = 5.0;
/// Position (m) and orientation (rad) tolerance of the closed-chain inverse kinematics.
pub const IK_TOLERANCE: f64 = 1e-12;

/// The compared quantities, in report order.
pub const QUANTITIES: [&str; 5] = ["jacobian", "jdot_qdot", "bias", "object_wrench", "mass_matrix"];

/// Settings of [`validate`].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, serde::Deserialize)]
#[serde(default)]
pub struct ValidateOptions {
    /// Number of random states `K` (>= 1).
    pub samples: usize,
    /// Seed of the random stream (the same seed gives the same states and report).
    pub seed: u64,
}

impl Default for ValidateOptions {
    fn default() -> Self {
        ValidateOptions { samples: 20, seed: 0 }
    }
}

/// Why a validation could not be carried out; every message names the scene file.
#[derive(Debug, thiserror::Error)]
pub enum ValidateError {
    /// The scene could not be loaded or resolved (missing file, malformed MJCF, convention).
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The native model could not be built from the scene.
    /// (The cause is in the message, not chained as `source`, so `{:#}` does not repeat it.)
    #[error("{file}: cannot build the native model: {error}")]
    Native { file: String, error: NativeBuildError },
    /// A native scene given to [`validate_with`] does not fit the MuJoCo scene.
    #[error("{file}: the native model does not match the scene: {reason}")]
    Mismatch { file: String, reason: String },
    /// MuJoCo refused a state or could not allocate data.
    #[error(transparent)]
    Oracle(#[from] OracleError),
    /// The native model refused a computation (other than a failed inverse kinematics).
    #[error("{file}: native model: {error}")]
    Robot { file: String, error: RobotError },
    /// `samples` is zero.
    #[error("{file}: the number of samples must be at least 1")]
    NoSamples { file: String },
    /// Every sampled state was skipped.
    #[error("{file}: all {samples} sampled states were skipped; the first: {first}")]
    AllSkipped { file: String, samples: usize, first: String },
}

/// The relative errors of the five quantities (see the module docs for the norm).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct QuantityErrors {
    /// `J_k` (m x n_k).
    pub jacobian: f64,
    /// `Jdot_k qdot_k` (m).
    pub jdot_qdot: f64,
    /// `C_k` (n_k).
    pub bias: f64,
    /// `w_obj` (m).
    pub object_wrench: f64,
    /// `M_k` (n_k x n_k).
    pub mass_matrix: f64,
}

impl QuantityErrors {
    /// `(name, error)` in [`QUANTITIES`] order.
    pub fn entries(&self) -> [(&'static str, f64); 5] {
        [
            ("jacobian", self.jacobian),
            ("jdot_qdot", self.jdot_qdot),
            ("bias", self.bias),
            ("object_wrench", self.object_wrench),
            ("mass_matrix", self.mass_matrix),
        ]
    }

    fn slot(&mut self, q: usize) -> &mut f64 {
        match q {
            0 => &mut self.jacobian,
            1 => &mut self.jdot_qdot,
            2 => &mut self.bias,
            3 => &mut self.object_wrench,
            _ => &mut self.mass_matrix,
        }
    }
}

/// One arm's relative errors of the four arm quantities.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct ArmErrors {
    /// `J_k` (m x n_k).
    pub jacobian: f64,
    /// `Jdot_k qdot_k` (m).
    pub jdot_qdot: f64,
    /// `C_k` (n_k).
    pub bias: f64,
    /// `M_k` (n_k x n_k).
    pub mass_matrix: f64,
}

impl ArmErrors {
    /// The slot of quantity `q` (index into [`QUANTITIES`]; the object wrench has none).
    fn slot(&mut self, q: usize) -> Option<&mut f64> {
        match q {
            0 => Some(&mut self.jacobian),
            1 => Some(&mut self.jdot_qdot),
            2 => Some(&mut self.bias),
            4 => Some(&mut self.mass_matrix),
            _ => None,
        }
    }
}

/// Where a quantity's largest error occurred.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct Worst {
    /// Index (0-based, among all `K` draws) of the sample; `None` when nothing was evaluated.
    pub sample: Option<usize>,
    /// The arm (`a{k}`); `None` for the object wrench.
    pub arm: Option<String>,
}

/// [`Worst`] for each quantity.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct WorstCases {
    pub jacobian: Worst,
    pub jdot_qdot: Worst,
    pub bias: Worst,
    pub object_wrench: Worst,
    pub mass_matrix: Worst,
}

impl WorstCases {
    fn slot(&mut self, q: usize) -> &mut Worst {
        match q {
            0 => &mut self.jacobian,
            1 => &mut self.jdot_qdot,
            2 => &mut self.bias,
            3 => &mut self.object_wrench,
            _ => &mut self.mass_matrix,
        }
    }
}

/// The largest weld residual, MuJoCo's measure (see the module docs).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct WeldResidual {
    /// Distance between the two weld points (m).
    pub position: f64,
    /// `|Im(q_obj^-1 q_link relpose)|`, the sine of half the orientation error (dimensionless).
    pub orientation: f64,
}

impl WeldResidual {
    fn absorb(&mut self, (p, r): (f64, f64)) {
        self.position = worse(self.position, p);
        self.orientation = worse(self.orientation, r);
    }
}

/// One arm's largest errors over the evaluated samples.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ArmReport {
    /// `a{k}`.
    pub name: String,
    /// Number of joints n_k.
    pub joints: usize,
    /// Its largest relative errors.
    pub max_rel_error: ArmErrors,
    /// Its weld's largest residual.
    pub weld_residual: WeldResidual,
}

/// The outcome of [`validate`]. Serialises (JSON) as
/// `{"model", "samples", "max_rel_error": {jacobian, jdot_qdot, bias, object_wrench,
/// mass_matrix}, "seed", "evaluated", "skipped", "skip_reasons", "threshold", "task_dim",
/// "weld_residual": {position, orientation}, "worst": {quantity: {sample, arm}}, "arms": [...]}`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ValidationReport {
    /// The scene file as given (or the generated scene's label).
    pub model: String,
    /// Number of sampled states `K` (evaluated + skipped).
    pub samples: usize,
    /// Largest relative error of each quantity over samples and arms.
    pub max_rel_error: QuantityErrors,
    /// The seed of the random stream.
    pub seed: u64,
    /// Samples evaluated.
    pub evaluated: usize,
    /// Samples skipped (inverse kinematics failed or an arm was singular).
    pub skipped: usize,
    /// One line per skipped sample: `sample i: <reason>`.
    pub skip_reasons: Vec<String>,
    /// [`THRESHOLD`].
    pub threshold: f64,
    /// Task dimension m (6 or 3).
    pub task_dim: usize,
    /// Largest weld residual of the sampled states (over samples and arms).
    pub weld_residual: WeldResidual,
    /// Where each quantity's largest error occurred.
    pub worst: WorstCases,
    /// Per-arm largest errors, in scene order.
    pub arms: Vec<ArmReport>,
}

impl ValidationReport {
    /// The quantities whose error exceeds [`THRESHOLD`] (or is NaN), in [`QUANTITIES`] order,
    /// followed by `"weld_residual"` when either weld residual does. Empty: the native model
    /// agrees with MuJoCo.
    pub fn failures(&self) -> Vec<&'static str> {
        let over = |x: f64| x.is_nan() || x > THRESHOLD;
        let mut out: Vec<&'static str> =
            self.max_rel_error.entries().into_iter().filter(|&(_, e)| over(e)).map(|(n, _)| n).collect();
        if over(self.weld_residual.position) || over(self.weld_residual.orientation) {
            out.push("weld_residual");
        }
        out
    }

    /// Whether [`ValidationReport::failures`] is empty.
    pub fn passed(&self) -> bool {
        self.failures().is_empty()
    }
}

/// SplitMix64 (Steele, Lea and Flood, "Fast splittable pseudorandom number generators",
/// OOPSLA 2014; the constants of Vigna's reference `splitmix64.c`): the 64-bit state advances
/// by the golden-ratio increment and is mixed by two multiply-xorshift rounds. Deterministic,
/// statistically adequate for sampling test states, not cryptographic.
#[derive(Debug, Clone)]
pub struct SplitMix64(u64);

impl SplitMix64 {
    /// A stream seeded with `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix64(seed)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` (the top 53 bits).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in the `dim`-dimensional ball of radius `radius` (rejection from the cube).
    pub fn in_ball(&mut self, dim: usize, radius: f64) -> Vec<f64> {
        loop {
            let v: Vec<f64> = (0..dim).map(|_| 2.0 * self.unit() - 1.0).collect();
            if v.iter().map(|x| x * x).sum::<f64>() <= 1.0 {
                return v.into_iter().map(|x| x * radius).collect();
            }
        }
    }
}

/// One sampled object state.
#[derive(Debug, Clone, PartialEq)]
pub struct ObjectSample {
    /// Pose, twist `[v_O; w]` and acceleration `[a_O; wdot]` of the object (world frame, SI).
    pub motion: RigidMotion,
    /// The object's MuJoCo `qpos` block (free: `[x, y, z, qw, qx, qy, qz]`; planar:
    /// `[object_x, object_z, object_ry]`).
    pub qpos: Vec<f64>,
    /// Its `qvel` block (free: `[v (world); w (body frame)]`; planar: `[vx, vz, wy]`).
    pub qvel: Vec<f64>,
    /// Its `qacc` block (as `qvel`).
    pub qacc: Vec<f64>,
}

fn v3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

fn six(lin: &Vector3<f64>, ang: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// The object states of [`validate`] for `scene` (see the module docs for the distribution):
/// `opts.samples` draws from the stream seeded with `opts.seed`.
///
/// # Errors
/// [`ValidateError::NoSamples`] for zero samples; [`ValidateError::Scene`] when MuJoCo cannot
/// allocate data for the keyframe.
pub fn sample_object_states(scene: &Scene, opts: &ValidateOptions) -> Result<Vec<ObjectSample>, ValidateError> {
    if opts.samples == 0 {
        return Err(ValidateError::NoSamples { file: scene.file.clone() });
    }
    let lay = scene.layout();
    let data = scene.grasp_data()?;
    let ob = lay.object.body;
    let p0 = Vector3::from(data.xpos()[ob]);
    let r0 = bridge::mat3_from_mj(&data.xmat()[ob]);
    let key_qpos = data.qpos().to_vec();
    let mut rng = SplitMix64::new(opts.seed);
    let mut out = Vec::with_capacity(opts.samples);
    for _ in 0..opts.samples {
        out.push(match &lay.object.joints {
            ObjectJoints::Free { .. } => {
                let dp = v3(&rng.in_ball(3, MAX_POSITION_OFFSET));
                let phi = v3(&rng.in_ball(3, MAX_ROTATION_OFFSET));
                let v = v3(&rng.in_ball(3, MAX_LINEAR_VELOCITY));
                let w = v3(&rng.in_ball(3, MAX_ANGULAR_VELOCITY));
                let a = v3(&rng.in_ball(3, MAX_LINEAR_ACCELERATION));
                let wd = v3(&rng.in_ball(3, MAX_ANGULAR_ACCELERATION));
                let rot = so3_exp(&phi) * r0;
                let pos = p0 + dp;
                // Evaluate natively the rotation of the very quaternion MuJoCo gets.
                let q = matrix_to_quat(&rot);
                let rot = quat_to_matrix(q);
                let (twist, accel) = (six(&v, &w), six(&a, &wd));
                ObjectSample {
                    motion: RigidMotion { pose: Pose::new(rot, pos), twist, accel },
                    qpos: vec![pos.x, pos.y, pos.z, q[0], q[1], q[2], q[3]],
                    qvel: bridge::twist_to_free_qvel(&twist, &rot).to_vec(),
                    qacc: bridge::twist_to_free_qvel(&accel, &rot).to_vec(),
                }
            }
            ObjectJoints::Planar { qpos_adr, .. } => {
                let d = rng.in_ball(2, MAX_POSITION_OFFSET);
                let dry = MAX_ROTATION_OFFSET * (2.0 * rng.unit() - 1.0);
                let v = rng.in_ball(2, MAX_LINEAR_VELOCITY);
                let wy = MAX_ANGULAR_VELOCITY * (2.0 * rng.unit() - 1.0);
                let a = rng.in_ball(2, MAX_LINEAR_ACCELERATION);
                let wdy = MAX_ANGULAR_ACCELERATION * (2.0 * rng.unit() - 1.0);
                // Slides along world x and z and a hinge about world y, all at O (checked by
                // the scene loader): O moves by (dx, 0, dz), the body turns about world y.
                let qpos: Vec<f64> = qpos_adr.iter().zip([d[0], d[1], dry]).map(|(&i, dq)| key_qpos[i] + dq).collect();
                let rot = so3_exp(&Vector3::new(0.0, dry, 0.0)) * r0;
                let pos = p0 + Vector3::new(d[0], 0.0, d[1]);
                ObjectSample {
                    motion: RigidMotion {
                        pose: Pose::new(rot, pos),
                        twist: Vector6::new(v[0], 0.0, v[1], 0.0, wy, 0.0),
                        accel: Vector6::new(a[0], 0.0, a[1], 0.0, wdy, 0.0),
                    },
                    qpos,
                    qvel: vec![v[0], v[1], wy],
                    qacc: vec![a[0], a[1], wdy],
                }
            }
        });
    }
    Ok(out)
}

/// Validate the scene file at `path`: load it ([`Scene::load`]), build its native model
/// ([`native::build_scene`]) and compare at `opts.samples` random states ([`validate_with`]).
///
/// # Errors
/// [`ValidateError`], naming the file: unreadable or malformed scene, a scene the native model
/// cannot represent, zero samples, every sample skipped. Never a panic or a MuJoCo abort.
pub fn validate(path: &Path, opts: &ValidateOptions) -> Result<ValidationReport, ValidateError> {
    let scene = Scene::load(path)?;
    let native = native::build_scene(scene.model())
        .map_err(|error| ValidateError::Native { file: scene.file.clone(), error })?;
    validate_with(&scene, &native, opts)
}

/// [`validate`] for a loaded scene and a native model of it that the caller may have altered
/// (e.g. to check that a model error is caught). `native` must have the scene's arms in order
/// with the same joint counts, and an object of the same task space.
///
/// # Errors
/// [`ValidateError::Mismatch`] when `native` does not fit `scene`; otherwise as [`validate`].
pub fn validate_with(scene: &Scene, native: &NativeScene, opts: &ValidateOptions) -> Result<ValidationReport, ValidateError> {
    let file = scene.file.clone();
    check_fit(scene, native)?;
    let samples = sample_object_states(scene, opts)?;
    let lay = scene.layout();
    let task = lay.task;
    let rtask = match task {
        TaskSpace::Spatial => rb::TaskSpace::Spatial,
        TaskSpace::Planar => rb::TaskSpace::Planar,
    };
    let cc = ClosedChainOptions {
        ik: IkOptions { task: rtask, position_tolerance: IK_TOLERANCE, orientation_tolerance: IK_TOLERANCE, ..IkOptions::default() },
        ..ClosedChainOptions::default()
    };
    let robot_err = |error: RobotError| ValidateError::Robot { file: file.clone(), error };
    let key_qpos = scene.grasp_qpos()?;
    let guesses: Vec<Vec<f64>> = lay.arms.iter().map(|a| a.qpos_adr.iter().map(|&i| key_qpos[i]).collect()).collect();
    let grasps: Vec<Pose> = lay.arms.iter().zip(&native.arms).map(|(a, arm)| weld_grasp(scene, a.weld).compose(arm.grasp())).collect();
    let mut states: Vec<rb::ArmState> = native.arms.iter().map(rb::Arm::state).collect();
    let mut oracle = Oracle::new(scene)?;
    let obj_qpos: Vec<usize> = match &lay.object.joints {
        ObjectJoints::Free { qpos_adr, .. } => (*qpos_adr..qpos_adr + 7).collect(),
        ObjectJoints::Planar { qpos_adr, .. } => qpos_adr.to_vec(),
    };
    let obj_dof = lay.object.dof_adr();

    let mut overall = QuantityErrors::default();
    let mut worst = WorstCases::default();
    let mut arms: Vec<ArmReport> = lay.arms.iter().map(|a| ArmReport {
        name: a.name.clone(),
        joints: a.n_joints(),
        max_rel_error: ArmErrors::default(),
        weld_residual: WeldResidual::default(),
    }).collect();
    let mut weld = WeldResidual::default();
    let mut skip_reasons = Vec::new();
    let mut evaluated = 0;
    let record = |overall: &mut QuantityErrors, worst: &mut WorstCases, q: usize, e: f64, sample: usize, arm: Option<&str>| {
        let slot = overall.slot(q);
        let w = worst.slot(q);
        if w.sample.is_none() || e > *slot {
            *slot = e;
            *w = Worst { sample: Some(sample), arm: arm.map(str::to_owned) };
        }
    };

    'samples: for (i, s) in samples.iter().enumerate() {
        // Close the chain with the native model.
        let mut motions = Vec::with_capacity(native.arms.len());
        for (k, arm) in native.arms.iter().enumerate() {
            match arm_motion(arm, &mut states[k], &s.motion, &grasps[k], &guesses[k], &cc) {
                Ok(m) => motions.push(m),
                Err(e @ (RobotError::IkNotConverged { .. } | RobotError::Singular { .. })) => {
                    skip_reasons.push(format!("sample {i}: {e}"));
                    continue 'samples;
                }
                Err(e) => return Err(robot_err(e)),
            }
        }
        // The same state in MuJoCo's coordinates.
        let (mut qpos, mut qvel, mut qacc) = (key_qpos.clone(), vec![0.0; lay.nv], vec![0.0; lay.nv]);
        for (&a, &x) in obj_qpos.iter().zip(&s.qpos) {
            qpos[a] = x;
        }
        for (j, &d) in obj_dof.iter().enumerate() {
            qvel[d] = s.qvel[j];
            qacc[d] = s.qacc[j];
        }
        for (a, m) in lay.arms.iter().zip(&motions) {
            for j in 0..a.n_joints() {
                qpos[a.qpos_adr[j]] = m.q[j];
                qvel[a.dof_adr[j]] = m.qd[j];
                qacc[a.dof_adr[j]] = m.qdd[j];
            }
        }
        let snap = oracle.evaluate(&qpos, &qvel, &qacc)?;
        let mass = oracle.mass_matrix();
        let residuals = scene.weld_residuals(oracle.data());
        let o = Vector3::from(snap.o);
        for (k, ((arm, a), m)) in native.arms.iter().zip(&lay.arms).zip(&motions).enumerate() {
            let st = &mut states[k];
            let end = arm.end_link();
            // arm_motion left st at (q, qd).
            let jac = arm.point_jacobian_task(st, end, &o, rtask).map_err(robot_err)?;
            let jdqd = task.select(&arm.point_jdot_qdot(st, end, &o).map_err(robot_err)?);
            let mut tau = vec![0.0; arm.dof()];
            arm.inverse_dynamics(st, &m.qd, &m.qdd, &mut tau).map_err(robot_err)?;
            let mut mk = DMatrix::zeros(arm.dof(), arm.dof());
            arm.mass_matrix(st, &mut mk).map_err(robot_err)?;
            let mj_mass = DMatrix::from_fn(a.n_joints(), a.n_joints(), |r, c| mass[(a.dof_adr[r], a.dof_adr[c])]);
            let t = &snap.arms[k];
            let errs = [
                (0, rel_err(jac.as_slice(), t.jacobian.as_slice())),
                (1, rel_err(jdqd.as_slice(), t.jdot_qdot.as_slice())),
                (2, rel_err(&tau, t.bias.as_slice())),
                (4, rel_err(mk.as_slice(), mj_mass.as_slice())),
            ];
            for (q, e) in errs {
                record(&mut overall, &mut worst, q, e, i, Some(&a.name));
                if let Some(slot) = arms[k].max_rel_error.slot(q) {
                    *slot = worse(*slot, e);
                }
            }
            arms[k].weld_residual.absorb(residuals[k]);
            weld.absorb(residuals[k]);
        }
        let w = task.select(&native.object.wrench(&s.motion, &native.gravity).map_err(robot_err)?);
        record(&mut overall, &mut worst, 3, rel_err(w.as_slice(), snap.object_wrench.as_slice()), i, None);
        evaluated += 1;
    }
    if evaluated == 0 {
        let first = skip_reasons.first().cloned().unwrap_or_default();
        return Err(ValidateError::AllSkipped { file, samples: samples.len(), first });
    }
    Ok(ValidationReport {
        model: file,
        samples: samples.len(),
        max_rel_error: overall,
        seed: opts.seed,
        evaluated,
        skipped: samples.len() - evaluated,
        skip_reasons,
        threshold: THRESHOLD,
        task_dim: task.dim(),
        weld_residual: weld,
        worst,
        arms,
    })
}

/// `max |n - m| / max(max |m|, 1)` over the entries (equal lengths); NaN becomes infinity.
/// The error norm of `validate` and of `coload run`'s model agreement.
pub fn rel_err(native: &[f64], mujoco: &[f64]) -> f64 {
    if native.len() != mujoco.len() {
        return f64::INFINITY;
    }
    let diff = native.iter().zip(mujoco).map(|(a, b)| (a - b).abs()).fold(0.0, worse);
    let scale = mujoco.iter().map(|x| x.abs()).fold(1.0, worse);
    let e = diff / scale;
    if e.is_nan() { f64::INFINITY } else { e }
}

/// The pose of weld `weld`'s body1 (the arm's last link) in the object's frame when the weld
/// is satisfied, from MuJoCo's `eq_data = [anchor, relpos, relquat, ..]` (body semantic):
/// `q_link relquat = q_obj` and `x_link + R_link relpos = x_obj + R_obj anchor` give
/// `R = R_rel^T`, `p = anchor - R_rel^T relpos`.
fn weld_grasp(scene: &Scene, weld: usize) -> Pose {
    let eq = &scene.model().eq_data()[weld];
    let r_rel: Matrix3<f64> = bridge::quat_from_mj(&[eq[6], eq[7], eq[8], eq[9]]).to_rotation_matrix().into_inner();
    let rt = r_rel.transpose();
    Pose::new(rt, v3(&eq[0..3]) - rt * v3(&eq[3..6]))
}

/// `native` has the scene's arms (same count and joint counts, and MuJoCo dofs when recorded)
/// and an object of the scene's task space.
fn check_fit(scene: &Scene, native: &NativeScene) -> Result<(), ValidateError> {
    let lay = scene.layout();
    let bad = |reason: String| Err(ValidateError::Mismatch { file: scene.file.clone(), reason });
    if native.arms.len() != lay.arms.len() {
        return bad(format!("{} native arms, the scene has {}", native.arms.len(), lay.arms.len()));
    }
    for (arm, a) in native.arms.iter().zip(&lay.arms) {
        if arm.dof() != a.n_joints() {
            return bad(format!("native arm `{}` has {} joints, scene arm `{}` has {}", arm.name(), arm.dof(), a.name, a.n_joints()));
        }
        if !arm.mujoco_dofs().is_empty() && arm.mujoco_dofs() != a.dof_adr.as_slice() {
            return bad(format!("native arm `{}` drives dofs {:?}, scene arm `{}` has {:?}", arm.name(), arm.mujoco_dofs(), a.name, a.dof_adr));
        }
    }
    let same = matches!(
        (native.object.task_space(), lay.task),
        (rb::TaskSpace::Spatial, TaskSpace::Spatial) | (rb::TaskSpace::Planar, TaskSpace::Planar)
    );
    if !same {
        return bad(format!("the native object moves in {:?}, the scene's task space is {:?}", native.object.task_space(), lay.task));
    }
    if !native.gravity.iter().all(|g| g.is_finite()) {
        return bad("native gravity is not finite".into());
    }
    Ok(())
}

fn fmt_err(e: f64) -> String {
    format!("{e:.3e}")
}

/// A plain-text table of `report`: one row per quantity (error, where, ok/FAIL), the weld
/// residual, one row per arm, and the verdict against [`THRESHOLD`].
pub fn render_table(report: &ValidationReport) -> String {
    use std::fmt::Write as _;
    let mut s = String::new();
    let _ = writeln!(s, "model: {} (m = {}, {} arms)", report.model, report.task_dim, report.arms.len());
    let _ = writeln!(
        s,
        "samples: {} (seed {}): {} evaluated, {} skipped",
        report.samples, report.seed, report.evaluated, report.skipped
    );
    for r in &report.skip_reasons {
        let _ = writeln!(s, "  skipped {r}");
    }
    let _ = writeln!(s);
    let _ = writeln!(s, "{:<15} {:>13}  {:<19} status", "quantity", "max rel error", "worst (sample, arm)");
    let worst = [&report.worst.jacobian, &report.worst.jdot_qdot, &report.worst.bias, &report.worst.object_wrench, &report.worst.mass_matrix];
    let status = |e: f64| if e.is_nan() || e > THRESHOLD { "FAIL" } else { "ok" };
    for ((name, e), w) in report.max_rel_error.entries().into_iter().zip(worst) {
        let at = match (&w.sample, &w.arm) {
            (Some(i), Some(a)) => format!("{i}, {a}"),
            (Some(i), None) => format!("{i}, object"),
            _ => "-".into(),
        };
        let _ = writeln!(s, "{name:<15} {:>13}  {at:<19} {}", fmt_err(e), status(e));
    }
    let wr = &report.weld_residual;
    let _ = writeln!(
        s,
        "{:<15} {:>13}  {:<19} {}",
        "weld_residual",
        format!("{:.3e} m", wr.position),
        format!("rot {:.3e}", wr.orientation),
        status(wr.position.max(wr.orientation))
    );
    let _ = writeln!(s);
    let _ = writeln!(
        s,
        "{:<6} {:>6} {:>10} {:>10} {:>10} {:>11} {:>12} {:>10}",
        "arm", "joints", "jacobian", "jdot_qdot", "bias", "mass_matrix", "weld pos (m)", "weld rot"
    );
    for a in &report.arms {
        let e = &a.max_rel_error;
        let _ = writeln!(
            s,
            "{:<6} {:>6} {:>10} {:>10} {:>10} {:>11} {:>12} {:>10}",
            a.name,
            a.joints,
            fmt_err(e.jacobian),
            fmt_err(e.jdot_qdot),
            fmt_err(e.bias),
            fmt_err(e.mass_matrix),
            fmt_err(a.weld_residual.position),
            fmt_err(a.weld_residual.orientation)
        );
    }
    let _ = writeln!(s);
    let failures = report.failures();
    if failures.is_empty() {
        let _ = writeln!(s, "PASS: every quantity within {THRESHOLD:.0e}");
    } else {
        let _ = writeln!(s, "FAIL (above {THRESHOLD:.0e}): {}", failures.join(", "));
    }
    s
}
