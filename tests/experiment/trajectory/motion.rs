//! Trajectory motion: analytic twists and accelerations against central differences, the
//! start/end guarantees, the formula of each kind (SI units, world frame), `is_planar` and
//! `end_time`.

use coload::experiment::trajectory::Trajectory;
use coload::robot::math::{so3_exp, so3_log};
use coload::robot::{Pose, RigidMotion};
use nalgebra::{Vector3, Vector6};

use super::{CIRCLE, LISSAJOUS, WAYPOINTS, ang, assert_at_rest_at, build, check_derivatives, lin, start};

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
