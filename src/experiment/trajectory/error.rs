//! Why a trajectory specification was refused. Every variant names the offending field by its
//! path in the experiment file (`trajectory.waypoints[2].time`) and says how to fix it.

use thiserror::Error;

/// Why [`super::Trajectory::new`] refused a [`super::TrajectorySpec`].
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TrajectoryError {
    /// A number is NaN or infinite.
    #[error("`{field}` is {value}; every number in a trajectory must be finite")]
    NonFinite {
        /// Path of the field, e.g. `trajectory.amplitude[1]`.
        field: String,
        /// The value found.
        value: f64,
    },

    /// A duration that must be strictly positive (a period) is zero or negative.
    #[error("`{field}` is {value} {unit}; it must be greater than zero ({fix})")]
    NotPositive {
        /// Path of the field, e.g. `trajectory.period`.
        field: String,
        /// The value found, in `unit`.
        value: f64,
        /// Unit of the field as written in the file (`s`).
        unit: &'static str,
        /// How to fix it.
        fix: &'static str,
    },

    /// A magnitude (radius, amplitude, frequency, ramp) is negative.
    #[error("`{field}` is {value} {unit}; it must be zero or positive ({fix})")]
    Negative {
        /// Path of the field, e.g. `trajectory.radius`.
        field: String,
        /// The value found, in `unit`.
        value: f64,
        /// Unit of the field as written in the file (`m`, `s`, `Hz`, `deg`).
        unit: &'static str,
        /// How to fix it.
        fix: &'static str,
    },

    /// A waypoint time is not after the previous waypoint's (the start pose is an implicit
    /// waypoint at `t = 0`, so the first time must be positive).
    #[error(
        "`{field}` is {time} s, which is not after the previous waypoint's time {previous} s \
         (the start pose is an implicit waypoint at t = 0); list the waypoints in strictly \
         increasing time, all after 0"
    )]
    TimeNotIncreasing {
        /// Path of the field, e.g. `trajectory.waypoints[2].time`.
        field: String,
        /// The time found (s).
        time: f64,
        /// The previous waypoint's time (s), 0 for the first waypoint.
        previous: f64,
    },

    /// An oscillation axis is the zero vector (it has no direction to normalise).
    #[error("`{field}` is the zero vector; give a nonzero world-frame rotation axis such as [0, 1, 0]")]
    ZeroAxis {
        /// Path of the field, e.g. `trajectory.orientation.axis`.
        field: String,
    },

    /// The rotation between two consecutive waypoints is (nearly) half a turn, where the
    /// shortest rotation between them is ambiguous.
    #[error(
        "`{field}`: waypoint {index} is turned {angle_deg:.4} deg from the previous waypoint (or \
         the start pose); at 180 deg or more the shortest rotation between them is ambiguous; \
         insert an intermediate waypoint so that each step turns less than 180 deg"
    )]
    RotationAmbiguous {
        /// Path of the field, e.g. `trajectory.waypoints[1].rotation_deg`.
        field: String,
        /// Index of the waypoint in the `waypoints` list (0-based).
        index: usize,
        /// The relative rotation angle (deg).
        angle_deg: f64,
    },

    /// A magnitude is past its largest allowed value.
    #[error("`{field}` is {value} {unit}; it must be less than {max} {unit} ({fix})")]
    TooLarge {
        /// Path of the field, e.g. `trajectory.rotation`.
        field: String,
        /// The value found, in `unit`.
        value: f64,
        /// The bound (exclusive), in `unit`.
        max: f64,
        /// Unit of the field as written in the file (`rad`).
        unit: &'static str,
        /// Why the bound.
        fix: &'static str,
    },

    /// A `random_waypoints` trajectory asks for no waypoint or for too many.
    #[error("`{field}` is {count}; give from 1 to {max} waypoints")]
    CountOutOfRange {
        /// Path of the field, `trajectory.count`.
        field: String,
        /// The count found.
        count: usize,
        /// The largest count allowed.
        max: usize,
    },

    /// A `waypoints` trajectory lists no waypoint.
    #[error("`{field}` is empty; list at least one waypoint, or use `type: hold` to stay still")]
    NoWaypoints {
        /// Path of the field, `trajectory.waypoints`.
        field: String,
    },
}

impl TrajectoryError {
    /// Path of the offending field in the experiment file (`trajectory.waypoints[2].time`;
    /// `trajectory.start` for a non-finite start pose). Every message starts with it, in
    /// backquotes.
    pub fn field(&self) -> &str {
        match self {
            TrajectoryError::NonFinite { field, .. }
            | TrajectoryError::NotPositive { field, .. }
            | TrajectoryError::Negative { field, .. }
            | TrajectoryError::TimeNotIncreasing { field, .. }
            | TrajectoryError::ZeroAxis { field }
            | TrajectoryError::TooLarge { field, .. }
            | TrajectoryError::CountOutOfRange { field, .. }
            | TrajectoryError::RotationAmbiguous { field, .. }
            | TrajectoryError::NoWaypoints { field } => field,
        }
    }
}

/// Prefix of every field path: the YAML block the specification is read from.
pub(crate) const ROOT: &str = "trajectory";

/// `value` must be finite.
pub(crate) fn finite(field: &dyn Fn() -> String, value: f64) -> Result<f64, TrajectoryError> {
    if value.is_finite() { Ok(value) } else { Err(TrajectoryError::NonFinite { field: field(), value }) }
}

/// `value` must be finite and `>= 0`.
pub(crate) fn non_negative(
    field: &dyn Fn() -> String,
    value: f64,
    unit: &'static str,
    fix: &'static str,
) -> Result<f64, TrajectoryError> {
    finite(field, value)?;
    if value < 0.0 { Err(TrajectoryError::Negative { field: field(), value, unit, fix }) } else { Ok(value) }
}

/// `value` must be finite and `> 0`.
pub(crate) fn positive(
    field: &dyn Fn() -> String,
    value: f64,
    unit: &'static str,
    fix: &'static str,
) -> Result<f64, TrajectoryError> {
    finite(field, value)?;
    if value > 0.0 { Ok(value) } else { Err(TrajectoryError::NotPositive { field: field(), value, unit, fix }) }
}
