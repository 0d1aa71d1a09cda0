//! Joint-space dynamics of an arm: recursive Newton-Euler inverse dynamics (RNEA,
//! Featherstone (2008) sec. 5.3, in absolute coordinates: every spatial
//! quantity in world axes about one point) and the composite-rigid-
//! body mass matrix (CRBA, Featherstone (2008) sec. 6.2).
//!
//! The torque the joints must supply is
//!
//! `tau = M(q) qddot + c(q, qdot) + diag(armature) qddot + diag(damping) qdot`
//!
//! with `c` the Coriolis, centrifugal and gravity terms (MuJoCo's `qfrc_bias`). MuJoCo's
//! passive damping force is `-damping * qdot`, so the torque needed to produce `qddot` includes
//! `+damping * qdot`; MuJoCo's `mj_rne` omits both armature and damping, `mj_inverse` includes
//! them (as `qfrc_inverse`, when no constraint is active). Springs are not modelled (the
//! builder refuses models with joint stiffness).
//!
//! Gravity enters as a fictitious base acceleration `a_0 = (0, -g)` (Featherstone sec. 5.3).

use nalgebra::DMatrix;

use super::error::RobotError;
use super::math::{Force, Motion};
use super::model::{Arm, ArmState};

impl Arm {
    /// Inverse dynamics at the configuration of the last [`Arm::forward_kinematics`]: writes
    /// `tau = M qddot + c + armature qddot + damping qdot` (N m or N, n entries) into `tau`.
    /// Also performs [`Arm::update_velocity`] with `qd`. Allocation-free.
    ///
    /// # Errors
    /// Wrong lengths or non-finite `qd`/`qdd`; forward kinematics not done.
    pub fn inverse_dynamics(
        &self,
        st: &mut ArmState,
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), RobotError> {
        self.check_joint_vector("qdd", qdd)?;
        if tau.len() != self.dof() {
            return Err(self.dim_err("tau", self.dof(), tau.len()));
        }
        self.update_velocity(qd, st)?;
        self.rnea(st, qdd, tau);
        Ok(())
    }

    /// [`Arm::inverse_dynamics`] at the joint velocities of the last [`Arm::update_velocity`]
    /// (`st.qd()`), without repeating that velocity pass: for a caller that has just updated the
    /// velocities for the Jacobian terms. Bit for bit the same torques. Allocation-free.
    ///
    /// # Errors
    /// Wrong lengths or non-finite `qdd`; velocities not updated.
    pub fn inverse_dynamics_updated(&self, st: &mut ArmState, qdd: &[f64], tau: &mut [f64]) -> Result<(), RobotError> {
        self.check_joint_vector("qdd", qdd)?;
        if tau.len() != self.dof() {
            return Err(self.dim_err("tau", self.dof(), tau.len()));
        }
        self.check_state(st, 2)?;
        self.rnea(st, qdd, tau);
        Ok(())
    }

    /// The RNEA passes at the state's configuration and velocities (`st.qd`); lengths checked
    /// by the caller.
    fn rnea(&self, st: &mut ArmState, qdd: &[f64], tau: &mut [f64]) {
        let ArmState { s, sdot, vel, acc, force, inertia, qd, .. } = st;
        let mut a = Motion { ang: nalgebra::Vector3::zeros(), lin: -self.gravity() };
        // The dofs in order, link by link (iterators: no index checks in the loops).
        let mut dofs = s.iter().zip(sdot.iter()).zip(qdd.iter().zip(qd.iter()));
        let per_link = self.links().iter().zip(acc.iter_mut()).zip(inertia.iter().zip(vel.iter()).zip(force.iter_mut()));
        for ((link, acc), ((link_inertia, v), force)) in per_link {
            for ((sj, sdj), (&qddj, &qdj)) in dofs.by_ref().take(link.joints.len()) {
                a.add_scaled(sj, qddj);
                a.add_scaled(sdj, qdj);
            }
            *acc = a;
            let mut f = link_inertia.mul(&a);
            f.add(&v.cross_force(&link_inertia.mul(v)));
            *force = f;
        }
        let mut total = Force::zero();
        let mut dofs = s.iter().zip(tau.iter_mut()).zip(qdd.iter().zip(qd.iter())).rev();
        for (link, force) in self.links().iter().zip(force.iter_mut()).rev() {
            total.add(force);
            *force = total;
            for (j, ((sj, t), (&qddj, &qdj))) in link.joints.iter().rev().zip(dofs.by_ref()) {
                *t = sj.dot(&total) + j.armature * qddj + j.damping * qdj;
            }
        }
    }

    /// Forward kinematics at `q`, then [`Arm::inverse_dynamics`].
    ///
    /// # Errors
    /// As the two calls.
    pub fn inverse_dynamics_at(
        &self,
        st: &mut ArmState,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
        tau: &mut [f64],
    ) -> Result<(), RobotError> {
        self.forward_kinematics(q, st)?;
        self.inverse_dynamics(st, qd, qdd, tau)
    }

    /// The joint-space mass matrix `M(q) + diag(armature)` (n x n, kg m^2 / kg / kg m mixed
    /// by joint kind) at the configuration of the last [`Arm::forward_kinematics`], by CRBA.
    /// `out` is resized to n x n when needed (no allocation when it already is).
    ///
    /// # Errors
    /// Forward kinematics not done, or a workspace of another arm.
    pub fn mass_matrix(&self, st: &mut ArmState, out: &mut DMatrix<f64>) -> Result<(), RobotError> {
        self.check_state(st, 1)?;
        let n = self.dof();
        if out.nrows() != n || out.ncols() != n {
            *out = DMatrix::zeros(n, n);
        }
        let nl = self.links().len();
        st.composite[nl - 1] = st.inertia[nl - 1];
        for li in (0..nl - 1).rev() {
            let mut c = st.inertia[li];
            c.add(&st.composite[li + 1]);
            st.composite[li] = c;
        }
        for k in 0..n {
            let f = st.composite[self.dof_link(k)].mul(&st.s[k]);
            for j in 0..k {
                let mjk = st.s[j].dot(&f);
                out[(j, k)] = mjk;
                out[(k, j)] = mjk;
            }
            out[(k, k)] = st.s[k].dot(&f) + self.joint(k).armature;
        }
        Ok(())
    }
}
