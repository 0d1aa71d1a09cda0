//! Builders of official Foxglove messages (`foxglove::schemas`) from our plain data: frame
//! transforms, body geometry, ellipsoids and force arrows.
//!
//! This is the ONE place that maps quaternions. Ours are MuJoCo's, `[w, x, y, z]` as `[f64; 4]`
//! (scalar first); Foxglove's `Quaternion` is `{x, y, z, w}` (scalar last). Every builder here
//! takes `[w, x, y, z]` and goes through [`quaternion_from_wxyz`].
//!
//! Units and frames: lengths in metres, poses of a child frame in its parent frame (MuJoCo's
//! `xpos`/`xquat` are children of `world`), colours `[r, g, b, a]` in 0..=1, times in
//! nanoseconds of simulation time (converted to Foxglove `Timestamp`s by [`timestamp`]).
//!
//! Entity ids and lifetimes: every entity has lifetime zero (it stays until replaced) and a
//! stable id, so re-sending an entity with the same id on the same topic replaces the old one.
//! Body geometry uses the id [`body_entity_id`] (`geoms/<frame_id>`) and is frame-locked to its
//! body frame: send the scene once and move it with `FrameTransforms`. Ellipsoids and arrows
//! take the id from the caller (e.g. `ellipsoid/object`, `force/a0`): send them every step
//! with the same id; an arrow whose vector is zero is sent as an entity without primitives,
//! which clears the previous arrow.

use foxglove::schemas::{
    ArrowPrimitive, Color, CubePrimitive, CylinderPrimitive, FrameTransform, FrameTransforms, Pose,
    Quaternion, SceneEntity, SceneUpdate, SpherePrimitive, Timestamp, Vector3,
};
use nalgebra::{Matrix3, Rotation3, UnitQuaternion};
use serde::{Deserialize, Serialize};

type NVector3 = nalgebra::Vector3<f64>;

/// Foxglove timestamp of a simulation time in ns (seconds saturate at `u32::MAX`, 136 years).
pub fn timestamp(t_ns: u64) -> Timestamp {
    let sec = u32::try_from(t_ns / 1_000_000_000).unwrap_or(u32::MAX);
    Timestamp::new(sec, (t_ns % 1_000_000_000) as u32)
}

/// The quaternion mapping: MuJoCo `[w, x, y, z]` to Foxglove `{x, y, z, w}`, normalised.
/// A zero or non-finite quaternion maps to the identity (Foxglove cannot draw it either way).
pub fn quaternion_from_wxyz(q: [f64; 4]) -> Quaternion {
    let [w, x, y, z] = q;
    let norm = (w * w + x * x + y * y + z * z).sqrt();
    if !(norm.is_finite() && norm > 0.0) {
        return Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 };
    }
    Quaternion { x: x / norm, y: y / norm, z: z / norm, w: w / norm }
}

/// nalgebra rotation of a MuJoCo `[w, x, y, z]` quaternion (identity if zero or non-finite).
fn unit_from_wxyz(q: [f64; 4]) -> UnitQuaternion<f64> {
    let f = quaternion_from_wxyz(q);
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(f.w, f.x, f.y, f.z))
}

/// A nalgebra rotation as `[w, x, y, z]`.
fn wxyz_from_unit(q: &UnitQuaternion<f64>) -> [f64; 4] {
    [q.w, q.i, q.j, q.k]
}

fn vector3(v: [f64; 3]) -> Vector3 {
    Vector3 { x: v[0], y: v[1], z: v[2] }
}

/// Pose of a position `[m]` and a MuJoCo `[w, x, y, z]` orientation.
pub fn pose(pos: [f64; 3], quat_wxyz: [f64; 4]) -> Pose {
    Pose { position: Some(vector3(pos)), orientation: Some(quaternion_from_wxyz(quat_wxyz)) }
}

/// Colour from `[r, g, b, a]`, each 0..=1.
pub fn color(rgba: [f64; 4]) -> Color {
    Color { r: rgba[0], g: rgba[1], b: rgba[2], a: rgba[3] }
}

/// `FrameTransforms` at `t_ns`: one transform per `(parent, child, pos, quat_wxyz)`, the
/// pose of frame `child` in frame `parent` (position in metres, MuJoCo quaternion).
pub fn frame_transforms(t_ns: u64, frames: &[(&str, &str, [f64; 3], [f64; 4])]) -> FrameTransforms {
    let stamp = timestamp(t_ns);
    FrameTransforms {
        transforms: frames
            .iter()
            .map(|(parent, child, pos, quat)| FrameTransform {
                timestamp: Some(stamp),
                parent_frame_id: parent.to_string(),
                child_frame_id: child.to_string(),
                translation: Some(vector3(*pos)),
                rotation: Some(quaternion_from_wxyz(*quat)),
            })
            .collect(),
    }
}

