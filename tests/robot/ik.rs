//! Damped least-squares IK: converges from documented perturbations of a reachable target
//! (every solution checked against MuJoCo's site pose), never returns a wrong answer from
//! larger perturbations, respects joint limits, and reports failure with an honest residual
//! for unreachable targets.
#![cfg(feature = "sim")]

use crate::common as robot_common;

use coload::robot::IkOptions;
use coload::robot::math::{Pose, pose_error};
use coload::robot::{Arm, RobotError, TaskSpace};
use coload::sim::native::{build_scene, scene_arm};
use mujoco_rs::prelude::*;
use nalgebra::{Matrix3, Vector3};
use rand::RngExt;
use robot_common::{PLANAR_XML, TEAM_XML, mj, rng};

fn options(arm: &Arm) -> IkOptions {
    IkOptions { task: if arm.dof() == 3 { TaskSpace::Planar } else { TaskSpace::Spatial }, ..IkOptions::default() }
}

/// A random configuration inside the joint limits (or [-2.5, 2.5] for unlimited joints).
fn random_q(arm: &Arm, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    (0..arm.dof())
        .map(|i| match arm.joint(i).limits {
            Some((lo, hi)) => r.random_range(lo.max(-2.5)..hi.min(2.5)),
            None => r.random_range(-2.5..2.5),
        })
        .collect()
}

/// The grasp-site pose MuJoCo computes at the arm's joint positions `q`.
fn mujoco_site_pose(model: &MjModel, data: &mut MjData<&MjModel>, arm: &Arm, q: &[f64]) -> Pose {
    for (i, &a) in arm.mujoco_qpos().iter().enumerate() {
        data.qpos_mut()[a] = q[i];
    }
    data.forward();
    let s = model.name_to_id(MjtObjBase::mjOBJ_SITE, &format!("{}_ee", arm.name())).unwrap();
    Pose::new(Matrix3::from_row_slice(&data.site_xmat()[s]), Vector3::from(data.site_xpos()[s]))
}

/// Residual of `target` at `q`, restricted to the task rows: (position, orientation).
fn task_residual(arm: &Arm, target: &Pose, pose: &Pose) -> (f64, f64) {
    let mut e = pose_error(target, pose);
    if options(arm).task == TaskSpace::Planar {
        e[1] = 0.0;
        e[3] = 0.0;
        e[5] = 0.0;
    }
    (e.fixed_rows::<3>(0).norm(), e.fixed_rows::<3>(3).norm())
}

#[test]
fn converges_from_perturbations_of_03_rad() {
    // Documented convergence region: every joint of the guess off by up to 0.3 rad.
    let model = mj::load(TEAM_XML);
    let scene = build_scene(&model).unwrap();
    let mut data = model.make_data();
    let mut r = rng(41);
    for arm in &scene.arms {
        let mut st = arm.state();
        let (mut worst, mut most_iters) = (0.0f64, 0);
        for _ in 0..50 {
            let qstar = random_q(arm, &mut r);
            arm.forward_kinematics(&qstar, &mut st).unwrap();
            let target = arm.grasp_pose(&st).unwrap();
            let guess: Vec<f64> = qstar.iter().map(|q| q + r.random_range(-0.3..0.3)).collect();
            let sol = arm.solve_ik(&mut st, &target, &guess, &options(arm)).unwrap_or_else(|e| panic!("{e}"));
            assert!(sol.position_residual <= 1e-10 && sol.orientation_residual <= 1e-10);
            let (ep, er) = task_residual(arm, &target, &mujoco_site_pose(&model, &mut data, arm, &sol.q));
            worst = worst.max(ep).max(er);
            most_iters = most_iters.max(sol.iterations);
        }
        println!("IK {}: max residual (MuJoCo FK) {worst:.2e}, max iterations {most_iters}", arm.name());
        assert!(worst < 1e-9, "{}: {worst:e}", arm.name());
    }
}

