//! Rigid-body geometry: poses, SO(3) exponential and logarithm, the SE(3) pose error, and the
//! spatial-vector helpers used by the recursive algorithms.
//!
//! Rotations are 3x3 matrices `R` mapping body-frame coordinates to world coordinates
//! (`x_world = R x_body + p`). Quaternions are MuJoCo's `(w, x, y, z)` and are normalised
//! on input. The spatial-vector algebra follows Featherstone, *Rigid Body Dynamics
//! Algorithms* (2008), ch. 2 (motion and force vectors, their cross products, spatial
//! inertia and the parallel-axis theorem), written with separate angular and linear 3-vectors so that no
//! `[angular; linear]` 6-vector ever leaks into the public API.

use nalgebra::{Matrix3, Vector3, Vector6};

/// A rigid transform: orientation `rot` (body to world) and position `pos` (m), world frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    /// Rotation matrix, body-frame coordinates to world coordinates (orthonormal, det +1).
    pub rot: Matrix3<f64>,
    /// Position of the frame origin (m), world frame.
    pub pos: Vector3<f64>,
}

impl Default for Pose {
    fn default() -> Self {
        Pose::identity()
    }
}

impl Pose {
    /// The identity transform.
    pub fn identity() -> Self {
        Pose { rot: Matrix3::identity(), pos: Vector3::zeros() }
    }

    /// A pose from a rotation matrix and a position (m).
    pub fn new(rot: Matrix3<f64>, pos: Vector3<f64>) -> Self {
        Pose { rot, pos }
    }

    /// A pose from MuJoCo arrays: position (m) and quaternion `(w, x, y, z)` (normalised here).
    pub fn from_pos_quat(pos: [f64; 3], quat: [f64; 4]) -> Self {
        Pose { rot: quat_to_matrix(quat), pos: Vector3::from(pos) }
    }

    /// `self * other`: the pose of a frame given relative to `self`'s frame, in `self`'s parent.
    pub fn compose(&self, other: &Pose) -> Pose {
        Pose { rot: self.rot * other.rot, pos: self.pos + self.rot * other.pos }
    }

    /// The inverse transform.
    pub fn inverse(&self) -> Pose {
        let rt = self.rot.transpose();
        Pose { rot: rt, pos: -(rt * self.pos) }
    }

    /// Map a point given in this frame to the parent (world) frame.
    pub fn transform_point(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.pos + self.rot * p
    }

    /// The orientation as a unit quaternion `(w, x, y, z)` with `w >= 0`.
    pub fn quat(&self) -> [f64; 4] {
        matrix_to_quat(&self.rot)
    }

    /// Whether every entry is finite.
    pub fn is_finite(&self) -> bool {
        self.rot.iter().chain(self.pos.iter()).all(|v| v.is_finite())
    }
}

/// The skew-symmetric matrix `[v]x` with `[v]x w = v x w`.
pub fn skew(v: &Vector3<f64>) -> Matrix3<f64> {
    Matrix3::new(0.0, -v.z, v.y, v.z, 0.0, -v.x, -v.y, v.x, 0.0)
}

/// Rotation matrix of the unit quaternion `q = (w, x, y, z)` (normalised here; a zero
/// quaternion gives the identity, as in MuJoCo's `mju_normalize4`).
pub fn quat_to_matrix(q: [f64; 4]) -> Matrix3<f64> {
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if n.is_nan() || n <= 0.0 || !n.is_finite() {
        return Matrix3::identity();
    }
    let (w, x, y, z) = (q[0] / n, q[1] / n, q[2] / n, q[3] / n);
    Matrix3::new(
        1.0 - 2.0 * (y * y + z * z),
        2.0 * (x * y - w * z),
        2.0 * (x * z + w * y),
        2.0 * (x * y + w * z),
        1.0 - 2.0 * (x * x + z * z),
        2.0 * (y * z - w * x),
        2.0 * (x * z - w * y),
        2.0 * (y * z + w * x),
        1.0 - 2.0 * (x * x + y * y),
    )
}

