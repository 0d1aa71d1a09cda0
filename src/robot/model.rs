//! The native arm model: a serial chain of rigid links from a base fixed in the world to the
//! end link that carries the grasp frame, and its per-evaluation workspace [`ArmState`].
//!
//! Joint transforms follow MuJoCo's `mj_kinematics` exactly: a link's frame is first placed
//! at `pos`/`rot` in its parent's frame (the base frame for the first link); then each of its
//! joints, in order, acts on the frame produced by the joints before it:
//! - hinge: rotation by `q - qpos0` (rad) about `axis` through the point `anchor` (both in
//!   the current body frame);
//! - slide: translation by `q - qpos0` (m) along `axis`.
//!
//! A link may have no joints (a rigid extension of its parent). Joint-space quantities are
//! ordered link by link, joints in order: the same order as MuJoCo's dofs of the chain.

use nalgebra::{DVector, Matrix3, Vector3, Vector6};

use super::error::RobotError;
use super::math::{Force, Motion, Pose, SpatialInertia, quat_to_matrix};

/// The kind of a one-degree-of-freedom joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointKind {
    /// Revolute: `q` in rad, generalised force in N m.
    Hinge,
    /// Prismatic: `q` in m, generalised force in N.
    Slide,
}

/// One joint of a link.
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Name (MuJoCo's joint name, e.g. `a0_j3`), used in every message.
    pub name: String,
    /// Hinge or slide.
    pub kind: JointKind,
    /// Joint axis (unit vector after [`Arm::new`] normalises it), current body frame.
    pub axis: Vector3<f64>,
    /// A point on a hinge axis (m), body frame (MuJoCo `jnt_pos`; unused by slides).
    pub anchor: Vector3<f64>,
    /// Reference position (rad or m; MuJoCo `qpos0`, the joint's `ref`): the transform uses
    /// `q - qpos0`.
    pub qpos0: f64,
    /// Armature (rotor) inertia (kg m^2 or kg), added to the mass-matrix diagonal.
    pub armature: f64,
    /// Viscous damping coefficient (N m s/rad or N s/m). MuJoCo's passive force is
    /// `-damping * qdot`, so the torque *needed* includes `+damping * qdot`.
    pub damping: f64,
    /// Position limits `(lower, upper)` when the joint is limited (rad or m; from a MuJoCo
    /// model, `jnt_range` when `jnt_limited`, read by `sim::native`). Used by the inverse
    /// kinematics (`respect_limits`), the reach check, `validate` and the controller's
    /// null-space limit avoidance (`robot::control`); MuJoCo enforces them in the simulation.
    pub limits: Option<(f64, f64)>,
}

impl Joint {
    /// A joint with no armature, damping or limits and `qpos0 = 0`.
    pub fn new(name: impl Into<String>, kind: JointKind, axis: Vector3<f64>, anchor: Vector3<f64>) -> Self {
        Joint { name: name.into(), kind, axis, anchor, qpos0: 0.0, armature: 0.0, damping: 0.0, limits: None }
    }
}

/// One rigid link (MuJoCo body) of the chain.
#[derive(Debug, Clone, PartialEq)]
pub struct Link {
    /// Name (MuJoCo's body name, e.g. `a0_l3`).
    pub name: String,
    /// Position (m) of the body frame in the parent frame, before the link's joints act.
    pub pos: Vector3<f64>,
    /// Orientation of the body frame in the parent frame (parent <- body), before the joints.
    pub rot: Matrix3<f64>,
    /// The link's joints, applied in order (may be empty).
    pub joints: Vec<Joint>,
    /// Mass (kg), >= 0.
    pub mass: f64,
    /// Centre of mass (m), body frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass, body-frame axes (kg m^2), symmetric
    /// positive semi-definite.
    pub inertia: Matrix3<f64>,
}

