//! The MuJoCo oracle: the terms of the load-distribution problem (THEORY.md (21)-(22)) at one
//! state, computed by MuJoCo itself, in our conventions (world frame at `O`, twists
//! `[linear; angular]`, wrenches `[force; moment]`, SI; planar scenes keep rows `[x, z, ry]`).
//!
//! - `J_k` (m x n_k): `mj_jac` at `O` on arm k's end-effector body, `[jacp; jacr]` restricted
//!   to the arm's dof columns.
//! - `C_k` (n_k, N m or N): `mj_inverse` with equality constraints (and contacts, joint limits,
//!   friction loss) disabled: `M qdd + c` including armature and passive (damping, spring) forces,
//!   so that `tau_k = C_k + J_k^T F_k`.
//! - `w_obj` (m): the object's block of the same `mj_inverse`, i.e. its Newton-Euler force
//!   `[m (a_O - g); I wdot + w x I w]`, converted from the free-joint convention (angular part in
//!   the body frame) to the world frame; planar: the three joint forces `[fx, fz, my]`.
//! - `Jdot_k qdot_k` (m): `mj_jacDot` at `O` on the end-effector body times the arm's `qvel`.
//! - [`weld_wrenches`]: the wrench `F_k` each weld actually transmits to the object in a running
//!   simulation, from its `efc_force` rows (`sum_k F_k = w_obj`).

use mujoco_rs::mujoco_c::{mj_jac, mj_jacDot, mj_mulM, mjtDisableBit, mjtEnableBit, mjtJoint};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
use nalgebra::{DMatrix, DVector};

use super::bridge;
use super::scene::{obj_name, Layout, ObjectJoints, Scene};

mod chain;
mod welds;

use chain::chain_motion;
pub use chain::chain_jacobian;
pub use welds::weld_wrenches;

/// Errors of the oracle; `file` is the scene's file, and the joint or weld is named.
#[derive(Debug, thiserror::Error)]
pub enum OracleError {
    #[error("{file}: {what} has {got} entries, the model needs {expected}")]
    Length { file: String, what: &'static str, expected: usize, got: usize },
    #[error("{file}: {what}[{index}] (joint `{joint}`) is not finite")]
    NonFinite { file: String, what: &'static str, index: usize, joint: String },
    #[error("{file}: the quaternion of free joint `{joint}` has norm {norm:e}; it must be a rotation")]
    BadQuaternion { file: String, joint: String, norm: f64 },
    #[error("{file}: the data does not belong to this scene's model: {reason}")]
    ModelMismatch { file: String, reason: String },
    #[error("{file}: weld `{weld}` has no constraint rows: run mj_forward or mj_step on the data first")]
    NoWeldRows { file: String, weld: String },
    #[error("{file}: weld `{weld}` has {rows} constraint rows, expected 6 consecutive ones")]
    WeldRows { file: String, weld: String, rows: usize },
    #[error("{file}: MuJoCo could not allocate data: {reason}")]
    Allocation { file: String, reason: String },
}

/// One arm's terms at the evaluated state.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmTerms {
    /// `a{k}`.
    pub name: String,
    /// `J_k` (m x n_k): joint velocities to the twist of the end-effector point at `O`.
    pub jacobian: DMatrix<f64>,
    /// `C_k = M_k qdd_k + h_k` (n_k; N m for hinges, N for slides).
    pub bias: DVector<f64>,
    /// `Jdot_k qdot_k` (m; m/s^2 and rad/s^2).
    pub jdot_qdot: DVector<f64>,
}

/// All terms at one state.
#[derive(Debug, Clone, PartialEq)]
pub struct Snapshot {
    /// Per arm, in scene order.
    pub arms: Vec<ArmTerms>,
    /// `w_obj` (m): what the arms must apply together at `O` (N, N m).
    pub object_wrench: DVector<f64>,
    /// The object's twist at `O` (m; m/s, rad/s), world frame.
    pub object_twist: DVector<f64>,
    /// The object's acceleration `[a_O; wdot]` at `O` (m; m/s^2, rad/s^2), world frame.
    pub object_accel: DVector<f64>,
    /// World position of `O` (m).
    pub o: [f64; 3],
}

/// The terms of [`Oracle::evaluate_terms`]: what a recorded tick compares the controller's
/// model with. Buffers sized on first use and reused.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct OracleTerms {
    /// Per arm, in scene order: `J_k` (m x n_k), as [`ArmTerms::jacobian`].
    pub jacobians: Vec<DMatrix<f64>>,
    /// Per arm: `C_k` (n_k; N m or N), as [`ArmTerms::bias`].
    pub biases: Vec<DVector<f64>>,
    /// `w_obj` (m; N, N m), as [`Snapshot::object_wrench`].
    pub object_wrench: DVector<f64>,
}

