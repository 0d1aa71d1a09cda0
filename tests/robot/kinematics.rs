//! Native kinematics against MuJoCo (independent oracle) and against finite differences:
//! forward kinematics (mj_forward's xpos/xmat, xaxis/xanchor, site_xpos/site_xmat), the point
//! Jacobian (mj_jac), `Jdot qdot` (mj_jacDot times qvel), and the finite-difference checks of
//! J (position, and orientation through the SO(3) log) and of `Jdot qdot` (d/dt J along a
//! trajectory). Seeded random states; the three arms of `TEAM_XML` (6, 3 and 7 joints) and
//! the slide-joint arm of `SLIDE_XML` (5 joints, two bodies with two joints each).
#![cfg(feature = "sim")]

use crate::common as robot_common;

use coload::robot::math::so3_log;
use coload::robot::{Arm, ArmState};
use coload::sim::native::build_scene;
use mujoco_rs::prelude::*;
use nalgebra::{Matrix3, Matrix6xX, Vector3};
use robot_common::{SLIDE_XML, TEAM_XML, mj, rel_err, rng, uniform};

fn row_major(j: &Matrix6xX<f64>) -> Vec<f64> {
    (0..6).flat_map(|r| (0..j.ncols()).map(move |c| j[(r, c)])).collect()
}

fn mat(x: &[f64; 9]) -> Matrix3<f64> {
    Matrix3::from_row_slice(x)
}

/// A point rigidly attached to `link` at a fixed offset in its body frame, in world.
fn attached_point(st: &ArmState, link: usize, local: &Vector3<f64>) -> Vector3<f64> {
    st.link_pose(link).unwrap().transform_point(local)
}

#[test]
fn forward_kinematics_matches_mujoco() {
    for xml in [TEAM_XML, SLIDE_XML] {
        let model = mj::load(xml);
        let scene = build_scene(&model).unwrap();
        let dofs: Vec<usize> = scene.arms.iter().map(Arm::dof).collect();
        assert_eq!(dofs, if xml == TEAM_XML { vec![6, 3, 7] } else { vec![5] });
        let mut data = model.make_data();
        let mut r = rng(11);
        let mut worst = 0.0f64;
        for _ in 0..50 {
            mj::randomize(&model, &mut data, &mut r, 3.0, 2.0);
            for arm in &scene.arms {
                let mut st = arm.state();
                let q = mj::gather(data.qpos(), arm.mujoco_qpos());
                arm.forward_kinematics(&q, &mut st).unwrap();
                for (li, link) in arm.links().iter().enumerate() {
                    let b = mj::body(&model, &link.name);
                    let pose = st.link_pose(li).unwrap();
                    worst = worst.max(rel_err(pose.pos.as_slice(), &data.xpos()[b]));
                    let rm = mat(&data.xmat()[b]);
                    worst = worst.max(rel_err(pose.rot.as_slice(), rm.as_slice()));
                }
                for i in 0..arm.dof() {
                    let jid = model.name_to_id(MjtObjBase::mjOBJ_JOINT, &arm.joint(i).name).unwrap();
                    worst = worst.max(rel_err(st.joint_axis(i).unwrap().as_slice(), &data.xaxis()[jid]));
                    worst = worst.max(rel_err(st.joint_anchor(i).unwrap().as_slice(), &data.xanchor()[jid]));
                }
                let site = model.name_to_id(MjtObjBase::mjOBJ_SITE, &format!("{}_ee", arm.name())).unwrap();
                let g = arm.grasp_pose(&st).unwrap();
                worst = worst.max(rel_err(g.pos.as_slice(), &data.site_xpos()[site]));
                worst = worst.max(rel_err(g.rot.as_slice(), mat(&data.site_xmat()[site]).as_slice()));
            }
        }
        println!("forward kinematics: max error {worst:.2e}");
        assert!(worst < 1e-12, "FK error {worst:e}");
    }
}

