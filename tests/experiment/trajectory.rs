//! Object trajectories (`coload::experiment::trajectory`): analytic twists and accelerations
//! checked against central differences of the sampled poses and twists, the start/end
//! guarantees, YAML parsing and validation, and `is_planar`.
//!
//! - `motion`: derivatives against differences, the start and end guarantees, the formulas of
//!   each kind, `is_planar` and `end_time`;
//! - `spec`: YAML parsing (defaults, unknown keys) and the validation errors naming their field.
//!
//! This file holds their shared fixture: the start pose, builders and the difference checks.

mod motion;
mod random;
mod spec;

use coload::experiment::trajectory::{Trajectory, TrajectoryError, TrajectorySpec};
use coload::robot::math::{so3_exp, so3_log};
use coload::robot::{Pose, RigidMotion};
use nalgebra::{Matrix3, Vector3, Vector6};

/// A generic start pose: turned about a skew axis and away from the origin, so that errors in
/// the left/right placement of rotations or in offsets show.
fn start() -> Pose {
    Pose::new(so3_exp(&Vector3::new(0.3, -0.2, 0.5)), Vector3::new(0.4, 0.1, 0.8))
}

fn parse(yaml: &str) -> TrajectorySpec {
    serde_yaml::from_str(yaml).unwrap_or_else(|e| panic!("{yaml}\n-> {e}"))
}

fn build(yaml: &str) -> Trajectory {
    Trajectory::new(&parse(yaml), &start()).unwrap_or_else(|e| panic!("{yaml}\n-> {e}"))
}

fn build_err(yaml: &str) -> TrajectoryError {
    match Trajectory::new(&parse(yaml), &start()) {
        Ok(_) => panic!("expected an error for\n{yaml}"),
        Err(e) => e,
    }
}

fn lin(v: &Vector6<f64>) -> Vector3<f64> {
    v.fixed_rows::<3>(0).into()
}

fn ang(v: &Vector6<f64>) -> Vector3<f64> {
    v.fixed_rows::<3>(3).into()
}

/// Step (s) of the central differences. Their error is O(h^2) where the motion is smooth, but
/// O(h |jump of jerk|) at waypoints and ramp ends (the jerk is discontinuous there; ~1e-7 for
/// the motions below), plus round-off ~1e-16 / h ~ 1e-9.
const H: f64 = 1e-7;
/// Tolerance of the difference checks, relative to `1 + |value|`.
const TOL: f64 = 1e-6;

fn assert_close3(what: &str, t: f64, got: &Vector3<f64>, want: &Vector3<f64>, tol: f64) {
    let err = (got - want).norm();
    assert!(
        err <= tol * (1.0 + want.norm()),
        "{what} at t = {t}: analytic {want:?} vs difference {got:?} (|err| = {err:e})"
    );
}

/// Central differences of the pose give the twist; of the twist, the acceleration.
fn check_derivatives(traj: &Trajectory, t: f64) {
    let m = traj.sample(t);
    let (p, q) = (traj.sample(t + H), traj.sample(t - H));
    let v_fd = (p.pose.pos - q.pose.pos) / (2.0 * H);
    let w_fd = so3_log(&(p.pose.rot * q.pose.rot.transpose())) / (2.0 * H);
    assert_close3("v_O", t, &v_fd, &lin(&m.twist), TOL);
    assert_close3("w", t, &w_fd, &ang(&m.twist), TOL);
    let acc_fd = (p.twist - q.twist) / (2.0 * H);
    assert_close3("a_O", t, &lin(&acc_fd), &lin(&m.accel), TOL);
    assert_close3("wdot", t, &ang(&acc_fd), &ang(&m.accel), TOL);
    // The orientation stays a rotation.
    let r = m.pose.rot;
    assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12 && (r.determinant() - 1.0).abs() < 1e-12);
}

fn assert_at_rest_at(m: &RigidMotion, pose: &Pose, tol: f64, what: &str) {
    assert!((m.pose.pos - pose.pos).norm() <= tol, "{what}: position {:?} vs {:?}", m.pose.pos, pose.pos);
    assert!((m.pose.rot - pose.rot).norm() <= tol, "{what}: rotation {:?} vs {:?}", m.pose.rot, pose.rot);
    assert!(m.twist.norm() <= tol, "{what}: twist {:?}", m.twist);
    assert!(m.accel.norm() <= tol, "{what}: accel {:?}", m.accel);
}

const WAYPOINTS: &str = "
type: waypoints
waypoints:
  - {time: 2.0, position: [0.10, -0.05, 0.08], rotation_deg: [10, 20, -15]}
  - {time: 3.5, position: [0.02, 0.03, 0.12]}
  - {time: 5.0, position: [-0.05, 0.0, 0.0], rotation_deg: [-30, 45, 60]}
  - {time: 7.0, rotation_deg: [0, 170, 0]}
";

const CIRCLE: &str = "
type: circle
radius: 0.08
period: 3.0
plane: yz
ramp: 2.5
orientation: {axis: [1, 2, -0.5], amplitude_deg: 25, period: 1.7}
";

const LISSAJOUS: &str = "
type: lissajous
amplitude: [0.05, 0.03, 0.04]
frequency_hz: [0.5, 0.75, 0.25]
phase_deg: [30, -60, 90]
ramp: 3.0
orientation: {axis: [0, 0, 1], amplitude_deg: 15, period: 2.2}
";