/// Evaluates [`Snapshot`]s on its own copy of the scene's model, with equality constraints,
/// contacts, joint limits and friction loss disabled (and discrete-time inverse dynamics off).
#[derive(Debug)]
pub struct Oracle {
    file: String,
    layout: Layout,
    data: MjData<Box<MjModel>>,
    /// `mj_jac` and `mj_jacDot` outputs (`jacp`, `jacr`, `jdotp`, `jdotr`; 3 x nv each), reused
    /// for every arm: allocating them per arm made an evaluation O(N nv), i.e. O(N^2).
    jac: [Vec<f64>; 4],
    /// The buffers of [`Oracle::evaluate_terms`] and [`Oracle::step_terms`].
    terms: OracleTerms,
    /// [`Oracle::step_terms`]: `M qacc` and `qfrc_inverse` (nv each).
    ma: Vec<f64>,
    qfrc: Vec<f64>,
    /// [`Oracle::step_dynamics_terms`]'s `C_k` and `w_obj` (its Jacobians stay empty).
    dynamics: OracleTerms,
    /// [`Oracle::step_motion_terms`]: each arm's `Jdot_k` columns (m x n_k).
    jdot_cols: Vec<DMatrix<f64>>,
}

impl Oracle {
    /// An oracle for `scene`.
    ///
    /// # Errors
    /// [`OracleError::Allocation`] when MuJoCo cannot allocate the data.
    pub fn new(scene: &Scene) -> Result<Oracle, OracleError> {
        let mut model = Box::new(scene.model().clone());
        let opt = model.opt_mut();
        opt.disableflags |= mjtDisableBit::mjDSBL_EQUALITY as i32
            | mjtDisableBit::mjDSBL_CONTACT as i32
            | mjtDisableBit::mjDSBL_LIMIT as i32
            | mjtDisableBit::mjDSBL_FRICTIONLOSS as i32;
        opt.enableflags &= !(mjtEnableBit::mjENBL_INVDISCRETE as i32);
        let file = scene.file.clone();
        let data = MjData::try_new(model).map_err(|e| OracleError::Allocation { file: file.clone(), reason: e.to_string() })?;
        let nv = scene.layout().nv;
        Ok(Oracle {
            file,
            layout: scene.layout().clone(),
            data,
            jac: std::array::from_fn(|_| vec![0.0; 3 * nv]),
            terms: OracleTerms::default(),
            ma: vec![0.0; nv],
            qfrc: vec![0.0; nv],
            dynamics: OracleTerms::default(),
            jdot_cols: scene.layout().arms.iter().map(|a| DMatrix::zeros(scene.layout().task.dim(), a.dof_adr.len())).collect(),
        })
    }

