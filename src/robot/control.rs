//! The control law: object-level feedback on SE(3) and each arm's joint acceleration from the
//! commanded object acceleration, with its small dense solves (task dimension m = 6 or 3, on
//! the stack). The experiment's YAML configures it (`experiment::spec::ControlSpec`).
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

use nalgebra::{Const, DimMin, SMatrix, SVector, Vector6};

use super::math::pose_error;
use super::{Pose, RigidMotion};

/// Gains of the object-level PD feedback, per unit mass: stiffness `kp` (1/s^2) on the pose
/// error and damping `kd` (1/s) on the twist error, one pair for the position of `O` and one
/// for the orientation. The experiment's `control.feedback` gives them
/// (`experiment::spec::Feedback::pose_gains`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PoseGains {
    pub kp_position: f64,
    pub kd_position: f64,
    pub kp_orientation: f64,
    pub kd_orientation: f64,
}

/// The commanded object acceleration `[a_O; wdot]` (m/s^2; rad/s^2, world frame) and the pose
/// error `[p_d - p; log(R_d R^T)]` (m; rad). `gains: None` is pure feed-forward (the
/// commanded acceleration is the desired one).
pub fn commanded_acceleration(
    desired: &RigidMotion,
    pose: &Pose,
    twist: &Vector6<f64>,
    gains: Option<PoseGains>,
) -> (Vector6<f64>, Vector6<f64>) {
    let e = pose_error(&desired.pose, pose);
    let mut a = desired.accel;
    if let Some(g) = gains {
        let ev = desired.twist - twist;
        for i in 0..3 {
            a[i] += g.kd_position * ev[i] + g.kp_position * e[i];
            a[i + 3] += g.kd_orientation * ev[i + 3] + g.kp_orientation * e[i + 3];
        }
    }
    (a, e)
}

/// The joint accelerations could not be solved: the task Jacobian is (numerically) singular.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SingularJacobian {
    /// Smallest over largest pivot magnitude of the elimination (a cheap conditioning proxy);
    /// 0 when a pivot is zero or not finite.
    pub pivot_ratio: f64,
}

/// Pivot ratio below which a Jacobian counts as singular.
pub const MIN_PIVOT_RATIO: f64 = 1e-10;

/// Solve the M x M system `a x = b` in place (`b` becomes `x`) by nalgebra's LU with partial
/// pivoting, on the stack. Fails when the pivot ratio (smallest over largest `|U_ii|`) is below
/// [`MIN_PIVOT_RATIO`], NaN included.
fn lu_solve<const M: usize>(a: SMatrix<f64, M, M>, b: &mut SVector<f64, M>) -> Result<(), SingularJacobian>
where
    Const<M>: DimMin<Const<M>, Output = Const<M>>,
{
    let lu = a.lu();
    let u = lu.u();
    let (mut pmin, mut pmax) = (f64::INFINITY, 0.0f64);
    for i in 0..M {
        let p = u[(i, i)].abs();
        if p == 0.0 || !p.is_finite() {
            return Err(SingularJacobian { pivot_ratio: 0.0 });
        }
        pmin = pmin.min(p);
        pmax = pmax.max(p);
    }
    let ratio = pmin / pmax;
    #[allow(clippy::neg_cmp_op_on_partial_ord)] // a NaN ratio must fail too
    if !(ratio >= MIN_PIVOT_RATIO) || !lu.solve_mut(b) {
        return Err(SingularJacobian { pivot_ratio: ratio });
    }
    Ok(())
}

/// `qddot` of one arm (see the module docs). `jac(r, c)` gives entry (r, c) of the m x n task
/// Jacobian at `O`; `m` is the task dimension, 6 or 3 ([`super::TaskSpace::dim`]); `rhs` =
/// `A - Jdot qdot` (m entries); `qd` (n); `damping` d (1/s, used only when n > m); the result
/// goes to `out` (n). No heap allocation.
///
/// # Errors
/// [`SingularJacobian`] when `J` (or `J J^T`) has a pivot ratio below [`MIN_PIVOT_RATIO`].
///
/// # Panics
/// When `m` is not 3 or 6, `n < m`, or a slice does not have its length (the caller's sizes
/// come from the task space and the arm).
pub fn joint_acceleration(
    jac: impl Fn(usize, usize) -> f64,
    m: usize,
    n: usize,
    rhs: &[f64],
    qd: &[f64],
    damping: f64,
    out: &mut [f64],
) -> Result<(), SingularJacobian> {
    assert!(
        (m == 3 || m == 6) && n >= m && rhs.len() == m && qd.len() == n && out.len() == n,
        "joint_acceleration: bad dimensions"
    );
    if m == 6 {
        arm_joint_acceleration::<6>(&jac, n, rhs, qd, damping, out)
    } else {
        arm_joint_acceleration::<3>(&jac, n, rhs, qd, damping, out)
    }
}

