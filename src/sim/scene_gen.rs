//! Generate the shipped MJCF scenes (`models/*.xml`) and ring scenes of N arms.
//!
//! Every scene follows the naming convention of [`super::scene`] (documented in
//! `models/README.md`); its keyframe `grasp` is found here by damped-least-squares inverse
//! kinematics with MuJoCo itself (`mj_kinematics`, `mj_comPos`, `mj_jacSite`), so that every weld
//! `a{k}_weld` is satisfied (residual below 1e-14 in practice). Units: m, kg, kg m^2, rad, s.
//!
//! Arm `k` holds the object at the grasp frame `G_k` (object frame): the site `a{k}_ee`
//! (pose `S` on the last link) must coincide with it, so the weld's `relpose` (pose of the
//! object in the last link's frame) is `S G_k^-1`, and the IK solves `T_link S = T_obj G_k`.

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use super::scene::SceneError;

mod arms;
mod build;
mod mjcf;
mod panda;

pub use arms::ArmKind;
use arms::{ArmModel, cylinder, planar_3r};
use build::build;
use mjcf::fmt_v;
pub use mjcf::with_object_last;

/// Smallest and largest arm count of [`ring_scene`].
pub const RING_ARMS: std::ops::RangeInclusive<usize> = 3..=64;

/// A scene generator: the MJCF text of one scene.
pub type Generator = fn() -> Result<String, SceneError>;

/// The shipped scene files: `(file name under models/, generator)`.
pub const SHIPPED: [(&str, Generator); 6] = [
    ("planar_3arm.xml", planar_scene),
    ("tri_arm.xml", tri_arm_scene),
    ("quad_arm.xml", quad_arm_scene),
    ("ring8_arm.xml", ring8_scene),
    ("tri_panda.xml", tri_panda_scene),
    ("mixed_ur5e_panda.xml", mixed_ur5e_panda_scene),
];

/// Smallest distance (rad) from every joint of a generated keyframe `grasp` to either end of
/// the joint's range (joints with a range; the generator refuses a keyframe closer).
pub const KEYFRAME_MARGIN: f64 = 0.2;

/// [`tri_arm_scene`] with three Panda-class arms (`models/tri_panda.xml`, `coload scene tri
/// --arm panda`).
///
/// # Errors
/// As [`planar_scene_with`].
pub fn tri_panda_scene() -> Result<String, SceneError> {
    tri(&Payload::default(), &[ArmKind::Panda])
}

/// [`tri_arm_scene`] with arms `a0`, `a1` UR5e-class and `a2` Panda-class
/// (`models/mixed_ur5e_panda.xml`, `coload scene tri --arm ur5e,ur5e,panda`).
///
/// # Errors
/// As [`planar_scene_with`].
pub fn mixed_ur5e_panda_scene() -> Result<String, SceneError> {
    tri(&Payload::default(), &[ArmKind::Ur5e, ArmKind::Ur5e, ArmKind::Panda])
}

/// The arm type of each of `n` arms from `--arm`'s list: none (every arm UR5e-class), one (every
/// arm of that type), or one per arm.
///
/// # Errors
/// [`SceneError::BadRequest`] naming `--arm` when the list has another length.
fn team(kinds: &[ArmKind], n: usize) -> Result<Vec<ArmKind>, SceneError> {
    match kinds.len() {
        0 => Ok(vec![ArmKind::Ur5e; n]),
        1 => Ok(vec![kinds[0]; n]),
        l if l == n => Ok(kinds.to_vec()),
        l => Err(SceneError::BadRequest {
            reason: format!("--arm lists {l} arm types for a scene of {n} arms: give one type for every arm, or one for all (known types: {})", ArmKind::known()),
        }),
    }
}

/// The scene's model name: `base` for UR5e-class arms only; else the arm types replace `arm`
/// (`tri_panda`) or, for a mixed team, follow `mixed` (`tri_mixed_ur5e_ur5e_panda`).
fn team_name(base: &str, kinds: &[ArmKind]) -> String {
    if kinds.iter().all(|k| *k == ArmKind::Ur5e) {
        return base.to_owned();
    }
    let stem = base.strip_suffix("_arm").unwrap_or(base);
    if kinds.iter().all(|k| *k == kinds[0]) {
        format!("{stem}_{}", kinds[0].name())
    } else {
        format!("{stem}_mixed_{}", kinds.iter().map(|k| k.name()).collect::<Vec<_>>().join("_"))
    }
}