    /// The scene layout this oracle evaluates.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The terms at the state `(qpos, qvel, qacc)` (MuJoCo's generalised coordinates: nq, nv, nv;
    /// the free joint's angular parts in the object's body frame).
    ///
    /// # Errors
    /// [`OracleError`] for a wrong length, a non-finite entry or a zero free-joint quaternion,
    /// naming the joint; MuJoCo never sees invalid input.
    pub fn evaluate(&mut self, qpos: &[f64], qvel: &[f64], qacc: &[f64]) -> Result<Snapshot, OracleError> {
        self.inverse_at(qpos, qvel, qacc)?;
        let (model, data, lay) = (self.data.model(), &self.data, &self.layout);
        let nv = lay.nv;
        let task = lay.task;
        let ob = lay.object.body;
        let o = data.xpos()[ob];
        let mut arms = Vec::with_capacity(lay.arms.len());
        let [jp, jr, dp, dr] = &mut self.jac;
        for arm in &lay.arms {
            // SAFETY: model and data belong together; the buffers are 3 x nv; the body id is in
            // range; mj_inverse has computed cdof, cvel and cdof_dot (mj_comVel) for this state.
            unsafe {
                mj_jac(model.ffi(), data.ffi(), jp.as_mut_ptr(), jr.as_mut_ptr(), &o, arm.ee_body as i32);
                mj_jacDot(model.ffi(), data.ffi(), dp.as_mut_ptr(), dr.as_mut_ptr(), &o, arm.ee_body as i32);
            }
            let jacobian = bridge::task_jacobian(jp, jr, nv, &arm.dof_adr, task);
            let jdot = bridge::task_jacobian(dp, dr, nv, &arm.dof_adr, task);
            let qd = DVector::from_iterator(arm.dof_adr.len(), arm.dof_adr.iter().map(|&d| data.qvel()[d]));
            let bias = DVector::from_iterator(arm.dof_adr.len(), arm.dof_adr.iter().map(|&d| data.qfrc_inverse()[d]));
            arms.push(ArmTerms { name: arm.name.clone(), jacobian, bias, jdot_qdot: jdot * qd });
        }
        let [object_wrench, object_twist, object_accel] = [data.qfrc_inverse(), data.qvel(), data.qacc()].map(|v| self.object_block(v));
        Ok(Snapshot { arms, object_wrench, object_twist, object_accel, o })
    }

    /// The terms a recorded tick measures (`run::measure`) at the state `(qpos, qvel, qacc)`,
    /// in buffers the oracle keeps and reuses: every arm's `J_k` and `C_k` and `w_obj`, the same numbers
    /// as [`Oracle::evaluate`]'s, without `Jdot_k qdot_k` (no `mj_jacDot`), and with `J_k` from
    /// the arm's own dof chain ([`chain_jacobian`]: `mj_jac`'s formula on the same `cdof` and
    /// `subtree_com`, O(n_k) per arm where `mj_jac` clears its 3 x nv outputs, O(nv) per arm and
    /// O(N nv) per tick).
    ///
    /// # Errors
    /// As [`Oracle::evaluate`].
    pub fn evaluate_terms(&mut self, qpos: &[f64], qvel: &[f64], qacc: &[f64]) -> Result<&OracleTerms, OracleError> {
        self.inverse_at(qpos, qvel, qacc)?;
        let data = &self.data;
        fill_terms(&self.layout, data.model(), data, data.qfrc_inverse(), true, &mut self.terms);
        Ok(&self.terms)
    }

    /// [`Oracle::evaluate_terms`] read from a running simulation's own `data` (of this scene's
    /// model, equality on) between `mj_step1` and `mj_step2`, where its position and velocity
    /// stages (`cdof`, `subtree_com`, `qM`, `qfrc_bias`, `qfrc_passive`) are those of its `qpos`
    /// and `qvel`: `mj_inverse`'s acceleration stage with no constraint row (engine_inverse.c:
    /// `qfrc_bias + (M qacc - qfrc_passive - 0)`), on the quantities the simulation computed,
    /// instead of the position and velocity passes on the oracle's own data. The same numbers
    /// as [`Oracle::evaluate_terms`] at `(qpos, qvel, qacc)`, bit for bit
    /// (tests/sim/oracle_terms.rs), for a recorded tick at a fraction of the cost; `data` is
    /// only read.
    ///
    /// # Errors
    /// [`OracleError::ModelMismatch`] for data of another model; [`OracleError::Length`] or
    /// [`OracleError::NonFinite`] for a bad `qacc` (MuJoCo never sees it).
    pub fn step_terms<M: ModelType>(&mut self, data: &MjData<M>, qacc: &[f64]) -> Result<&OracleTerms, OracleError> {
        self.step_qfrc(data, qacc)?;
        fill_terms(&self.layout, data.model(), data, &self.qfrc, true, &mut self.terms);
        Ok(&self.terms)
    }

