//! The oracle's per-state terms against independent computations: the object's Newton-Euler
//! force by hand, Jacobians and Jdot qdot by finite differences of positions (mj_kinematics at
//! perturbed qpos), C_k from the forward pipeline's M, bias and passive forces; bad input.
#![cfg(feature = "sim")]

use std::path::PathBuf;

use coload::sim::oracle::{Oracle, OracleError};
use coload::sim::scene::Scene;
use coload::sim::scene_gen::ring_scene;
use mujoco_rs::prelude::*;
use nalgebra::{DMatrix, DVector, Matrix3, Quaternion, UnitQuaternion, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn load(file: &str) -> Scene {
    Scene::load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models").join(file)).unwrap()
}

fn uq(q: &[f64]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// A random state near keyframe `grasp`: arm joints moved by up to `spread` rad, the free
/// object at a random pose; random qvel and qacc in [-1, 1] and [-3, 3].
fn random_state(scene: &Scene, rng: &mut ChaCha8Rng, spread: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let mut qpos = scene.grasp_qpos().unwrap();
    for arm in &scene.layout().arms {
        for &a in &arm.qpos_adr {
            qpos[a] += rng.random_range(-spread..spread);
        }
    }
    if let coload::sim::scene::ObjectJoints::Free { qpos_adr, .. } = scene.layout().object.joints {
        let q = UnitQuaternion::from_euler_angles(rng.random_range(-3.0..3.0), rng.random_range(-1.5..1.5), rng.random_range(-3.0..3.0));
        qpos[qpos_adr + 3..qpos_adr + 7].copy_from_slice(&[q.w, q.i, q.j, q.k]);
    }
    let nv = scene.layout().nv;
    let qvel = (0..nv).map(|_| rng.random_range(-1.0..1.0)).collect();
    let qacc = (0..nv).map(|_| rng.random_range(-3.0..3.0)).collect();
    (qpos, qvel, qacc)
}

#[test]
fn object_block_is_newton_euler_by_hand() {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let g = Vector3::new(0.0, 0.0, -9.81);
    for file in ["tri_arm.xml", "quad_arm.xml"] {
        let scene = load(file);
        let mut oracle = Oracle::new(&scene).unwrap();
        let ob = scene.layout().object.body;
        let model = scene.model();
        let (m, inertia, iq) = (model.body_mass()[ob], model.body_inertia()[ob], uq(&model.body_iquat()[ob]));
        let adr = scene.layout().object.dof_adr()[0];
        let qadr = match scene.layout().object.joints { coload::sim::scene::ObjectJoints::Free { qpos_adr, .. } => qpos_adr, _ => unreachable!() };
        for _ in 0..5 {
            let (qpos, qvel, qacc) = random_state(&scene, &mut rng, 0.3);
            let snap = oracle.evaluate(&qpos, &qvel, &qacc).unwrap();
            let r = uq(&qpos[qadr + 3..qadr + 7]).to_rotation_matrix().into_inner();
            let v3 = |s: &[f64], i: usize| Vector3::new(s[adr + i], s[adr + i + 1], s[adr + i + 2]);
            let a = v3(&qacc, 0);
            let w = r * v3(&qvel, 3);
            let wdot = r * v3(&qacc, 3);
            let ri = iq.to_rotation_matrix().into_inner();
            let iw: Matrix3<f64> = r * ri * Matrix3::from_diagonal(&Vector3::from(inertia)) * ri.transpose() * r.transpose();
            let force = m * (a - g);
            let moment = iw * wdot + w.cross(&(iw * w));
            let expect = DVector::from_iterator(6, force.iter().chain(moment.iter()).copied());
            let err = (&snap.object_wrench - &expect).amax();
            println!("{file}: Newton-Euler error {err:.2e} (|w_obj| {:.2})", expect.amax());
            assert!(err < 1e-10 * (1.0 + expect.amax()), "{file}: {err}");
            let twist = DVector::from_iterator(6, v3(&qvel, 0).iter().chain(w.iter()).copied());
            assert!((&snap.object_twist - twist).amax() < 1e-12);
            let accel = DVector::from_iterator(6, a.iter().chain(wdot.iter()).copied());
            assert!((&snap.object_accel - accel).amax() < 1e-12);
        }
    }
    // Planar: [fx, fz, my] = [m ax, m (az + 9.81), Iyy alpha].
    let scene = load("planar_3arm.xml");
    let mut oracle = Oracle::new(&scene).unwrap();
    let ob = scene.layout().object.body;
    let (m, iyy) = (scene.model().body_mass()[ob], scene.model().body_inertia()[ob][1]);
    let d = scene.layout().object.dof_adr();
    for _ in 0..5 {
        let (mut qpos, qvel, qacc) = random_state(&scene, &mut rng, 0.3);
        for &a in &d {
            qpos[a] = rng.random_range(-0.2..0.2);
        }
        let snap = oracle.evaluate(&qpos, &qvel, &qacc).unwrap();
        let expect = DVector::from_vec(vec![m * qacc[d[0]], m * (qacc[d[1]] + 9.81), iyy * qacc[d[2]]]);
        let err = (&snap.object_wrench - &expect).amax();
        println!("planar: Newton-Euler error {err:.2e}");
        assert!(err < 1e-11);
    }
}

/// Position of the material point `p_local` (end-effector body frame) and the body rotation.
fn point_and_rot(data: &mut MjData<&MjModel>, qpos: &[f64], body: usize, p_local: &Vector3<f64>) -> (Vector3<f64>, Matrix3<f64>) {
    data.qpos_mut().copy_from_slice(qpos);
    data.kinematics();
    data.com_pos();
    let r = Matrix3::from_row_slice(&data.xmat()[body]);
    (Vector3::from(data.xpos()[body]) + r * p_local, r)
}

fn task_rows(scene: &Scene, lin: Vector3<f64>, ang: Vector3<f64>) -> Vec<f64> {
    let v = [lin.x, lin.y, lin.z, ang.x, ang.y, ang.z];
    scene.layout().task.rows().iter().map(|&r| v[r]).collect()
}

#[test]
fn jacobians_match_finite_differences_of_the_point_position() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    let ring = Scene::from_xml(&ring_scene(8).unwrap(), "ring_8", 1e6).unwrap();
    for scene in [load("tri_arm.xml"), load("planar_3arm.xml"), ring] {
        let mut oracle = Oracle::new(&scene).unwrap();
        let model = scene.model();
        let mut data = model.make_data();
        let (qpos, _, _) = random_state(&scene, &mut rng, 0.2);
        let nv = scene.layout().nv;
        let snap = oracle.evaluate(&qpos, &vec![0.0; nv], &vec![0.0; nv]).unwrap();
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        for (k, arm) in scene.layout().arms.iter().enumerate() {
            let (x, r) = point_and_rot(&mut data, &qpos, arm.ee_body, &Vector3::zeros());
            let o = Vector3::from(data.xpos()[scene.layout().object.body]);
            let p_local = r.transpose() * (o - x);
            let mut fd = DMatrix::zeros(scene.task_dim(), arm.n_joints());
            for (j, &a) in arm.qpos_adr.iter().enumerate() {
                let (mut qp, mut qm) = (qpos.clone(), qpos.clone());
                qp[a] += h;
                qm[a] -= h;
                let (pp, rp) = point_and_rot(&mut data, &qp, arm.ee_body, &p_local);
                let (pm, rm) = point_and_rot(&mut data, &qm, arm.ee_body, &p_local);
                let lin = (pp - pm) / (2.0 * h);
                // Small rotation: vee of the skew part of rp rm^T is sin(angle) * axis (not
                // acos of the trace, which loses half the digits at tiny angles).
                let d = rp * rm.transpose();
                let ang = Vector3::new(d[(2, 1)] - d[(1, 2)], d[(0, 2)] - d[(2, 0)], d[(1, 0)] - d[(0, 1)]) / (4.0 * h);
                fd.set_column(j, &DVector::from_vec(task_rows(&scene, lin, ang)));
                if scene.task_dim() == 3 {
                    assert!(lin.y.abs() < 1e-9 && ang.x.abs() < 1e-9 && ang.z.abs() < 1e-9, "planar motion leaves the plane");
                }
            }
            let err = (&snap.arms[k].jacobian - &fd).amax();
            worst = worst.max(err);
            assert!(err < 1e-7, "{} arm {k}: {err}\n{}\n{fd}", scene.file, snap.arms[k].jacobian);
        }
        println!("{}: Jacobian vs finite differences, max error {worst:.2e}", scene.file);
    }
}

/// What a recorded tick measures (`evaluate_terms`: `J_k` from the arm's dof chain, no
/// `mj_jacDot`) is `evaluate`'s `J_k` (`mj_jac`), `C_k` and `w_obj` to the last bit, on spatial,
/// planar and generated scenes at random states; the chain Jacobian off the chain is zero.
#[test]
fn evaluate_terms_equal_evaluate_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(12);
    let ring = Scene::from_xml(&ring_scene(8).unwrap(), "ring_8", 1e6).unwrap();
    let mut compared = 0;
    for scene in [load("tri_arm.xml"), load("quad_arm.xml"), load("planar_3arm.xml"), ring] {
        let mut oracle = Oracle::new(&scene).unwrap();
        for _ in 0..5 {
            let (qpos, qvel, qacc) = random_state(&scene, &mut rng, 0.3);
            let snap = oracle.evaluate(&qpos, &qvel, &qacc).unwrap();
            let terms = oracle.evaluate_terms(&qpos, &qvel, &qacc).unwrap().clone();
            assert_eq!(terms.jacobians.len(), snap.arms.len());
            for (k, a) in snap.arms.iter().enumerate() {
                assert!(a.jacobian.iter().any(|v| *v != 0.0), "{}: arm {k} has a zero Jacobian", scene.file);
                // Bit for bit: `==` on f64 (no tolerance).
                assert_eq!(terms.jacobians[k], a.jacobian, "{}: arm {k} J", scene.file);
                assert_eq!(terms.biases[k], a.bias, "{}: arm {k} C", scene.file);
                compared += 1;
            }
            assert_eq!(terms.object_wrench, snap.object_wrench, "{}: w_obj", scene.file);
        }
    }
    assert_eq!(compared, 5 * (3 + 4 + 3 + 8));
    // A dof column off the body's chain (another arm's) is zero, as mj_jac's.
    let scene = load("tri_arm.xml");
    let mut oracle = Oracle::new(&scene).unwrap();
    let (qpos, qvel, qacc) = random_state(&scene, &mut rng, 0.3);
    oracle.evaluate_terms(&qpos, &qvel, &qacc).unwrap();
    let lay = scene.layout();
    let (a0, a1) = (&lay.arms[0], &lay.arms[1]);
    let o = oracle.data().xpos()[lay.object.body];
    let mut out = DMatrix::from_element(lay.task.dim(), a1.dof_adr.len(), 7.0);
    coload::sim::oracle::chain_jacobian(scene.model(), oracle.data(), a0.ee_body, &o, &a1.dof_adr, lay.task, &mut out);
    assert!(out.iter().all(|v| *v == 0.0), "{out}");
}

