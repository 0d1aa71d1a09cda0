//! Trajectory specs: YAML parsing (defaults, round trips, unknown keys named with the valid
//! ones) and validation (every invalid value names its field, e.g. `trajectory.radius`).

use coload::experiment::trajectory::{CirclePlane, Trajectory, TrajectoryError, TrajectorySpec};

use super::{CIRCLE, assert_at_rest_at, build, build_err, parse, start};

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