/// Unit quaternion `(w, x, y, z)` of a rotation matrix, `w >= 0` (Shepperd's method: the
/// largest of the four squared components is taken first, so it is accurate for all angles).
pub fn matrix_to_quat(r: &Matrix3<f64>) -> [f64; 4] {
    let tr = r[(0, 0)] + r[(1, 1)] + r[(2, 2)];
    let mut q = if tr >= r[(0, 0)].max(r[(1, 1)]).max(r[(2, 2)]) {
        let s = 2.0 * (1.0 + tr).sqrt();
        [0.25 * s, (r[(2, 1)] - r[(1, 2)]) / s, (r[(0, 2)] - r[(2, 0)]) / s, (r[(1, 0)] - r[(0, 1)]) / s]
    } else if r[(0, 0)] >= r[(1, 1)] && r[(0, 0)] >= r[(2, 2)] {
        let s = 2.0 * (1.0 + r[(0, 0)] - r[(1, 1)] - r[(2, 2)]).sqrt();
        [(r[(2, 1)] - r[(1, 2)]) / s, 0.25 * s, (r[(0, 1)] + r[(1, 0)]) / s, (r[(0, 2)] + r[(2, 0)]) / s]
    } else if r[(1, 1)] >= r[(2, 2)] {
        let s = 2.0 * (1.0 - r[(0, 0)] + r[(1, 1)] - r[(2, 2)]).sqrt();
        [(r[(0, 2)] - r[(2, 0)]) / s, (r[(0, 1)] + r[(1, 0)]) / s, 0.25 * s, (r[(1, 2)] + r[(2, 1)]) / s]
    } else {
        let s = 2.0 * (1.0 - r[(0, 0)] - r[(1, 1)] + r[(2, 2)]).sqrt();
        [(r[(1, 0)] - r[(0, 1)]) / s, (r[(0, 2)] + r[(2, 0)]) / s, (r[(1, 2)] + r[(2, 1)]) / s, 0.25 * s]
    };
    let n = (q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    let sign = if q[0] < 0.0 { -1.0 } else { 1.0 };
    for c in &mut q {
        *c *= sign / n;
    }
    q
}

/// Rotation by `angle` (rad) about the unit vector `axis` (Rodrigues' formula).
///
/// `I + sin(angle) [u]x + (1 - cos(angle)) [u]x^2`, with `[u]x^2 = u u^T - |u|^2 I` written
/// out (no 3 x 3 products: this runs once per joint per step in forward kinematics).
pub fn axis_angle(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    let (s, c) = angle.sin_cos();
    let t = 1.0 - c;
    let (x, y, z) = (axis.x, axis.y, axis.z);
    let n2 = x * x + y * y + z * z;
    let (txy, txz, tyz) = (t * x * y, t * x * z, t * y * z);
    Matrix3::new(
        1.0 + t * (x * x - n2), txy - s * z, txz + s * y,
        txy + s * z, 1.0 + t * (y * y - n2), tyz - s * x,
        txz - s * y, tyz + s * x, 1.0 + t * (z * z - n2),
    )
}

/// The SO(3) exponential: rotation by `|w|` (rad) about `w / |w|`.
pub fn so3_exp(w: &Vector3<f64>) -> Matrix3<f64> {
    let th = w.norm();
    if th < 1e-300 {
        return Matrix3::identity();
    }
    axis_angle(&(w / th), th)
}

/// The SO(3) logarithm: the rotation vector `w` (rad, `|w| <= pi`) with `so3_exp(w) = r`.
///
/// Computed through the quaternion (Shepperd), `w = 2 atan2(|v|, q_w) v / |v|`, which stays
/// accurate at small angles and near `pi`.
pub fn so3_log(r: &Matrix3<f64>) -> Vector3<f64> {
    let q = matrix_to_quat(r);
    let v = Vector3::new(q[1], q[2], q[3]);
    let s = v.norm();
    let w = q[0];
    let factor = if s < 1e-8 {
        // 2 atan2(s, w) / s = (2 / w) (1 - s^2 / (3 w^2) + ...), w ~ 1 here.
        2.0 / w * (1.0 - s * s / (3.0 * w * w))
    } else {
        2.0 * s.atan2(w) / s
    };
    v * factor
}

/// SE(3) pose error of `current` relative to `target`, `[p_t - p_c; log(R_t R_c^T)]`
/// (m; rad), world frame. To first order it is the world-frame twist (times one second)
/// that carries `current` onto `target`, so a Jacobian step `J dq = e` reduces it.
pub fn pose_error(target: &Pose, current: &Pose) -> Vector6<f64> {
    let dp = target.pos - current.pos;
    let dr = so3_log(&(target.rot * current.rot.transpose()));
    Vector6::new(dp.x, dp.y, dp.z, dr.x, dr.y, dr.z)
}

/// A spatial motion vector (Featherstone (2008) ch. 2) about the arm's reference point
/// `o`: angular velocity `ang` and the velocity `lin` of the body-fixed point at `o`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Motion {
    pub ang: Vector3<f64>,
    pub lin: Vector3<f64>,
}

/// A spatial force vector about `o`: moment `ang` about `o` and force `lin`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct Force {
    pub ang: Vector3<f64>,
    pub lin: Vector3<f64>,
}

