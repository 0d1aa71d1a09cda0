//! Foxglove builders: quaternion order, geometry sizes and poses, ellipsoid orientation and
//! handedness, arrow direction, and the no-NaN rule, checked by applying the produced
//! rotations to vectors.

use coload::record::foxglove as fx;
use coload::record::foxglove::{BodyGeoms, Geom, GeomShape};
use foxglove::schemas::{Pose, Quaternion};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};

const TOL: f64 = 1e-12;

fn rot(q: &Quaternion) -> UnitQuaternion<f64> {
    let n = (q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z).sqrt();
    assert!((n - 1.0).abs() < 1e-12, "unit quaternion: {q:?}");
    UnitQuaternion::new_unchecked(nalgebra::Quaternion::new(q.w, q.x, q.y, q.z))
}

fn pos(p: &Pose) -> Vector3<f64> {
    let v = p.position.unwrap();
    Vector3::new(v.x, v.y, v.z)
}

fn wxyz(axis: [f64; 3], angle: f64) -> [f64; 4] {
    let (s, c) = (0.5 * angle).sin_cos();
    [c, s * axis[0], s * axis[1], s * axis[2]]
}

#[test]
fn quaternion_mapping_is_scalar_first_to_scalar_last() {
    // 90 degrees about y: [w, x, y, z] = [c, 0, s, 0] -> {x: 0, y: s, z: 0, w: c}.
    let q = fx::quaternion_from_wxyz(wxyz([0.0, 1.0, 0.0], std::f64::consts::FRAC_PI_2));
    let h = std::f64::consts::FRAC_1_SQRT_2;
    assert!(q.x.abs() < TOL && (q.y - h).abs() < TOL && q.z.abs() < TOL && (q.w - h).abs() < TOL);
    // It rotates +z to +x.
    assert!((rot(&q) * Vector3::z() - Vector3::x()).norm() < TOL);
    // Not normalised input is normalised; zero maps to identity.
    let q = fx::quaternion_from_wxyz([2.0, 0.0, 0.0, 0.0]);
    assert_eq!((q.x, q.y, q.z, q.w), (0.0, 0.0, 0.0, 1.0));
    let q = fx::quaternion_from_wxyz([0.0; 4]);
    assert_eq!(q.w, 1.0);
}

#[test]
fn frame_transforms_keep_names_times_and_poses() {
    let q = wxyz([0.0, 0.0, 1.0], 0.3);
    let msg = fx::frame_transforms(3_000_000_123, &[("world", "object", [1.0, 2.0, 3.0], q)]);
    let t = &msg.transforms[0];
    assert_eq!((t.parent_frame_id.as_str(), t.child_frame_id.as_str()), ("world", "object"));
    let s = t.timestamp.unwrap();
    assert_eq!((s.sec(), s.nsec()), (3, 123));
    let r = t.rotation.unwrap();
    assert!((r.z - (0.15f64).sin()).abs() < TOL && (r.w - (0.15f64).cos()).abs() < TOL);
}

#[test]
fn body_geoms_become_one_frame_locked_entity() {
    let turn = wxyz([1.0, 0.0, 0.0], std::f64::consts::FRAC_PI_2); // local z -> body -y
    let body = BodyGeoms {
        frame_id: "a0_link1".into(),
        geoms: vec![
            Geom {
                shape: GeomShape::Box { half_extents: [0.1, 0.2, 0.3] },
                pos: [0.0; 3],
                quat_wxyz: [1.0, 0.0, 0.0, 0.0],
                rgba: [1.0, 0.0, 0.0, 1.0],
            },
            Geom {
                shape: GeomShape::Sphere { radius: 0.05 },
                pos: [0.0, 0.0, 1.0],
                quat_wxyz: [1.0, 0.0, 0.0, 0.0],
                rgba: [0.0, 1.0, 0.0, 1.0],
            },
            Geom {
                shape: GeomShape::Capsule { radius: 0.04, half_length: 0.2 },
                pos: [0.5, 0.0, 0.0],
                quat_wxyz: turn,
                rgba: [0.0, 0.0, 1.0, 0.5],
            },
            Geom {
                shape: GeomShape::Cylinder { radius: 0.03, half_length: 0.1 },
                pos: [0.0; 3],
                quat_wxyz: [1.0, 0.0, 0.0, 0.0],
                rgba: [1.0; 4],
            },
            Geom {
                shape: GeomShape::Ellipsoid { radii: [0.1, 0.2, 0.3] },
                pos: [0.0; 3],
                quat_wxyz: [1.0, 0.0, 0.0, 0.0],
                rgba: [1.0; 4],
            },
        ],
    };
    let update = fx::scene_update(7, std::slice::from_ref(&body));
    assert_eq!(update.entities.len(), 1);
    let e = &update.entities[0];
    assert_eq!(e.id, "geoms/a0_link1");
    assert_eq!(e.id, fx::body_entity_id("a0_link1"));
    assert_eq!(e.frame_id, "a0_link1");
    assert!(e.frame_locked);
    assert!(e.lifetime.is_none_or(|d| d.sec() == 0 && d.nsec() == 0), "lifetime 0: until replaced");

    let size = |v: Option<foxglove::schemas::Vector3>| {
        let v = v.unwrap();
        [v.x, v.y, v.z]
    };
    assert_eq!(e.cubes.len(), 1);
    assert_eq!(size(e.cubes[0].size), [0.2, 0.4, 0.6]);
    // Sphere, two capsule caps, ellipsoid.
    assert_eq!(e.spheres.len(), 4);
    assert_eq!(size(e.spheres[0].size), [0.1, 0.1, 0.1]);
    assert_eq!(pos(e.spheres[0].pose.as_ref().unwrap()), Vector3::new(0.0, 0.0, 1.0));
    // Capsule: cylinder of length 0.4 and caps at the geom's local +-z, i.e. body -+y.
    assert_eq!(e.cylinders.len(), 2);
    assert_eq!(size(e.cylinders[0].size), [0.08, 0.08, 0.4]);
    let caps: Vec<_> = e.spheres[1..3].iter().map(|s| pos(s.pose.as_ref().unwrap())).collect();
    assert!((caps[0] - Vector3::new(0.5, -0.2, 0.0)).norm() < TOL, "{:?}", caps[0]);
    assert!((caps[1] - Vector3::new(0.5, 0.2, 0.0)).norm() < TOL, "{:?}", caps[1]);
    assert_eq!(size(e.spheres[1].size), [0.08, 0.08, 0.08]);
    assert_eq!(size(e.cylinders[1].size), [0.06, 0.06, 0.2]);
    assert_eq!((e.cylinders[1].bottom_scale, e.cylinders[1].top_scale), (1.0, 1.0));
    assert_eq!(size(e.spheres[3].size), [0.2, 0.4, 0.6]);
    // Re-sending replaces: same id at a later time.
    assert_eq!(fx::scene_update(99, &[body]).entities[0].id, e.id);
}

