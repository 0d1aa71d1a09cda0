//! The pure parts of the control law: object-level feedback on SE(3) and each arm's joint
//! acceleration from the commanded object acceleration.
//!
//! **Feedback.** With the desired motion `(T_d, V_d, A_d)` and the measured pose `T` and twist
//! `V = [v; w]` of `O` (world frame), the commanded object acceleration is
//!
//! ```text
//! a_cmd    = a_d    + kd_p (v_d - v) + kp_p (p_d - p)
//! wdot_cmd = wdot_d + kd_o (w_d - w) + kp_o log(R_d R^T)
//! ```
//!
//! (`robot::math::pose_error`: the world-frame rotation vector carrying `R` onto `R_d`). For
//! small errors this is a decoupled second-order system per axis with natural frequency
//! `sqrt(kp)` and damping ratio `kd / (2 sqrt(kp))`.
//!
//! **Joint accelerations.** Arm k's end-effector point coincident with `O` moves with the
//! object (rigid grasp), so its acceleration `J_k qddot_k + Jdot_k qdot_k` must equal the
//! object's `[a_O; wdot]` (THEORY.md (21): `J_k` at `O`, world frame). For a square `J_k`
//! (n_k = m) `qddot_k = J_k^-1 (A - Jdot_k qdot_k)` by LU with partial pivoting. For a
//! redundant arm (n_k > m) the minimum-norm solution plus damping of self-motion,
//! `qddot_k = J^+ (A - Jdot qdot) - d (I - J^+ J) qdot` with `J^+ = J^T (J J^T)^-1`, so the
//! null-space velocity decays at rate `d` instead of drifting.

use nalgebra::Vector6;

use super::spec::Feedback;
use crate::robot::math::pose_error;
use crate::robot::{Pose, RigidMotion};

/// The commanded object acceleration `[a_O; wdot]` (m/s^2; rad/s^2, world frame) and the pose
/// error `[p_d - p; log(R_d R^T)]` (m; rad).
pub fn commanded_acceleration(
    desired: &RigidMotion,
    pose: &Pose,
    twist: &Vector6<f64>,
    feedback: &Feedback,
) -> (Vector6<f64>, Vector6<f64>) {
    let e = pose_error(&desired.pose, pose);
    let mut a = desired.accel;
    if let Feedback::Pd { position, orientation } = feedback {
        let ev = desired.twist - twist;
        for i in 0..3 {
            a[i] += position.kd * ev[i] + position.kp * e[i];
            a[i + 3] += orientation.kd * ev[i + 3] + orientation.kp * e[i + 3];
        }
    }
    (a, e)
}

/// The joint accelerations could not be solved: the task Jacobian is (numerically) singular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularJacobian {
    /// Smallest over largest pivot magnitude of the elimination (a cheap conditioning proxy).
    pub pivot_ratio: f64,
}

/// Pivot ratio below which a Jacobian counts as singular.
pub const MIN_PIVOT_RATIO: f64 = 1e-10;

const MAX_M: usize = 6;

/// Solve the m x m system `a x = b` in place by Gaussian elimination with partial pivoting
/// (`a` row-major, m <= M). Returns the pivot ratio. Called with `m == M` for the task sizes
/// 3 and 6, so that the loops have constant bounds (unrolled, no bounds checks).
#[inline(always)]
#[allow(clippy::needless_range_loop)] // rows r and c of one array are read and written together
fn lu_solve<const M: usize>(a: &mut [[f64; M]; M], b: &mut [f64; M], m: usize) -> Result<(), SingularJacobian> {
    let (mut pmin, mut pmax) = (f64::INFINITY, 0.0f64);
    for c in 0..m {
        let mut p = c;
        for i in c + 1..m {
            if a[i][c].abs() > a[p][c].abs() {
                p = i;
            }
        }
        a.swap(c, p);
        b.swap(c, p);
        let piv = a[c][c];
        pmin = pmin.min(piv.abs());
        pmax = pmax.max(piv.abs());
        if piv == 0.0 || !piv.is_finite() {
            return Err(SingularJacobian { pivot_ratio: 0.0 });
        }
        for r in c + 1..m {
            let f = a[r][c] / piv;
            for k in c..m {
                a[r][k] -= f * a[c][k];
            }
            b[r] -= f * b[c];
        }
    }
    let ratio = pmin / pmax;
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN ratio must fail too
    if !(ratio >= MIN_PIVOT_RATIO) {
        return Err(SingularJacobian { pivot_ratio: ratio });
    }
    for c in (0..m).rev() {
        let mut s = b[c];
        for k in c + 1..m {
            s -= a[c][k] * b[k];
        }
        b[c] = s / a[c][c];
    }
    Ok(())
}

/// [`lu_solve`] specialised on the task sizes 6 and 3.
fn solve_task(a: &mut [[f64; MAX_M]; MAX_M], b: &mut [f64; MAX_M], m: usize) -> Result<(), SingularJacobian> {
    match m {
        MAX_M => lu_solve::<MAX_M>(a, b, MAX_M),
        3 => {
            let mut a3 = [[a[0][0], a[0][1], a[0][2]], [a[1][0], a[1][1], a[1][2]], [a[2][0], a[2][1], a[2][2]]];
            let mut b3 = [b[0], b[1], b[2]];
            lu_solve::<3>(&mut a3, &mut b3, 3)?;
            b[..3].copy_from_slice(&b3);
            Ok(())
        }
        _ => lu_solve::<MAX_M>(a, b, m),
    }
}

