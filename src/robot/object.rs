//! The held object: a rigid body with reference point `O` (its body-frame origin), and the
//! wrench the arms must apply together to move it (Newton-Euler, THEORY.md (22)).
//!
//! With the object pose `(R, p_O)`, twist `[v_O; w]` and acceleration `[a_O; wdot]` of `O`
//! (world frame; `a_O` the classical acceleration of the material point `O`), the centre of
//! mass at `c = R c_b` from `O`, and `I_w = R I_c R^T` the inertia about the centre of mass:
//!
//! - `a_c = a_O + wdot x c + w x (w x c)` (acceleration of the centre of mass),
//! - `f = m (a_c - g)`,
//! - `n_c = I_w wdot + w x (I_w w)` (Euler's equation about the centre of mass),
//! - `w_obj = [f; n_c + c x f]`, the moment transferred to `O`.
//!
//! With `c = 0` this is `[m (a_O - g); I_w wdot + w x (I_w w)]`.
//!
//! Planar objects move in the world x-z plane with task coordinates `[x, z, ry]` (position of
//! `O` and rotation about world +y), twists `[vx, vz, wy]` and wrenches `[fx, fz, my]`.

use nalgebra::{Matrix3, Vector3, Vector6};

use super::error::RobotError;
use super::math::{Pose, quat_to_matrix};
use super::model::TaskSpace;

/// How the object moves in its MuJoCo model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ObjectKind {
    /// A free joint: 6 degrees of freedom, m = 6.
    Free,
    /// Slides along world x and z and a hinge about world y through `O`, m = 3. `origin`
    /// (m) is the world position of `O` at zero joint positions (the task coordinates are
    /// `x = origin.x + q_x`, `z = origin.z + q_z`, `ry = q_ry`, and `O` stays at
    /// `y = origin.y`).
    Planar {
        /// World position of `O` at zero joint positions (m).
        origin: Vector3<f64>,
    },
}

/// The object's motion at one instant: pose, twist `[v_O; w]` (m/s; rad/s) and acceleration
/// `[a_O; wdot]` (m/s^2; rad/s^2) of `O`, world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RigidMotion {
    /// Pose of the body frame (origin `O`), world frame.
    pub pose: Pose,
    /// `[v_O; w]` (m/s; rad/s), world frame.
    pub twist: Vector6<f64>,
    /// `[a_O; wdot]` (m/s^2; rad/s^2), world frame; `a_O` is the classical acceleration of
    /// the material point `O`.
    pub accel: Vector6<f64>,
}

impl RigidMotion {
    /// The object at rest at `pose`.
    pub fn at_rest(pose: Pose) -> Self {
        RigidMotion { pose, twist: Vector6::zeros(), accel: Vector6::zeros() }
    }

    /// The motion of a frame rigidly attached to this body at `offset` (its pose in the body
    /// frame): pose `T offset`, twist `[v_O + w x r; w]` and acceleration
    /// `[a_O + wdot x r + w x (w x r); wdot]`, with `r = R offset.pos` (the last term is the
    /// centripetal acceleration of the offset point).
    pub fn of_attached_frame(&self, offset: &Pose) -> RigidMotion {
        let pose = self.pose.compose(offset);
        let r = pose.pos - self.pose.pos;
        let v: Vector3<f64> = self.twist.fixed_rows::<3>(0).into();
        let w: Vector3<f64> = self.twist.fixed_rows::<3>(3).into();
        let a: Vector3<f64> = self.accel.fixed_rows::<3>(0).into();
        let wd: Vector3<f64> = self.accel.fixed_rows::<3>(3).into();
        let vp = v + w.cross(&r);
        let ap = a + wd.cross(&r) + w.cross(&w.cross(&r));
        RigidMotion {
            pose,
            twist: Vector6::new(vp.x, vp.y, vp.z, w.x, w.y, w.z),
            accel: Vector6::new(ap.x, ap.y, ap.z, wd.x, wd.y, wd.z),
        }
    }

    /// Whether every number is finite.
    pub fn is_finite(&self) -> bool {
        self.pose.is_finite() && self.twist.iter().chain(self.accel.iter()).all(|v| v.is_finite())
    }
}

/// Planar motion in the world x-z plane: coordinates `[x, z, ry]` (m, m, rad), velocity
/// `[vx, vz, wy]` and acceleration `[ax, az, wydot]` of `O`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlanarMotion {
    /// `[x, z, ry]` (m, m, rad): world x and z of `O`, rotation about world +y.
    pub x: Vector3<f64>,
    /// `[vx, vz, wy]` (m/s, m/s, rad/s).
    pub v: Vector3<f64>,
    /// `[ax, az, wydot]` (m/s^2, m/s^2, rad/s^2).
    pub a: Vector3<f64>,
}

impl PlanarMotion {
    /// The same motion as a [`RigidMotion`], with `O` at height `y` (m) out of the plane.
    /// The orientation is the rotation by `ry` about world +y.
    pub fn to_rigid(&self, y: f64) -> RigidMotion {
        let (s, c) = self.x.z.sin_cos();
        let rot = Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c);
        RigidMotion {
            pose: Pose { rot, pos: Vector3::new(self.x.x, y, self.x.y) },
            twist: Vector6::new(self.v.x, 0.0, self.v.y, 0.0, self.v.z, 0.0),
            accel: Vector6::new(self.a.x, 0.0, self.a.y, 0.0, self.a.z, 0.0),
        }
    }
}

