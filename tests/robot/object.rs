//! The object's Newton-Euler wrench: analytic cases (a spinning body needs `w x I w`; a body
//! at rest with an offset centre of mass needs `-m g` and its moment), the power balance
//! `F . v_O + n_O . w = dE/dt` (kinetic plus potential energy, independent of the formula),
//! and MuJoCo's `mj_inverse` for a free body and for a planar (slide x, slide z, hinge y) body,
//! both with offset, rotated inertial frames.

use crate::common as robot_common;

use coload::robot::math::so3_exp;
use coload::robot::{ObjectKind, Pose, RigidMotion, RigidObject};
use nalgebra::{Matrix3, Vector3, Vector6};
use robot_common::{rel_err, rng, uniform};

fn v3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

#[test]
fn spinning_body_needs_the_gyroscopic_moment() {
    let i = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 3.0));
    let obj = RigidObject::new("object", 4.0, Vector3::zeros(), i, ObjectKind::Free).unwrap();
    let w = Vector3::new(1.0, 1.0, 0.0);
    let motion = RigidMotion {
        pose: Pose::identity(),
        twist: Vector6::new(0.5, 0.0, 0.0, w.x, w.y, w.z),
        accel: Vector6::zeros(),
    };
    let wr = obj.wrench(&motion, &Vector3::zeros()).unwrap();
    // w x I w = (1, 1, 0) x (1, 2, 0) = (0, 0, 1); no force at constant velocity.
    assert_eq!(wr, Vector6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0));

    // Rotated object: the same body turned by R, spinning with R w: moment R (w x I w).
    let r = so3_exp(&Vector3::new(0.3, -0.7, 0.2));
    let rw = r * w;
    let motion = RigidMotion {
        pose: Pose::new(r, Vector3::new(1.0, 2.0, 3.0)),
        twist: Vector6::new(0.0, 0.0, 0.0, rw.x, rw.y, rw.z),
        accel: Vector6::zeros(),
    };
    let wr = obj.wrench(&motion, &Vector3::zeros()).unwrap();
    let expect = r * Vector3::new(0.0, 0.0, 1.0);
    assert!((wr.fixed_rows::<3>(3) - expect).norm() < 1e-14 && wr.fixed_rows::<3>(0).norm() == 0.0);
}

#[test]
fn object_at_rest_with_offset_com_needs_its_weight_and_moment() {
    let c = Vector3::new(0.1, -0.05, 0.02);
    let obj = RigidObject::new("object", 2.0, c, Matrix3::identity() * 0.01, ObjectKind::Free).unwrap();
    let r = so3_exp(&Vector3::new(0.0, 0.0, 0.5));
    let g = Vector3::new(0.0, 0.0, -9.81);
    let wr = obj.wrench(&RigidMotion::at_rest(Pose::new(r, Vector3::new(0.3, 0.3, 1.0))), &g).unwrap();
    let f = -g * 2.0;
    let n = (r * c).cross(&f);
    assert!(rel_err(wr.as_slice(), &[f.x, f.y, f.z, n.x, n.y, n.z]) < 1e-15);
}

#[test]
fn wrench_power_equals_rate_of_energy() {
    // For any state: F . v_O + n_O . w = d/dt (1/2 m |v_c|^2 + 1/2 w^T I_w w - m g . p_c),
    // with dE/dt = m v_c . a_c + w . (I_w wdot) - m g . v_c (the w x I w term does no work,
    // and d/dt(I_w) contributes w . ([w] I_w - I_w [w]) w / 2 = 0).
    let mut r = rng(31);
    let mut worst = 0.0f64;
    for _ in 0..100 {
        let c = v3(&uniform(&mut r, 3, 0.2));
        let a = so3_exp(&v3(&uniform(&mut r, 3, 2.0)));
        let ic = a * Matrix3::from_diagonal(&Vector3::new(0.02, 0.015, 0.01)) * a.transpose();
        let obj = RigidObject::new("object", 1.7, c, ic, ObjectKind::Free).unwrap();
        let rot = so3_exp(&v3(&uniform(&mut r, 3, 3.0)));
        let tw = Vector6::from_column_slice(&uniform(&mut r, 6, 2.0));
        let ac = Vector6::from_column_slice(&uniform(&mut r, 6, 5.0));
        let g = Vector3::new(0.3, -0.2, -9.81);
        let motion = RigidMotion { pose: Pose::new(rot, v3(&uniform(&mut r, 3, 1.0))), twist: tw, accel: ac };
        let wr = obj.wrench(&motion, &g).unwrap();
        let power = wr.dot(&tw);
        let (v, w, ao, wd) =
            (tw.fixed_rows::<3>(0), tw.fixed_rows::<3>(3), ac.fixed_rows::<3>(0), ac.fixed_rows::<3>(3));
        let cw = rot * c;
        let vc = v + w.cross(&cw);
        let acc_c = ao + wd.cross(&cw) + w.cross(&w.cross(&cw));
        let iw = rot * ic * rot.transpose();
        let de = 1.7 * vc.dot(&acc_c) + w.dot(&(iw * wd)) - 1.7 * g.dot(&vc);
        worst = worst.max((power - de).abs() / (1.0 + de.abs()));
    }
    println!("power balance: max relative error {worst:.2e}");
    assert!(worst < 1e-13);
}