    /// The `C_k` (per arm, n_k) and `w_obj` (m) of [`Oracle::step_terms`], bit for bit, without
    /// the Jacobians (the controller of `control.model: mujoco` has them from
    /// [`Oracle::step_motion_terms`]); in a buffer of their own, so that [`Oracle::terms`] keeps
    /// the last recorded tick's.
    ///
    /// # Errors
    /// As [`Oracle::step_terms`].
    pub fn step_dynamics_terms<M: ModelType>(&mut self, data: &MjData<M>, qacc: &[f64]) -> Result<(&[DVector<f64>], &DVector<f64>), OracleError> {
        self.step_qfrc(data, qacc)?;
        fill_terms(&self.layout, data.model(), data, &self.qfrc, false, &mut self.dynamics);
        Ok((&self.dynamics.biases, &self.dynamics.object_wrench))
    }

    /// `qfrc = qfrc_bias + (M qacc - qfrc_passive - 0)` into `self.qfrc` (see [`Oracle::step_terms`]).
    fn step_qfrc<M: ModelType>(&mut self, data: &MjData<M>, qacc: &[f64]) -> Result<(), OracleError> {
        let model = data.model();
        self.check_sizes(model)?;
        let nv = self.layout.nv;
        if qacc.len() != nv {
            return Err(OracleError::Length { file: self.file.clone(), what: "qacc", expected: nv, got: qacc.len() });
        }
        if let Some(index) = qacc.iter().position(|x| !x.is_finite()) {
            let j = model.dof_jntid()[index] as usize;
            return Err(OracleError::NonFinite { file: self.file.clone(), what: "qacc", index, joint: obj_name(model, MjtObjBase::mjOBJ_JOINT, j) });
        }
        // SAFETY: model and data belong together (sizes checked); `ma` and `qacc` hold nv
        // entries; mj_mulM reads `qM` (built by mj_step1's position stage).
        unsafe { mj_mulM(model.ffi(), data.ffi(), self.ma.as_mut_ptr(), qacc.as_ptr()) };
        let (bias, passive) = (data.qfrc_bias(), data.qfrc_passive());
        for i in 0..nv {
            // mj_inverseSkip's sum: the bias (mj_rne without acceleration, as mj_fwdVelocity's
            // qfrc_bias) plus M qacc - qfrc_passive - qfrc_constraint, the last 0 (no rows).
            self.qfrc[i] = bias[i] + (self.ma[i] - passive[i] - 0.0);
        }
        Ok(())
    }

    /// Arm `k`'s `J_k` (m x n_k, into `jacobian`) and `Jdot_k qdot_k` (m, into `jdot_qdot`) read
    /// from a running simulation's own `data` after `mj_step1` (its `cdof`, `cdof_dot`, `cvel`
    /// and `subtree_com` at its `qpos` and `qvel`): `chain_motion` ([`chain_jacobian`], and
    /// `mj_jacDot` times `qvel`, in one walk up the chain) at `O` on the arm's end-effector
    /// body: [`Oracle::evaluate`]'s `jacobian` and `jdot_qdot` at that state bit for bit
    /// (tests/sim/oracle_terms.rs, five scenes), without the oracle's own position and velocity
    /// passes nor `mj_jacDot`'s two cleared 3 x nv outputs (`control.model: mujoco`).
    ///
    /// # Errors
    /// [`OracleError::ModelMismatch`] for data of another model.
    ///
    /// # Panics
    /// When `k` is not an arm of the scene, `jacobian` is not m x n_k or `jdot_qdot` not m long.
    pub fn step_motion_terms<M: ModelType>(&mut self, data: &MjData<M>, k: usize, jacobian: &mut DMatrix<f64>, jdot_qdot: &mut [f64]) -> Result<(), OracleError> {
        let (lay, model) = (&self.layout, data.model());
        self.check_sizes(model)?;
        let arm = &lay.arms[k];
        assert_eq!(jdot_qdot.len(), lay.task.dim(), "step_motion_terms: jdot_qdot must have m entries");
        let o = data.xpos()[lay.object.body];
        chain_motion(model, data, arm.ee_body, &o, &arm.dof_adr, lay.task, jacobian, &mut self.jdot_cols[k], jdot_qdot);
        Ok(())
    }

