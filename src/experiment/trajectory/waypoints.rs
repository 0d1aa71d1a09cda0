//! Waypoint trajectories: rest-to-rest minimum-jerk segments (Flash and Hogan, *The
//! coordination of arm movements*, J. Neurosci. 5(7), 1985) between consecutive waypoints,
//! position and orientation blended by the same `s(u) = 10u^3 - 15u^4 + 6u^5`.

use nalgebra::{Matrix3, Vector3, Vector6};

use super::error::{ROOT, TrajectoryError, finite};
use super::profile::min_jerk;
use super::spec::WaypointSpec;
use crate::robot::math::{so3_exp, so3_log};
use crate::robot::{Pose, RigidMotion};

/// Largest relative rotation (rad) allowed between consecutive waypoints: `log` is ambiguous
/// at `pi`.
pub(crate) const MAX_SEGMENT_ANGLE: f64 = std::f64::consts::PI - 1e-6;

/// One rest-to-rest segment from pose `(rot0, pos0)` at `t0` to `(rot0 exp([phi]), pos1)` at `t1`.
#[derive(Debug, Clone, PartialEq)]
struct Segment {
    /// Start and end times (s), `t0 < t1`.
    t0: f64,
    t1: f64,
    /// Start position of `O` (m, world) and displacement over the segment (m, world).
    pos0: Vector3<f64>,
    delta: Vector3<f64>,
    /// Start orientation (body to world).
    rot0: Matrix3<f64>,
    /// Body-frame rotation vector of the segment (rad), `phi = log(R_0^T R_1)`, `|phi| < pi`.
    phi: Vector3<f64>,
}

/// A validated waypoint trajectory: the segments and the absolute waypoint poses.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct WaypointPath {
    segments: Vec<Segment>,
    /// Absolute poses (world) of the implicit start waypoint and of every listed waypoint.
    poses: Vec<Pose>,
    /// The listed offsets: position (m, world) and rotation vector (rad, world), for `is_planar`.
    offsets: Vec<(Vector3<f64>, Vector3<f64>)>,
}

/// One waypoint, validated: time (s), position offset (m, world) and rotation vector (rad,
/// world) from the start pose.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Waypoint {
    pub(crate) time: f64,
    pub(crate) offset: Vector3<f64>,
    pub(crate) rotation: Vector3<f64>,
}

impl WaypointPath {
    /// Validate `spec` and anchor it at `start`.
    pub(crate) fn new(spec: &[WaypointSpec], start: &Pose) -> Result<WaypointPath, TrajectoryError> {
        if spec.is_empty() {
            return Err(TrajectoryError::NoWaypoints { field: format!("{ROOT}.waypoints") });
        }
        let field = |k: usize, name: &str| format!("{ROOT}.waypoints[{k}].{name}");
        let mut list = Vec::with_capacity(spec.len());
        let mut previous_time = 0.0;
        for (k, w) in spec.iter().enumerate() {
            let time = finite(&|| field(k, "time"), w.time)?;
            if time <= previous_time {
                return Err(TrajectoryError::TimeNotIncreasing { field: field(k, "time"), time, previous: previous_time });
            }
            let mut dp = Vector3::zeros();
            let mut rv = Vector3::zeros();
            for i in 0..3 {
                dp[i] = finite(&|| format!("{}[{i}]", field(k, "position")), w.position[i])?;
                rv[i] = finite(&|| format!("{}[{i}]", field(k, "rotation_deg")), w.rotation_deg[i])?.to_radians();
            }
            list.push(Waypoint { time, offset: dp, rotation: rv });
            previous_time = time;
        }
        WaypointPath::through(&list, start, &|k| field(k, "rotation_deg"))
    }

    /// The path through `list` (finite, times strictly increasing from above 0, at least one
    /// waypoint) from `start`; `field(k)` names waypoint `k`'s rotation in an error.
    pub(crate) fn through(list: &[Waypoint], start: &Pose, field: &dyn Fn(usize) -> String) -> Result<WaypointPath, TrajectoryError> {
        let mut poses = vec![*start];
        let mut offsets = Vec::with_capacity(list.len());
        let mut segments = Vec::with_capacity(list.len());
        let mut previous_time = 0.0;
        for (k, w) in list.iter().enumerate() {
            let pose = Pose::new(so3_exp(&w.rotation) * start.rot, start.pos + w.offset);
            let prev = poses[k];
            let phi = so3_log(&(prev.rot.transpose() * pose.rot));
            if phi.norm() >= MAX_SEGMENT_ANGLE {
                return Err(TrajectoryError::RotationAmbiguous { field: field(k), index: k, angle_deg: phi.norm().to_degrees() });
            }
            segments.push(Segment { t0: previous_time, t1: w.time, pos0: prev.pos, delta: pose.pos - prev.pos, rot0: prev.rot, phi });
            poses.push(pose);
            offsets.push((w.offset, w.rotation));
            previous_time = w.time;
        }
        Ok(WaypointPath { segments, poses, offsets })
    }

    /// Time (s) of the last waypoint.
    pub(crate) fn end_time(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.t1)
    }

    /// Whether no waypoint leaves the x-z plane or turns about anything but world y.
    pub(crate) fn is_planar(&self, tol: f64) -> bool {
        self.offsets.iter().all(|(dp, rv)| dp.y.abs() <= tol && rv.x.abs() <= tol && rv.z.abs() <= tol)
    }

    /// The motion at `t` (s, `t >= 0`): inside segment `[t0, t1)`
    /// `p = p_0 + (p_1 - p_0) s`, `R = R_0 exp([phi] s)`, `v = (p_1 - p_0) s'`, `w = R_0 phi s'`,
    /// `a = (p_1 - p_0) s''`, `wdot = R_0 phi s''` (world frame; `exp([phi] s) phi = phi`, so
    /// the world angular velocity `R phi s'` equals `R_0 phi s'`). Exactly at a waypoint's time,
    /// and after the last, the waypoint pose at rest.
    pub(crate) fn sample(&self, t: f64) -> RigidMotion {
        // First segment whose end is after t; segments[k] covers [t0, t1).
        let k = self.segments.partition_point(|s| s.t1 <= t);
        let Some(seg) = self.segments.get(k) else {
            return RigidMotion::at_rest(self.poses[self.poses.len() - 1]);
        };
        if t <= seg.t0 {
            return RigidMotion::at_rest(self.poses[k]);
        }
        let s = min_jerk(t - seg.t0, seg.t1 - seg.t0);
        let pos = seg.pos0 + seg.delta * s.value;
        let rot = seg.rot0 * so3_exp(&(seg.phi * s.value));
        let axis = seg.rot0 * seg.phi;
        let v = seg.delta * s.rate;
        let w = axis * s.rate;
        let a = seg.delta * s.accel;
        let wd = axis * s.accel;
        RigidMotion {
            pose: Pose::new(rot, pos),
            twist: Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z),
            accel: Vector6::new(a.x, a.y, a.z, wd.x, wd.y, wd.z),
        }
    }
}