/// [`ring_scene`] with 8 arms (`models/ring8_arm.xml`).
///
/// # Errors
/// As [`ring_scene`].
pub fn ring8_scene() -> Result<String, SceneError> {
    ring_scene(8)
}

/// Shape of the held object: a box or a flat cylinder (uniform density).
#[derive(Debug, Clone)]
enum Shape {
    /// Half sizes (m).
    Box([f64; 3]),
    /// Radius and half height (m).
    Disk(f64, f64),
}

impl Shape {
    /// Principal inertia of a uniform solid of mass m (kg m^2).
    fn inertia(&self, m: f64) -> [f64; 3] {
        match *self {
            Shape::Box([x, y, z]) => [m * (y * y + z * z) / 3.0, m * (x * x + z * z) / 3.0, m * (x * x + y * y) / 3.0],
            Shape::Disk(r, h) => cylinder(m, r, 2.0 * h, 2),
        }
    }
}

#[derive(Debug, Clone)]
struct Placement {
    /// Base pose in the world.
    base: Isometry3<f64>,
    /// Grasp frame `G_k` in the object frame.
    grasp: Isometry3<f64>,
    arm: ArmModel,
}

#[derive(Debug, Clone)]
struct SceneSpec {
    name: String,
    shape: Shape,
    mass: f64,
    object_pos: [f64; 3],
    planar: bool,
    arms: Vec<Placement>,
}

/// Angle `phi_k = 2 pi k / n` (rad, about world z) and horizontal unit vector `u_k` of arm `k` of `n`.
fn ring_direction(k: usize, n: usize) -> (f64, Vector3<f64>) {
    let phi = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
    (phi, Vector3::new(phi.cos(), phi.sin(), 0.0))
}

/// Spatial arms of types `kinds` (one per arm) around the object, arm `k` along `u_k`
/// ([`ring_direction`]) with its base `base_dist(u_k)` from the object's vertical axis, each
/// base's x axis pointing away from the object (so a UR5e's DH -x points at it) before the
/// arm type's own mount turn (`ArmModel::mount_yaw`). `reach(u)` is the distance from the
/// object centre to the grasp point along the horizontal unit `u`; the grasp frame's z points
/// into the object (tilted down by the arm type's `approach_pitch`: 0 for the UR5e, 45 deg for
/// the Panda) and its x points down.
fn ring_of_arms(kinds: &[ArmKind], base_dist: impl Fn(Vector3<f64>) -> f64, reach: impl Fn(Vector3<f64>) -> f64) -> Vec<Placement> {
    let n = kinds.len();
    (0..n).map(|k| {
        let arm = kinds[k].model();
        let (phi, u) = ring_direction(k, n);
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), phi + arm.mount_yaw);
        let radius = base_dist(u);
        let base = Isometry3::from_parts(Translation3::new(radius * u.x, radius * u.y, 0.0), yaw);
        let (z, x) = if arm.approach_pitch == 0.0 {
            (-u, Vector3::new(0.0, 0.0, -1.0))
        } else {
            let (s, c) = arm.approach_pitch.sin_cos();
            (-u * c - Vector3::z() * s, u * s - Vector3::z() * c)
        };
        let rot = nalgebra::Rotation3::from_basis_unchecked(&[x, z.cross(&x), z]);
        let grasp = Isometry3::from_parts(Translation3::from(reach(u) * u), UnitQuaternion::from_rotation_matrix(&rot));
        Placement { base, grasp, arm }
    }).collect()
}

/// Distance from the centre of a box of half sizes `half` to its side faces along the
/// horizontal unit `u` (m).
fn box_reach(half: [f64; 3]) -> impl Fn(Vector3<f64>) -> f64 {
    move |u: Vector3<f64>| (0..2).map(|i| if u[i].abs() > 1e-12 { half[i] / u[i].abs() } else { f64::INFINITY }).fold(f64::INFINITY, f64::min)
}

/// Horizontal distance (m) from a spatial arm's base to its grasp point when the payload's size
/// is given: every arm then sees the ring scene's local geometry.
pub const BASE_TO_GRASP: f64 = 0.6;

/// Smallest distance (m) between neighbouring bases of a ring ([`ring_scene`]).
pub const MIN_BASE_SPACING: f64 = 0.45;