impl Motion {
    pub(crate) fn zero() -> Self {
        Motion { ang: Vector3::zeros(), lin: Vector3::zeros() }
    }
    pub(crate) fn add_scaled(&mut self, m: &Motion, s: f64) {
        self.ang += m.ang * s;
        self.lin += m.lin * s;
    }
    /// Motion cross product `self x m` (Featherstone ch. 2, `crm`).
    pub(crate) fn cross_motion(&self, m: &Motion) -> Motion {
        Motion { ang: self.ang.cross(&m.ang), lin: self.ang.cross(&m.lin) + self.lin.cross(&m.ang) }
    }
    /// Force cross product `self x* f` (Featherstone ch. 2, `crf`).
    pub(crate) fn cross_force(&self, f: &Force) -> Force {
        Force { ang: self.ang.cross(&f.ang) + self.lin.cross(&f.lin), lin: self.ang.cross(&f.lin) }
    }
    /// The power pairing `self . f` (Featherstone ch. 2).
    pub(crate) fn dot(&self, f: &Force) -> f64 {
        self.ang.dot(&f.ang) + self.lin.dot(&f.lin)
    }
    /// The classical velocity of the body-fixed point at `r` (relative to `o`) and the
    /// angular velocity, `[lin + ang x r; ang]`.
    pub(crate) fn at_point(&self, r: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
        (self.lin + self.ang.cross(r), self.ang)
    }
}

impl Force {
    pub(crate) fn zero() -> Self {
        Force { ang: Vector3::zeros(), lin: Vector3::zeros() }
    }
    pub(crate) fn add(&mut self, f: &Force) {
        self.ang += f.ang;
        self.lin += f.lin;
    }
}

/// A spatial inertia about `o`, world axes (Featherstone ch. 2): mass `m`, first moment
/// `h = m c` (c: centre of mass relative to `o`) and rotational inertia `io` about `o`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct SpatialInertia {
    pub m: f64,
    pub h: Vector3<f64>,
    pub io: Matrix3<f64>,
}

impl Default for SpatialInertia {
    fn default() -> Self {
        SpatialInertia { m: 0.0, h: Vector3::zeros(), io: Matrix3::zeros() }
    }
}

impl SpatialInertia {
    /// Mass `m`, centre of mass `c` (relative to `o`), inertia `ic` about the centre of mass;
    /// the parallel-axis theorem gives `io = ic + m ([c]x [c]x^T)`.
    /// `ic` must be symmetric (its upper triangle is read). Written out entry by entry: the
    /// operations of `ic + (I cc - c c^T) m` less its products with the identity's zeros and
    /// ones (the same numbers up to the sign of a zero), once per entry of the symmetric result.
    pub(crate) fn from_com(m: f64, c: &Vector3<f64>, ic: &Matrix3<f64>) -> Self {
        let cc = c.dot(c);
        let d = |i: usize| (cc - c[i] * c[i]) * m + ic[(i, i)];
        let o = |i: usize, j: usize| (-(c[i] * c[j])) * m + ic[(i, j)];
        let (xy, xz, yz) = (o(0, 1), o(0, 2), o(1, 2));
        let io = Matrix3::new(d(0), xy, xz, xy, d(1), yz, xz, yz, d(2));
        SpatialInertia { m, h: c * m, io }
    }
    pub(crate) fn add(&mut self, o: &SpatialInertia) {
        self.m += o.m;
        self.h += o.h;
        self.io += o.io;
    }
    /// `I v`: the spatial momentum of motion `v`.
    pub(crate) fn mul(&self, v: &Motion) -> Force {
        Force { ang: self.io * v.ang + self.h.cross(&v.lin), lin: v.lin * self.m - self.h.cross(&v.ang) }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_inverts_exp_at_all_angles() {
        for &th in &[0.0, 1e-12, 1e-6, 0.3, 2.0, 3.1, std::f64::consts::PI - 1e-9] {
            let w = Vector3::new(0.3, -0.5, 0.81).normalize() * th;
            let back = so3_log(&so3_exp(&w));
            assert!((back - w).norm() < 1e-12 * (1.0 + th), "th {th}: {back:?} vs {w:?}");
        }
    }

    #[test]
    fn axis_angle_matches_nalgebra_and_the_skew_form() {
        for (i, &th) in [0.0, 1e-9, 0.4, -1.3, 2.9, 7.0].iter().enumerate() {
            let u = Vector3::new(0.3 + i as f64, -0.5, 0.81 - 0.2 * i as f64).normalize();
            let r = axis_angle(&u, th);
            let want = nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(u), th);
            assert!((r - want.matrix()).amax() < 1e-15, "th {th}: {r} vs {want}");
            // The general form I + s K + (1 - c) K^2 also for a non-unit axis.
            let v = u * 1.7;
            let k = skew(&v);
            let skew_form = Matrix3::identity() + k * th.sin() + k * k * (1.0 - th.cos());
            assert!((axis_angle(&v, th) - skew_form).amax() < 1e-14, "th {th}");
        }
    }

    #[test]
    fn quaternion_round_trip() {
        let q = [0.3, -0.2, 0.9, 0.1];
        let r = quat_to_matrix(q);
        let r2 = quat_to_matrix(matrix_to_quat(&r));
        assert!((r - r2).norm() < 1e-14);
        assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-14);
    }
}