#[test]
fn never_a_wrong_answer_from_far_guesses_and_limits_hold() {
    // Guesses off by up to 1.5 rad per joint: success is not guaranteed, but an Ok is correct
    // and inside the limits, and an Err reports the true residual of its q.
    let model = mj::load(TEAM_XML);
    let scene = build_scene(&model).unwrap();
    let mut data = model.make_data();
    let mut r = rng(42);
    for arm in &scene.arms {
        let mut st = arm.state();
        let (mut ok, mut failed) = (0, 0);
        for _ in 0..40 {
            let qstar = random_q(arm, &mut r);
            arm.forward_kinematics(&qstar, &mut st).unwrap();
            let target = arm.grasp_pose(&st).unwrap();
            let guess: Vec<f64> = qstar.iter().map(|q| q + r.random_range(-1.5..1.5)).collect();
            let (q, tol_ok) = match arm.solve_ik(&mut st, &target, &guess, &options(arm)) {
                Ok(sol) => {
                    ok += 1;
                    (sol.q, true)
                }
                Err(RobotError::IkNotConverged { q, position_residual, orientation_residual, .. }) => {
                    failed += 1;
                    arm.forward_kinematics(&q, &mut st).unwrap();
                    let (ep, er) = task_residual(arm, &target, &arm.grasp_pose(&st).unwrap());
                    assert!((ep - position_residual).abs() < 1e-12 && (er - orientation_residual).abs() < 1e-12);
                    assert!(position_residual > 1e-10 || orientation_residual > 1e-10);
                    (q, false)
                }
                Err(e) => panic!("unexpected error {e}"),
            };
            for (i, qi) in q.iter().enumerate() {
                if let Some((lo, hi)) = arm.joint(i).limits {
                    assert!(*qi >= lo && *qi <= hi, "{} outside its limits", arm.joint(i).name);
                }
            }
            if tol_ok {
                let (ep, er) = task_residual(arm, &target, &mujoco_site_pose(&model, &mut data, arm, &q));
                assert!(ep < 1e-9 && er < 1e-9);
            }
        }
        println!("IK {} from 1.5 rad guesses: {ok} converged, {failed} reported failure", arm.name());
        assert!(ok >= 20, "{}: only {ok} of 40 converged", arm.name());
    }
}

#[test]
fn unreachable_target_is_reported_with_its_residual() {
    let model = mj::load(TEAM_XML);
    let scene = build_scene(&model).unwrap();
    for arm in &scene.arms {
        let mut st = arm.state();
        // 3 m from the base: beyond every arm's reach (< 1.3 m).
        let target = Pose::new(Matrix3::identity(), arm.base().pos + Vector3::new(3.0, 0.0, 0.0));
        let err = arm.solve_ik(&mut st, &target, &vec![0.1; arm.dof()], &options(arm)).unwrap_err();
        match &err {
            RobotError::IkNotConverged { position_residual, iterations, .. } => {
                assert!(*position_residual > 1.5, "{}: residual {position_residual}", arm.name());
                assert!(*iterations >= 1);
            }
            e => panic!("unexpected error {e}"),
        }
        assert!(err.to_string().contains(arm.name()));
    }
}

#[test]
fn planar_arm_reaches_planar_targets_and_refuses_out_of_reach_ones() {
    let model = mj::load(PLANAR_XML);
    let arm = scene_arm(&model, 0).unwrap();
    let mut st = arm.state();
    let opts = IkOptions { task: TaskSpace::Planar, ..IkOptions::default() };
    let mut r = rng(43);
    for _ in 0..30 {
        let qstar: Vec<f64> = (0..3).map(|_| r.random_range(-2.0..2.0)).collect();
        arm.forward_kinematics(&qstar, &mut st).unwrap();
        let target = arm.grasp_pose(&st).unwrap();
        let guess: Vec<f64> = qstar.iter().map(|q| q + r.random_range(-0.3..0.3)).collect();
        let sol = arm.solve_ik(&mut st, &target, &guess, &opts).unwrap();
        let pose = arm.grasp_pose(&st).unwrap();
        assert!(pose_error(&target, &pose).norm() < 1e-9);
        assert_eq!(sol.q.len(), 3);
    }
    // Reach is 0.9 m: a target 1.5 m from the first joint is refused.
    let far = Pose::new(Matrix3::identity(), arm.base().pos + Vector3::new(1.5, 0.0, 0.1));
    assert!(matches!(arm.solve_ik(&mut st, &far, &[0.0; 3], &opts), Err(RobotError::IkNotConverged { .. })));
}

#[test]
fn bad_options_are_errors() {
    let model = mj::load(PLANAR_XML);
    let arm = scene_arm(&model, 0).unwrap();
    let mut st = arm.state();
    let target = Pose::identity();
    for opts in [
        IkOptions { position_tolerance: 0.0, ..IkOptions::default() },
        IkOptions { damping: f64::NAN, ..IkOptions::default() },
        IkOptions { max_iterations: 0, ..IkOptions::default() },
    ] {
        assert!(matches!(arm.solve_ik(&mut st, &target, &[0.0; 3], &opts), Err(RobotError::BadOption { .. })));
    }
    assert!(arm.solve_ik(&mut st, &target, &[0.0; 2], &IkOptions::default()).is_err());
}
