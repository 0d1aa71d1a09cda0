//! Reading the YAML `trajectory:` block into a [`TrajectorySpec`]. `type` selects the kind and
//! the keys it takes; every other key is refused, listing the kind's keys (all kinds' keys
//! while `type` has not been read yet).
//!
//! Written by hand rather than as a serde internally tagged enum: serde buffers such an enum
//! into its own content tree before picking the variant, and every error inside (a wrong type,
//! a list of the wrong length, an unknown key in a waypoint) then lost its line, column and
//! field path. Here each value is read straight from the file's own deserializer.

use std::fmt;

use serde::de::{self, DeserializeSeed, Deserializer, MapAccess, Visitor};
use serde::Deserialize;

use super::spec::{CirclePlane, OrientationSpec, TrajectorySpec, WaypointSpec};

/// The kinds, as `type` names them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
enum Kind {
    Hold,
    Waypoints,
    RandomWaypoints,
    Circle,
    Lissajous,
}

/// Every key of some kind (in the order the README lists them).
const ANY: &[&str] =
    &["type", "waypoints", "count", "segment_time", "radius", "rotation", "period", "plane", "amplitude", "frequency_hz", "phase_deg", "ramp", "orientation"];

impl Kind {
    /// The keys of this kind.
    fn keys(self) -> &'static [&'static str] {
        match self {
            Kind::Hold => &["type"],
            Kind::Waypoints => &["type", "waypoints"],
            Kind::RandomWaypoints => &["type", "count", "segment_time", "radius", "rotation"],
            Kind::Circle => &["type", "radius", "period", "plane", "ramp", "orientation"],
            Kind::Lissajous => &["type", "amplitude", "frequency_hz", "phase_deg", "ramp", "orientation"],
        }
    }
}

/// A key of the block: one of the kind's keys (any kind's before `type` is known).
struct Key(Option<Kind>);

impl<'de> DeserializeSeed<'de> for Key {
    type Value = &'static str;
    fn deserialize<D: Deserializer<'de>>(self, d: D) -> Result<&'static str, D::Error> {
        d.deserialize_identifier(self)
    }
}

impl Visitor<'_> for Key {
    type Value = &'static str;
    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a trajectory key")
    }
    fn visit_str<E: de::Error>(self, s: &str) -> Result<&'static str, E> {
        let keys = self.0.map_or(ANY, Kind::keys);
        keys.iter().find(|k| **k == s).copied().ok_or_else(|| E::unknown_field(s, keys))
    }
}

struct Block;

impl<'de> Visitor<'de> for Block {
    type Value = TrajectorySpec;

    fn expecting(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("a trajectory block with `type: hold`, `waypoints`, `random_waypoints`, `circle` or `lissajous` and its keys")
    }

    fn visit_map<A: MapAccess<'de>>(self, mut map: A) -> Result<TrajectorySpec, A::Error> {
        let mut kind = None;
        let mut seen: Vec<&'static str> = Vec::new();
        let mut waypoints: Option<Vec<WaypointSpec>> = None;
        let (mut radius, mut period, mut plane, mut ramp, mut orientation) = (None, None, None, None, None);
        let (mut amplitude, mut frequency_hz, mut phase_deg) = (None, None, None);
        let (mut count, mut segment_time, mut rotation) = (None, None, None);
        while let Some(key) = map.next_key_seed(Key(kind))? {
            seen.push(key);
            match key {
                "type" => kind = Some(map.next_value::<Kind>()?),
                "waypoints" => waypoints = Some(map.next_value()?),
                "count" => count = Some(map.next_value::<usize>()?),
                "segment_time" => segment_time = Some(map.next_value::<f64>()?),
                "rotation" => rotation = Some(map.next_value::<f64>()?),
                "radius" => radius = Some(map.next_value::<f64>()?),
                "period" => period = Some(map.next_value::<f64>()?),
                "plane" => plane = Some(map.next_value::<CirclePlane>()?),
                "ramp" => ramp = map.next_value::<Option<f64>>()?,
                "orientation" => orientation = map.next_value::<Option<OrientationSpec>>()?,
                "amplitude" => amplitude = Some(map.next_value::<[f64; 3]>()?),
                "frequency_hz" => frequency_hz = Some(map.next_value::<[f64; 3]>()?),
                "phase_deg" => phase_deg = Some(map.next_value::<[f64; 3]>()?),
                _ => {
                    map.next_value::<de::IgnoredAny>()?;
                }
            }
        }
        let kind = kind.ok_or_else(|| de::Error::missing_field("type"))?;
        // A key listed before `type` that this kind does not take.
        if let Some(bad) = seen.iter().find(|k| !kind.keys().contains(k)) {
            return Err(de::Error::unknown_field(bad, kind.keys()));
        }
        fn need<T, E: de::Error>(v: Option<T>, key: &'static str) -> Result<T, E> {
            v.ok_or_else(|| E::missing_field(key))
        }
        Ok(match kind {
            Kind::Hold => TrajectorySpec::Hold {},
            Kind::Waypoints => TrajectorySpec::Waypoints { waypoints: need(waypoints, "waypoints")? },
            Kind::RandomWaypoints => TrajectorySpec::RandomWaypoints {
                count: need(count, "count")?,
                segment_time: need(segment_time, "segment_time")?,
                radius: need(radius, "radius")?,
                rotation: need(rotation, "rotation")?,
                seed: 0,
            },
            Kind::Circle => TrajectorySpec::Circle {
                radius: need(radius, "radius")?,
                period: need(period, "period")?,
                plane: plane.unwrap_or_default(),
                ramp,
                orientation,
            },
            Kind::Lissajous => TrajectorySpec::Lissajous {
                amplitude: need(amplitude, "amplitude")?,
                frequency_hz: need(frequency_hz, "frequency_hz")?,
                phase_deg: phase_deg.unwrap_or_default(),
                ramp,
                orientation,
            },
        })
    }
}

impl<'de> Deserialize<'de> for TrajectorySpec {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        d.deserialize_map(Block)
    }
}
