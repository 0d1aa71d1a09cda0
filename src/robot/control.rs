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
//! redundant arm (n_k > m) the minimum-norm solution plus a null-space term,
//! `qddot_k = J^+ (A - Jdot qdot) + (I - J^+ J) z` with `J^+ = J^T (J J^T)^-1` and
//! ([`null_space_acceleration`])
//!
//! ```text
//! z = -d qdot - k_l grad H(q),   H(q) = sum_j max(0, |q_j - mid_j| - (half_j - b_j))^2 / (2 b_j)
//! ```
//!
//! over the arm's limited joints (`mid_j` the middle of the range, `half_j` half its width,
//! `b_j =` [`LIMIT_BAND`] `(upper_j - lower_j)` the band next to each limit; unlimited joints
//! add nothing). Damping `d` (1/s) makes the null-space velocity decay instead of drifting.
//! The limit cost `H` is zero away from the limits and grows quadratically across the band,
//! so its gradient (`dH/dq_j = sign(q_j - mid_j) max(0, ..) / b_j`: 0 at the band's inner
//! edge, 1 at a limit) asks a joint at a limit for `k_l` rad/s^2 towards mid-range and leaves
//! joints inside the middle 80 % of their range alone (gradient projection: Liegeois 1977,
//! "Automatic supervisory control of the configuration and behavior of multibody mechanisms";
//! a cost active only near the limits, as in Chan and Dubey 1995). The projector `I - J^+ J`
//! keeps the term out of the task: `J qddot` is the same for every `d` and `k_l`. Square arms
//! (n_k = m) have no null space; both are ignored.

use nalgebra::Vector6;

use super::lu::Lu;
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

