//! `type: random_waypoints`: waypoints drawn from the experiment's seed. The same seed gives the
//! same waypoints bit for bit (pinned numbers: a change of generator or of the order of the
//! draws fails here), different seeds differ, every waypoint lies within `radius` and
//! `rotation` of the start pose, and the path is continuous in position, velocity and
//! acceleration at every waypoint (rest to rest).

use std::path::Path;

use coload::experiment::Experiment;
use coload::experiment::trajectory::{MAX_RANDOM_ROTATION, Trajectory, TrajectoryError, TrajectorySpec};
use coload::robot::Pose;
use coload::robot::math::so3_log;

use super::{H, build_err, check_derivatives, start};

fn spec(count: usize, segment_time: f64, radius: f64, rotation: f64, seed: u64) -> TrajectorySpec {
    TrajectorySpec::RandomWaypoints { count, segment_time, radius, rotation, seed }
}

fn traj(s: &TrajectorySpec, start: &Pose) -> Trajectory {
    Trajectory::new(s, start).unwrap_or_else(|e| panic!("{s:?}: {e}"))
}

/// The waypoint poses: the motion exactly at `(k + 1) segment_time`.
fn waypoints(t: &Trajectory, count: usize, segment_time: f64) -> Vec<Pose> {
    (0..count).map(|k| t.sample((k + 1) as f64 * segment_time).pose).collect()
}

#[test]
fn the_same_seed_gives_the_same_waypoints_bit_for_bit() {
    let s = spec(4, 0.5, 0.05, 0.2, 7);
    let (a, b) = (traj(&s, &Pose::identity()), traj(&s, &Pose::identity()));
    let wa = waypoints(&a, 4, 0.5);
    for (x, y) in wa.iter().zip(waypoints(&b, 4, 0.5)) {
        assert_eq!(x.pos.map(f64::to_bits), y.pos.map(f64::to_bits));
        assert_eq!(x.rot.map(f64::to_bits), y.rot.map(f64::to_bits));
    }
    // Pinned: seed 7 from the identity start pose (the offsets themselves, made of IEEE
    // arithmetic alone: the same on every machine). These numbers are the contract that a seed
    // gives the same run on any machine and with any later version; the rotations go through
    // `exp` (sin, cos of the platform's libm), so they are compared with a tolerance.
    let pinned = [
        [0.0028105747292076267, -0.04416034727644316, 0.009566527429124916],
        [0.024827245215125096, 0.030412837339740206, -0.022258791554936],
        [-0.02095958466589373, 0.03682680678478343, -0.01755511194312226],
        [-0.008142236061437491, -0.0009756208359731344, -0.028773061502864218],
    ];
    for (w, p) in wa.iter().zip(pinned) {
        assert_eq!(w.pos.as_slice(), p.as_slice());
    }
    let rv = so3_log(&wa[1].rot);
    let want = nalgebra::Vector3::new(0.06370341369657563, -0.0023804485423995253, 0.16278724964926802);
    assert!((rv - want).norm() < 1e-14, "{rv:?}");
    // Different seeds differ, in every waypoint.
    let c = traj(&spec(4, 0.5, 0.05, 0.2, 8), &Pose::identity());
    for (x, y) in wa.iter().zip(waypoints(&c, 4, 0.5)) {
        assert!((x.pos - y.pos).norm() > 1e-6 && (x.rot - y.rot).norm() > 1e-6);
    }
    // The count does not change the waypoints already drawn (one stream, drawn in order).
    let d = traj(&spec(2, 0.5, 0.05, 0.2, 7), &Pose::identity());
    assert_eq!(waypoints(&d, 2, 0.5), wa[..2].to_vec());
}

#[test]
fn every_waypoint_lies_within_the_radius_and_the_rotation() {
    let s0 = start();
    let mut farthest: f64 = 0.0;
    let mut most_turned: f64 = 0.0;
    for seed in 0..200 {
        let (radius, rotation) = (0.05, 0.3);
        let t = traj(&spec(10, 0.4, radius, rotation, seed), &s0);
        for (k, w) in waypoints(&t, 10, 0.4).iter().enumerate() {
            let d = (w.pos - s0.pos).norm();
            let a = so3_log(&(w.rot * s0.rot.transpose())).norm();
            assert!(d <= radius * (1.0 + 1e-12), "seed {seed} waypoint {k}: {d} m from the start, radius {radius}");
            assert!(a <= rotation + 1e-12, "seed {seed} waypoint {k}: turned {a} rad, rotation {rotation}");
            farthest = farthest.max(d / radius);
            most_turned = most_turned.max(a / rotation);
        }
    }
    // The bounds are reached, not just respected (2000 draws uniform in the ball and the angle).
    assert!(farthest > 0.95 && most_turned > 0.99, "{farthest} {most_turned}");
    // Radius and rotation 0: every waypoint is the start pose.
    let t = traj(&spec(3, 1.0, 0.0, 0.0, 5), &s0);
    for w in waypoints(&t, 3, 1.0) {
        assert_eq!(w.pos, s0.pos);
        assert!((w.rot - s0.rot).norm() < 1e-15);
    }
}