impl Link {
    /// A link from MuJoCo-style arrays: `pos`/`quat` relative to the parent, the inertial frame
    /// `ipos`/`iquat` and the principal moments `diag_inertia` in that frame. Quaternions are
    /// `(w, x, y, z)`; the inertia becomes `R_i diag(diag_inertia) R_i^T` in the body frame.
    #[allow(clippy::too_many_arguments)]
    pub fn from_principal(
        name: impl Into<String>,
        pos: [f64; 3],
        quat: [f64; 4],
        joints: Vec<Joint>,
        mass: f64,
        ipos: [f64; 3],
        iquat: [f64; 4],
        diag_inertia: [f64; 3],
    ) -> Self {
        let ri = quat_to_matrix(iquat);
        let d = Matrix3::from_diagonal(&Vector3::from(diag_inertia));
        Link {
            name: name.into(),
            pos: Vector3::from(pos),
            rot: quat_to_matrix(quat),
            joints,
            mass,
            com: Vector3::from(ipos),
            inertia: ri * d * ri.transpose(),
        }
    }
}

/// Which rows of a `[linear; angular]` 6-vector a task uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TaskSpace {
    /// All six: `[vx, vy, vz, wx, wy, wz]` (m = 6).
    #[default]
    Spatial,
    /// Motion in the world x-z plane: `[vx, vz, wy]`, rows 0, 2 and 4 (m = 3); wrenches
    /// `[fx, fz, my]`.
    Planar,
}

impl TaskSpace {
    /// Indices into a spatial 6-vector `[linear; angular]` of the task rows, in task order.
    pub fn rows(self) -> &'static [usize] {
        match self {
            TaskSpace::Spatial => &[0, 1, 2, 3, 4, 5],
            TaskSpace::Planar => &[0, 2, 4],
        }
    }

    /// The task dimension m (6 or 3).
    pub fn dim(self) -> usize {
        self.rows().len()
    }

    /// The task components (m-vector) of a spatial 6-vector `[linear; angular]`.
    pub fn select(self, v: &Vector6<f64>) -> DVector<f64> {
        DVector::from_iterator(self.dim(), self.rows().iter().map(|&r| v[r]))
    }

    /// The spatial 6-vector with the task components of `v` (m-vector) and zeros elsewhere.
    ///
    /// # Panics
    /// When `v.len() != self.dim()` (a programming error inside the crate).
    pub fn embed(self, v: &DVector<f64>) -> Vector6<f64> {
        assert_eq!(v.len(), self.dim(), "task vector length");
        let mut out = Vector6::zeros();
        for (i, &r) in self.rows().iter().enumerate() {
            out[r] = v[i];
        }
        out
    }
}

/// A link's `pos` in its parent frame, as [`Arm::forward_kinematics`] uses it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Offset {
    /// Exactly zero.
    Zero,
    /// On the parent's coordinate axis `k` (0, 1, 2): the other two entries exactly zero.
    Axis(usize),
    /// Anything else.
    General,
}

/// A serial arm: base pose, links, grasp frame, gravity. Immutable after [`Arm::new`]
/// validated it; to study model errors, copy [`Arm::links`], change them and build anew.
#[derive(Debug, Clone, PartialEq)]
pub struct Arm {
    name: String,
    base: Pose,
    links: Vec<Link>,
    grasp: Pose,
    gravity: Vector3<f64>,
    dof_link: Vec<usize>,
    dof_joint: Vec<(usize, usize)>,
    /// Per dof, for [`Arm::forward_kinematics`]: the coordinate axis (0, 1, 2) the joint's unit
    /// axis is exactly, if it is one, and whether its anchor is exactly zero.
    pub(crate) fk_shape: Vec<(Option<usize>, bool)>,
    /// Per link, for [`Arm::forward_kinematics`]: whether its `rot` is exactly the identity, and
    /// the shape of its `pos`.
    pub(crate) link_shape: Vec<(bool, Offset)>,
    mj_dof: Vec<usize>,
    mj_qpos: Vec<usize>,
}