/// A recorded tick reads the terms from the simulation's own data between `mj_step1` and
/// `mj_step2` (`step_terms`: `qfrc_bias + M qacc - qfrc_passive` of the simulation's position
/// and velocity stages) instead of running `mj_inverse` on the oracle's data: the same `J_k`, `C_k` and `w_obj` to the last
/// bit, on spatial, planar, 7-DOF and mixed scenes (armature and damping included) at random
/// states; so are `J_k` and `Jdot_k qdot_k` (`step_motion_terms`, `control.model: mujoco`)
/// against `evaluate`'s `mj_jac` and `mj_jacDot`, and `C_k` and `w_obj` of
/// `step_dynamics_terms` (the controller's, without the Jacobians).
#[test]
fn step_terms_equal_evaluate_terms_bit_for_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let ring = Scene::from_xml(&ring_scene(5).unwrap(), "ring_5", 1e6).unwrap();
    let mut compared = 0;
    for scene in [load("tri_arm.xml"), load("planar_3arm.xml"), load("tri_panda.xml"), load("mixed_ur5e_panda.xml"), ring] {
        let model = scene.model();
        assert!(model.dof_armature().iter().any(|a| *a != 0.0) || scene.file.contains("planar"), "{}: no armature to test", scene.file);
        let mut oracle = Oracle::new(&scene).unwrap();
        let mut sim = model.make_data();
        for _ in 0..4 {
            let (qpos, qvel, qacc) = random_state(&scene, &mut rng, 0.3);
            sim.qpos_mut().copy_from_slice(&qpos);
            sim.qvel_mut().copy_from_slice(&qvel);
            sim.step1();
            let from_step = oracle.step_terms(&sim, &qacc).unwrap().clone();
            let reference = oracle.evaluate_terms(&qpos, &qvel, &qacc).unwrap().clone();
            assert!(reference.biases.iter().any(|b| b.iter().any(|v| v.abs() > 1e-3)), "{}: zero C_k", scene.file);
            assert_eq!(from_step, reference, "{}: step_terms differ from evaluate_terms", scene.file);
            // The controller's variant without the Jacobians; `terms()` keeps step_terms'.
            let (biases, object_wrench) = oracle.step_dynamics_terms(&sim, &qacc).unwrap();
            assert_eq!((biases, object_wrench), (&reference.biases[..], &reference.object_wrench), "{}: step_dynamics_terms", scene.file);
            assert_eq!(oracle.terms(), &reference, "{}: step_dynamics_terms overwrote terms()", scene.file);
            compared += reference.biases.len();
            // `J_k` and `Jdot_k qdot_k` of the simulation's stages (`control.model: mujoco`).
            let snap = oracle.evaluate(&qpos, &qvel, &qacc).unwrap();
            let m = scene.layout().task.dim();
            for (k, a) in snap.arms.iter().enumerate() {
                let mut jac = DMatrix::from_element(m, a.jacobian.ncols(), 7.0);
                let mut jdqd = vec![7.0; m];
                oracle.step_motion_terms(&sim, k, &mut jac, &mut jdqd).unwrap();
                assert_eq!(jac, a.jacobian, "{}: arm {k} J", scene.file);
                assert!(a.jdot_qdot.iter().any(|v| v.abs() > 1e-6), "{}: arm {k}: zero Jdot qdot", scene.file);
                assert_eq!(jdqd.as_slice(), a.jdot_qdot.as_slice(), "{}: arm {k} Jdot qdot", scene.file);
            }
        }
    }
    assert_eq!(compared, 4 * (3 + 3 + 3 + 3 + 5));
    // Bad input never reaches MuJoCo; data of another model is refused.
    let scene = load("tri_arm.xml");
    let mut oracle = Oracle::new(&scene).unwrap();
    let mut sim = scene.model().make_data();
    sim.step1();
    let mut qacc = vec![0.0; scene.layout().nv];
    qacc[2] = f64::NAN;
    let e = oracle.step_terms(&sim, &qacc).unwrap_err().to_string();
    assert!(e.contains("qacc[2]") && e.contains("not finite"), "{e}");
    let e = oracle.step_terms(&sim, &qacc[1..]).unwrap_err().to_string();
    assert!(e.contains("qacc has"), "{e}");
    let other = load("quad_arm.xml");
    let other_data = other.model().make_data();
    let e = oracle.step_terms(&other_data, &vec![0.0; other.layout().nv]).unwrap_err().to_string();
    assert!(e.contains("does not belong"), "{e}");
    let (mut jac, mut jdqd) = (DMatrix::zeros(6, 6), vec![0.0; 6]);
    let e = oracle.step_motion_terms(&other_data, 0, &mut jac, &mut jdqd).unwrap_err().to_string();
    assert!(e.contains("does not belong"), "{e}");
}