#[test]
fn jacobian_and_jdot_qdot_match_mujoco() {
    for xml in [TEAM_XML, SLIDE_XML] {
        let model = mj::load(xml);
        let scene = build_scene(&model).unwrap();
        let nv = model.nv() as usize;
        let mut data = model.make_data();
        let mut r = rng(12);
        let (mut worst_j, mut worst_jd) = (0.0f64, 0.0f64);
        let mut jac = Matrix6xX::zeros(1);
        for _ in 0..50 {
            mj::randomize(&model, &mut data, &mut r, 3.0, 2.0);
            for arm in &scene.arms {
                let mut st = arm.state();
                let q = mj::gather(data.qpos(), arm.mujoco_qpos());
                let qd = mj::gather(data.qvel(), arm.mujoco_dofs());
                arm.forward_kinematics(&q, &mut st).unwrap();
                arm.update_velocity(&qd, &mut st).unwrap();
                // The grasp point on the end link and an off-body point on every link.
                let mut points = vec![(arm.end_link(), arm.grasp_pose(&st).unwrap().pos)];
                for li in 0..arm.links().len() {
                    let local = Vector3::new(0.05, -0.1, 0.2 + 0.01 * li as f64);
                    points.push((li, attached_point(&st, li, &local)));
                }
                for (li, p) in points {
                    let b = mj::body(&model, &arm.links()[li].name);
                    let pa = [p.x, p.y, p.z];
                    arm.point_jacobian(&st, li, &p, &mut jac).unwrap();
                    let (jp, jr) = mj::jac(&data, pa, b);
                    worst_j = worst_j.max(rel_err(&row_major(&jac), &mj::stack(&jp, &jr, nv, arm.mujoco_dofs())));
                    // Jdot qdot: MuJoCo's Jdot over all dofs times qvel; the arm's columns only
                    // are non-zero for a point on this arm.
                    let (jdp, jdr) = mj::jac_dot(&model, &data, pa, b);
                    let mjd: Vec<f64> = (0..6)
                        .map(|row| {
                            let part = if row < 3 { &jdp } else { &jdr };
                            (0..nv).map(|c| part[(row % 3) * nv + c] * data.qvel()[c]).sum()
                        })
                        .collect();
                    let ours = arm.point_jdot_qdot(&st, li, &p).unwrap();
                    worst_jd = worst_jd.max(rel_err(ours.as_slice(), &mjd));
                }
            }
        }
        println!("jacobian: max error {worst_j:.2e}; Jdot qdot: max error {worst_jd:.2e}");
        assert!(worst_j < 1e-12, "J error {worst_j:e}");
        assert!(worst_jd < 1e-11, "Jdot qdot error {worst_jd:e}");
    }
}

#[test]
fn jacobian_matches_finite_differences() {
    for xml in [TEAM_XML, SLIDE_XML] {
        let model = mj::load(xml);
        let scene = build_scene(&model).unwrap();
        let mut r = rng(13);
        let h = 1e-6;
        let mut worst = 0.0f64;
        for arm in &scene.arms {
            let n = arm.dof();
            let mut st = arm.state();
            let mut jac = Matrix6xX::zeros(n);
            for _ in 0..20 {
                let q = uniform(&mut r, n, 3.0);
                arm.forward_kinematics(&q, &mut st).unwrap();
                arm.grasp_jacobian(&st, &mut jac).unwrap();
                for i in 0..n {
                    let pose_at = |dq: f64, st: &mut ArmState| {
                        let mut qq = q.clone();
                        qq[i] += dq;
                        arm.forward_kinematics(&qq, st).unwrap();
                        arm.grasp_pose(st).unwrap()
                    };
                    let plus = pose_at(h, &mut st);
                    let minus = pose_at(-h, &mut st);
                    let dp = (plus.pos - minus.pos) / (2.0 * h);
                    let dr = so3_log(&(plus.rot * minus.rot.transpose())) / (2.0 * h);
                    let col: Vec<f64> = jac.column(i).iter().copied().collect();
                    let fd = [dp.as_slice(), dr.as_slice()].concat();
                    worst = worst.max(rel_err(&col, &fd));
                }
            }
        }
        println!("jacobian vs finite differences: max error {worst:.2e}");
        assert!(worst < 1e-8, "FD error {worst:e}");
    }
}