/// Solve the M x M system `a x = b` in place (`b` becomes `x`) by LU with partial pivoting
/// on the stack (`robot::lu`: nalgebra's operations, bit for bit). Fails when the pivot ratio
/// (smallest over largest `|U_ii|`) is below [`MIN_PIVOT_RATIO`], NaN included.
fn lu_solve<const M: usize>(a: [[f64; M]; M], b: &mut [f64; M]) -> Result<(), SingularJacobian> {
    let lu = Lu::new(a);
    let (mut pmin, mut pmax) = (f64::INFINITY, 0.0f64);
    for i in 0..M {
        let p = lu.pivot(i).abs();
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

/// Width of the band next to each joint limit in which the limit cost acts, as a fraction of
/// the range (see the module docs): 0.1, so a joint in the middle 80 % of its range feels
/// nothing.
pub const LIMIT_BAND: f64 = 0.1;

/// `(mid, half, band)` of a usable range (`upper > lower`).
fn band_of(r: Option<(f64, f64)>) -> Option<(f64, f64, f64)> {
    r.filter(|(lo, hi)| hi > lo).map(|(lo, hi)| (0.5 * (lo + hi), 0.5 * (hi - lo), LIMIT_BAND * (hi - lo)))
}

/// `dH/dq_j` of one joint (dimensionless; see the module docs).
fn limit_gradient(q: f64, r: Option<(f64, f64)>) -> f64 {
    band_of(r).map_or(0.0, |(mid, half, band)| {
        let p = (q - mid).abs() - (half - band);
        if p > 0.0 { (q - mid).signum() * p / band } else { 0.0 }
    })
}

/// The null-space joint acceleration `z = -d qdot - k_l grad H(q)` of a redundant arm (see
/// the module docs): `ranges[j]` is joint j's `(lower, upper)` (rad or m) when limited,
/// `damping` d (1/s), `limit_gain` k_l (rad/s^2, or m/s^2 for slides); into `out` (n). A
/// degenerate range (`upper == lower`) adds nothing. No heap allocation.
///
/// # Panics
/// When the slices do not all have the same length (a programming error).
pub fn null_space_acceleration(q: &[f64], qd: &[f64], ranges: &[Option<(f64, f64)>], damping: f64, limit_gain: f64, out: &mut [f64]) {
    assert!(q.len() == qd.len() && q.len() == ranges.len() && q.len() == out.len(), "null_space_acceleration: bad dimensions");
    for (j, o) in out.iter_mut().enumerate() {
        *o = -damping * qd[j];
        if limit_gain != 0.0 {
            *o -= limit_gain * limit_gradient(q[j], ranges[j]);
        }
    }
}

/// The limit cost `H(q)` (rad or m; 0 when no joint is in a band; see the module docs), whose
/// gradient [`null_space_acceleration`] descends.
pub fn limit_cost(q: &[f64], ranges: &[Option<(f64, f64)>]) -> f64 {
    q.iter()
        .zip(ranges)
        .filter_map(|(&qj, &r)| {
            let (mid, half, band) = band_of(r)?;
            let p = (qj - mid).abs() - (half - band);
            Some(if p > 0.0 { p * p / (2.0 * band) } else { 0.0 })
        })
        .sum()
}

/// `qddot` of one arm with null-space damping only (`z = -d qdot`; see
/// [`joint_acceleration_projected`]).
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
    assert!(qd.len() == n, "joint_acceleration: bad dimensions");
    solve_dims(m, n, rhs, out);
    if m == 6 {
        arm_joint_acceleration::<6>(&jac, n, rhs, &|i| -damping * qd[i], out)
    } else {
        arm_joint_acceleration::<3>(&jac, n, rhs, &|i| -damping * qd[i], out)
    }
}

/// `qddot` of one arm (see the module docs). `jac(r, c)` gives entry (r, c) of the m x n task
/// Jacobian at `O`; `m` is the task dimension, 6 or 3 ([`super::TaskSpace::dim`]); `rhs` =
/// `A - Jdot qdot` (m entries); `z` the null-space acceleration (n entries, used only when
/// n > m; [`null_space_acceleration`]); the result goes to `out` (n). No heap allocation.
///
/// # Errors
/// [`SingularJacobian`] when `J` (or `J J^T`) has a pivot ratio below [`MIN_PIVOT_RATIO`].
///
/// # Panics
/// When `m` is not 3 or 6, `n < m`, or a slice does not have its length.
pub fn joint_acceleration_projected(
    jac: impl Fn(usize, usize) -> f64,
    m: usize,
    n: usize,
    rhs: &[f64],
    z: &[f64],
    out: &mut [f64],
) -> Result<(), SingularJacobian> {
    assert!(z.len() == n, "joint_acceleration_projected: bad dimensions");
    solve_dims(m, n, rhs, out);
    if m == 6 {
        arm_joint_acceleration::<6>(&jac, n, rhs, &|i| z[i], out)
    } else {
        arm_joint_acceleration::<3>(&jac, n, rhs, &|i| z[i], out)
    }
}

fn solve_dims(m: usize, n: usize, rhs: &[f64], out: &[f64]) {
    assert!((m == 3 || m == 6) && n >= m && rhs.len() == m && out.len() == n, "joint_acceleration: bad dimensions");
}

/// [`joint_acceleration_projected`] for the task dimension `M`, `z(i)` the null-space term.
fn arm_joint_acceleration<const M: usize>(
    jac: &impl Fn(usize, usize) -> f64,
    n: usize,
    rhs: &[f64],
    z: &impl Fn(usize) -> f64,
    out: &mut [f64],
) -> Result<(), SingularJacobian> {
    if n == M {
        let mut b: [f64; M] = std::array::from_fn(|r| rhs[r]);
        lu_solve(std::array::from_fn(|r| std::array::from_fn(|c| jac(r, c))), &mut b)?;
        out.copy_from_slice(&b);
        return Ok(());
    }
    // Redundant: x = J^T y + z with (J J^T) y = rhs - J z. This equals
    // J^+ rhs + (I - J^+ J) z.
    let mut a = [[0.0; M]; M];
    let mut b = [0.0; M];
    #[allow(clippy::needless_range_loop)] // `a` is filled symmetrically: rows and columns by index
    for r in 0..M {
        for c in 0..=r {
            let s: f64 = (0..n).map(|i| jac(r, i) * jac(c, i)).sum();
            a[r][c] = s;
            a[c][r] = s;
        }
        let jz: f64 = (0..n).map(|i| jac(r, i) * z(i)).sum();
        b[r] = rhs[r] - jz;
    }
    lu_solve(a, &mut b)?;
    for (i, o) in out.iter_mut().enumerate() {
        *o = (0..M).map(|r| jac(r, i) * b[r]).sum::<f64>() + z(i);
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
    fn the_limit_term_is_the_gradient_of_the_limit_cost() {
        // Oracle: central differences of `limit_cost`; z = -grad H at d = 0, k_l = 1.
        // Joint 0 in its upper band, 2 in its lower band, 3 in the middle, 5 past its lower limit.
        let ranges = [Some((-1.0, 2.0)), None, Some((0.1, 0.3)), Some((-2.9, 2.9)), Some((0.5, 0.5)), Some((-1.0, 1.0))];
        let q = [1.85, 4.0, 0.11, -0.4, 0.5, -1.3];
        let mut z = [0.0; 6];
        null_space_acceleration(&q, &[0.0; 6], &ranges, 0.0, 1.0, &mut z);
        assert!(z[0] < 0.0 && z[2] > 0.0 && z[3] == 0.0 && z[5] > 1.0, "{z:?}");
        for j in 0..6 {
            let h = 1e-6;
            let (mut qp, mut qm) = (q, q);
            qp[j] += h;
            qm[j] -= h;
            let fd = (limit_cost(&qp, &ranges) - limit_cost(&qm, &ranges)) / (2.0 * h);
            assert!((z[j] + fd).abs() < 1e-8, "joint {j}: {} vs {}", z[j], -fd);
        }
        // A joint at its limit is asked for k_l towards mid-range; one at the band's inner edge,
        // in the middle, unlimited or degenerate, for nothing.
        null_space_acceleration(&[2.0, 0.0, 0.1, 0.0, 0.5, 0.8], &[0.0; 6], &ranges, 0.0, 7.0, &mut z);
        assert!((z[0] + 7.0).abs() < 1e-12 && (z[2] - 7.0).abs() < 1e-12, "{z:?}");
        assert_eq!(&z[3..], &[0.0, 0.0, 0.0]);
        assert_eq!(z[1], 0.0);
    }

    #[test]
    fn limit_avoidance_leaves_the_task_alone_and_descends_the_limit_cost() {
        let (m, n, d, k) = (3, 5, 4.0, 30.0);
        let j = jac(m, n);
        let rhs = [0.3, -0.7, 1.1];
        let qd = [0.5, -0.2, 0.1, 0.9, -0.4];
        let q = [1.95, 0.0, 0.295, -0.4, 0.0];
        let ranges = [Some((-1.0, 2.0)), None, Some((0.1, 0.3)), Some((-2.9, 2.9)), None];
        let (mut z0, mut z1) = ([0.0; 5], [0.0; 5]);
        null_space_acceleration(&q, &qd, &ranges, d, 0.0, &mut z0);
        null_space_acceleration(&q, &qd, &ranges, d, k, &mut z1);
        let (mut x0, mut x1) = ([0.0; 5], [0.0; 5]);
        joint_acceleration_projected(|r, c| j[(r, c)], m, n, &rhs, &z0, &mut x0).unwrap();
        joint_acceleration_projected(|r, c| j[(r, c)], m, n, &rhs, &z1, &mut x1).unwrap();
        // Damping alone is the old law, to round-off.
        let mut old = [0.0; 5];
        joint_acceleration(|r, c| j[(r, c)], m, n, &rhs, &qd, d, &mut old).unwrap();
        assert!(old.iter().zip(&x0).all(|(a, b)| (a - b).abs() < 1e-12), "{old:?} vs {x0:?}");
        // The task: J x = rhs with and without the limit term.
        let (x0, x1) = (DVector::from_column_slice(&x0), DVector::from_column_slice(&x1));
        let rhs_v = DVector::from_column_slice(&rhs);
        assert!((&j * &x1 - &rhs_v).amax() < 1e-12 && (&j * &x0 - &rhs_v).amax() < 1e-12);
        // Oracle: the SVD pseudo-inverse projector applied to -k grad H.
        let pinv = j.clone().pseudo_inverse(1e-14).unwrap();
        let null = DMatrix::identity(n, n) - &pinv * &j;
        let mut g = [0.0; 5];
        null_space_acceleration(&q, &[0.0; 5], &ranges, 0.0, 1.0, &mut g); // -grad H
        let g = DVector::from_column_slice(&g);
        let want = k * (&null * &g);
        assert!((&x1 - &x0 - &want).amax() < 1e-12, "{}", (&x1 - &x0 - &want).amax());
        // It descends H: grad H . (x1 - x0) = -k g^T N g < 0, and moves joint 0 (at 1.95 of
        // [-1, 2]) and joint 2 (at 0.295 of [0.1, 0.3]) away from their upper limits.
        assert!(g.dot(&(&x1 - &x0)) > 0.0);
        assert!(x1[0] < x0[0] && x1[2] < x0[2], "{x0} {x1}");
    }

    #[test]
    fn a_square_arm_ignores_the_null_space_term() {
        let j = jac(6, 6);
        let rhs = [1.0, -2.0, 0.5, 0.0, 3.0, -1.0];
        let (q, qd) = ([0.9; 6], [0.3; 6]);
        let ranges = [Some((-1.0, 1.0)); 6];
        let (mut z, mut a, mut b) = ([0.0; 6], [0.0; 6], [0.0; 6]);
        null_space_acceleration(&q, &qd, &ranges, 10.0, 100.0, &mut z);
        joint_acceleration_projected(|r, c| j[(r, c)], 6, 6, &rhs, &z, &mut a).unwrap();
        joint_acceleration(|r, c| j[(r, c)], 6, 6, &rhs, &qd, 0.0, &mut b).unwrap();
        assert_eq!(a, b);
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