/// `qddot` of one arm (see the module docs). `jac(r, c)` gives entry (r, c) of the m x n task
/// Jacobian at `O`; `rhs` = `A - Jdot qdot` (m entries); `qd` (n); `damping` d (1/s, used
/// only when n > m); the result goes to `out` (n). m <= 6.
///
/// # Errors
/// [`SingularJacobian`] when `J` (or `J J^T`) has a pivot ratio below [`MIN_PIVOT_RATIO`].
pub fn joint_acceleration(
    jac: impl Fn(usize, usize) -> f64,
    m: usize,
    n: usize,
    rhs: &[f64],
    qd: &[f64],
    damping: f64,
    out: &mut [f64],
) -> Result<(), SingularJacobian> {
    assert!(m <= MAX_M && n >= m && rhs.len() == m && qd.len() == n && out.len() == n, "joint_acceleration: bad dimensions");
    let mut a = [[0.0; MAX_M]; MAX_M];
    let mut b = [0.0; MAX_M];
    if n == m {
        for (r, row) in a.iter_mut().enumerate().take(m) {
            for (c, x) in row.iter_mut().enumerate().take(m) {
                *x = jac(r, c);
            }
        }
        b[..m].copy_from_slice(rhs);
        solve_task(&mut a, &mut b, m)?;
        out.copy_from_slice(&b[..m]);
        return Ok(());
    }
    // Redundant: x = J^T y with (J J^T) y = rhs + d J qd, then x -= d qd. This equals
    // J^+ rhs - d (I - J^+ J) qd.
    #[allow(clippy::needless_range_loop)] // a[r][c] and a[c][r] are both written
    for r in 0..m {
        for c in 0..=r {
            let s: f64 = (0..n).map(|i| jac(r, i) * jac(c, i)).sum();
            a[r][c] = s;
            a[c][r] = s;
        }
        let jqd: f64 = (0..n).map(|i| jac(r, i) * qd[i]).sum();
        b[r] = rhs[r] + damping * jqd;
    }
    solve_task(&mut a, &mut b, m)?;
    for (i, o) in out.iter_mut().enumerate() {
        *o = (0..m).map(|r| jac(r, i) * b[r]).sum::<f64>() - damping * qd[i];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::spec::Gains;
    use nalgebra::{DMatrix, DVector};

    fn jac(m: usize, n: usize) -> DMatrix<f64> {
        DMatrix::from_fn(m, n, |r, c| ((r * 7 + c * 3) % 5) as f64 * 0.3 + if r == c { 2.0 } else { 0.1 * (r as f64 - c as f64) })
    }

    #[test]
    fn square_solve_matches_nalgebra() {
        let j = jac(6, 6);
        let rhs = [1.0, -2.0, 0.5, 0.0, 3.0, -1.0];
        let mut out = [0.0; 6];
        joint_acceleration(|r, c| j[(r, c)], 6, 6, &rhs, &[0.0; 6], 0.0, &mut out).unwrap();
        let want = j.clone().lu().solve(&DVector::from_column_slice(&rhs)).unwrap();
        for i in 0..6 {
            assert!((out[i] - want[i]).abs() < 1e-12, "{i}: {} vs {}", out[i], want[i]);
        }
    }

    #[test]
    fn redundant_solve_satisfies_task_and_damps_null_space() {
        let (m, n, d) = (3, 5, 4.0);
        let j = jac(m, n);
        let rhs = [0.3, -0.7, 1.1];
        let qd = [0.5, -0.2, 0.1, 0.9, -0.4];
        let mut out = [0.0; 5];
        joint_acceleration(|r, c| j[(r, c)], m, n, &rhs, &qd, d, &mut out).unwrap();
        let x = DVector::from_column_slice(&out);
        let task = &j * &x;
        for r in 0..m {
            assert!((task[r] - rhs[r]).abs() < 1e-12);
        }
        // Oracle: the SVD pseudo-inverse.
        let pinv = j.clone().pseudo_inverse(1e-14).unwrap();
        let qdv = DVector::from_column_slice(&qd);
        let null = DMatrix::identity(n, n) - &pinv * &j;
        let want = &pinv * DVector::from_column_slice(&rhs) - d * (&null * &qdv);
        assert!((x - want).amax() < 1e-12);
    }

    #[test]
    fn singular_is_reported() {
        let mut j = jac(3, 3);
        for c in 0..3 {
            j[(2, c)] = j[(0, c)] * 2.0;
        }
        let mut out = [0.0; 3];
        assert!(joint_acceleration(|r, c| j[(r, c)], 3, 3, &[1.0, 0.0, 0.0], &[0.0; 3], 0.0, &mut out).is_err());
    }

    #[test]
    fn feedback_is_pd_on_pose_error() {
        let desired = RigidMotion::at_rest(Pose::identity());
        let mut pose = Pose::identity();
        pose.pos.x = 0.01;
        pose.rot = crate::robot::math::so3_exp(&nalgebra::Vector3::new(0.0, 0.0, 0.02));
        let twist = Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, -0.3);
        let fb = Feedback::Pd { position: Gains { kp: 100.0, kd: 20.0 }, orientation: Gains { kp: 50.0, kd: 10.0 } };
        let (a, e) = commanded_acceleration(&desired, &pose, &twist, &fb);
        assert!((e[0] + 0.01).abs() < 1e-15 && (e[5] + 0.02).abs() < 1e-12);
        assert!((a[0] - (-100.0 * 0.01 - 20.0 * 0.1)).abs() < 1e-12);
        assert!((a[5] - (-50.0 * 0.02 + 10.0 * 0.3)).abs() < 1e-10);
        let (a0, _) = commanded_acceleration(&desired, &pose, &twist, &Feedback::None);
        assert_eq!(a0, Vector6::zeros());
    }
}
