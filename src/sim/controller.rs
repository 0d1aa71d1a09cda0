//! The controller's side of one step: from the measured state and the commanded object
//! acceleration to each arm's `qddot_k`, `J_k`, `C_k` and the object wrench `w_obj`, with the
//! model the experiment chose (`native`: `src/robot/`; `mujoco`: the oracle), then the
//! distribution problem (THEORY.md (21)-(22)). Reads MuJoCo's arrays, never writes them.
//!
//! Conventions: world frame at `O` (the object body's origin), twists `[linear; angular]`,
//! wrenches `[force; moment]`; planar scenes keep the rows `[x, z, ry]`. `J_k` is the Jacobian
//! of arm k's end-effector point coincident with `O`, so the rigid grasp gives
//! `J_k qddot_k + Jdot_k qdot_k = [a_O; wdot]` (`robot::control::joint_acceleration`).

use mujoco_rs::prelude::*;
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3, Vector6};

use super::bridge;
use super::oracle::{Oracle, OracleError};
use super::run::plan::ArmPlan;
use super::scene::{Layout, ObjectJoints};
use crate::distributor::{self, InputError, Problem};
use crate::experiment::spec::ModelChoice;
use crate::robot::control::{SingularJacobian, joint_acceleration_projected, null_space_acceleration};
use crate::robot::{self as rb, Pose, RigidMotion, RobotError};
use super::native::NativeScene;