    /// The terms of the last [`Oracle::evaluate_terms`] or [`Oracle::step_terms`].
    pub fn terms(&self) -> &OracleTerms {
        &self.terms
    }

    /// [`OracleError::ModelMismatch`] unless `model` (of a simulation's data) has this scene's
    /// `nq`, `nv` and `nbody`.
    fn check_sizes(&self, model: &MjModel) -> Result<(), OracleError> {
        let lay = &self.layout;
        let sizes = [(model.nq() as usize, lay.nq), (model.nv() as usize, lay.nv), (model.nbody() as usize, lay.nbody)];
        if sizes.iter().any(|(a, b)| a != b) {
            return Err(OracleError::ModelMismatch { file: self.file.clone(), reason: format!("(nq, nv, nbody) differ: {sizes:?}") });
        }
        Ok(())
    }

    /// Validate the state, set it and run `mj_inverse`.
    fn inverse_at(&mut self, qpos: &[f64], qvel: &[f64], qacc: &[f64]) -> Result<(), OracleError> {
        self.validate(qpos, qvel, qacc)?;
        self.data.qpos_mut().copy_from_slice(qpos);
        self.data.qvel_mut().copy_from_slice(qvel);
        self.data.qacc_mut().copy_from_slice(qacc);
        self.data.inverse();
        Ok(())
    }

    /// The object's block (m) of the generalised vector `v` (nv; `qfrc_inverse`, `qvel` or
    /// `qacc`) in our conventions at the evaluated state ([`object_block`]).
    fn object_block(&self, v: &[f64]) -> DVector<f64> {
        object_block(&self.layout, &self.data.xmat()[self.layout.object.body], v)
    }

    /// The oracle's MuJoCo data at the last [`Oracle::evaluate`] (equality, contacts, limits and
    /// friction loss disabled in its model): positions (`xpos`, `xquat`, ...), velocities and
    /// the inverse-dynamics results of that state. Before the first evaluation it is MuJoCo's
    /// fresh data (`qpos0`, nothing computed).
    pub fn data(&self) -> &MjData<Box<MjModel>> {
        &self.data
    }

    /// MuJoCo's joint-space mass matrix `M(q)` (nv x nv, dense, symmetric; kg m^2 / kg m / kg by
    /// dof kind), armature included, at the `qpos` of the last [`Oracle::evaluate`]: `mj_fullM`
    /// of the inertia that `mj_inverse` built (`mj_invPosition` runs `mj_crb` / `mj_makeM`).
    /// Before the first evaluation it is all zeros.
    pub fn mass_matrix(&self) -> DMatrix<f64> {
        let nv = self.layout.nv;
        let mut full = vec![0.0; nv * nv];
        self.data.full_m(&mut full).expect("buffer is nv x nv");
        DMatrix::from_row_slice(nv, nv, &full)
    }

    /// [`Oracle::evaluate`] at the state of a simulation's data (its `qpos`, `qvel`, `qacc`).
    ///
    /// # Errors
    /// See [`Oracle::evaluate`].
    pub fn evaluate_data<M: ModelType>(&mut self, data: &MjData<M>) -> Result<Snapshot, OracleError> {
        let (qpos, qvel, qacc) = (data.qpos().to_vec(), data.qvel().to_vec(), data.qacc().to_vec());
        self.evaluate(&qpos, &qvel, &qacc)
    }