/// The held object's mass and size in a generated scene; `None` keeps the scene's default.
/// A given size makes the object a uniform box (principal inertia
/// `m (y^2 + z^2) / 12`, `m (x^2 + z^2) / 12`, `m (x^2 + y^2) / 12` about its centre) and moves
/// the grasp points onto its faces: planar arms `a0`, `a1` at the ends of its x extent, `a2` at
/// its bottom; spatial arms where their direction `u_k` meets its side faces, each base
/// [`BASE_TO_GRASP`] beyond its grasp point along `u_k`.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Payload {
    /// Mass (kg), positive and finite (`coload scene --payload-mass`).
    pub mass: Option<f64>,
    /// Full size `[x, y, z]` of the box (m, object frame), each positive and finite
    /// (`coload scene --payload-size X,Y,Z`).
    pub size: Option<[f64; 3]>,
}

impl Payload {
    /// Refuse a mass or size that is not positive and finite, naming the flag.
    ///
    /// # Errors
    /// [`SceneError::BadRequest`].
    pub fn check(&self) -> Result<(), SceneError> {
        let bad = |reason: String| Err(SceneError::BadRequest { reason });
        if let Some(m) = self.mass
            && !(m.is_finite() && m > 0.0)
        {
            return bad(format!("--payload-mass must be a positive, finite mass in kg, not {m}"));
        }
        if let Some(s) = self.size
            && let Some(x) = s.iter().find(|x| !(x.is_finite() && **x > 0.0))
        {
            return bad(format!("--payload-size X,Y,Z must be three positive, finite lengths in m (the box's full size), not {x} in {}", fmt_v(&s)));
        }
        Ok(())
    }

    fn mass_or(&self, default: f64) -> f64 {
        self.mass.unwrap_or(default)
    }

    fn half_size(&self) -> Option<[f64; 3]> {
        self.size.map(|s| s.map(|x| x / 2.0))
    }
}

/// Three planar 3R arms in the x-z plane holding a 2 kg plate (0.5 x 0.1 x 0.04 m) at (0, 0, 0.6):
/// `a0` from the left edge, `a1` from the right edge, `a2` from below.
pub fn planar_scene() -> Result<String, SceneError> {
    planar_scene_with(&Payload::default())
}

/// [`planar_scene`] with `payload`'s mass and size (box of full size `[x, y, z]`: `a0` and
/// `a1` grasp the ends of its x extent from bases 0.35 m beyond them, `a2` its bottom centre).
///
/// # Errors
/// [`SceneError::BadRequest`] for a bad payload; [`SceneError::IkFailed`] when an arm cannot
/// reach its grasp.
pub fn planar_scene_with(payload: &Payload) -> Result<String, SceneError> {
    use std::f64::consts::FRAC_PI_2 as H;
    payload.check()?;
    let half = payload.half_size().unwrap_or([0.25, 0.05, 0.02]);
    let side = half[0] + 0.35;
    let grasp = |x: f64, z: f64, phi: f64| Isometry3::from_parts(Translation3::new(x, 0.0, z), UnitQuaternion::from_axis_angle(&Vector3::y_axis(), phi));
    let arms = vec![
        Placement { base: Isometry3::translation(-side, 0.0, 0.0), grasp: grasp(-half[0], 0.0, H), arm: planar_3r([0.3, 0.9, 0.4]) },
        Placement { base: Isometry3::translation(side, 0.0, 0.0), grasp: grasp(half[0], 0.0, -H), arm: planar_3r([-0.3, -0.9, -0.4]) },
        Placement { base: Isometry3::translation(0.0, 0.0, 0.0), grasp: grasp(0.0, -half[2], 0.0), arm: planar_3r([0.6, -1.2, 0.6]) },
    ];
    build(&SceneSpec { name: "planar_3arm".into(), shape: Shape::Box(half), mass: payload.mass_or(2.0), object_pos: [0.0, 0.0, 0.6], planar: true, arms })
}

/// Three UR5e-class arms, bases 120 degrees apart on a 0.75 m circle, holding a 2 kg,
/// 0.3 x 0.3 x 0.2 m box (centre at 0.5 m) at its side faces.
pub fn tri_arm_scene() -> Result<String, SceneError> {
    tri_arm_scene_with(&Payload::default())
}

/// [`tri_arm_scene`] with `payload`'s mass and size (see [`Payload`]).
///
/// # Errors
/// As [`planar_scene_with`].
pub fn tri_arm_scene_with(payload: &Payload) -> Result<String, SceneError> {
    tri(payload, &[])
}

