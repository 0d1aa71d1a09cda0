//! The one place where MuJoCo's orderings and frames become ours.
//!
//! Ours (everywhere in the crate): twists `[linear; angular]`, wrenches `[force; moment]`, world
//! frame, at the object reference point `O` (the object body's origin); quaternions `(w, x, y, z)`
//! (MuJoCo's order, also what [`UnitQuaternion::new_normalize`] is given here); SI units.
//!
//! MuJoCo's (3.17):
//! - `mj_jac` / `mj_jacDot` return `jacp` and `jacr`, each 3 x nv, row-major, world frame.
//! - `xmat` / `site_xmat` are 3 x 3 row-major; `xquat` is `(w, x, y, z)`.
//! - A free joint's `qvel` / `qacc` / generalised force are `[linear; angular]` with the linear
//!   part in the world frame (velocity of the body origin) and the angular part in the body frame;
//!   its generalised force is therefore `[force (world); moment about the origin (body frame)]`.
//! - A weld equality contributes 6 constraint rows (`efc_force`, see [`weld_rows_to_object_wrench`]).

use nalgebra::{DMatrix, Matrix3, Quaternion, UnitQuaternion, Vector3, Vector6};

/// The task space (the one type of [`crate::robot`]): which components of a spatial twist /
/// wrench the scene uses.
pub use crate::robot::TaskSpace;