#[test]
fn ellipsoid_orientation_sizes_and_handedness() {
    // Principal directions: a rotation about z by 0.5 rad, then the third column flipped
    // (left-handed, det = -1), as an eigen-solver may return.
    let r = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), 0.5);
    let mut axes: Matrix3<f64> = *r.matrix();
    axes.set_column(2, &(-axes.column(2)));
    assert!(axes.determinant() < 0.0);
    let e = fx::ellipsoid_entity(
        1,
        "ellipsoid/object",
        "world",
        [1.0, 0.0, 0.5],
        &axes,
        [3.0, 2.0, 1.0],
        [0.0, 0.5, 1.0, 0.3],
    );
    assert_eq!(e.id, "ellipsoid/object");
    assert_eq!(e.spheres.len(), 1);
    let s = &e.spheres[0];
    let v = s.size.unwrap();
    assert_eq!([v.x, v.y, v.z], [6.0, 4.0, 2.0], "diameters");
    let pose = s.pose.as_ref().unwrap();
    assert_eq!(pos(pose), Vector3::new(1.0, 0.0, 0.5));
    let q = rot(pose.orientation.as_ref().unwrap());
    let m = q.to_rotation_matrix();
    assert!((m.matrix().determinant() - 1.0).abs() < 1e-12, "a proper rotation");
    for i in 0..3 {
        // Local axis i is principal direction i, up to sign.
        let local = q * Vector3::ith(i, 1.0);
        let dir = axes.column(i).into_owned();
        assert!((local.dot(&dir).abs() - 1.0).abs() < 1e-12, "axis {i}: {local:?} vs {dir:?}");
    }
    // Unnormalised columns are fine.
    let e2 =
        fx::ellipsoid_entity(1, "e", "world", [0.0; 3], &(axes * 5.0), [3.0, 2.0, 1.0], [1.0; 4]);
    let q2 = rot(e2.spheres[0].pose.as_ref().unwrap().orientation.as_ref().unwrap());
    assert!(q2.angle_to(&q) < 1e-12);
    // Non-finite or degenerate input gives no primitive (never NaN).
    let bad =
        fx::ellipsoid_entity(1, "e", "world", [0.0; 3], &axes, [f64::NAN, 1.0, 1.0], [1.0; 4]);
    assert!(bad.spheres.is_empty());
    let flat =
        fx::ellipsoid_entity(1, "e", "world", [0.0; 3], &Matrix3::zeros(), [1.0; 3], [1.0; 4]);
    assert!(flat.spheres.is_empty());
}

#[test]
fn arrows_point_along_the_vector_and_zero_gives_none() {
    for v in
        [[0.0, 0.0, 9.81], [3.0, -4.0, 0.0], [1.0, 0.0, 0.0], [-2.0, 0.0, 0.0], [-1e-3, 1e-9, 0.0]]
    {
        let e = fx::arrow_entity(
            0,
            "force/a0",
            "world",
            [0.1, 0.2, 0.3],
            v,
            0.01,
            [1.0, 0.0, 0.0, 1.0],
        );
        assert_eq!(e.arrows.len(), 1, "{v:?}");
        let a = &e.arrows[0];
        let pose = a.pose.as_ref().unwrap();
        assert_eq!(pos(pose), Vector3::new(0.1, 0.2, 0.3));
        let dir = rot(pose.orientation.as_ref().unwrap()) * Vector3::x();
        let want = Vector3::from(v).normalize();
        assert!((dir - want).norm() < 1e-9, "{v:?}: {dir:?}");
        let length = Vector3::from(v).norm() * 0.01;
        assert!((a.shaft_length + a.head_length - length).abs() < 1e-12);
        for x in [a.shaft_length, a.shaft_diameter, a.head_length, a.head_diameter] {
            assert!(x.is_finite() && x > 0.0);
        }
    }
    for v in [[0.0; 3], [f64::NAN, 0.0, 1.0], [f64::INFINITY, 0.0, 0.0]] {
        let e = fx::arrow_entity(0, "force/a0", "world", [0.0; 3], v, 0.01, [1.0; 4]);
        assert!(e.arrows.is_empty(), "{v:?}");
        assert_eq!(e.id, "force/a0", "the empty entity replaces (clears) the old arrow");
    }
    assert!(
        fx::arrow_entity(0, "f", "world", [0.0; 3], [1.0, 0.0, 0.0], 0.0, [1.0; 4])
            .arrows
            .is_empty()
    );
}