impl Arm {
    /// Validate and build an arm.
    ///
    /// - `base`: world pose of the base frame (the parent of `links[0]`);
    /// - `links`: the chain, parent first; joint axes are normalised here;
    /// - `grasp`: the grasp frame relative to the last link's body frame;
    /// - `gravity`: gravitational acceleration (m/s^2), world frame (MuJoCo `opt.gravity`).
    ///
    /// # Errors
    /// [`RobotError::InvalidModel`] naming the link or joint for a non-finite number, a
    /// negative mass or armature or damping, a zero axis, an empty chain, or a non-rotation.
    pub fn new(
        name: impl Into<String>,
        base: Pose,
        mut links: Vec<Link>,
        grasp: Pose,
        gravity: Vector3<f64>,
    ) -> Result<Self, RobotError> {
        let name = name.into();
        let bad = |item: String, reason: &str| RobotError::InvalidModel {
            arm: name.clone(),
            item,
            reason: reason.to_owned(),
        };
        if links.is_empty() {
            return Err(bad("links".into(), "the chain has no links"));
        }
        let is_rotation =
            |r: &Matrix3<f64>| (r * r.transpose() - Matrix3::identity()).norm() < 1e-9 && r.determinant() > 0.0;
        if !base.is_finite() || !is_rotation(&base.rot) {
            return Err(bad("base pose".into(), "must be finite with a proper rotation"));
        }
        if !grasp.is_finite() || !is_rotation(&grasp.rot) {
            return Err(bad("grasp frame".into(), "must be finite with a proper rotation"));
        }
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(bad("gravity".into(), "must be finite"));
        }
        let mut dof_link = Vec::new();
        let mut dof_joint = Vec::new();
        for (li, link) in links.iter_mut().enumerate() {
            let item = format!("link `{}`", link.name);
            let finite = link.pos.iter().chain(link.rot.iter()).chain(link.com.iter()).chain(link.inertia.iter());
            if !finite.copied().chain([link.mass]).all(f64::is_finite) {
                return Err(bad(item, "has a non-finite pose or inertial parameter"));
            }
            if !is_rotation(&link.rot) {
                return Err(bad(item, "`rot` is not a proper rotation"));
            }
            if link.mass < 0.0 {
                return Err(bad(item, "mass is negative"));
            }
            if (link.inertia - link.inertia.transpose()).norm() > 1e-12 * (1.0 + link.inertia.norm()) {
                return Err(bad(item, "inertia is not symmetric"));
            }
            for (ji, j) in link.joints.iter_mut().enumerate() {
                let item = format!("joint `{}`", j.name);
                let nums = j.axis.iter().chain(j.anchor.iter()).copied().chain([j.qpos0, j.armature, j.damping]);
                if !nums.chain(j.limits.map_or([0.0; 2], |(a, b)| [a, b])).all(f64::is_finite) {
                    return Err(bad(item, "has a non-finite parameter"));
                }
                let n = j.axis.norm();
                if n < 1e-12 {
                    return Err(bad(item, "axis is zero"));
                }
                j.axis /= n;
                if j.armature < 0.0 || j.damping < 0.0 {
                    return Err(bad(item, "armature and damping must be >= 0"));
                }
                if let Some((lo, hi)) = j.limits
                    && lo > hi
                {
                    return Err(bad(item, "lower limit exceeds upper limit"));
                }
                dof_link.push(li);
                dof_joint.push((li, ji));
            }
        }
        let fk_shape = dof_joint
            .iter()
            .map(|&(l, j)| {
                let jt = &links[l].joints[j];
                let unit = (0..3).find(|&k| jt.axis[k] == 1.0 && (0..3).all(|i| i == k || jt.axis[i] == 0.0));
                (unit, jt.anchor == Vector3::zeros())
            })
            .collect();
        let link_shape = links
            .iter()
            .map(|l| {
                let nonzero: Vec<usize> = (0..3).filter(|&k| l.pos[k] != 0.0).collect();
                let pos = match nonzero.as_slice() {
                    [] => Offset::Zero,
                    [k] => Offset::Axis(*k),
                    _ => Offset::General,
                };
                (l.rot == Matrix3::identity(), pos)
            })
            .collect();
        Ok(Arm { name, base, links, grasp, gravity, dof_link, dof_joint, fk_shape, link_shape, mj_dof: Vec::new(), mj_qpos: Vec::new() })
    }

    /// Record, for each joint, its dof address (`qvel` index) and `qpos` address in the MuJoCo
    /// model it was built from (metadata for the bridge and the tests; never used in
    /// computation).
    ///
    /// # Errors
    /// [`RobotError::Dimension`] when either list does not have one entry per joint.
    pub fn with_mujoco_indices(mut self, mj_dof: Vec<usize>, mj_qpos: Vec<usize>) -> Result<Self, RobotError> {
        if mj_dof.len() != self.dof() {
            return Err(self.dim_err("mj_dof", self.dof(), mj_dof.len()));
        }
        if mj_qpos.len() != self.dof() {
            return Err(self.dim_err("mj_qpos", self.dof(), mj_qpos.len()));
        }
        self.mj_dof = mj_dof;
        self.mj_qpos = mj_qpos;
        Ok(self)
    }

    /// The arm's name (e.g. `a0`).
    pub fn name(&self) -> &str {
        &self.name
    }
    /// World pose of the base frame.
    pub fn base(&self) -> &Pose {
        &self.base
    }
    /// The links, base side first.
    pub fn links(&self) -> &[Link] {
        &self.links
    }
    /// The grasp frame relative to the last link's body frame.
    pub fn grasp(&self) -> &Pose {
        &self.grasp
    }
    /// Gravitational acceleration (m/s^2), world frame.
    pub fn gravity(&self) -> &Vector3<f64> {
        &self.gravity
    }
    /// Number of joints n (degrees of freedom).
    pub fn dof(&self) -> usize {
        self.dof_link.len()
    }
    /// Index of the last link (the one carrying the grasp frame).
    pub fn end_link(&self) -> usize {
        self.links.len() - 1
    }
    /// The link that joint (dof) `i` moves.
    pub fn dof_link(&self, i: usize) -> usize {
        self.dof_link[i]
    }
    /// Joint `i` (dof order).
    pub fn joint(&self, i: usize) -> &Joint {
        let (l, j) = self.dof_joint[i];
        &self.links[l].joints[j]
    }
    /// MuJoCo dof (`qvel`) address of each joint (empty unless set by
    /// [`Arm::with_mujoco_indices`]).
    pub fn mujoco_dofs(&self) -> &[usize] {
        &self.mj_dof
    }
    /// MuJoCo `qpos` address of each joint (empty unless set by [`Arm::with_mujoco_indices`]).
    pub fn mujoco_qpos(&self) -> &[usize] {
        &self.mj_qpos
    }
    /// Joint names in dof order.
    pub fn joint_names(&self) -> Vec<String> {
        (0..self.dof()).map(|i| self.joint(i).name.clone()).collect()
    }

    /// A fresh workspace sized for this arm (the only allocation; reuse it).
    pub fn state(&self) -> ArmState {
        ArmState::new(self.links.len(), self.dof())
    }

    pub(crate) fn dim_err(&self, what: &'static str, expected: usize, got: usize) -> RobotError {
        RobotError::Dimension { arm: self.name.clone(), what, expected, got }
    }

    /// Check a joint-space argument: length n and finite entries.
    pub(crate) fn check_joint_vector(&self, what: &'static str, v: &[f64]) -> Result<(), RobotError> {
        if v.len() != self.dof() {
            return Err(self.dim_err(what, self.dof(), v.len()));
        }
        super::error::check_finite_named(&self.name, what, v, &|i| self.joint(i).name.clone())
    }

    pub(crate) fn check_state(&self, st: &ArmState, needed_stage: u8) -> Result<(), RobotError> {
        if st.link_pose.len() != self.links.len() || st.n != self.dof() {
            return Err(RobotError::StateMismatch {
                arm: self.name.clone(),
                expected: self.links.len(),
                got: st.link_pose.len(),
            });
        }
        if st.stage < needed_stage {
            let needed = if needed_stage <= 1 { "forward_kinematics" } else { "update_velocity" };
            return Err(RobotError::StateNotReady { arm: self.name.clone(), needed });
        }
        Ok(())
    }

    pub(crate) fn check_link(&self, link: usize) -> Result<(), RobotError> {
        if link >= self.links.len() {
            return Err(RobotError::LinkIndex { arm: self.name.clone(), index: link, links: self.links.len() });
        }
        Ok(())
    }
}

