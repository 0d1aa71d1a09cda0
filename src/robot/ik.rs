//! Damped least-squares (Levenberg-Marquardt) inverse kinematics of an arm's grasp frame.
//!
//! The residual is the SE(3) pose error `e = [p_t - p; log(R_t R^T)]` (m; rad, world frame,
//! [`crate::robot::math::pose_error`]), restricted to the task rows (all six, or `[x, z, ry]`
//! for planar arms). Each iteration solves the damped normal equations
//!
//! `dq = J^T (J J^T + lambda^2 I)^-1 e` (Wampler 1986; Nakamura and Hanafusa 1986; Buss 2004),
//!
//! limits the step to `max_step` (the largest joint change), and accepts the step only when it lowers `|e|^2`; the damping
//! `lambda` shrinks after an accepted step and grows after a rejected one
//! (Levenberg-Marquardt). With `respect_limits`, limited joints stay in their range: a joint
//! at a limit whose step points outwards is locked for that step (its Jacobian column is
//! removed and the step recomputed: an active-set projection), and the remaining steps are
//! clamped into the range. Position and orientation errors are weighted equally (1 m ~ 1 rad).
//!
//! Converged means `|e_pos| <= position_tolerance` and `|e_rot| <= orientation_tolerance`.
//! Otherwise (iteration limit, or the damping grows past `1e6` because no step helps: a local
//! minimum with non-zero residual, i.e. an unreachable target) the result is
//! [`RobotError::IkNotConverged`] carrying the best `q` and its residuals; never a wrong
//! answer. Tolerances should stay above ~1e-13 (rounding).

use nalgebra::{DVector, Matrix6, Matrix6xX, Vector6};

use super::error::RobotError;
use super::math::{Pose, pose_error};
use super::model::{Arm, ArmState, TaskSpace};

/// Settings of [`Arm::solve_ik`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct IkOptions {
    /// Iteration limit (each iteration is one forward kinematics and at most one Jacobian).
    pub max_iterations: usize,
    /// Position tolerance (m).
    pub position_tolerance: f64,
    /// Orientation tolerance (rad).
    pub orientation_tolerance: f64,
    /// Initial damping `lambda` (in units of the Jacobian, m/rad ~ 1).
    pub damping: f64,
    /// Largest joint change per iteration (rad or m).
    pub max_step: f64,
    /// Which rows of the pose error to drive to zero.
    pub task: TaskSpace,
    /// Clamp limited joints into their range.
    pub respect_limits: bool,
}

impl Default for IkOptions {
    fn default() -> Self {
        IkOptions {
            max_iterations: 200,
            position_tolerance: 1e-10,
            orientation_tolerance: 1e-10,
            damping: 1e-2,
            max_step: 0.5,
            task: TaskSpace::Spatial,
            respect_limits: true,
        }
    }
}

/// A converged inverse-kinematics solution.
#[derive(Debug, Clone, PartialEq)]
pub struct IkSolution {
    /// Joint positions (rad or m); `ArmState` holds its forward kinematics on return.
    pub q: Vec<f64>,
    /// Iterations used (0 when the guess already met the tolerances).
    pub iterations: usize,
    /// Final position residual (m).
    pub position_residual: f64,
    /// Final orientation residual (rad).
    pub orientation_residual: f64,
}

fn masked_error(target: &Pose, current: &Pose, task: TaskSpace) -> Vector6<f64> {
    let mut e = pose_error(target, current);
    if task == TaskSpace::Planar {
        e[1] = 0.0;
        e[3] = 0.0;
        e[5] = 0.0;
    }
    e
}

fn residuals(e: &Vector6<f64>) -> (f64, f64) {
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
}

impl Arm {
    fn clamp_to_limits(&self, q: &mut [f64]) {
        for (i, qi) in q.iter_mut().enumerate() {
            if let Some((lo, hi)) = self.joint(i).limits {
                *qi = qi.clamp(lo, hi);
            }
        }
    }

