//! Object trajectories (`coload::experiment::trajectory`): analytic twists and accelerations
//! checked against central differences of the sampled poses and twists, the start/end
//! guarantees, YAML parsing and validation, and `is_planar`.

use coload::experiment::trajectory::{CirclePlane, Trajectory, TrajectoryError, TrajectorySpec};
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

#[test]
fn waypoints_derivatives_match_differences_inside_segments_and_at_boundaries() {
    let traj = build(WAYPOINTS);
    for t in [0.01, 0.7, 1.3, 2.0, 2.6, 3.5, 4.2, 5.0, 5.9, 6.99, 7.0, 8.0] {
        check_derivatives(&traj, t);
    }
}

#[test]
fn circle_derivatives_match_differences_during_and_after_the_ramp() {
    for plane in ["xy", "xz", "yz"] {
        let traj = build(&CIRCLE.replace("plane: yz", &format!("plane: {plane}")));
        for t in [0.01, 0.4, 1.25, 2.4, 2.5, 2.6, 4.0, 11.3] {
            check_derivatives(&traj, t);
        }
    }
    // Without a ramp: full speed from the start.
    let traj = build(&CIRCLE.replace("ramp: 2.5", "ramp: 0"));
    for t in [0.01, 0.8, 5.2] {
        check_derivatives(&traj, t);
    }
}

#[test]
fn lissajous_derivatives_match_differences_during_and_after_the_ramp() {
    let traj = build(LISSAJOUS);
    for t in [0.01, 0.9, 1.5, 2.99, 3.0, 3.2, 6.4, 17.0] {
        check_derivatives(&traj, t);
    }
    let traj = build(&LISSAJOUS.replace("ramp: 3.0", "ramp: 0"));
    for t in [0.01, 1.1, 4.7] {
        check_derivatives(&traj, t);
    }
}

#[test]
fn ramped_and_rest_to_rest_trajectories_start_at_the_start_pose_at_rest() {
    for yaml in [WAYPOINTS, CIRCLE, LISSAJOUS, "type: hold"] {
        let traj = build(yaml);
        assert_at_rest_at(&traj.sample(0.0), &start(), 1e-15, yaml);
        // A negative or NaN time reads as 0.
        assert_eq!(traj.sample(-1.0), traj.sample(0.0));
        assert_eq!(traj.sample(f64::NAN), traj.sample(0.0));
    }
}

#[test]
fn without_a_ramp_the_circle_starts_at_the_start_pose_at_full_speed() {
    let traj = build("{type: circle, radius: 0.1, period: 2.0, plane: xz, ramp: 0}");
    let m = traj.sample(0.0);
    assert!((m.pose.pos - start().pos).norm() < 1e-15);
    assert_eq!(m.pose.rot, start().rot);
    // v = r omega e2 (+z), a = -r omega^2 e1 (centripetal, -x).
    let omega = std::f64::consts::PI;
    assert!((lin(&m.twist) - Vector3::new(0.0, 0.0, 0.1 * omega)).norm() < 1e-14);
    assert!((lin(&m.accel) - Vector3::new(-0.1 * omega * omega, 0.0, 0.0)).norm() < 1e-14);
}

#[test]
fn circle_runs_round_its_centre_at_the_full_rate_after_the_ramp() {
    let traj = build("{type: circle, radius: 0.1, period: 2.0, plane: xy}");
    // Default ramp = one period; the centre is start - r e1.
    let centre = start().pos - Vector3::new(0.1, 0.0, 0.0);
    let omega = std::f64::consts::PI;
    for t in [0.3, 1.0, 1.99, 2.0, 3.7, 10.1] {
        let m = traj.sample(t);
        assert!(((m.pose.pos - centre).norm() - 0.1).abs() < 1e-14, "t = {t}");
        assert!((m.pose.pos.z - start().pos.z).abs() < 1e-15);
        assert_eq!(m.pose.rot, start().rot);
        if t >= 2.0 {
            assert!((lin(&m.twist).norm() - 0.1 * omega).abs() < 1e-13, "t = {t}");
            // Periodic after the ramp.
            assert!((traj.sample(t + 2.0).pose.pos - m.pose.pos).norm() < 1e-13);
        } else {
            assert!(lin(&m.twist).norm() < 0.1 * omega);
        }
    }
    // phase(ramp) = omega ramp / 2 = pi: half way round.
    assert!((traj.sample(2.0).pose.pos - (centre - Vector3::new(0.1, 0.0, 0.0))).norm() < 1e-13);
}