/// The held rigid object.
#[derive(Debug, Clone, PartialEq)]
pub struct RigidObject {
    /// Name (MuJoCo body name, `object`).
    pub name: String,
    /// Mass (kg), >= 0.
    pub mass: f64,
    /// Centre of mass relative to `O` (m), object frame.
    pub com: Vector3<f64>,
    /// Rotational inertia about the centre of mass (kg m^2), object-frame axes.
    pub inertia: Matrix3<f64>,
    /// Free or planar.
    pub kind: ObjectKind,
}

impl RigidObject {
    /// Validate and build an object.
    ///
    /// # Errors
    /// [`RobotError::InvalidObject`] for a non-finite number, a negative mass or an inertia
    /// that is not symmetric.
    pub fn new(
        name: impl Into<String>,
        mass: f64,
        com: Vector3<f64>,
        inertia: Matrix3<f64>,
        kind: ObjectKind,
    ) -> Result<Self, RobotError> {
        let name = name.into();
        let bad = |reason: &str| RobotError::InvalidObject { object: name.clone(), reason: reason.to_owned() };
        let origin = match kind {
            ObjectKind::Planar { origin } => origin,
            ObjectKind::Free => Vector3::zeros(),
        };
        let all = com.iter().chain(inertia.iter()).chain(origin.iter()).copied().chain([mass]);
        if !all.into_iter().all(f64::is_finite) {
            return Err(bad("mass, centre of mass, inertia and origin must be finite"));
        }
        if mass < 0.0 {
            return Err(bad("mass is negative"));
        }
        if (inertia - inertia.transpose()).norm() > 1e-12 * (1.0 + inertia.norm()) {
            return Err(bad("inertia is not symmetric"));
        }
        Ok(RigidObject { name, mass, com, inertia, kind })
    }

    /// An object from MuJoCo-style inertial data: `ipos`, `iquat` `(w, x, y, z)` and the
    /// principal moments `diag_inertia` (kg m^2) in that frame.
    ///
    /// # Errors
    /// As [`RigidObject::new`].
    pub fn from_principal(
        name: impl Into<String>,
        mass: f64,
        ipos: [f64; 3],
        iquat: [f64; 4],
        diag_inertia: [f64; 3],
        kind: ObjectKind,
    ) -> Result<Self, RobotError> {
        let ri = quat_to_matrix(iquat);
        let ic = ri * Matrix3::from_diagonal(&Vector3::from(diag_inertia)) * ri.transpose();
        RigidObject::new(name, mass, Vector3::from(ipos), ic, kind)
    }

    /// The task space of this object (6-D for free, planar x-z for planar).
    pub fn task_space(&self) -> TaskSpace {
        match self.kind {
            ObjectKind::Free => TaskSpace::Spatial,
            ObjectKind::Planar { .. } => TaskSpace::Planar,
        }
    }

    /// The Newton-Euler wrench `w_obj = [f; n_O]` (N; N m) at `O`, world frame, that the
    /// arms must apply together for the object to have `motion` under `gravity` (m/s^2,
    /// world frame); see the module docs.
    ///
    /// # Errors
    /// [`RobotError::InvalidObject`] when `motion` or `gravity` is not finite.
    pub fn wrench(&self, motion: &RigidMotion, gravity: &Vector3<f64>) -> Result<Vector6<f64>, RobotError> {
        if !motion.is_finite() || !gravity.iter().all(|g| g.is_finite()) {
            return Err(RobotError::InvalidObject {
                object: self.name.clone(),
                reason: "the motion and gravity must be finite".to_owned(),
            });
        }
        let r = &motion.pose.rot;
        let c = r * self.com;
        let iw = r * self.inertia * r.transpose();
        let w: Vector3<f64> = motion.twist.fixed_rows::<3>(3).into();
        let a: Vector3<f64> = motion.accel.fixed_rows::<3>(0).into();
        let wd: Vector3<f64> = motion.accel.fixed_rows::<3>(3).into();
        let ac = a + wd.cross(&c) + w.cross(&w.cross(&c));
        let f = (ac - gravity) * self.mass;
        let n = iw * wd + w.cross(&(iw * w)) + c.cross(&f);
        Ok(Vector6::new(f.x, f.y, f.z, n.x, n.y, n.z))
    }

    /// The planar wrench `[fx, fz, my]` (N, N, N m) at `O` for planar motion (rows 0, 2, 4 of
    /// [`RigidObject::wrench`] with `O` at the object's `origin.y`, or `y = 0` for a free
    /// object).
    ///
    /// # Errors
    /// As [`RigidObject::wrench`].
    pub fn planar_wrench(&self, motion: &PlanarMotion, gravity: &Vector3<f64>) -> Result<Vector3<f64>, RobotError> {
        let y = match self.kind {
            ObjectKind::Planar { origin } => origin.y,
            ObjectKind::Free => 0.0,
        };
        let w = self.wrench(&motion.to_rigid(y), gravity)?;
        Ok(Vector3::new(w[0], w[2], w[4]))
    }
}