/// [`joint_acceleration`] for the task dimension `M`.
fn arm_joint_acceleration<const M: usize>(
    jac: &impl Fn(usize, usize) -> f64,
    n: usize,
    rhs: &[f64],
    qd: &[f64],
    damping: f64,
    out: &mut [f64],
) -> Result<(), SingularJacobian>
where
    Const<M>: DimMin<Const<M>, Output = Const<M>>,
{
    if n == M {
        let mut b = SVector::<f64, M>::from_column_slice(rhs);
        lu_solve(SMatrix::<f64, M, M>::from_fn(jac), &mut b)?;
        out.copy_from_slice(b.as_slice());
        return Ok(());
    }
    // Redundant: x = J^T y with (J J^T) y = rhs + d J qd, then x -= d qd. This equals
    // J^+ rhs - d (I - J^+ J) qd.
    let mut a = SMatrix::<f64, M, M>::zeros();
    let mut b = SVector::<f64, M>::zeros();
    for r in 0..M {
        for c in 0..=r {
            let s: f64 = (0..n).map(|i| jac(r, i) * jac(c, i)).sum();
            a[(r, c)] = s;
            a[(c, r)] = s;
        }
        let jqd: f64 = (0..n).map(|i| jac(r, i) * qd[i]).sum();
        b[r] = rhs[r] + damping * jqd;
    }
    lu_solve(a, &mut b)?;
    for (i, o) in out.iter_mut().enumerate() {
        *o = (0..M).map(|r| jac(r, i) * b[r]).sum::<f64>() - damping * qd[i];
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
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
        // Oracle: the SVD (the implementation is an LU).
        let want = j.clone().svd(true, true).solve(&DVector::from_column_slice(&rhs), 1e-14).unwrap();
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
    fn pivot_ratio_below_the_bound_is_singular_and_nan_is_zero() {
        // Pivots 1, 1e-12, 1: a ratio of 1e-12 < MIN_PIVOT_RATIO although no pivot is zero.
        let j = DMatrix::from_diagonal(&DVector::from_column_slice(&[1.0, 1e-12, 1.0]));
        let mut out = [0.0; 3];
        let e = joint_acceleration(|r, c| j[(r, c)], 3, 3, &[1.0, 0.0, 0.0], &[0.0; 3], 0.0, &mut out).unwrap_err();
        assert!((e.pivot_ratio - 1e-12).abs() < 1e-24, "{e:?}");
        let mut j = jac(6, 6);
        j[(2, 2)] = f64::NAN;
        let mut out = [0.0; 6];
        let e = joint_acceleration(|r, c| j[(r, c)], 6, 6, &[1.0; 6], &[0.0; 6], 0.0, &mut out).unwrap_err();
        assert_eq!(e.pivot_ratio, 0.0);
    }

    #[test]
    fn feedback_is_pd_on_pose_error() {
        let desired = RigidMotion::at_rest(Pose::identity());
        let mut pose = Pose::identity();
        pose.pos.x = 0.01;
        pose.rot = crate::robot::math::so3_exp(&nalgebra::Vector3::new(0.0, 0.0, 0.02));
        let twist = Vector6::new(0.1, 0.0, 0.0, 0.0, 0.0, -0.3);
        let fb = PoseGains { kp_position: 100.0, kd_position: 20.0, kp_orientation: 50.0, kd_orientation: 10.0 };
        let (a, e) = commanded_acceleration(&desired, &pose, &twist, Some(fb));
        assert!((e[0] + 0.01).abs() < 1e-15 && (e[5] + 0.02).abs() < 1e-12);
        assert!((a[0] - (-100.0 * 0.01 - 20.0 * 0.1)).abs() < 1e-12);
        assert!((a[5] - (-50.0 * 0.02 + 10.0 * 0.3)).abs() < 1e-10);
        let (a0, _) = commanded_acceleration(&desired, &pose, &twist, None);
        assert_eq!(a0, Vector6::zeros());
    }
}