#[test]
fn hold_is_constant() {
    let traj = build("type: hold");
    assert_eq!(traj.end_time(), None);
    for t in [0.0, 0.5, 3.0, 1e6, f64::INFINITY] {
        assert_eq!(traj.sample(t), RigidMotion::at_rest(start()), "t = {t}");
    }
}

#[test]
fn waypoints_are_reached_at_their_times_at_rest_and_held_after_the_end() {
    let traj = build(WAYPOINTS);
    assert_eq!(traj.end_time(), Some(7.0));
    let s = start();
    let expect = [
        (2.0, [0.10, -0.05, 0.08], [10.0, 20.0, -15.0]),
        (3.5, [0.02, 0.03, 0.12], [0.0, 0.0, 0.0]),
        (5.0, [-0.05, 0.0, 0.0], [-30.0, 45.0, 60.0]),
        (7.0, [0.0, 0.0, 0.0], [0.0, 170.0, 0.0]),
    ];
    for (time, dp, rv_deg) in expect {
        // World-frame rotation vector applied on the left of the start orientation.
        let rv = Vector3::from(rv_deg).map(f64::to_radians);
        let pose = Pose::new(so3_exp(&rv) * s.rot, s.pos + Vector3::from(dp));
        assert_at_rest_at(&traj.sample(time), &pose, 1e-12, &format!("waypoint at {time} s"));
        // Continuous at the waypoint: just before it is almost there.
        let before = traj.sample(time - 1e-7);
        assert!((before.pose.pos - pose.pos).norm() < 1e-12 && (before.pose.rot - pose.rot).norm() < 1e-12);
    }
    let last = traj.sample(7.0);
    for t in [7.0 + 1e-9, 8.0, 100.0, f64::INFINITY] {
        assert_eq!(traj.sample(t), last, "t = {t}");
        assert_eq!(traj.sample(t).twist, Vector6::zeros());
    }
    // Between waypoints it moves.
    assert!(traj.sample(1.0).twist.norm() > 1e-3);
}

#[test]
fn waypoint_orientation_follows_the_segment_geodesic() {
    // One segment turning 90 deg about world y: half way (s = 1/2) it is turned 45 deg.
    let traj = build("{type: waypoints, waypoints: [{time: 2, rotation_deg: [0, 90, 0]}]}");
    let m = traj.sample(1.0);
    let want = so3_exp(&Vector3::new(0.0, std::f64::consts::FRAC_PI_4, 0.0)) * start().rot;
    assert!((m.pose.rot - want).norm() < 1e-14);
    // World angular velocity about +y only: w = R_0 phi s', s'(1/2) = 30/16 / T.
    let w = ang(&m.twist);
    let want_w = Vector3::new(0.0, std::f64::consts::FRAC_PI_2 * 30.0 / 16.0 / 2.0, 0.0);
    assert!((w - want_w).norm() < 1e-13, "{w:?}");
    assert!(lin(&m.twist).norm() == 0.0);
}

#[test]
fn orientation_oscillation_turns_about_its_world_axis() {
    let traj = build(
        "{type: circle, radius: 0.0, period: 1.0, ramp: 0, \
          orientation: {axis: [0, 0, 2], amplitude_deg: 30, period: 4.0}}",
    );
    // theta(1) = amplitude sin(pi / 2) = 30 deg about world z, on the left of R_start.
    let want = so3_exp(&Vector3::new(0.0, 0.0, 30f64.to_radians())) * start().rot;
    let m = traj.sample(1.0);
    assert!((m.pose.rot - want).norm() < 1e-14);
    assert!(ang(&m.twist).norm() < 1e-14, "theta' = 0 at the peak");
    // wdot = -A omega^2 about z.
    let omega = std::f64::consts::FRAC_PI_2;
    let wdot = ang(&m.accel);
    assert!((wdot - Vector3::new(0.0, 0.0, -30f64.to_radians() * omega * omega)).norm() < 1e-13);
}