/// MuJoCo quaternion `(w, x, y, z)` to a unit quaternion (normalised; a zero quaternion gives NaN,
/// so validate first).
pub fn quat_from_mj(q: &[f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::new_normalize(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// A unit quaternion to MuJoCo's `(w, x, y, z)`.
pub fn quat_to_mj(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

/// MuJoCo's row-major 3 x 3 matrix (`xmat`, `site_xmat`) to a matrix.
pub fn mat3_from_mj(m: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(m)
}

/// Build the task Jacobian (m x n, world frame, `[linear; angular]` rows selected by `task`)
/// from MuJoCo's `jacp` / `jacr` (each 3 x nv row-major), keeping the dof columns `cols` in order.
///
/// # Panics
/// When `jacp` / `jacr` are not 3 x nv or a column is out of range (programming errors).
pub fn task_jacobian(jacp: &[f64], jacr: &[f64], nv: usize, cols: &[usize], task: TaskSpace) -> DMatrix<f64> {
    assert!(jacp.len() == 3 * nv && jacr.len() == 3 * nv, "jacp/jacr must be 3 x nv");
    let rows = task.rows();
    DMatrix::from_fn(rows.len(), cols.len(), |i, j| {
        let r = rows[i];
        let c = cols[j];
        assert!(c < nv, "dof column out of range");
        if r < 3 { jacp[r * nv + c] } else { jacr[(r - 3) * nv + c] }
    })
}

/// A free joint's generalised force `[f (world); m (body frame)]` (e.g. its `qfrc_inverse` or
/// `qfrc_constraint` block) to our wrench `[force; moment]` in the world frame at the body origin.
/// `rot` is the body's orientation (body to world).
pub fn free_qfrc_to_wrench(qfrc: &[f64], rot: &Matrix3<f64>) -> Vector6<f64> {
    let f = Vector3::new(qfrc[0], qfrc[1], qfrc[2]);
    let m = rot * Vector3::new(qfrc[3], qfrc[4], qfrc[5]);
    Vector6::new(f.x, f.y, f.z, m.x, m.y, m.z)
}

/// A free joint's `qvel` (or `qacc`) `[v (world); w (body)]` to our twist `[v; w]`, world frame
/// at the body origin. For `qacc` this is `[a_O; wdot]` (world), since `d/dt (R w_b) = R wdot_b`.
pub fn free_qvel_to_twist(qvel: &[f64], rot: &Matrix3<f64>) -> Vector6<f64> {
    let w = rot * Vector3::new(qvel[3], qvel[4], qvel[5]);
    Vector6::new(qvel[0], qvel[1], qvel[2], w.x, w.y, w.z)
}

/// Our twist `[v; w]` (world, at the body origin) to a free joint's `qvel` `[v; R^T w]`; also
/// maps `[a_O; wdot]` to `qacc`.
pub fn twist_to_free_qvel(twist: &Vector6<f64>, rot: &Matrix3<f64>) -> [f64; 6] {
    let wb = rot.transpose() * Vector3::new(twist[3], twist[4], twist[5]);
    [twist[0], twist[1], twist[2], wb.x, wb.y, wb.z]
}

/// The geometry of one weld equality (body semantic) at the current state, as MuJoCo 3.17's
/// `mj_instantiateEquality` sees it: body1 = the arm's end-effector body (`q0`, `x0`), body2 =
/// the object (`q1`, `x1`), `eq_data = [anchor (3), relpose pos (3), relpose quat (4), torquescale]`.
#[derive(Debug, Clone, Copy)]
pub struct WeldGeometry {
    /// Orientation of body1 (end effector), MuJoCo `(w, x, y, z)`.
    pub q0: [f64; 4],
    /// Orientation of body2 (object).
    pub q1: [f64; 4],
    /// World position of body2's origin.
    pub x1: [f64; 3],
    /// `eq_data[0..3]`: the anchor in body2's frame (m).
    pub anchor: [f64; 3],
    /// `eq_data[6..10]`: the relative orientation, `(w, x, y, z)`.
    pub relquat: [f64; 4],
    /// `eq_data[10]`: torquescale (dimensionless; MuJoCo's default 1).
    pub torquescale: f64,
}

/// The wrench (our `[force; moment]`, world frame, at the world point `o`) that one weld
/// equality applies to its body2 (the object), from that weld's 6 `efc_force` rows.
///
/// Derivation (MuJoCo 3.17 `mj_instantiateEquality`, weld, body semantic): with
/// `p0 = x0 + R0 relpos` and `p1 = x1 + R1 anchor`, the rows are
/// - translational: `J_t = Jp(body1, p0) - Jp(body2, p1)` (world frame), so `J_t^T f_t` applies
///   the force `+f_t` to body1 at `p0` and `-f_t` to body2 at `p1`;
/// - rotational: column `j` is `0.5 ts Im[q1^-1 (0, a_j) q0 r]` with `a_j` the column of
///   `Jr(body1) - Jr(body2)`. Writing `q0 r = q1 e` (`e = (ew, ev)` the error quaternion; the
///   identity when the weld is satisfied), `Im[(0, u) e] = ew u + u x ev`, so
///   `J_r = 0.5 ts E R1^T (Jr1 - Jr2)` with `E = ew I - [ev]x`, and `J_r^T f_r` applies the
///   moment `-0.5 ts R1 E^T f_r = -0.5 ts R1 (ew f_r + ev x f_r)` (world) to body2.
///
/// At the satisfied weld the rotational rows are thus the angular velocity error in body2's
/// frame scaled by `0.5 ts`: their force is a body2-frame moment divided by `0.5 ts`.
/// The result is exact at any state (not only at the satisfied weld), because it applies the
/// same Jacobian MuJoCo used; `qfrc_constraint` restricted to body2's dofs agrees.
pub fn weld_rows_to_object_wrench(efc: &[f64; 6], g: &WeldGeometry, o: &Vector3<f64>) -> Vector6<f64> {
    let f_t = Vector3::new(efc[0], efc[1], efc[2]);
    let f_r = Vector3::new(efc[3], efc[4], efc[5]);
    let q0 = quat_from_mj(&g.q0);
    let q1 = quat_from_mj(&g.q1);
    let r = quat_from_mj(&g.relquat);
    // Error quaternion e = q1^-1 q0 r (identity at the satisfied weld).
    let e = (q1.inverse() * q0 * r).into_inner();
    let ev = Vector3::new(e.i, e.j, e.k);
    let rot1 = q1.to_rotation_matrix().into_inner();
    let anchor = Vector3::new(g.anchor[0], g.anchor[1], g.anchor[2]);
    let p1 = Vector3::new(g.x1[0], g.x1[1], g.x1[2]) + rot1 * anchor;
    let force = -f_t;
    let pure = -0.5 * g.torquescale * (rot1 * (e.w * f_r + ev.cross(&f_r)));
    let moment = (p1 - o).cross(&force) + pure;
    Vector6::new(force.x, force.y, force.z, moment.x, moment.y, moment.z)
}

/// Weld residual of one weld (body semantic) from the two bodies' poses, as MuJoCo measures it:
/// returns `(|p0 - p1|` in m, `|Im(q1^-1 q0 r)|` (dimensionless, sin of half the angle)`)`.
/// `x0`, `q0`: body1; `x1`, `q1`: body2; `eq_data` as in [`WeldGeometry`].
pub fn weld_residual(x0: &[f64; 3], q0: &[f64; 4], x1: &[f64; 3], q1: &[f64; 4], eq_data: &[f64]) -> (f64, f64) {
    let uq0 = quat_from_mj(q0);
    let uq1 = quat_from_mj(q1);
    let relpos = Vector3::new(eq_data[3], eq_data[4], eq_data[5]);
    let anchor = Vector3::new(eq_data[0], eq_data[1], eq_data[2]);
    let p0 = Vector3::from(*x0) + uq0 * relpos;
    let p1 = Vector3::from(*x1) + uq1 * anchor;
    let r = quat_from_mj(&[eq_data[6], eq_data[7], eq_data[8], eq_data[9]]);
    let e = (uq1.inverse() * uq0 * r).into_inner();
    ((p0 - p1).norm(), Vector3::new(e.i, e.j, e.k).norm())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_rows_are_x_z_ry() {
        let v = Vector6::new(1.0, 2.0, 3.0, 4.0, 5.0, 6.0);
        assert_eq!(TaskSpace::Planar.select(&v).as_slice(), &[1.0, 3.0, 5.0]);
        let back = TaskSpace::Planar.embed(&TaskSpace::Planar.select(&v));
        assert_eq!(back, Vector6::new(1.0, 0.0, 3.0, 0.0, 5.0, 0.0));
    }

    #[test]
    fn free_joint_round_trip() {
        let q = UnitQuaternion::from_euler_angles(0.3, -0.2, 1.1);
        let rot = q.to_rotation_matrix().into_inner();
        let t = Vector6::new(0.1, 0.2, 0.3, -1.0, 0.5, 2.0);
        let qv = twist_to_free_qvel(&t, &rot);
        assert!((free_qvel_to_twist(&qv, &rot) - t).norm() < 1e-14);
        assert_eq!(quat_to_mj(&quat_from_mj(&quat_to_mj(&q))), quat_to_mj(&q));
    }
}