/// The workspace of one arm: results of the last [`Arm::forward_kinematics`] (stage 1) and
/// [`Arm::update_velocity`] (stage 2), and scratch for the dynamics. Made by [`Arm::state`];
/// all buffers are allocated once, so the hot loop does not allocate.
///
/// Spatial quantities are kept in world axes about the arm's base origin `o` (absolute
/// coordinates; Featherstone (2008) ch. 2), which keeps lever arms short.
#[derive(Debug, Clone)]
pub struct ArmState {
    pub(crate) n: usize,
    pub(crate) stage: u8,
    pub(crate) origin: Vector3<f64>,
    pub(crate) q: Vec<f64>,
    pub(crate) qd: Vec<f64>,
    pub(crate) link_pose: Vec<Pose>,
    pub(crate) inertia: Vec<SpatialInertia>,
    pub(crate) joint_axis: Vec<Vector3<f64>>,
    pub(crate) joint_anchor: Vec<Vector3<f64>>,
    pub(crate) s: Vec<Motion>,
    pub(crate) sdot: Vec<Motion>,
    pub(crate) vel: Vec<Motion>,
    pub(crate) bias_acc: Vec<Motion>,
    pub(crate) acc: Vec<Motion>,
    pub(crate) force: Vec<Force>,
    pub(crate) composite: Vec<SpatialInertia>,
}