#[test]
fn lissajous_follows_its_formula_after_the_ramp() {
    let traj = build(LISSAJOUS);
    let t = 5.3;
    let m = traj.sample(t);
    let (a, f, ph) = ([0.05, 0.03, 0.04], [0.5, 0.75, 0.25], [30f64, -60.0, 90.0]);
    for i in 0..3 {
        let phi = ph[i].to_radians();
        let w = std::f64::consts::TAU * f[i];
        let want = start().pos[i] + a[i] * ((w * t + phi).sin() - phi.sin());
        assert!((m.pose.pos[i] - want).abs() < 1e-14, "axis {i}");
        assert!((m.twist[i] - a[i] * w * (w * t + phi).cos()).abs() < 1e-14);
        assert!((m.accel[i] + a[i] * w * w * (w * t + phi).sin()).abs() < 1e-13);
    }
}

#[test]
fn yaml_defaults_are_applied() {
    // circle: plane xz, ramp one period, no orientation.
    let spec = parse("{type: circle, radius: 0.1, period: 2.0}");
    let TrajectorySpec::Circle { plane, ramp, orientation, .. } = &spec else { panic!("{spec:?}") };
    assert_eq!((*plane, *ramp, orientation.is_none()), (CirclePlane::Xz, None, true));
    let default = Trajectory::new(&spec, &start()).unwrap();
    let explicit = build("{type: circle, radius: 0.1, period: 2.0, plane: xz, ramp: 2.0}");
    for t in [0.5, 1.7, 3.0] {
        assert_eq!(default.sample(t), explicit.sample(t));
    }
    // lissajous: phase 0, ramp = one period of the slowest nonzero frequency (1 / 0.25 Hz).
    let default = build("{type: lissajous, amplitude: [0.1, 0, 0.1], frequency_hz: [0.5, 0, 0.25]}");
    let explicit = build(
        "{type: lissajous, amplitude: [0.1, 0, 0.1], frequency_hz: [0.5, 0, 0.25], phase_deg: [0, 0, 0], ramp: 4}",
    );
    let other_ramp = build("{type: lissajous, amplitude: [0.1, 0, 0.1], frequency_hz: [0.5, 0, 0.25], ramp: 2}");
    for t in [0.5, 3.0, 6.0] {
        assert_eq!(default.sample(t), explicit.sample(t));
    }
    assert_ne!(default.sample(1.0), other_ramp.sample(1.0));
    // waypoint position and rotation default to zero.
    let traj = build("{type: waypoints, waypoints: [{time: 1.0}]}");
    assert_at_rest_at(&traj.sample(1.0), &start(), 1e-15, "zero waypoint");
}

#[test]
fn yaml_parses_inside_an_experiment_block() {
    #[derive(serde::Deserialize)]
    struct Experiment {
        trajectory: TrajectorySpec,
    }
    let file = "trajectory:\n  type: waypoints\n  waypoints:\n    - time: 1.5\n      position: [0.0, 0.0, 0.1]\n";
    let e: Experiment = serde_yaml::from_str(file).unwrap();
    let TrajectorySpec::Waypoints { waypoints } = &e.trajectory else { panic!() };
    assert_eq!((waypoints.len(), waypoints[0].time, waypoints[0].position), (1, 1.5, [0.0, 0.0, 0.1]));
    // Round trip through YAML.
    let back: TrajectorySpec = serde_yaml::from_str(&serde_yaml::to_string(&e.trajectory).unwrap()).unwrap();
    assert_eq!(back, e.trajectory);
    let spec = parse(CIRCLE);
    assert_eq!(parse(&serde_yaml::to_string(&spec).unwrap()), spec);
}