/// A geom's shape, in MuJoCo's conventions: sizes are half-sizes and radii in metres;
/// capsules and cylinders have their axis along the geom's local z.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case", tag = "type")]
pub enum GeomShape {
    /// Box with half-extents along local x, y, z.
    Box {
        half_extents: [f64; 3],
    },
    Sphere {
        radius: f64,
    },
    /// Cylinder of half-length `half_length` along z with hemispherical caps of `radius`.
    Capsule {
        radius: f64,
        half_length: f64,
    },
    Cylinder {
        radius: f64,
        half_length: f64,
    },
    /// Ellipsoid with radii along local x, y, z.
    Ellipsoid {
        radii: [f64; 3],
    },
}

/// One geom of a body: shape, pose in the body frame, colour.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Geom {
    pub shape: GeomShape,
    /// Centre in the body frame, m.
    pub pos: [f64; 3],
    /// Orientation in the body frame, MuJoCo `[w, x, y, z]`.
    pub quat_wxyz: [f64; 4],
    /// `[r, g, b, a]`, each 0..=1.
    pub rgba: [f64; 4],
}

/// The geoms attached to one body frame (`frame_id` is the frame's name in the
/// `FrameTransforms`, e.g. the MuJoCo body name).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BodyGeoms {
    pub frame_id: String,
    pub geoms: Vec<Geom>,
}

/// Entity id of a body's geometry: `geoms/<frame_id>`.
pub fn body_entity_id(frame_id: &str) -> String {
    format!("geoms/{frame_id}")
}

fn empty_entity(t_ns: u64, id: &str, frame_id: &str) -> SceneEntity {
    SceneEntity {
        timestamp: Some(timestamp(t_ns)),
        frame_id: frame_id.to_string(),
        id: id.to_string(),
        // Zero lifetime: the entity stays until an entity with the same id replaces it.
        lifetime: None,
        frame_locked: true,
        ..Default::default()
    }
}

/// One frame-locked entity holding all of a body's geoms (id [`body_entity_id`]).
///
/// A capsule becomes a cylinder and two spheres; the other shapes map one to one (sizes in
/// Foxglove are full extents, so half-sizes and radii are doubled).
pub fn body_entity(t_ns: u64, body: &BodyGeoms) -> SceneEntity {
    let mut entity = empty_entity(t_ns, &body_entity_id(&body.frame_id), &body.frame_id);
    for geom in &body.geoms {
        let geom_pose = pose(geom.pos, geom.quat_wxyz);
        let rgba = Some(color(geom.rgba));
        match geom.shape {
            GeomShape::Box { half_extents: h } => entity.cubes.push(CubePrimitive {
                pose: Some(geom_pose),
                size: Some(vector3([2.0 * h[0], 2.0 * h[1], 2.0 * h[2]])),
                color: rgba,
            }),
            GeomShape::Sphere { radius: r } => entity.spheres.push(SpherePrimitive {
                pose: Some(geom_pose),
                size: Some(vector3([2.0 * r; 3])),
                color: rgba,
            }),
            GeomShape::Ellipsoid { radii: r } => entity.spheres.push(SpherePrimitive {
                pose: Some(geom_pose),
                size: Some(vector3([2.0 * r[0], 2.0 * r[1], 2.0 * r[2]])),
                color: rgba,
            }),
            GeomShape::Cylinder { radius: r, half_length: h } => {
                entity.cylinders.push(cylinder(geom_pose, r, h, rgba))
            }
            GeomShape::Capsule { radius: r, half_length: h } => {
                entity.cylinders.push(cylinder(geom_pose, r, h, rgba));
                // Cap centres at +-h along the geom's local z, expressed in the body frame.
                let rot = unit_from_wxyz(geom.quat_wxyz);
                for sign in [1.0, -1.0] {
                    let c = NVector3::from(geom.pos) + rot * NVector3::new(0.0, 0.0, sign * h);
                    entity.spheres.push(SpherePrimitive {
                        pose: Some(pose([c.x, c.y, c.z], geom.quat_wxyz)),
                        size: Some(vector3([2.0 * r; 3])),
                        color: rgba,
                    });
                }
            }
        }
    }
    entity
}

fn cylinder(pose: Pose, radius: f64, half_length: f64, color: Option<Color>) -> CylinderPrimitive {
    CylinderPrimitive {
        pose: Some(pose),
        size: Some(vector3([2.0 * radius, 2.0 * radius, 2.0 * half_length])),
        bottom_scale: 1.0,
        top_scale: 1.0,
        color,
    }
}

/// `SceneUpdate` with one entity per body ([`body_entity`]); re-sending replaces them.
pub fn scene_update(t_ns: u64, bodies: &[BodyGeoms]) -> SceneUpdate {
    SceneUpdate {
        deletions: Vec::new(),
        entities: bodies.iter().map(|b| body_entity(t_ns, b)).collect(),
    }
}

/// `SceneUpdate` adding or replacing the given entities (e.g. ellipsoids and arrows of a step).
pub fn entities_update(entities: Vec<SceneEntity>) -> SceneUpdate {
    SceneUpdate { deletions: Vec::new(), entities }
}