#[test]
fn jdot_qdot_matches_finite_differences_along_qdot() {
    let mut rng = ChaCha8Rng::seed_from_u64(13);
    for scene in [load("tri_arm.xml"), load("planar_3arm.xml")] {
        let mut oracle = Oracle::new(&scene).unwrap();
        let model = scene.model();
        let mut data = model.make_data();
        let nv = scene.layout().nv;
        let (qpos, mut qvel, _) = random_state(&scene, &mut rng, 0.2);
        for d in scene.layout().object.dof_adr() {
            qvel[d] = 0.0;
        }
        let snap = oracle.evaluate(&qpos, &qvel, &vec![0.0; nv]).unwrap();
        let h = 1e-6;
        let mut worst: f64 = 0.0;
        for (k, arm) in scene.layout().arms.iter().enumerate() {
            let (x, r) = point_and_rot(&mut data, &qpos, arm.ee_body, &Vector3::zeros());
            let o = Vector3::from(data.xpos()[scene.layout().object.body]);
            let p_local = r.transpose() * (o - x);
            let qd = DVector::from_iterator(arm.n_joints(), arm.dof_adr.iter().map(|&d| qvel[d]));
            let mut jv = Vec::new();
            for s in [h, -h] {
                let mut q = qpos.clone();
                for (j, &a) in arm.qpos_adr.iter().enumerate() {
                    q[a] += s * qd[j];
                }
                let (p, _) = point_and_rot(&mut data, &q, arm.ee_body, &p_local);
                let (jp, jr) = data.jac(true, true, &[p.x, p.y, p.z], arm.ee_body);
                let col = |m: &[f64], i: usize| arm.dof_adr.iter().zip(qd.iter()).map(|(&d, v)| m[i * nv + d] * v).sum::<f64>();
                jv.push(DVector::from_vec(task_rows(&scene, Vector3::new(col(&jp, 0), col(&jp, 1), col(&jp, 2)), Vector3::new(col(&jr, 0), col(&jr, 1), col(&jr, 2)))));
            }
            let fd = (&jv[0] - &jv[1]) / (2.0 * h);
            let err = (&snap.arms[k].jdot_qdot - &fd).amax();
            worst = worst.max(err);
            assert!(err < 1e-6 * (1.0 + fd.amax()), "{} arm {k}: {err}", scene.file);
        }
        println!("{}: Jdot qdot vs finite differences, max error {worst:.2e}", scene.file);
    }
}