    /// Place the grasp frame on `target` (world frame) starting from `q0`; see the module docs.
    /// On return (success or [`RobotError::IkNotConverged`]) `st` holds the forward kinematics
    /// of the returned (best) `q`.
    ///
    /// # Errors
    /// [`RobotError::IkNotConverged`] (with the best `q` and residuals) when the tolerances
    /// are not met; bad options, `q0` or `target`.
    pub fn solve_ik(
        &self,
        st: &mut ArmState,
        target: &Pose,
        q0: &[f64],
        opts: &IkOptions,
    ) -> Result<IkSolution, RobotError> {
        self.check_joint_vector("q0", q0)?;
        check_options(opts)?;
        if let Some(&value) = target.rot.iter().chain(target.pos.iter()).find(|v| !v.is_finite()) {
            return Err(RobotError::NonFinite { arm: self.name().to_owned(), what: "target pose".into(), value });
        }
        let n = self.dof();
        let mut q = q0.to_vec();
        if opts.respect_limits {
            self.clamp_to_limits(&mut q);
        }
        let mut q_try = vec![0.0; n];
        let mut jac = Matrix6xX::zeros(n);
        let mut jac_work = Matrix6xX::zeros(n);
        let mut dq = DVector::zeros(n);
        let mut locked = vec![false; n];
        self.forward_kinematics(&q, st)?;
        let mut e = masked_error(target, &self.grasp_pose(st)?, opts.task);
        let mut cost = e.norm_squared();
        let mut lambda = opts.damping;
        let mut jac_current = false;
        for it in 0..opts.max_iterations {
            let (rp, rr) = residuals(&e);
            if rp <= opts.position_tolerance && rr <= opts.orientation_tolerance {
                self.forward_kinematics(&q, st)?; // leave st at the solution
                return Ok(IkSolution { q, iterations: it, position_residual: rp, orientation_residual: rr });
            }
            if !jac_current {
                self.forward_kinematics(&q, st)?;
                self.grasp_jacobian(st, &mut jac)?;
                if opts.task == TaskSpace::Planar {
                    for r in [1, 3, 5] {
                        jac.row_mut(r).fill(0.0);
                    }
                }
                jac_current = true;
            }
            // Active set: a limited joint sitting at a limit that the step would push
            // outwards is locked (its column removed) and the step recomputed.
            locked.fill(false);
            let mut step_ok = false;
            for _pass in 0..=n {
                jac_work.copy_from(&jac);
                for (i, &l) in locked.iter().enumerate() {
                    if l {
                        jac_work.column_mut(i).fill(0.0);
                    }
                }
                let mut a = Matrix6::identity() * (lambda * lambda);
                for c in jac_work.column_iter() {
                    a += c * c.transpose(); // J J^T, allocation-free
                }
                let Some(ch) = a.cholesky() else { break };
                dq.gemv_tr(1.0, &jac_work, &ch.solve(&e), 0.0);
                step_ok = true;
                let mut newly = false;
                if opts.respect_limits {
                    for i in 0..n {
                        if let Some((lo, hi)) = self.joint(i).limits
                            && !locked[i]
                            && ((q[i] <= lo && dq[i] < 0.0) || (q[i] >= hi && dq[i] > 0.0))
                        {
                            locked[i] = true;
                            newly = true;
                        }
                    }
                }
                if !newly {
                    break;
                }
            }
            let accepted = step_ok && {
                let big = dq.amax();
                if big > opts.max_step {
                    dq *= opts.max_step / big;
                }
                for i in 0..n {
                    q_try[i] = q[i] + dq[i];
                }
                if opts.respect_limits {
                    self.clamp_to_limits(&mut q_try);
                }
                self.forward_kinematics(&q_try, st)?;
                let e_try = masked_error(target, &self.grasp_pose(st)?, opts.task);
                let c_try = e_try.norm_squared();
                if c_try < cost {
                    q.copy_from_slice(&q_try);
                    e = e_try;
                    cost = c_try;
                    true
                } else {
                    false
                }
            };
            if accepted {
                jac_current = false;
                lambda = (lambda * 0.3).max(1e-12);
            } else {
                lambda *= 10.0;
                if lambda > 1e6 {
                    let (rp, rr) = residuals(&e);
                    self.forward_kinematics(&q, st)?;
                    return Err(self.ik_failure(it + 1, rp, rr, q));
                }
            }
        }
        let (rp, rr) = residuals(&e);
        if rp <= opts.position_tolerance && rr <= opts.orientation_tolerance {
            self.forward_kinematics(&q, st)?;
            return Ok(IkSolution {
                q,
                iterations: opts.max_iterations,
                position_residual: rp,
                orientation_residual: rr,
            });
        }
        self.forward_kinematics(&q, st)?;
        Err(self.ik_failure(opts.max_iterations, rp, rr, q))
    }

    fn ik_failure(&self, iterations: usize, rp: f64, rr: f64, q: Vec<f64>) -> RobotError {
        RobotError::IkNotConverged {
            arm: self.name().to_owned(),
            iterations,
            position_residual: rp,
            orientation_residual: rr,
            q,
        }
    }
}

fn check_options(o: &IkOptions) -> Result<(), RobotError> {
    let pos = |field: &'static str, value: f64| {
        if value.is_finite() && value > 0.0 {
            Ok(())
        } else {
            Err(RobotError::BadOption { field, value, reason: "must be finite and > 0" })
        }
    };
    pos("position_tolerance", o.position_tolerance)?;
    pos("orientation_tolerance", o.orientation_tolerance)?;
    pos("damping", o.damping)?;
    pos("max_step", o.max_step)?;
    if o.max_iterations == 0 {
        return Err(RobotError::BadOption { field: "max_iterations", value: 0.0, reason: "must be >= 1" });
    }
    Ok(())
}
