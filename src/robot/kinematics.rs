//! Forward kinematics, world-frame point Jacobians and the bias acceleration `Jdot qdot`.
//!
//! Each joint `i` contributes a world-frame motion axis `S_i` (Featherstone (2008) ch. 4,
//! joint motion subspaces, in absolute coordinates about the base origin `o`): a hinge with world axis `u` through the
//! anchor `a` has `S = (u, (a - o) x u)` (angular, linear at `o`), a slide `S = (0, u)`.
//! Link velocities are `v_k = sum S_i qdot_i` over the joints up to link `k`; `S_i` moves with
//! the frame that carries it, so `Sdot_i = v_(i-1) x S_i` (the motion cross product, Featherstone ch. 2), `v_(i-1)` being the velocity
//! of that frame (the parent's velocity plus the link's earlier joints).
//!
//! For a world point `p` rigidly attached to link `k` the Jacobian column of joint `i` (on
//! the path to `k`) is `[S_i.lin + S_i.ang x (p - o); S_i.ang]` (`[linear; angular]`, m = 6):
//! `u x (p - a)` and `u` for a hinge, `u` and `0` for a slide, as MuJoCo's `mj_jac`.
//!
//! `Jdot qdot` is defined by `[pddot; wdot] = J qddot + Jdot qdot`, with `pddot` the classical
//! acceleration of the material point and `wdot` the link's angular acceleration; it equals
//! `d/dt(J) qdot` for the point moving with the link (MuJoCo's `mj_jacDot` times `qvel`).
//! With the spatial bias acceleration `b_k = sum Sdot_i qdot_i` (qddot = 0) and the link
//! velocity `(w, v_o)`: `Jdot qdot = [b.lin + b.ang x r + w x (v_o + w x r); b.ang]`,
//! `r = p - o` (the `w x (w x r)`-type term is the centripetal part).

use nalgebra::{DMatrix, Matrix3, Matrix6xX, Vector3, Vector6};

use super::error::RobotError;
use super::math::{Motion, Pose, SpatialInertia, axis_angle};
use super::model::{Arm, ArmState, JointKind, Offset, TaskSpace};

fn six(lin: &Vector3<f64>, ang: &Vector3<f64>) -> Vector6<f64> {
    Vector6::new(lin.x, lin.y, lin.z, ang.x, ang.y, ang.z)
}

/// `r <- r * axis_angle(e_k, angle)` for the coordinate axis `e_k` (k = 0, 1, 2), written out.
/// Rodrigues' matrix for `e_k` has `1` at `(k, k)`, exact zeros elsewhere in row and column
/// `k`, `1 + t (0 - 1) = 1 - t` (`t = 1 - cos`) on the rest of the diagonal and `-/+ sin` off
/// it; the product keeps column `k` of `r` and mixes the other two, `(a, b) = (k+1, k+2) mod 3`:
/// `r_ia (1 - t) + r_ib sin` and `r_ib (1 - t) - r_ia sin`. These are the operations of the
/// full product less its terms `x * 0` and `x * 1`, so the numbers are the same (up to the
/// sign of a zero), at a quarter of the multiplications.
fn rotate_about_coordinate_axis(r: &mut Matrix3<f64>, k: usize, angle: f64) {
    let (s, c) = angle.sin_cos();
    let d = 1.0 - (1.0 - c);
    // `(a, b) = (k+1, k+2) mod 3` as constants (no division, no bounds checks).
    match k {
        0 => mix_columns::<1, 2>(r, d, s),
        1 => mix_columns::<2, 0>(r, d, s),
        _ => mix_columns::<0, 1>(r, d, s),
    }
}

/// Columns `A`, `B` of `r` become `r_A d + r_B s` and `r_B d - r_A s`.
#[inline(always)]
fn mix_columns<const A: usize, const B: usize>(r: &mut Matrix3<f64>, d: f64, s: f64) {
    for i in 0..3 {
        let (ra, rb) = (r[(i, A)], r[(i, B)]);
        r[(i, A)] = ra * d + rb * s;
        r[(i, B)] = rb * d - ra * s;
    }
}

/// `r s r^T` for a symmetric `s` (the body-frame inertia to world axes): `b = r s` as
/// nalgebra's product, then the upper triangle of `b r^T` (each entry summed in nalgebra's
/// order) mirrored below, so the result is exactly symmetric at two thirds of the products.
#[inline]
fn rotate_symmetric(r: &Matrix3<f64>, s: &Matrix3<f64>) -> Matrix3<f64> {
    let b = r * s;
    let e = |i: usize, j: usize| b[(i, 0)] * r[(j, 0)] + b[(i, 1)] * r[(j, 1)] + b[(i, 2)] * r[(j, 2)];
    let (xx, xy, xz, yy, yz, zz) = (e(0, 0), e(0, 1), e(0, 2), e(1, 1), e(1, 2), e(2, 2));
    Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz)
}

