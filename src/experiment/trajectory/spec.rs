//! The YAML `trajectory:` block, as written (angles in degrees). [`super::Trajectory::new`]
//! validates it and converts it to radians; `trajectory/read.rs` reads it from YAML.

use serde::{Deserialize, Serialize};

/// What the YAML `trajectory:` block deserialises into; `type` selects the kind. Positions are
/// offsets (m, world frame) from the start pose's position; rotations (deg, world frame) act
/// on the start orientation. Unknown keys are refused. Read by hand (`trajectory/read.rs`), not as
/// a serde tagged enum, so that errors inside keep their line, column and field path.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "type", rename_all = "snake_case")]
pub enum TrajectorySpec {
    /// `type: hold`: stay at the start pose (zero twist and acceleration). No other keys (a
    /// struct variant, so that `deny_unknown_fields` refuses them; a unit variant would not).
    Hold {},
    /// `type: waypoints`: rest-to-rest minimum-jerk segments through the listed waypoints,
    /// starting from the start pose at `t = 0`; holds the last waypoint afterwards.
    Waypoints {
        /// The waypoints in strictly increasing `time` (all > 0); at least one.
        waypoints: Vec<WaypointSpec>,
    },
    /// `type: random_waypoints`: `count` waypoints drawn from the experiment's `seed`, one every
    /// `segment_time`, each within `radius` of the start position and `rotation` of the start
    /// orientation (see `trajectory/random.rs`); minimum-jerk segments as `waypoints`.
    RandomWaypoints {
        /// Number of waypoints, 1 to `MAX_RANDOM_WAYPOINTS` (100,000).
        count: usize,
        /// Time (s) from one waypoint to the next (and from the start to the first), `> 0`.
        segment_time: f64,
        /// Largest distance (m) of a waypoint from the start position, `>= 0`.
        radius: f64,
        /// Largest rotation angle (rad) of a waypoint from the start orientation, in
        /// `[0, (pi - 1e-6) / 2)`.
        rotation: f64,
        /// The experiment's top-level `seed` (set when the experiment is read; not a key of
        /// the block).
        #[serde(skip)]
        seed: u64,
    },
    /// `type: circle`: the reference point `O` runs round a circle through the start position
    /// at a rate that rises smoothly from zero over `ramp`; periodic, never ends.
    Circle {
        /// Circle radius (m), `>= 0`.
        radius: f64,
        /// Time of one revolution at full speed (s), `> 0`.
        period: f64,
        /// World plane of the circle (default `xz`, the plane of planar scenes).
        #[serde(default)]
        plane: CirclePlane,
        /// Duration (s) of the smooth start, `>= 0`; `0` starts at full speed. Default: one
        /// `period`.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ramp: Option<f64>,
        /// Optional orientation oscillation (default: none, the orientation stays the start's).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        orientation: Option<OrientationSpec>,
    },
    /// `type: lissajous`: an independent sinusoid on each world axis, faded in by the ramp
    /// envelope; periodic (or quasi-periodic), never ends.
    Lissajous {
        /// Amplitude per world axis `[ax, ay, az]` (m), each `>= 0`.
        amplitude: [f64; 3],
        /// Frequency per world axis `[fx, fy, fz]` (Hz), each `>= 0`.
        frequency_hz: [f64; 3],
        /// Phase per world axis (deg); default `[0, 0, 0]`.
        #[serde(default)]
        phase_deg: [f64; 3],
        /// Duration (s) of the envelope fade-in, `>= 0`; `0` for none. Default: one period
        /// of the slowest axis with a nonzero frequency (`1 / min f_i`), 0 if all are zero.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        ramp: Option<f64>,
        /// Optional orientation oscillation (default: none).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        orientation: Option<OrientationSpec>,
    },
}

impl Default for TrajectorySpec {
    /// `hold`.
    fn default() -> Self {
        TrajectorySpec::Hold {}
    }
}

/// One waypoint: where `O` is, and how the object is turned, at `time`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WaypointSpec {
    /// Time (s) from the start of the run at which the waypoint is reached at rest, `> 0`.
    pub time: f64,
    /// Offset `[dx, dy, dz]` (m, world frame) of `O` from the start position; default zero.
    #[serde(default)]
    pub position: [f64; 3],
    /// Rotation vector `[rx, ry, rz]` (axis times angle, deg, world frame) applied to the start
    /// orientation: `R = exp(rv) R_start`; default zero.
    #[serde(default)]
    pub rotation_deg: [f64; 3],
}

/// A world plane of a circle, named by its two axes `e1`, `e2` (the circle starts moving along
/// `+e2`, with its centre at `start - radius e1`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CirclePlane {
    /// `e1 = x`, `e2 = y`.
    Xy,
    /// `e1 = x`, `e2 = z` (the only plane planar scenes accept).
    #[default]
    Xz,
    /// `e1 = y`, `e2 = z`.
    Yz,
}

impl CirclePlane {
    /// The plane's axes `(e1, e2)` as world-axis indices (0 = x, 1 = y, 2 = z).
    pub fn axes(self) -> (usize, usize) {
        match self {
            CirclePlane::Xy => (0, 1),
            CirclePlane::Xz => (0, 2),
            CirclePlane::Yz => (1, 2),
        }
    }
}

/// A sinusoidal rotation about a fixed world axis, applied on top of the start orientation:
/// `R(t) = exp([a] theta(t)) R_start`, `theta = amplitude E(t) sin(2 pi t / period)` with `E`
/// the trajectory's ramp envelope.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OrientationSpec {
    /// Rotation axis `[x, y, z]` (world frame); normalised, must be nonzero.
    pub axis: [f64; 3],
    /// Peak rotation angle (deg), `>= 0`.
    pub amplitude_deg: f64,
    /// Period of the oscillation (s), `> 0`.
    pub period: f64,
}