/// [`tri_arm_scene_with`] with the arm types `kinds` (see [`team`]).
fn tri(payload: &Payload, kinds: &[ArmKind]) -> Result<String, SceneError> {
    payload.check()?;
    let kinds = team(kinds, 3)?;
    let arms = match payload.half_size() {
        None => ring_of_arms(&kinds, |_| 0.75, box_reach([0.15, 0.15, 0.1])),
        Some(h) => ring_of_arms(&kinds, |u| box_reach(h)(u) + BASE_TO_GRASP, box_reach(h)),
    };
    let half = payload.half_size().unwrap_or([0.15, 0.15, 0.1]);
    build(&SceneSpec { name: team_name("tri_arm", &kinds), shape: Shape::Box(half), mass: payload.mass_or(2.0), object_pos: [0.0, 0.0, 0.5], planar: false, arms })
}

/// Four UR5e-class arms, bases 90 degrees apart on a 0.85 m circle, holding a 4 kg,
/// 0.5 x 0.5 x 0.03 m plate (centre at 0.5 m) at its edge midpoints.
pub fn quad_arm_scene() -> Result<String, SceneError> {
    quad_arm_scene_with(&Payload::default())
}

/// [`quad_arm_scene`] with `payload`'s mass and size (see [`Payload`]).
///
/// # Errors
/// As [`planar_scene_with`].
pub fn quad_arm_scene_with(payload: &Payload) -> Result<String, SceneError> {
    quad(payload, &[])
}

/// [`quad_arm_scene_with`] with the arm types `kinds` (see [`team`]).
fn quad(payload: &Payload, kinds: &[ArmKind]) -> Result<String, SceneError> {
    payload.check()?;
    let kinds = team(kinds, 4)?;
    let arms = match payload.half_size() {
        None => ring_of_arms(&kinds, |_| 0.85, |_| 0.25),
        Some(h) => ring_of_arms(&kinds, |u| box_reach(h)(u) + BASE_TO_GRASP, box_reach(h)),
    };
    let half = payload.half_size().unwrap_or([0.25, 0.25, 0.015]);
    build(&SceneSpec { name: team_name("quad_arm", &kinds), shape: Shape::Box(half), mass: payload.mass_or(4.0), object_pos: [0.0, 0.0, 0.5], planar: false, arms })
}

/// `n_arms` UR5e-class arms evenly on a ring around a disk 0.03 m thick at 0.5 m height, for
/// scaling studies. Every arm sees the same local geometry (its base 0.6 m from the disk's
/// rim), the ring radius grows so neighbouring bases stay at least 0.45 m apart
/// (`R = max(0.75, 0.45 N / (2 pi))`, disk radius `R - 0.6`), and the mass is 1 kg per arm.
///
/// # Errors
/// [`SceneError::BadRequest`] when `n_arms` is outside 3..=64.
pub fn ring_scene(n_arms: usize) -> Result<String, SceneError> {
    ring_scene_with(n_arms, &Payload::default())
}

/// [`ring_scene`] with `payload`'s mass and size (see [`Payload`]: a box instead of the disk,
/// each base [`BASE_TO_GRASP`] beyond its grasp point on the box).
///
/// # Errors
/// [`SceneError::BadRequest`] when `n_arms` is outside 3..=64, for a bad payload, or when the
/// box is too small for the arms: neighbouring bases closer than [`MIN_BASE_SPACING`].
pub fn ring_scene_with(n_arms: usize, payload: &Payload) -> Result<String, SceneError> {
    ring(n_arms, payload, &[])
}

/// [`ring_scene_with`] with the arm types `kinds` (see [`team`]).
fn ring(n_arms: usize, payload: &Payload, kinds: &[ArmKind]) -> Result<String, SceneError> {
    if !RING_ARMS.contains(&n_arms) {
        return Err(SceneError::BadRequest { reason: format!("ring scenes have {} to {} arms, not {n_arms}", RING_ARMS.start(), RING_ARMS.end()) });
    }
    payload.check()?;
    let kinds = team(kinds, n_arms)?;
    let mass = payload.mass_or(n_arms as f64);
    let name = team_name(&format!("ring_{n_arms}"), &kinds);
    let Some(half) = payload.half_size() else {
        let radius = (MIN_BASE_SPACING * n_arms as f64 / (2.0 * std::f64::consts::PI)).max(0.75);
        let r = radius - BASE_TO_GRASP;
        let arms = ring_of_arms(&kinds, |_| radius, |_| r);
        return build(&SceneSpec { name, shape: Shape::Disk(r, 0.015), mass, object_pos: [0.0, 0.0, 0.5], planar: false, arms });
    };
    let arms = ring_of_arms(&kinds, |u| box_reach(half)(u) + BASE_TO_GRASP, box_reach(half));
    let spacing = (0..n_arms)
        .map(|k| (arms[k].base.translation.vector - arms[(k + 1) % n_arms].base.translation.vector).norm())
        .fold(f64::INFINITY, f64::min);
    if spacing < MIN_BASE_SPACING {
        return Err(SceneError::BadRequest {
            reason: format!(
                "--payload-size {}: a box that small leaves neighbouring bases of the {n_arms} arms {spacing:.3} m apart (at least {MIN_BASE_SPACING} m): use a larger box or fewer arms",
                fmt_v(&payload.size.unwrap_or_default())
            ),
        });
    }
    build(&SceneSpec { name, shape: Shape::Box(half), mass, object_pos: [0.0, 0.0, 0.5], planar: false, arms })
}