#[test]
fn bias_is_m_qacc_plus_c_minus_passive_from_the_forward_pipeline() {
    let mut rng = ChaCha8Rng::seed_from_u64(17);
    for scene in [load("tri_arm.xml"), load("planar_3arm.xml")] {
        let mut oracle = Oracle::new(&scene).unwrap();
        let model = scene.model();
        let nv = scene.layout().nv;
        let mut data = model.make_data();
        let (qpos, qvel, qacc) = random_state(&scene, &mut rng, 0.3);
        let snap = oracle.evaluate(&qpos, &qvel, &qacc).unwrap();
        data.qpos_mut().copy_from_slice(&qpos);
        data.qvel_mut().copy_from_slice(&qvel);
        data.forward();
        let mut mfull = vec![0.0; nv * nv];
        data.full_m(&mut mfull).unwrap();
        let mq = DMatrix::from_row_slice(nv, nv, &mfull) * DVector::from_vec(qacc.clone());
        for (k, arm) in scene.layout().arms.iter().enumerate() {
            let expect = DVector::from_iterator(arm.n_joints(), arm.dof_adr.iter().map(|&d| mq[d] + data.qfrc_bias()[d] - data.qfrc_passive()[d]));
            let err = (&snap.arms[k].bias - &expect).amax();
            assert!(err < 1e-10 * (1.0 + expect.amax()), "{} arm {k}: {err}", scene.file);
            // Damping is in it: the passive force is -b qdot on every arm joint.
            for &d in &arm.dof_adr {
                assert!((data.qfrc_passive()[d] + model.dof_damping()[d] * qvel[d]).abs() < 1e-12);
            }
        }
    }
}

