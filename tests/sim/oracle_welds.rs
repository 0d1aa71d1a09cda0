//! The wrench each weld transmits (from efc_force) against independent answers: a statically
//! held object (the welds carry its weight, and with tau_k = C_k + J_k^T w/N each carries w/N);
//! the weld's own constraint Jacobian rows (efc_J, dense and sparse) projected on the object's
//! dofs; the object's equation of motion in the running simulation; bad use.
#![cfg(feature = "sim")]

use std::path::PathBuf;

use coload::sim::oracle::{weld_wrenches, Oracle, OracleError};
use coload::sim::scene::{ObjectJoints, Scene};
use coload::sim::scene_gen::ring_scene;
use mujoco_rs::mujoco_c::mjtConstraint;
use mujoco_rs::prelude::*;
use nalgebra::{DVector, Matrix3, Vector3};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn load(file: &str) -> Scene {
    Scene::load(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models").join(file)).unwrap()
}

fn scenes() -> Vec<Scene> {
    let ring = Scene::from_xml(&ring_scene(16).unwrap(), "ring_16", 1e6).unwrap();
    vec![load("planar_3arm.xml"), load("tri_arm.xml"), load("quad_arm.xml"), ring]
}

/// Start at `grasp` with ctrl `tau_k = C_k + J_k^T (w / N)` (gravity only), as a load
/// distribution would command.
fn hold(scene: &Scene) -> (MjData<&MjModel>, DVector<f64>) {
    let mut oracle = Oracle::new(scene).unwrap();
    let nv = scene.layout().nv;
    let q = scene.grasp_qpos().unwrap();
    let snap = oracle.evaluate(&q, &vec![0.0; nv], &vec![0.0; nv]).unwrap();
    let mut data = scene.model().make_data();
    data.reset_keyframe(scene.layout().grasp_key).unwrap();
    let share = &snap.object_wrench / scene.n_arms() as f64;
    for (arm, t) in scene.layout().arms.iter().zip(&snap.arms) {
        let tau = &t.bias + t.jacobian.transpose() * &share;
        for (j, &a) in arm.actuators.iter().enumerate() {
            data.ctrl_mut()[a] = tau[j];
        }
    }
    (data, snap.object_wrench)
}

#[test]
fn held_still_the_welds_carry_the_weight() {
    for scene in scenes() {
        let m = scene.layout().object.mass;
        let weight = scene.layout().task.select(&nalgebra::Vector6::new(0.0, 0.0, m * 9.81, 0.0, 0.0, 0.0));
        let (mut data, w_key) = hold(&scene);
        assert!((&w_key - &weight).amax() < 1e-12, "w_obj at rest is the weight");
        for _ in 0..500 {
            data.step();
        }
        data.forward();
        let f = weld_wrenches(&scene, &data).unwrap();
        let sum = f.iter().fold(DVector::zeros(scene.task_dim()), |a, b| a + b);
        let share = &weight / scene.n_arms() as f64;
        let share_err = f.iter().map(|fk| (fk - &share).amax()).fold(0.0, f64::max);
        let vmax = data.qvel().iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        let err = (&sum - &weight).amax();
        println!("{}: |sum F - weight| {err:.2e} N, max |F_k - w/N| {share_err:.2e}, max |qvel| {vmax:.1e}", scene.file);
        assert!(err < 1e-6 * m * 9.81, "{}: sum {sum} vs {weight}", scene.file);
        assert!(share_err < 1e-4 * m * 9.81, "{}: shares {f:?}", scene.file);
        assert!(vmax < 1e-6);
    }
}

/// Generalised force of one weld's rows, `J_rows^T f_rows` (nv), from efc_J (dense or sparse).
fn weld_qfrc(data: &MjData<&MjModel>, weld: usize) -> Vec<f64> {
    let nv = data.model().nv() as usize;
    let mut out = vec![0.0; nv];
    let (types, ids, jac) = (data.efc_type(), data.efc_id(), data.efc_j());
    // SAFETY: forward has run, so the constraint arrays are filled for nefc rows.
    let (force, nnz, adr, col) = unsafe { (data.efc_force(), data.efc_j_rownnz(), data.efc_j_rowadr(), data.efc_j_colind()) };
    let sparse = data.model().is_sparse();
    for r in 0..types.len() {
        if types[r] == mjtConstraint::mjCNSTR_EQUALITY && ids[r] as usize == weld {
            if sparse {
                for i in adr[r] as usize..(adr[r] + nnz[r]) as usize {
                    out[col[i] as usize] += jac[i] * force[r];
                }
            } else {
                for (c, o) in out.iter_mut().enumerate() {
                    *o += jac[r * nv + c] * force[r];
                }
            }
        }
    }
    out
}

/// The object's dof block of a generalised force as our wrench: free joint `[f; R m_body]`,
/// planar joints as they are.
fn object_block(scene: &Scene, data: &MjData<&MjModel>, g: &[f64]) -> DVector<f64> {
    let ob = scene.layout().object.body;
    match scene.layout().object.joints {
        ObjectJoints::Free { dof_adr: d, .. } => {
            let r = Matrix3::from_row_slice(&data.xmat()[ob]);
            let mb = r * Vector3::new(g[d + 3], g[d + 4], g[d + 5]);
            DVector::from_vec(vec![g[d], g[d + 1], g[d + 2], mb.x, mb.y, mb.z])
        }
        ObjectJoints::Planar { dof_adr, .. } => DVector::from_iterator(3, dof_adr.iter().map(|&d| g[d])),
    }
}

#[test]
fn weld_wrenches_match_the_constraint_jacobian_in_motion() {
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    for scene in scenes() {
        let (mut data, _) = hold(&scene);
        // Shake it: random torques on top of the hold for 200 ms, so welds stretch and twist.
        for _ in 0..200 {
            let nu = data.ctrl().len();
            for a in 0..nu {
                data.ctrl_mut()[a] += rng.random_range(-0.5..0.5);
            }
            data.step();
        }
        data.forward();
        let f = weld_wrenches(&scene, &data).unwrap();
        let mut total = DVector::zeros(scene.task_dim());
        let mut worst: f64 = 0.0;
        for (k, arm) in scene.layout().arms.iter().enumerate() {
            let via_jac = object_block(&scene, &data, &weld_qfrc(&data, arm.weld));
            worst = worst.max((&f[k] - &via_jac).amax());
            total += &f[k];
        }
        // Only the welds act on the object: their sum is its constraint force, and the object's
        // equation of motion holds with the simulation's own qacc.
        let qc = object_block(&scene, &data, data.qfrc_constraint());
        let mut oracle = Oracle::new(&scene).unwrap();
        let w_obj = oracle.evaluate_data(&data).unwrap().object_wrench;
        let (e_qc, e_ne) = ((&total - qc).amax(), (&total - &w_obj).amax());
        let vmax = data.qvel().iter().fold(0.0_f64, |a, v| a.max(v.abs()));
        println!("{} (sparse {}): max |F_k - efc_J rows| {worst:.2e}, |sum - qfrc_constraint| {e_qc:.2e}, |sum - w_obj| {e_ne:.2e}, max |qvel| {vmax:.2}", scene.file, scene.model().is_sparse());
        let scale = 1.0 + w_obj.amax();
        assert!(worst < 1e-10 * scale && e_qc < 1e-10 * scale, "{}", scene.file);
        assert!(e_ne < 1e-6 * scale, "{}: {total} vs {w_obj}", scene.file);
        assert!(vmax > 1e-3, "the test must actually move");
    }
}

#[test]
fn bad_use_is_an_error_or_an_honest_zero() {
    let scene = load("tri_arm.xml");
    let mut data = scene.model().make_data();
    data.reset_keyframe(scene.layout().grasp_key).unwrap();
    let e = weld_wrenches(&scene, &data).unwrap_err();
    assert!(matches!(e, OracleError::NoWeldRows { .. }) && e.to_string().contains("a0_weld"), "{e}");
    let other = load("quad_arm.xml");
    let odata = other.model().make_data();
    let e = weld_wrenches(&scene, &odata).unwrap_err();
    assert!(matches!(e, OracleError::ModelMismatch { .. }) && e.to_string().contains("tri_arm.xml"), "{e}");
    // A weld switched off transmits nothing; the others carry the load.
    let w1 = scene.layout().arms[1].weld;
    data.eq_active_mut()[w1] = false;
    data.forward();
    let f = weld_wrenches(&scene, &data).unwrap();
    assert_eq!(f[1].amax(), 0.0);
    assert!(f[0].amax() > 0.0);
}