/// Why the controller could not produce torques at a step.
#[derive(Debug, thiserror::Error)]
pub enum ControlError {
    #[error("arm `{arm}`: the Jacobian at O is singular (pivot ratio {ratio:.2e})")]
    Singular { arm: String, ratio: f64 },
    #[error("native model: {0}")]
    Robot(#[from] RobotError),
    #[error("MuJoCo model: {0}")]
    Oracle(#[from] OracleError),
    #[error("distribution problem: {0}")]
    Problem(#[from] InputError),
}

/// The object's measured pose and twist (world frame at `O`) from MuJoCo's state: the pose
/// from `xpos`/`xquat` (valid after `mj_step1`), the twist from `qvel` (free joint: angular
/// part rotated out of the body frame).
pub fn object_state(lay: &Layout, xpos: &[[f64; 3]], xquat: &[[f64; 4]], qvel: &[f64]) -> (Pose, Vector6<f64>) {
    let ob = lay.object.body;
    let pose = Pose::from_pos_quat(xpos[ob], xquat[ob]);
    let twist = match &lay.object.joints {
        ObjectJoints::Free { dof_adr, .. } => bridge::free_qvel_to_twist(&qvel[*dof_adr..dof_adr + 6], &pose.rot),
        ObjectJoints::Planar { dof_adr, .. } => Vector6::new(qvel[dof_adr[0]], 0.0, qvel[dof_adr[1]], 0.0, qvel[dof_adr[2]], 0.0),
    };
    (pose, twist)
}

/// MuJoCo's `qacc` (nv, into `qacc`; zero off the arms and the object) commanded by the
/// controller: each arm's `qddot_k` (`arms`, the last [`Controller::compute`]'s) and the
/// object's acceleration `[a_O; wdot]` (world, [`object_qacc`] with the object's rotation `rot`).
pub fn commanded_qacc(lay: &Layout, arms: &[ArmTerms], rot: &nalgebra::Matrix3<f64>, accel: &Vector6<f64>, qacc: &mut [f64]) {
    qacc.fill(0.0);
    for (a, t) in lay.arms.iter().zip(arms) {
        for (&d, &x) in a.dof_adr.iter().zip(&t.qdd) {
            qacc[d] = x;
        }
    }
    object_qacc(lay, rot, accel, qacc);
}

/// Write the object's part of a MuJoCo `qacc` for the acceleration `[a_O; wdot]` (world).
pub fn object_qacc(lay: &Layout, rot: &nalgebra::Matrix3<f64>, accel: &Vector6<f64>, qacc: &mut [f64]) {
    match &lay.object.joints {
        ObjectJoints::Free { dof_adr, .. } => qacc[*dof_adr..dof_adr + 6].copy_from_slice(&bridge::twist_to_free_qvel(accel, rot)),
        ObjectJoints::Planar { dof_adr, .. } => {
            qacc[dof_adr[0]] = accel[0];
            qacc[dof_adr[1]] = accel[2];
            qacc[dof_adr[2]] = accel[4];
        }
    }
}

/// Per-arm buffers, reused every step.
#[derive(Debug, Clone)]
pub struct ArmTerms {
    /// Joint positions, velocities, accelerations (n_k).
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    pub qdd: Vec<f64>,
    /// `C_k` (n_k).
    pub bias: Vec<f64>,
    /// `J_k` (m x n_k).
    pub jacobian: DMatrix<f64>,
    /// Grasp point relative to `O` (3 or 2 entries), for the internal-wrench split.
    pub grasp_point: Vec<f64>,
    /// The joints' ranges (rad or m; `None` unlimited), for the null-space limit avoidance.
    ranges: Vec<Option<(f64, f64)>>,
    /// The null-space acceleration `z` of this step (n_k; `robot::control`).
    null: Vec<f64>,
    full: Matrix6xX<f64>,
}

/// The controller's model and buffers.
pub struct Controller {
    choice: ModelChoice,
    native: NativeScene,
    states: Vec<rb::ArmState>,
    /// Per arm.
    pub arms: Vec<ArmTerms>,
    /// `w_obj` (m).
    pub object_wrench: DVector<f64>,
    null_damping: f64,
    limit_gain: f64,
    problem: Option<Problem>,
}

impl Controller {
    /// A controller for the scene's arms; `null_damping` (1/s) and `limit_gain` (rad/s^2) are
    /// the null-space terms of redundant arms (`control.null_space_damping`,
    /// `control.joint_limit_gain`; `robot::control`), the ranges those of the scene (`lay`).
    pub fn new(choice: ModelChoice, native: NativeScene, lay: &Layout, null_damping: f64, limit_gain: f64) -> Controller {
        let m = lay.task.dim();
        let gp = if m == 3 { 2 } else { 3 };
        let states = native.arms.iter().map(rb::Arm::state).collect();
        let arms = native
            .arms
            .iter()
            .zip(&lay.arms)
            .map(|(a, la)| {
                let n = a.dof();
                ArmTerms {
                    q: vec![0.0; n],
                    qd: vec![0.0; n],
                    qdd: vec![0.0; n],
                    bias: vec![0.0; n],
                    jacobian: DMatrix::zeros(m, n),
                    grasp_point: vec![0.0; gp],
                    ranges: la.ranges.clone(),
                    null: vec![0.0; n],
                    full: Matrix6xX::zeros(n),
                }
            })
            .collect();
        Controller { choice, native, states, arms, object_wrench: DVector::zeros(m), null_damping, limit_gain, problem: None }
    }

    /// Compute every arm's terms and `w_obj` at the state of `data` (the simulation's, after
    /// `mj_step1`: `qpos`, `qvel`, and for the MuJoCo model its position and velocity stages) for
    /// the commanded object acceleration `accel` (world, at `O`), then set this step's
    /// distribution problem ([`Controller::problem`]); `pose`/`twist` are the object's measured
    /// ones. With the MuJoCo model, `qacc` is scratch (nv) and the terms come from `data`
    /// through `oracle` (`Oracle::step_motion_terms`, `Oracle::step_dynamics_terms`).
    ///
    /// # Errors
    /// [`ControlError`] naming the arm.
    #[allow(clippy::too_many_arguments)]
    pub fn compute(
        &mut self,
        lay: &Layout,
        plans: &[ArmPlan],
        data: &MjData<Box<MjModel>>,
        pose: &Pose,
        twist: &Vector6<f64>,
        accel: &Vector6<f64>,
        oracle: &mut Oracle,
        qacc: &mut [f64],
    ) -> Result<(), ControlError> {
        let rows = lay.task.rows();
        let m = rows.len();
        let o = pose.pos;
        let (qpos, qvel) = (data.qpos(), data.qvel());
        for (k, a) in lay.arms.iter().enumerate() {
            let t = &mut self.arms[k];
            for j in 0..a.n_joints() {
                t.q[j] = qpos[a.qpos_adr[j]];
                t.qd[j] = qvel[a.dof_adr[j]];
            }
        }
        match self.choice {
            ModelChoice::Native => {
                self.native_terms(rows, &o, accel)?;
                let motion = RigidMotion { pose: *pose, twist: *twist, accel: *accel };
                let w = self.native.object.wrench(&motion, &self.native.gravity)?;
                for (r, &row) in rows.iter().enumerate() {
                    self.object_wrench[r] = w[row];
                }
            }
            ModelChoice::Mujoco => {
                // MuJoCo's terms of the simulation's own state (its mj_step1 stages): `J_k` and
                // `Jdot_k qdot_k`, the joint accelerations, then `C_k` and `w_obj` at the
                // commanded `qacc` (the numbers of `Oracle::evaluate` at this state, bit for bit).
                let mut jdqd = [0.0; 6];
                for (k, a) in lay.arms.iter().enumerate() {
                    let t = &mut self.arms[k];
                    oracle.step_motion_terms(data, k, &mut t.jacobian, &mut jdqd[..m])?;
                    let mut rhs = [0.0; 6];
                    for r in 0..m {
                        rhs[r] = accel[rows[r]] - jdqd[r];
                    }
                    if a.n_joints() > m {
                        // Redundant: the null-space term (a square J_k does not use it).
                        null_space_acceleration(&t.q, &t.qd, &t.ranges, self.null_damping, self.limit_gain, &mut t.null);
                    }
                    let jac = &t.jacobian;
                    joint_acceleration_projected(|r, c| jac[(r, c)], m, a.n_joints(), &rhs[..m], &t.null, &mut t.qdd)
                        .map_err(|SingularJacobian { pivot_ratio }| ControlError::Singular { arm: a.name.clone(), ratio: pivot_ratio })?;
                }
                commanded_qacc(lay, &self.arms, &pose.rot, accel, qacc);
                let (biases, object_wrench) = oracle.step_dynamics_terms(data, qacc)?;
                for (t, b) in self.arms.iter_mut().zip(biases) {
                    t.bias.copy_from_slice(b.as_slice());
                }
                self.object_wrench.as_mut_slice().copy_from_slice(object_wrench.as_slice());
                // Grasp points (for the internal-wrench split): the sites `a{k}_ee` of the
                // simulation's own position stage, relative to `O`.
                let sites = data.site_xpos();
                for (t, a) in self.arms.iter_mut().zip(&lay.arms) {
                    let g = Vector3::from(sites[a.ee_site]) - o;
                    set_grasp(&mut t.grasp_point, &g);
                }
            }
        }
        Ok(self.update_problem(plans)?)
    }

    fn native_terms(&mut self, rows: &[usize], o: &Vector3<f64>, accel: &Vector6<f64>) -> Result<(), ControlError> {
        let m = rows.len();
        let mut rhs = [0.0; 6];
        for (k, arm) in self.native.arms.iter().enumerate() {
            let st = &mut self.states[k];
            let t = &mut self.arms[k];
            let end = arm.end_link();
            arm.forward_kinematics(&t.q, st)?;
            arm.update_velocity(&t.qd, st)?;
            arm.point_jacobian(st, end, o, &mut t.full)?;
            let jdqd = arm.point_jdot_qdot(st, end, o)?;
            let (jac, full) = (t.jacobian.as_mut_slice(), t.full.as_slice());
            for (r, &row) in rows.iter().enumerate() {
                rhs[r] = accel[row] - jdqd[row];
            }
            if m == 6 {
                // All six rows, in order: the same column-major layout.
                jac.copy_from_slice(full);
            } else {
                for (r, &row) in rows.iter().enumerate() {
                    // Column-major: `jacobian` is m x n, `full` 6 x n.
                    for c in 0..arm.dof() {
                        jac[c * m + r] = full[c * 6 + row];
                    }
                }
            }
            if arm.dof() > m {
                // Redundant: the null-space term (a square J_k does not use it).
                null_space_acceleration(&t.q, &t.qd, &t.ranges, self.null_damping, self.limit_gain, &mut t.null);
            }
            // `jacobian` holds the task rows of `full` (the same numbers).
            let jac = t.jacobian.as_slice();
            joint_acceleration_projected(|r, c| jac[c * m + r], m, arm.dof(), &rhs[..m], &t.null, &mut t.qdd)
                .map_err(|SingularJacobian { pivot_ratio }| ControlError::Singular { arm: arm.name().to_owned(), ratio: pivot_ratio })?;
            // The velocities of `update_velocity` above: no second velocity pass.
            arm.inverse_dynamics_updated(st, &t.qdd, &mut t.bias)?;
            let g = arm.grasp_pose(st)?.pos - o;
            set_grasp(&mut t.grasp_point, &g);
        }
        Ok(())
    }

    /// Set the distribution problem of this step: built on the first call, then updated in place
    /// ([`Problem::update_terms`], no allocation).
    ///
    /// # Errors
    /// [`InputError`] (a non-finite term), naming the arm and field.
    fn update_problem(&mut self, plans: &[ArmPlan]) -> Result<(), InputError> {
        if self.problem.is_none() {
            let arms = self
                .arms
                .iter()
                .zip(plans)
                .map(|(t, p)| {
                    let mut a = distributor::Arm::new(p.name.clone(), t.jacobian.clone(), DVector::from_column_slice(&t.bias));
                    a.power_cap = p.power_cap;
                    a.torque_limit = p.torque_limit.as_ref().map(|v| DVector::from_column_slice(v));
                    a.weight = p.weight.as_ref().map(|v| DVector::from_column_slice(v));
                    a.grasp_point = Some(DVector::from_column_slice(&t.grasp_point));
                    a
                })
                .collect();
            self.problem = Some(Problem::new(self.object_wrench.clone(), arms)?);
        } else if let Some(p) = self.problem.as_mut() {
            let arms = &self.arms;
            p.update_terms(self.object_wrench.as_slice(), |k, j, c, g| {
                j.as_mut_slice().copy_from_slice(arms[k].jacobian.as_slice());
                c.as_mut_slice().copy_from_slice(&arms[k].bias);
                if let Some(g) = g {
                    g.as_mut_slice().copy_from_slice(&arms[k].grasp_point);
                }
            })?;
        }
        Ok(())
    }

    /// The problem of the last successful [`Controller::compute`].
    ///
    /// # Panics
    /// Before the first successful compute.
    pub fn problem(&self) -> &Problem {
        self.problem.as_ref().expect("update_problem first")
    }
}

fn set_grasp(out: &mut [f64], g: &Vector3<f64>) {
    if out.len() == 2 {
        out[0] = g.x;
        out[1] = g.z;
    } else {
        out.copy_from_slice(g.as_slice());
    }
}