/// An ellipsoid entity: centre `center` (m, in `frame_id`), principal directions the columns
/// of `axes`, semi-axis lengths `semi_axes` along them (the ellipsoid
/// `{center + sum_i s_i u_i a_i : |u| <= 1}`, e.g. a force ellipsoid with semi-axes in N).
///
/// The `SpherePrimitive`'s size is the diameters `2 s_i` and its orientation the rotation
/// whose columns are the (normalised, Gram-Schmidt orthogonalised) axes. The third axis is
/// taken as `a_1 x a_2`, so a left-handed `axes` (det < 0, as eigen-solvers may return) gives
/// a proper rotation; flipping an axis does not change the ellipsoid. Non-finite input or
/// degenerate axes give an entity without primitives (which clears the previous one).
pub fn ellipsoid_entity(
    t_ns: u64,
    id: &str,
    frame_id: &str,
    center: [f64; 3],
    axes: &Matrix3<f64>,
    semi_axes: [f64; 3],
    rgba: [f64; 4],
) -> SceneEntity {
    let mut entity = empty_entity(t_ns, id, frame_id);
    let finite = center.iter().chain(semi_axes.iter()).all(|v| v.is_finite())
        && axes.iter().all(|v| v.is_finite());
    if !finite {
        return entity;
    }
    let Some(rotation) = proper_rotation(axes) else {
        return entity;
    };
    let q = UnitQuaternion::from_rotation_matrix(&rotation);
    entity.spheres.push(SpherePrimitive {
        pose: Some(pose(center, wxyz_from_unit(&q))),
        size: Some(vector3(semi_axes.map(|s| 2.0 * s.abs()))),
        color: Some(color(rgba)),
    });
    entity
}

/// Rotation whose first two columns are `axes`' first two, orthonormalised, and whose third
/// is their cross product. `None` if the first two columns are (nearly) zero or parallel.
fn proper_rotation(axes: &Matrix3<f64>) -> Option<Rotation3<f64>> {
    const TINY: f64 = 1e-12;
    let c1 = axes.column(0).into_owned();
    let c2 = axes.column(1).into_owned();
    let a1 = c1.try_normalize(TINY)?;
    let a2 = (c2 - a1 * a1.dot(&c2)).try_normalize(TINY * c2.norm().max(1.0))?;
    let a3 = a1.cross(&a2);
    Some(Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[a1, a2, a3])))
}

/// A force arrow entity: tail at `origin` (m, in `frame_id`), pointing along `vector` (e.g. a
/// force in N), length `|vector| * scale` m (`scale` in m per unit of `vector`, > 0).
///
/// Proportions: head 20 % of the length, shaft diameter 5 % of the length clamped to
/// 2..20 mm, head diameter twice the shaft's. A zero, non-finite or non-positive-length
/// arrow gives an entity without primitives (never NaN), which clears the previous arrow.
pub fn arrow_entity(
    t_ns: u64,
    id: &str,
    frame_id: &str,
    origin: [f64; 3],
    vector: [f64; 3],
    scale: f64,
    rgba: [f64; 4],
) -> SceneEntity {
    const MIN_LENGTH: f64 = 1e-9;
    let mut entity = empty_entity(t_ns, id, frame_id);
    let v = NVector3::from(vector);
    let norm = v.norm();
    let length = norm * scale;
    if !(length.is_finite() && length > MIN_LENGTH && origin.iter().all(|o| o.is_finite())) {
        return entity;
    }
    // Foxglove's arrow points along its local +x.
    let direction = v / norm;
    let q = UnitQuaternion::rotation_between(&NVector3::x(), &direction).unwrap_or_else(|| {
        // Anti-parallel to +x: half a turn about z.
        UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), std::f64::consts::PI)
    });
    let shaft_diameter = (0.05 * length).clamp(0.002, 0.02);
    entity.arrows.push(ArrowPrimitive {
        pose: Some(pose(origin, wxyz_from_unit(&q))),
        shaft_length: 0.8 * length,
        shaft_diameter,
        head_length: 0.2 * length,
        head_diameter: 2.0 * shaft_diameter,
        color: Some(color(rgba)),
    });
    entity
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timestamps_split_seconds() {
        let t = timestamp(2_500_000_001);
        assert_eq!((t.sec(), t.nsec()), (2, 500_000_001));
    }

    #[test]
    fn quaternion_order() {
        // 90 degrees about z: MuJoCo [w, x, y, z] = [c, 0, 0, s].
        let h = std::f64::consts::FRAC_1_SQRT_2;
        let q = quaternion_from_wxyz([h, 0.0, 0.0, h]);
        assert_eq!((q.x, q.y, q.z), (0.0, 0.0, h));
        assert!((q.w - h).abs() < 1e-15);
        let u = unit_from_wxyz([h, 0.0, 0.0, h]);
        let moved = u * NVector3::x();
        assert!((moved - NVector3::y()).norm() < 1e-15);
        assert_eq!(quaternion_from_wxyz([0.0; 4]).w, 1.0);
    }
}