    fn validate(&self, qpos: &[f64], qvel: &[f64], qacc: &[f64]) -> Result<(), OracleError> {
        let model = self.data.model();
        let lay = &self.layout;
        for (what, v, n) in [("qpos", qpos, lay.nq), ("qvel", qvel, lay.nv), ("qacc", qacc, lay.nv)] {
            if v.len() != n {
                return Err(OracleError::Length { file: self.file.clone(), what, expected: n, got: v.len() });
            }
            if let Some(index) = v.iter().position(|x| !x.is_finite()) {
                let j = if what == "qpos" { qpos_joint(model, index) } else { model.dof_jntid()[index] as usize };
                return Err(OracleError::NonFinite { file: self.file.clone(), what, index, joint: obj_name(model, MjtObjBase::mjOBJ_JOINT, j) });
            }
        }
        for j in 0..model.njnt() as usize {
            let t = model.jnt_type()[j];
            if t == mjtJoint::mjJNT_FREE || t == mjtJoint::mjJNT_BALL {
                let a = model.jnt_qposadr()[j] as usize + if t == mjtJoint::mjJNT_FREE { 3 } else { 0 };
                let norm = qpos[a..a + 4].iter().map(|x| x * x).sum::<f64>().sqrt();
                if norm.is_nan() || norm <= 1e-6 {
                    return Err(OracleError::BadQuaternion { file: self.file.clone(), joint: obj_name(model, MjtObjBase::mjOBJ_JOINT, j), norm });
                }
            }
        }
        Ok(())
    }
}

/// The object's block (m) of the generalised vector `v` (nv; `qfrc_inverse`, `qvel` or `qacc`)
/// in our conventions, `xmat` the object body's rotation (MuJoCo's row-major 3 x 3): a free
/// joint's `[linear (world); angular (body)]` rotated to the world frame (the same map for
/// forces and motions), restricted to the task rows; planar: the three joints' entries.
fn object_block(lay: &Layout, xmat: &[f64; 9], v: &[f64]) -> DVector<f64> {
    let mut out = DVector::zeros(lay.task.dim());
    object_block_into(lay, xmat, v, out.as_mut_slice());
    out
}

/// [`object_block`] into `out` (m entries; no allocation: the control loop's path).
fn object_block_into(lay: &Layout, xmat: &[f64; 9], v: &[f64], out: &mut [f64]) {
    match &lay.object.joints {
        ObjectJoints::Free { dof_adr, .. } => {
            let rot = bridge::mat3_from_mj(xmat);
            let w = bridge::free_qfrc_to_wrench(&v[*dof_adr..*dof_adr + 6], &rot);
            for (o, &r) in out.iter_mut().zip(lay.task.rows()) {
                *o = w[r];
            }
        }
        ObjectJoints::Planar { dof_adr, .. } => {
            for (o, &d) in out.iter_mut().zip(dof_adr) {
                *o = v[d];
            }
        }
    }
}

/// [`OracleTerms`] at the state of `data` (its kinematics and `cdof`), `qfrc` the inverse
/// dynamics there (nv): every arm's `J_k` ([`chain_jacobian`]; only when `jacobians`) and
/// `C_k`, and `w_obj`.
fn fill_terms<M: ModelType>(lay: &Layout, model: &MjModel, data: &MjData<M>, qfrc: &[f64], jacobians: bool, out: &mut OracleTerms) {
    let (m, na) = (lay.task.dim(), lay.arms.len());
    out.jacobians.resize_with(na, || DMatrix::zeros(0, 0));
    out.biases.resize_with(na, || DVector::zeros(0));
    let ob = lay.object.body;
    let o = data.xpos()[ob];
    for ((arm, jac), bias) in lay.arms.iter().zip(&mut out.jacobians).zip(&mut out.biases) {
        let n = arm.dof_adr.len();
        if jacobians {
            if jac.shape() != (m, n) {
                *jac = DMatrix::zeros(m, n);
            }
            chain_jacobian(model, data, arm.ee_body, &o, &arm.dof_adr, lay.task, jac);
        }
        if bias.len() != n {
            *bias = DVector::zeros(n);
        }
        for (b, &d) in bias.as_mut_slice().iter_mut().zip(&arm.dof_adr) {
            *b = qfrc[d];
        }
    }
    if out.object_wrench.len() != m {
        out.object_wrench = DVector::zeros(m);
    }
    object_block_into(lay, &data.xmat()[ob], qfrc, out.object_wrench.as_mut_slice());
}

/// The joint whose `qpos` block holds index `i`.
fn qpos_joint(model: &MjModel, i: usize) -> usize {
    let adr = model.jnt_qposadr();
    (0..adr.len()).rev().find(|&j| adr[j] as usize <= i).unwrap_or(0)
}