#[test]
fn the_path_is_continuous_at_every_waypoint_and_ends_at_rest() {
    let (count, dt) = (6, 1.5);
    let t = traj(&spec(count, dt, 0.08, 0.5, 42), &start());
    assert_eq!(t.end_time(), Some(count as f64 * dt));
    for k in 1..=count {
        let tk = k as f64 * dt;
        let (before, at, after) = (t.sample(tk - 1e-9), t.sample(tk), t.sample(tk + 1e-9));
        // Position, velocity and acceleration meet at the waypoint (rest to rest: both zero).
        assert!((before.pose.pos - at.pose.pos).norm() < 1e-12 && (after.pose.pos - at.pose.pos).norm() < 1e-12, "position jumps at t = {tk}");
        assert!((before.pose.rot - at.pose.rot).norm() < 1e-12 && (after.pose.rot - at.pose.rot).norm() < 1e-12, "orientation jumps at t = {tk}");
        for m in [&before, &at, &after] {
            assert!(m.twist.norm() < 1e-6 && m.accel.norm() < 1e-6, "t = {tk}: twist {:?} accel {:?}", m.twist, m.accel);
        }
        // And the analytic derivatives match differences inside the segments and next to the
        // waypoint (at it, the jerk jumps and the difference is off by O(H jerk)).
        check_derivatives(&t, tk - 10.0 * H);
        check_derivatives(&t, tk - 0.3 * dt);
        check_derivatives(&t, tk - 0.5 * dt + H);
    }
    // Held at the last waypoint afterwards.
    assert_eq!(t.sample(100.0).pose, t.sample(count as f64 * dt).pose);
}

#[test]
fn the_experiments_seed_draws_the_waypoints() {
    let text = |seed: u64| {
        format!("name: r\nscene: s.xml\nduration: 1\nseed: {seed}\ntrajectory: {{type: random_waypoints, count: 3, segment_time: 0.3, radius: 0.02, rotation: 0.1}}\n")
    };
    let exp = |seed| Experiment::parse(Path::new("r.yaml"), text(seed)).unwrap();
    assert_eq!(exp(9).spec.trajectory, Some(spec(3, 0.3, 0.02, 0.1, 9)));
    // `--set seed=..` draws again.
    let o = coload::experiment::Overrides { set: vec![coload::experiment::Override::from_assignment("seed=4").unwrap()], ..Default::default() };
    assert_eq!(exp(9).with_overrides(&o).unwrap().spec.trajectory, Some(spec(3, 0.3, 0.02, 0.1, 4)));
}

#[test]
fn bad_parameters_name_their_field() {
    let yaml = |count: &str, segment_time: &str, radius: &str, rotation: &str| {
        format!("{{type: random_waypoints, count: {count}, segment_time: {segment_time}, radius: {radius}, rotation: {rotation}}}")
    };
    let cases = [
        (yaml("0", "0.5", "0.05", "0.2"), "trajectory.count", "is 0; give from 1 to 100000 waypoints"),
        (yaml("100001", "0.5", "0.05", "0.2"), "trajectory.count", "give from 1 to 100000"),
        (yaml("3", "0", "0.05", "0.2"), "trajectory.segment_time", "greater than zero"),
        (yaml("3", "1e308", "0.05", "0.2"), "trajectory.segment_time", "finite"),
        (yaml("3", "0.5", "-0.1", "0.2"), "trajectory.radius", "zero or positive"),
        (yaml("3", "0.5", "0.05", "1.6"), "trajectory.rotation", "it must be less than 1.5707958"),
        (yaml("3", "0.5", "0.05", "-1"), "trajectory.rotation", "zero or positive"),
        (yaml("3", "0.5", "0.05", ".nan"), "trajectory.rotation", "finite"),
    ];
    for (yaml, field, words) in cases {
        let e: TrajectoryError = build_err(&yaml);
        assert_eq!(e.field(), field, "{yaml}: {e}");
        assert!(e.to_string().contains(words), "{yaml}: {e}");
    }
    // The largest rotation keeps two waypoints (each up to it from the start) less than
    // pi - 1e-6 apart: the segment check never fires for an accepted rotation.
    let t = traj(&spec(200, 0.1, 0.0, MAX_RANDOM_ROTATION * (1.0 - 1e-12), 3), &start());
    assert_eq!(t.end_time(), Some(200.0 * 0.1));
}
