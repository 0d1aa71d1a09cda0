//! Closed-chain kinematics: the joint motion of every arm that rigidly holds the object, given
//! the object's motion and the grasps.
//!
//! Grasp `k` is the pose `G_k` of arm k's grasp frame in the object frame. For the object
//! pose `T_O`, twist `[v_O; w]` and acceleration `[a_O; wdot]` (world frame, at `O`) the grasp
//! frame must be at `T_O G_k`, with twist `V_k = [v_O + w x r_k; w]` and acceleration
//! `A_k = [a_O + wdot x r_k + w x (w x r_k); wdot]`, `r_k = R_O G_k.pos` (the last term is the
//! centripetal acceleration of the offset point; [`RigidMotion::of_attached_frame`]). Then
//!
//! - `q_k`: inverse kinematics of `T_O G_k`, warm-started from the caller's guess;
//! - `qdot_k = J_k^+ V_k`;
//! - `qddot_k = J_k^+ (A_k - Jdot_k qdot_k)`,
//!
//! with `J_k` the grasp-frame Jacobian restricted to the task rows (m = 6, or `[vx, vz, wy]`
//! for planar tasks). For a square `J_k` (n = m) `J^+ = J^-1`. For a redundant arm (n > m)
//! `J^+` is the Moore-Penrose pseudo-inverse, i.e. the *minimum-norm* joint velocity and
//! acceleration that realise the grasp motion (no self-motion is added; `qddot` is the
//! minimum-norm solution of its own equation, not the time derivative of the minimum-norm
//! `qdot`). Near-singular Jacobians (smallest singular value below `min_singular_value`) are
//! refused with [`RobotError::Singular`] rather than producing huge joint rates.

use nalgebra::DVector;

use super::error::RobotError;
use super::ik::IkOptions;
use super::math::Pose;
use super::model::{Arm, ArmState};
use super::object::RigidMotion;

/// Settings of [`arm_motion`] and [`closed_chain`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ClosedChainOptions {
    /// Inverse-kinematics settings; `ik.task` also selects the task rows of `J`.
    pub ik: IkOptions,
    /// Smallest acceptable singular value of the task Jacobian (m/rad ~ 1).
    pub min_singular_value: f64,
}

impl Default for ClosedChainOptions {
    fn default() -> Self {
        ClosedChainOptions { ik: IkOptions::default(), min_singular_value: 1e-6 }
    }
}

/// One arm's joint motion while holding the object.
#[derive(Debug, Clone, PartialEq)]
pub struct ArmMotion {
    /// Joint positions (rad or m).
    pub q: Vec<f64>,
    /// Joint velocities (rad/s or m/s).
    pub qd: Vec<f64>,
    /// Joint accelerations (rad/s^2 or m/s^2).
    pub qdd: Vec<f64>,
    /// The grasp frame's required motion (pose, twist, acceleration; world frame).
    pub grasp: RigidMotion,
    /// Inverse-kinematics iterations used.
    pub ik_iterations: usize,
    /// Smallest singular value of the task Jacobian at `q`.
    pub sigma_min: f64,
}

/// The motion of one arm whose grasp frame sits at `object_to_grasp` in the object frame
/// while the object moves as `object`; `q_guess` warm-starts the inverse kinematics. On
/// return `st` holds the arm's kinematics at `(q, qd)`.
///
/// # Errors
/// [`RobotError::IkNotConverged`] when the grasp pose is unreachable;
/// [`RobotError::Singular`] at a singular configuration; [`RobotError::Dimension`] when the
/// arm has fewer joints than the task dimension; non-finite inputs.
pub fn arm_motion(
    arm: &Arm,
    st: &mut ArmState,
    object: &RigidMotion,
    object_to_grasp: &Pose,
    q_guess: &[f64],
    opts: &ClosedChainOptions,
) -> Result<ArmMotion, RobotError> {
    let numbers = object.pose.rot.iter().chain(object.pose.pos.iter()).chain(object.twist.iter());
    let numbers =
        numbers.chain(object.accel.iter()).chain(object_to_grasp.rot.iter()).chain(object_to_grasp.pos.iter());
    if let Some(&value) = numbers.into_iter().find(|v| !v.is_finite()) {
        return Err(RobotError::NonFinite { arm: arm.name().to_owned(), what: "object motion or grasp".into(), value });
    }
    let rows = opts.ik.task.rows();
    let (m, n) = (rows.len(), arm.dof());
    if n < m {
        return Err(arm.dim_err("joints (n >= task dimension m)", m, n));
    }
    if !(opts.min_singular_value.is_finite() && opts.min_singular_value >= 0.0) {
        return Err(RobotError::BadOption {
            field: "min_singular_value",
            value: opts.min_singular_value,
            reason: "must be finite and >= 0",
        });
    }
    let grasp = object.of_attached_frame(object_to_grasp);
    let sol = arm.solve_ik(st, &grasp.pose, q_guess, &opts.ik)?;
    let p = arm.grasp_pose(st)?.pos;
    let js = arm.point_jacobian_task(st, arm.end_link(), &p, opts.ik.task)?;
    let svd = js.svd(true, true);
    let sv = &svd.singular_values;
    let (sigma_min, sigma_max) = (sv.min(), sv.max());
    if sigma_min.is_nan() || sigma_min < opts.min_singular_value || sigma_min == 0.0 {
        return Err(RobotError::Singular { arm: arm.name().to_owned(), sigma_min, sigma_max });
    }
    let solve = |b: DVector<f64>| -> Result<Vec<f64>, RobotError> {
        svd.solve(&b, 0.0).map(|x| x.as_slice().to_vec()).map_err(|_| RobotError::Singular {
            arm: arm.name().to_owned(),
            sigma_min,
            sigma_max,
        })
    };
    let v = DVector::from_fn(m, |r, _| grasp.twist[rows[r]]);
    let qd = solve(v)?;
    arm.update_velocity(&qd, st)?;
    let jdqd = arm.grasp_jdot_qdot(st)?;
    let b = DVector::from_fn(m, |r, _| grasp.accel[rows[r]] - jdqd[rows[r]]);
    let qdd = solve(b)?;
    Ok(ArmMotion { q: sol.q, qd, qdd, grasp, ik_iterations: sol.iterations, sigma_min })
}

/// [`arm_motion`] for every arm: `grasps[k]` is arm k's grasp frame in the object frame and
/// `guesses[k]` its warm start (e.g. the previous solution).
///
/// # Errors
/// The first arm's error, or [`RobotError::Dimension`] when the slices differ in length.
pub fn closed_chain(
    arms: &[Arm],
    states: &mut [ArmState],
    object: &RigidMotion,
    grasps: &[Pose],
    guesses: &[Vec<f64>],
    opts: &ClosedChainOptions,
) -> Result<Vec<ArmMotion>, RobotError> {
    let k = arms.len();
    for (what, len) in [("states", states.len()), ("grasps", grasps.len()), ("guesses", guesses.len())] {
        if len != k {
            return Err(RobotError::Dimension { arm: "(all arms)".into(), what, expected: k, got: len });
        }
    }
    arms.iter()
        .zip(states.iter_mut())
        .zip(grasps.iter().zip(guesses))
        .map(|((arm, st), (g, q0))| arm_motion(arm, st, object, g, q0, opts))
        .collect()
}