impl Arm {
    /// Forward kinematics at joint positions `q` (n entries, rad or m; MuJoCo `qpos` of the
    /// arm's joints): world pose of every link, world joint axes and anchors, motion axes and
    /// world-frame spatial inertias. Invalidates the velocity stage.
    ///
    /// # Errors
    /// Wrong length or non-finite `q` (naming the joint); a workspace of another arm.
    pub fn forward_kinematics(&self, q: &[f64], st: &mut ArmState) -> Result<(), RobotError> {
        self.check_joint_vector("q", q)?;
        self.check_state(st, 0)?;
        let o = self.base().pos;
        let mut parent = *self.base();
        let mut dof = 0;
        for (li, (link, &(rot_identity, offset))) in self.links().iter().zip(&self.link_shape).enumerate() {
            // A link frame not rotated from its parent's, or offset along one parent axis (most
            // MJCF arms, UR5e's), skips the products with the exact zeros and ones: the same
            // numbers up to the sign of a zero.
            let mut r = if rot_identity { parent.rot } else { parent.rot * link.rot };
            let mut p = match offset {
                Offset::Zero => parent.pos,
                Offset::Axis(k) => parent.pos + parent.rot.column(k) * link.pos[k],
                Offset::General => parent.pos + parent.rot * link.pos,
            };
            for j in &link.joints {
                // A joint along a body-frame coordinate axis through the body origin (most
                // MJCF arms, UR5e's) skips the products with the exact zeros and ones of its
                // axis, anchor and rotation ([`rotate_about_coordinate_axis`]): the same numbers.
                let (unit, zero_anchor) = self.fk_shape[dof];
                let u = match unit {
                    Some(k) => r.column(k).into_owned(),
                    None => r * j.axis,
                };
                let a = if zero_anchor { p } else { p + r * j.anchor };
                let dq = q[dof] - j.qpos0;
                st.s[dof] = match j.kind {
                    JointKind::Hinge => {
                        match unit {
                            Some(k) => rotate_about_coordinate_axis(&mut r, k, dq),
                            None => r *= axis_angle(&j.axis, dq),
                        }
                        if !zero_anchor {
                            p = a - r * j.anchor;
                        }
                        Motion { ang: u, lin: (a - o).cross(&u) }
                    }
                    JointKind::Slide => {
                        p += u * dq;
                        Motion { ang: Vector3::zeros(), lin: u }
                    }
                };
                st.joint_axis[dof] = u;
                st.joint_anchor[dof] = a;
                dof += 1;
            }
            let pose = Pose { rot: r, pos: p };
            let c = pose.transform_point(&link.com) - o;
            st.inertia[li] = SpatialInertia::from_com(link.mass, &c, &rotate_symmetric(&r, &link.inertia));
            st.link_pose[li] = pose;
            parent = pose;
        }
        st.origin = o;
        st.q.copy_from_slice(q);
        st.stage = 1;
        Ok(())
    }

    /// Link velocities and the motion-axis derivatives for joint velocities `qd` at the
    /// configuration of the last [`Arm::forward_kinematics`].
    ///
    /// # Errors
    /// Wrong length or non-finite `qd`; forward kinematics not done.
    pub fn update_velocity(&self, qd: &[f64], st: &mut ArmState) -> Result<(), RobotError> {
        self.check_joint_vector("qd", qd)?;
        self.check_state(st, 1)?;
        let mut v = Motion::zero();
        let mut b = Motion::zero();
        // The dofs in order, link by link (iterators: no index checks in the loop).
        let mut dofs = st.s.iter().zip(st.sdot.iter_mut()).zip(qd);
        for ((link, vel), bias) in self.links().iter().zip(st.vel.iter_mut()).zip(st.bias_acc.iter_mut()) {
            for ((s, sdot), &qdj) in dofs.by_ref().take(link.joints.len()) {
                let sd = v.cross_motion(s);
                *sdot = sd;
                v.add_scaled(s, qdj);
                b.add_scaled(&sd, qdj);
            }
            *vel = v;
            *bias = b;
        }
        st.qd.copy_from_slice(qd);
        st.stage = 2;
        Ok(())
    }

    /// World pose of the grasp frame (last link's pose composed with [`Arm::grasp`]).
    ///
    /// # Errors
    /// Forward kinematics not done, or a workspace of another arm.
    pub fn grasp_pose(&self, st: &ArmState) -> Result<Pose, RobotError> {
        self.check_state(st, 1)?;
        Ok(st.link_pose[self.end_link()].compose(self.grasp()))
    }

    /// The 6 x n world-frame Jacobian `[linear; angular]` of the world point `point` (m)
    /// rigidly attached to link `link`, written into `out` (6 x n, resized if needed; no
    /// allocation when already 6 x n). Columns of joints beyond `link` are zero.
    ///
    /// # Errors
    /// Bad link index; forward kinematics not done; non-finite `point`.
    pub fn point_jacobian(
        &self,
        st: &ArmState,
        link: usize,
        point: &Vector3<f64>,
        out: &mut Matrix6xX<f64>,
    ) -> Result<(), RobotError> {
        self.check_state(st, 1)?;
        self.check_link(link)?;
        self.check_point(point)?;
        if out.ncols() != self.dof() {
            *out = Matrix6xX::zeros(self.dof());
        }
        let r = point - st.origin;
        for i in 0..self.dof() {
            let col = if self.dof_link(i) <= link {
                let (lin, ang) = st.s[i].at_point(&r);
                six(&lin, &ang)
            } else {
                Vector6::zeros()
            };
            out.set_column(i, &col);
        }
        Ok(())
    }