impl ArmState {
    fn new(nlinks: usize, n: usize) -> Self {
        ArmState {
            n,
            stage: 0,
            origin: Vector3::zeros(),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            link_pose: vec![Pose::identity(); nlinks],
            inertia: vec![SpatialInertia::default(); nlinks],
            joint_axis: vec![Vector3::zeros(); n],
            joint_anchor: vec![Vector3::zeros(); n],
            s: vec![Motion::zero(); n],
            sdot: vec![Motion::zero(); n],
            vel: vec![Motion::zero(); nlinks],
            bias_acc: vec![Motion::zero(); nlinks],
            acc: vec![Motion::zero(); nlinks],
            force: vec![Force::zero(); nlinks],
            composite: vec![SpatialInertia::default(); nlinks],
        }
    }

    /// The joint positions of the last forward kinematics.
    pub fn q(&self) -> &[f64] {
        &self.q
    }
    /// The joint velocities of the last velocity update.
    pub fn qd(&self) -> &[f64] {
        &self.qd
    }
    /// World pose of link `i`'s body frame (MuJoCo `xpos`/`xquat`) after forward kinematics;
    /// `None` when out of range or before [`Arm::forward_kinematics`].
    pub fn link_pose(&self, i: usize) -> Option<&Pose> {
        if self.stage >= 1 { self.link_pose.get(i) } else { None }
    }
    /// World joint axis of joint `i` (MuJoCo `xaxis`) after forward kinematics.
    pub fn joint_axis(&self, i: usize) -> Option<&Vector3<f64>> {
        if self.stage >= 1 { self.joint_axis.get(i) } else { None }
    }
    /// World anchor of joint `i` (m; MuJoCo `xanchor`) after forward kinematics.
    pub fn joint_anchor(&self, i: usize) -> Option<&Vector3<f64>> {
        if self.stage >= 1 { self.joint_anchor.get(i) } else { None }
    }
}