#[test]
fn bad_state_is_an_error_naming_the_joint() {
    let scene = load("tri_arm.xml");
    let mut oracle = Oracle::new(&scene).unwrap();
    let (nq, nv) = (scene.layout().nq, scene.layout().nv);
    let q = scene.grasp_qpos().unwrap();
    let z = vec![0.0; nv];
    let e = oracle.evaluate(&q[..nq - 1], &z, &z).unwrap_err();
    assert!(matches!(e, OracleError::Length { what: "qpos", .. }), "{e}");
    let mut qv = z.clone();
    qv[scene.layout().arms[1].dof_adr[1]] = f64::NAN;
    let e = oracle.evaluate(&q, &qv, &z).unwrap_err();
    assert!(e.to_string().contains("a1_j2") && e.to_string().contains("tri_arm.xml"), "{e}");
    let mut bad = q.clone();
    let qa = match scene.layout().object.joints { coload::sim::scene::ObjectJoints::Free { qpos_adr, .. } => qpos_adr, _ => unreachable!() };
    bad[qa + 4] = f64::INFINITY;
    let e = oracle.evaluate(&bad, &z, &z).unwrap_err();
    assert!(e.to_string().contains("object_free"), "{e}");
    bad[qa + 3..qa + 7].copy_from_slice(&[0.0; 4]);
    let e = oracle.evaluate(&bad, &z, &z).unwrap_err();
    assert!(matches!(e, OracleError::BadQuaternion { .. }) && e.to_string().contains("object_free"), "{e}");
    let mut qa_bad = z.clone();
    qa_bad[scene.layout().arms[2].dof_adr[5]] = f64::NAN;
    let e = oracle.evaluate(&q, &z, &qa_bad).unwrap_err();
    assert!(e.to_string().contains("qacc") && e.to_string().contains("a2_j6"), "{e}");
    // The oracle still works after refusing bad input.
    assert!(oracle.evaluate(&q, &z, &z).is_ok());
}