    /// The task rows of [`Arm::point_jacobian`] as an m x n matrix (m = 6, or 3 for
    /// [`TaskSpace::Planar`]: rows `[vx, vz, wy]`). With `point` at the object reference point
    /// `O` and `link` the end link, this is the `J_k` of the load distributor (the twist of a
    /// frame on the end effector coincident with `O`). Allocates the result.
    ///
    /// # Errors
    /// As [`Arm::point_jacobian`].
    pub fn point_jacobian_task(
        &self,
        st: &ArmState,
        link: usize,
        point: &Vector3<f64>,
        task: TaskSpace,
    ) -> Result<DMatrix<f64>, RobotError> {
        let mut full = Matrix6xX::zeros(self.dof());
        self.point_jacobian(st, link, point, &mut full)?;
        let rows = task.rows();
        Ok(DMatrix::from_fn(rows.len(), self.dof(), |r, c| full[(rows[r], c)]))
    }

    /// The Jacobian of the grasp frame origin (on the last link), see [`Arm::point_jacobian`].
    ///
    /// # Errors
    /// As [`Arm::point_jacobian`].
    pub fn grasp_jacobian(&self, st: &ArmState, out: &mut Matrix6xX<f64>) -> Result<(), RobotError> {
        let p = self.grasp_pose(st)?.pos;
        self.point_jacobian(st, self.end_link(), &p, out)
    }

    /// `Jdot qdot` of the world point `point` rigidly attached to `link` (see the module
    /// docs): `[m/s^2; rad/s^2]`, world frame, at the velocities of the last
    /// [`Arm::update_velocity`].
    ///
    /// # Errors
    /// Bad link index; velocities not updated; non-finite `point`.
    pub fn point_jdot_qdot(
        &self,
        st: &ArmState,
        link: usize,
        point: &Vector3<f64>,
    ) -> Result<Vector6<f64>, RobotError> {
        self.check_state(st, 2)?;
        self.check_link(link)?;
        self.check_point(point)?;
        let r = point - st.origin;
        let b = &st.bias_acc[link];
        let v = &st.vel[link];
        let (vp, w) = v.at_point(&r);
        let lin = b.lin + b.ang.cross(&r) + w.cross(&vp);
        Ok(six(&lin, &b.ang))
    }

    /// `Jdot qdot` of the grasp frame origin.
    ///
    /// # Errors
    /// As [`Arm::point_jdot_qdot`].
    pub fn grasp_jdot_qdot(&self, st: &ArmState) -> Result<Vector6<f64>, RobotError> {
        let p = self.grasp_pose(st)?.pos;
        self.point_jdot_qdot(st, self.end_link(), &p)
    }

    /// The twist `J qdot = [v_p; w]` (m/s; rad/s), world frame, of the world point `point`
    /// attached to `link`, at the velocities of the last [`Arm::update_velocity`].
    ///
    /// # Errors
    /// Bad link index; velocities not updated; non-finite `point`.
    pub fn point_twist(&self, st: &ArmState, link: usize, point: &Vector3<f64>) -> Result<Vector6<f64>, RobotError> {
        self.check_state(st, 2)?;
        self.check_link(link)?;
        self.check_point(point)?;
        let (lin, ang) = st.vel[link].at_point(&(point - st.origin));
        Ok(six(&lin, &ang))
    }

    fn check_point(&self, p: &Vector3<f64>) -> Result<(), RobotError> {
        match p.iter().position(|v| !v.is_finite()) {
            None => Ok(()),
            Some(i) => {
                Err(RobotError::NonFinite { arm: self.name().to_owned(), what: format!("point[{i}]"), value: p[i] })
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{RngExt, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// The written-out rotation about a coordinate axis is the full product `r * axis_angle`
    /// to the last bit (`==`, which also equates the two signs of zero), for random rotations
    /// `r` and angles, zero and multiples of pi included.
    #[test]
    fn rotation_about_a_coordinate_axis_is_the_full_product_bit_for_bit() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut angles: Vec<f64> = (0..200).map(|_| rng.random_range(-7.0..7.0)).collect();
        angles.extend([0.0, -0.0, std::f64::consts::PI, -std::f64::consts::PI, 1e-300, 2.0 * std::f64::consts::PI]);
        for (n, &angle) in angles.iter().enumerate() {
            let w = Vector3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0));
            // Every tenth frame is the identity, whose exact zeros test the skipped terms.
            let r0 = if n % 10 == 0 { Matrix3::identity() } else { super::super::math::so3_exp(&w) };
            for k in 0..3 {
                let mut e = Vector3::zeros();
                e[k] = 1.0;
                let full = r0 * axis_angle(&e, angle);
                let mut fast = r0;
                rotate_about_coordinate_axis(&mut fast, k, angle);
                assert_eq!(fast, full, "axis {k}, angle {angle}");
            }
        }
    }
}