/// A spatial scene generator taking the payload and the arm types (`tri`, `quad`).
type TeamGenerator = dyn Fn(&Payload, &[ArmKind]) -> Result<String, SceneError>;

/// The scene called `name`, for the CLI (`coload scene NAME [--arms N] [--arm TYPES]
/// [--payload-mass KG] [--payload-size X,Y,Z]`): `planar` (3 arms), `tri` (3), `quad` (4), or
/// `ring` (N from `n_arms`, required). The file-name forms `planar_3arm`, `tri_arm`,
/// `quad_arm`, `tri_panda` and `mixed_ur5e_panda` are accepted too. `kinds` is `--arm`'s list
/// of arm types for the spatial scenes: empty (UR5e-class), one for every arm, or one per arm
/// in arm order (`ur5e,ur5e,panda`).
///
/// # Errors
/// [`SceneError::BadRequest`] for an unknown name, a ring without `n_arms`, an arm count the
/// named scene does not have, arm types for the planar scene, a list of arm types of another
/// length than the arm count, or a bad payload; generation errors as for the scene itself.
pub fn scene_by_name(name: &str, n_arms: Option<usize>, payload: &Payload, kinds: &[ArmKind]) -> Result<String, SceneError> {
    let fixed = |n: usize, f: &TeamGenerator, kinds: &[ArmKind]| match n_arms {
        Some(k) if k != n => Err(SceneError::BadRequest { reason: format!("scene `{name}` has {n} arms, not {k}") }),
        _ => f(payload, kinds),
    };
    let preset = |preset: &[ArmKind]| {
        if kinds.is_empty() || kinds == preset {
            Ok(preset.to_vec())
        } else {
            Err(SceneError::BadRequest { reason: format!("scene `{name}` has its arm types already; use `tri --arm ...` for others") })
        }
    };
    let generated = match name {
        "planar" | "planar_3arm" if !kinds.is_empty() => {
            Err(SceneError::BadRequest { reason: format!("--arm: scene `{name}` has planar 3R arms only; arm types ({}) are for the spatial scenes tri, quad and ring", ArmKind::known()) })
        }
        "planar" | "planar_3arm" => fixed(3, &|p, _| planar_scene_with(p), kinds),
        "tri" | "tri_arm" => fixed(3, &tri, kinds),
        "tri_panda" => fixed(3, &tri, &preset(&[ArmKind::Panda])?),
        "mixed_ur5e_panda" => fixed(3, &tri, &preset(&[ArmKind::Ur5e, ArmKind::Ur5e, ArmKind::Panda])?),
        "quad" | "quad_arm" => fixed(4, &quad, kinds),
        "ring" => ring(n_arms.ok_or_else(|| SceneError::BadRequest { reason: "scene `ring` needs an arm count (--arms N)".into() })?, payload, kinds),
        _ => Err(SceneError::BadRequest { reason: format!("unknown scene `{name}`: use planar, tri, tri_panda, mixed_ur5e_panda, quad or ring") }),
    };
    // An arm that cannot reach its grasp on a box of the requested size: name the flag.
    match (generated, payload.size) {
        (Err(SceneError::IkFailed { arm, pos_err, .. }), Some(size)) => Err(SceneError::BadRequest {
            reason: format!(
                "--payload-size {}: arm `{arm}` cannot reach its grasp point on a box of this size (inverse kinematics: \
                 position error {pos_err:.3e} m); use a size nearer the scene's default (`coload scene {name}` without \
                 --payload-size writes it)",
                fmt_v(&size).replace(' ', ",")
            ),
        }),
        (generated, _) => generated,
    }
}