fn parse_error(yaml: &str) -> String {
    match serde_yaml::from_str::<TrajectorySpec>(yaml) {
        Ok(spec) => panic!("expected a parse error for {yaml}, got {spec:?}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn yaml_unknown_keys_are_rejected_naming_the_valid_ones() {
    let cases: [(&str, &[&str]); 6] = [
        (
            "{type: circle, radius: 0.1, period: 2, radious: 3}",
            &["radious", "radius", "period", "plane", "ramp", "orientation"],
        ),
        (
            "{type: lissajous, amplitude: [0,0,0], frequency_hz: [0,0,0], freq: 1}",
            &["freq", "amplitude", "frequency_hz", "phase_deg", "ramp", "orientation"],
        ),
        ("{type: waypoints, waypoints: [], extra: 1}", &["extra", "waypoints"]),
        (
            "{type: waypoints, waypoints: [{time: 1, rotation: [0, 0, 0]}]}",
            &["rotation", "time", "position", "rotation_deg"],
        ),
        (
            "{type: circle, radius: 0.1, period: 2, orientation: {axis: [0,1,0], amplitude: 3, period: 1}}",
            &["amplitude", "axis", "amplitude_deg", "period"],
        ),
        ("{type: spiral, radius: 1}", &["spiral", "hold", "waypoints", "circle", "lissajous"]),
    ];
    for (yaml, names) in cases {
        let msg = parse_error(yaml);
        for name in names {
            assert!(msg.contains(&format!("`{name}`")), "{yaml}: message `{msg}` does not name `{name}`");
        }
    }
    // hold takes no other key.
    let msg = parse_error("{type: hold, radius: 0.1}");
    assert!(msg.contains("radius"), "{msg}");
    // Missing required keys are named too.
    assert!(parse_error("{type: circle, radius: 0.1}").contains("`period`"));
    assert!(parse_error("{radius: 0.1, period: 1}").contains("type"));
}

#[track_caller]
fn assert_field(err: &TrajectoryError, want: &str) {
    assert_eq!(err.field(), want, "{err}");
    // Callers locate the field from the message's leading backquoted path.
    assert!(err.to_string().starts_with(&format!("`{want}`")), "message `{err}` does not start with `{want}`");
}

#[test]
fn invalid_values_name_the_field() {
    use TrajectoryError as E;
    let circle = |extra: &str| format!("{{type: circle, radius: 0.1, period: 2.0, {extra}}}");
    let e = build_err("{type: circle, radius: .nan, period: 2.0}");
    assert!(matches!(e, E::NonFinite { .. }));
    assert_field(&e, "trajectory.radius");
    let e = build_err("{type: circle, radius: -0.1, period: 2.0}");
    assert!(matches!(e, E::Negative { value, unit: "m", .. } if value == -0.1));
    assert_field(&e, "trajectory.radius");
    let e = build_err("{type: circle, radius: 0.1, period: 0}");
    assert!(matches!(e, E::NotPositive { unit: "s", .. }));
    assert_field(&e, "trajectory.period");
    let e = build_err("{type: circle, radius: 0.1, period: .inf}");
    assert!(matches!(e, E::NonFinite { .. }));
    assert_field(&e, "trajectory.period");
    let e = build_err(&circle("ramp: -1"));
    assert!(matches!(e, E::Negative { .. }));
    assert_field(&e, "trajectory.ramp");
    assert!(e.to_string().contains("use 0"), "{e}");
    // ramp 0 is allowed.
    build(&circle("ramp: 0"));
    let e = build_err(&circle("orientation: {axis: [0, 0, 0], amplitude_deg: 5, period: 1}"));
    assert!(matches!(e, E::ZeroAxis { .. }));
    assert_field(&e, "trajectory.orientation.axis");
    let e = build_err(&circle("orientation: {axis: [0, .nan, 1], amplitude_deg: 5, period: 1}"));
    assert!(matches!(e, E::NonFinite { .. }));
    assert_field(&e, "trajectory.orientation.axis[1]");
    let e = build_err(&circle("orientation: {axis: [0, 1, 0], amplitude_deg: -5, period: 1}"));
    assert!(matches!(e, E::Negative { unit: "deg", .. }));
    assert_field(&e, "trajectory.orientation.amplitude_deg");
    let e = build_err(&circle("orientation: {axis: [0, 1, 0], amplitude_deg: 5, period: -1}"));
    assert!(matches!(e, E::NotPositive { .. }));
    assert_field(&e, "trajectory.orientation.period");

    let liss =
        |a: &str, f: &str, p: &str| format!("{{type: lissajous, amplitude: {a}, frequency_hz: {f}, phase_deg: {p}}}");
    let e = build_err(&liss("[0.1, -0.2, 0]", "[1, 1, 1]", "[0, 0, 0]"));
    assert!(matches!(e, E::Negative { unit: "m", .. }));
    assert_field(&e, "trajectory.amplitude[1]");
    let e = build_err(&liss("[0.1, 0.2, 0]", "[1, 1, -1]", "[0, 0, 0]"));
    assert!(matches!(e, E::Negative { unit: "Hz", .. }));
    assert_field(&e, "trajectory.frequency_hz[2]");
    let e = build_err(&liss("[0.1, 0.2, 0]", "[1, 1, 1]", "[.inf, 0, 0]"));
    assert!(matches!(e, E::NonFinite { .. }));
    assert_field(&e, "trajectory.phase_deg[0]");

    let e = build_err("{type: waypoints, waypoints: []}");
    assert!(matches!(e, E::NoWaypoints { .. }));
    assert_field(&e, "trajectory.waypoints");
    let e = build_err("{type: waypoints, waypoints: [{time: 0}]}");
    assert!(matches!(e, E::TimeNotIncreasing { time, previous, .. } if time == 0.0 && previous == 0.0));
    assert_field(&e, "trajectory.waypoints[0].time");
    let e = build_err("{type: waypoints, waypoints: [{time: 1}, {time: 2}, {time: 2}]}");
    assert!(matches!(e, E::TimeNotIncreasing { time, previous, .. } if time == 2.0 && previous == 2.0));
    assert_field(&e, "trajectory.waypoints[2].time");
    let e = build_err("{type: waypoints, waypoints: [{time: 1}, {time: 3}, {time: 2}]}");
    assert_field(&e, "trajectory.waypoints[2].time");
    let e = build_err("{type: waypoints, waypoints: [{time: 1, position: [0, .nan, 0]}]}");
    assert!(matches!(e, E::NonFinite { .. }));
    assert_field(&e, "trajectory.waypoints[0].position[1]");
    let e = build_err("{type: waypoints, waypoints: [{time: 1, rotation_deg: [0, 0, -.inf]}]}");
    assert_field(&e, "trajectory.waypoints[0].rotation_deg[2]");
}

#[test]
fn half_turns_between_waypoints_are_refused() {
    // 179 deg from the previous waypoint is fine; 180 deg is ambiguous.
    build("{type: waypoints, waypoints: [{time: 1, rotation_deg: [0, 0, 179]}]}");
    let e = build_err(
        "{type: waypoints, waypoints: [{time: 1, rotation_deg: [0, 0, 90]}, {time: 2, rotation_deg: [0, 0, -90]}]}",
    );
    assert!(
        matches!(e, TrajectoryError::RotationAmbiguous { index: 1, angle_deg, .. } if (angle_deg - 180.0).abs() < 1e-6)
    );
    assert_field(&e, "trajectory.waypoints[1].rotation_deg");
    assert!(e.to_string().contains("intermediate waypoint"), "{e}");
    // Relative to the start pose for the first waypoint (a 190 deg rotation vector is a
    // 170 deg turn the other way: allowed).
    let e = build_err("{type: waypoints, waypoints: [{time: 1, rotation_deg: [180, 0, 0]}]}");
    assert!(matches!(e, TrajectoryError::RotationAmbiguous { index: 0, .. }));
    build("{type: waypoints, waypoints: [{time: 1, rotation_deg: [190, 0, 0]}]}");
}

#[test]
fn a_non_finite_start_pose_is_refused() {
    let mut s = start();
    s.pos.y = f64::NAN;
    let e = Trajectory::new(&TrajectorySpec::Hold {}, &s).unwrap_err();
    assert!(matches!(e, TrajectoryError::NonFinite { .. }));
    assert_field(&e, "trajectory.start");
    assert_eq!(parse(CIRCLE).validate(), Ok(()));
    assert!(parse("{type: circle, radius: -1, period: 1}").validate().is_err());
}

/// Whether every sample keeps `y` at the start's and turns about world y only.
fn stays_planar(traj: &Trajectory) -> bool {
    let s = start();
    (0..400).map(|k| k as f64 * 0.025).all(|t| {
        let m = traj.sample(t);
        let turn = so3_log(&(m.pose.rot * s.rot.transpose()));
        let w = ang(&m.twist);
        let wd = ang(&m.accel);
        (m.pose.pos.y - s.pos.y).abs() < 1e-14
            && m.twist[1] == 0.0
            && m.accel[1] == 0.0
            && [turn.x, turn.z, w.x, w.z, wd.x, wd.z].iter().all(|c| c.abs() < 1e-12)
    })
}

#[test]
fn is_planar_matches_the_motion() {
    let planar = [
        "type: hold",
        "{type: circle, radius: 0.1, period: 2, plane: xz}",
        "{type: circle, radius: 0.1, period: 2}",
        "{type: circle, radius: 0, period: 2, plane: xy}",
        "{type: circle, radius: 0.1, period: 2, orientation: {axis: [0, -2, 0], amplitude_deg: 20, period: 1}}",
        "{type: circle, radius: 0.1, period: 2, orientation: {axis: [1, 0, 0], amplitude_deg: 0, period: 1}}",
        "{type: lissajous, amplitude: [0.1, 0, 0.05], frequency_hz: [1, 2, 0.5]}",
        "{type: lissajous, amplitude: [0.1, 0.2, 0.05], frequency_hz: [1, 0, 0.5]}",
        "{type: waypoints, waypoints: [{time: 1, position: [0.1, 0, -0.1], rotation_deg: [0, 40, 0]}, \
          {time: 2, rotation_deg: [0, -30, 0]}]}",
    ];
    for yaml in planar {
        let traj = build(yaml);
        assert!(traj.is_planar(), "{yaml} should be planar");
        assert!(stays_planar(&traj), "{yaml} leaves the plane");
    }
    let not_planar = [
        "{type: circle, radius: 0.1, period: 2, plane: xy}",
        "{type: circle, radius: 0.1, period: 2, plane: yz}",
        "{type: circle, radius: 0.1, period: 2, orientation: {axis: [0, 1, 0.1], amplitude_deg: 20, period: 1}}",
        "{type: lissajous, amplitude: [0.1, 0.01, 0.05], frequency_hz: [1, 2, 0.5]}",
        "{type: lissajous, amplitude: [0.1, 0, 0], frequency_hz: [1, 0, 0], \
          orientation: {axis: [1, 0, 0], amplitude_deg: 5, period: 1}}",
        "{type: waypoints, waypoints: [{time: 1, position: [0.1, 0.001, 0]}]}",
        "{type: waypoints, waypoints: [{time: 1, position: [0.1, 0, 0]}, {time: 2, rotation_deg: [0, 10, 1]}]}",
    ];
    for yaml in not_planar {
        let traj = build(yaml);
        assert!(!traj.is_planar(), "{yaml} should not be planar");
        assert!(!stays_planar(&traj), "{yaml} stays in the plane");
    }
}

#[test]
fn end_time_is_none_for_periodic_kinds() {
    assert_eq!(build(CIRCLE).end_time(), None);
    assert_eq!(build(LISSAJOUS).end_time(), None);
    assert_eq!(build(WAYPOINTS).end_time(), Some(7.0));
}