#[test]
fn jdot_qdot_matches_time_derivative_of_jacobian() {
    // Along q(t) = q + t qd, d/dt [J(q(t))] qd at t = 0 (central differences), J taken at the
    // grasp point moving with the end link.
    for xml in [TEAM_XML, SLIDE_XML] {
        let model = mj::load(xml);
        let scene = build_scene(&model).unwrap();
        let mut r = rng(14);
        let h = 1e-6;
        let mut worst = 0.0f64;
        for arm in &scene.arms {
            let n = arm.dof();
            let mut st = arm.state();
            let mut jp = Matrix6xX::zeros(n);
            let mut jm = Matrix6xX::zeros(n);
            for _ in 0..20 {
                let q = uniform(&mut r, n, 3.0);
                let qd = uniform(&mut r, n, 2.0);
                let qdv = nalgebra::DVector::from_column_slice(&qd);
                let at = |t: f64| -> Vec<f64> { q.iter().zip(&qd).map(|(a, b)| a + t * b).collect() };
                arm.forward_kinematics(&at(h), &mut st).unwrap();
                arm.grasp_jacobian(&st, &mut jp).unwrap();
                arm.forward_kinematics(&at(-h), &mut st).unwrap();
                arm.grasp_jacobian(&st, &mut jm).unwrap();
                let fd = (&jp - &jm) * &qdv / (2.0 * h);
                arm.forward_kinematics(&q, &mut st).unwrap();
                arm.update_velocity(&qd, &mut st).unwrap();
                let ours = arm.grasp_jdot_qdot(&st).unwrap();
                worst = worst.max(rel_err(ours.as_slice(), fd.as_slice()));
            }
        }
        println!("Jdot qdot vs d/dt J: max error {worst:.2e}");
        assert!(worst < 1e-7, "FD error {worst:e}");
    }
}

#[test]
fn stale_or_foreign_state_and_bad_input_are_errors() {
    let model = mj::load(TEAM_XML);
    let scene = build_scene(&model).unwrap();
    let (a0, a1) = (&scene.arms[0], &scene.arms[1]);
    let mut st = a0.state();
    let mut jac = Matrix6xX::zeros(6);
    assert!(a0.grasp_jacobian(&st, &mut jac).is_err(), "no FK yet");
    a0.forward_kinematics(&[0.1; 6], &mut st).unwrap();
    assert!(a0.grasp_jdot_qdot(&st).is_err(), "no velocity yet");
    let err = a0.forward_kinematics(&[0.0, 0.0, f64::NAN, 0.0, 0.0, 0.0], &mut st).unwrap_err();
    assert!(err.to_string().contains("a0_j3"), "{err}");
    // Infinities too, of either sign, next to huge finite values (which pass).
    let err = a0.forward_kinematics(&[1e308, 0.0, 0.0, 0.0, f64::NEG_INFINITY, 0.0], &mut st).unwrap_err();
    assert!(err.to_string().contains("a0_j5"), "{err}");
    let err = a0.update_velocity(&[0.0, f64::INFINITY, 0.0, 0.0, 0.0, 0.0], &mut st).unwrap_err();
    assert!(err.to_string().contains("a0_j2"), "{err}");
    a0.forward_kinematics(&[1e308, -1e308, 0.0, 0.0, 0.0, 0.0], &mut st).unwrap();
    assert!(a0.forward_kinematics(&[0.0; 5], &mut st).is_err());
    assert!(a1.forward_kinematics(&[0.0; 3], &mut st).is_err(), "state of another arm");
    assert!(a0.point_jacobian(&st, 9, &Vector3::zeros(), &mut jac).is_err());
}