#[test]
fn bad_object_input_is_an_error() {
    assert!(RigidObject::new("object", -1.0, Vector3::zeros(), Matrix3::identity(), ObjectKind::Free).is_err());
    let asym = Matrix3::new(1.0, 0.5, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0);
    assert!(RigidObject::new("object", 1.0, Vector3::zeros(), asym, ObjectKind::Free).is_err());
    let obj = RigidObject::new("object", 1.0, Vector3::zeros(), Matrix3::identity(), ObjectKind::Free).unwrap();
    let mut m = RigidMotion::at_rest(Pose::identity());
    m.accel[4] = f64::NAN;
    let err = obj.wrench(&m, &Vector3::zeros()).unwrap_err();
    assert!(err.to_string().contains("object"), "{err}");
}

#[cfg(feature = "sim")]
mod against_mujoco {
    use super::*;
    use coload::robot::PlanarMotion;
    use coload::sim::native::{build_object, gravity};
    use mujoco_rs::prelude::*;
    use nalgebra::Matrix3;
    use robot_common::{PLANAR_XML, TEAM_XML, mj};

    #[test]
    fn free_object_wrench_matches_mj_inverse() {
        // qvel of a free joint: [v_O (world); w (body frame)]; qacc likewise [a_O; R^T wdot];
        // qfrc_inverse = [f (world); R^T n_O] with n_O about the body origin.
        let model = mj::load(TEAM_XML);
        let obj = build_object(&model, "object").unwrap();
        assert_eq!(obj.kind, ObjectKind::Free);
        let g = gravity(&model);
        let jid = model.name_to_id(MjtObjBase::mjOBJ_JOINT, "object_free").unwrap();
        let (qa, da) = (model.jnt_qposadr()[jid] as usize, model.jnt_dofadr()[jid] as usize);
        let b = mj::body(&model, "object");
        let mut data = model.make_data();
        let mut r = rng(32);
        let mut worst = 0.0f64;
        for _ in 0..50 {
            mj::randomize(&model, &mut data, &mut r, 1.0, 3.0);
            let mut qacc = vec![0.0; model.nv() as usize];
            for (k, v) in uniform(&mut r, 6, 8.0).into_iter().enumerate() {
                qacc[da + k] = v;
            }
            data.qacc_mut().copy_from_slice(&qacc);
            data.inverse();
            let rot = Matrix3::from_row_slice(&data.xmat()[b]);
            let pos = v3(&data.qpos()[qa..qa + 3]);
            assert!((pos - v3(&data.xpos()[b])).norm() < 1e-15);
            let w = rot * v3(&data.qvel()[da + 3..da + 6]);
            let wd = rot * v3(&qacc[da + 3..da + 6]);
            let (v, a) = (v3(&data.qvel()[da..da + 3]), v3(&qacc[da..da + 3]));
            let motion = RigidMotion {
                pose: Pose::new(rot, pos),
                twist: Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z),
                accel: Vector6::new(a.x, a.y, a.z, wd.x, wd.y, wd.z),
            };
            let ours = obj.wrench(&motion, &g).unwrap();
            let f = v3(&data.qfrc_inverse()[da..da + 3]);
            let n = rot * v3(&data.qfrc_inverse()[da + 3..da + 6]);
            worst = worst.max(rel_err(ours.as_slice(), &[f.x, f.y, f.z, n.x, n.y, n.z]));
        }
        println!("free object wrench vs mj_inverse: max relative error {worst:.2e}");
        assert!(worst < 1e-9, "object wrench error {worst:e}");
    }

    #[test]
    fn planar_object_wrench_matches_mj_inverse() {
        let model = mj::load(PLANAR_XML);
        let obj = build_object(&model, "object").unwrap();
        let ObjectKind::Planar { origin } = obj.kind else { panic!("planar expected") };
        assert!((origin - Vector3::new(0.2, 0.05, 0.6)).norm() < 1e-15);
        let g = gravity(&model);
        let adr: Vec<usize> = ["object_x", "object_z", "object_ry"]
            .iter()
            .map(|n| model.jnt_dofadr()[model.name_to_id(MjtObjBase::mjOBJ_JOINT, n).unwrap()] as usize)
            .collect();
        let mut data = model.make_data();
        let mut r = rng(33);
        let mut worst = 0.0f64;
        for _ in 0..50 {
            mj::randomize(&model, &mut data, &mut r, 2.0, 3.0);
            let qacc = uniform(&mut r, model.nv() as usize, 8.0);
            data.qacc_mut().copy_from_slice(&qacc);
            data.inverse();
            let q = mj::gather(data.qpos(), &adr);
            let motion = PlanarMotion {
                x: Vector3::new(origin.x + q[0], origin.z + q[1], q[2]),
                v: v3(&mj::gather(data.qvel(), &adr)),
                a: v3(&mj::gather(&qacc, &adr)),
            };
            let ours = obj.planar_wrench(&motion, &g).unwrap();
            worst = worst.max(rel_err(ours.as_slice(), &mj::gather(data.qfrc_inverse(), &adr)));
        }
        println!("planar object wrench vs mj_inverse: max relative error {worst:.2e}");
        assert!(worst < 1e-9, "planar wrench error {worst:e}");
    }
}
