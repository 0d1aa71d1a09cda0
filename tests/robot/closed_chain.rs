//! Closed-chain kinematics: each arm's `(q, qdot, qddot)` for a moving object.
//!
//! Oracles: (1) the grasp frame's pose from forward kinematics equals the object-implied
//! pose; (2) the grasp frame's twist `J qdot` and acceleration `J qddot + Jdot qdot` equal
//! finite differences of the object-implied grasp trajectory (which checks the offset point's
//! centripetal term independently); (3) for the 6-joint arm, `qdot` and `qddot` equal finite
//! differences of the IK solutions along the trajectory; (4) for the 7-joint arm, `qdot` and
//! `qddot` are the minimum-norm solutions `J^T (J J^T)^-1 b` (computed here by Cholesky);
//! (5) the planar arm with a planar object; (6) a singular configuration is refused.
#![cfg(feature = "sim")]

use crate::common as robot_common;

use coload::robot::{ClosedChainOptions, arm_motion, closed_chain};
use coload::robot::IkOptions;
use coload::robot::math::{Pose, so3_exp, so3_log};
use coload::robot::PlanarMotion;
use coload::robot::{Arm, ArmState, ObjectKind, RigidMotion, RobotError, TaskSpace};
use coload::sim::native::{build_object, build_scene, scene_arm};
use nalgebra::{DMatrix, DVector, Matrix6xX, Vector3, Vector6};
use rand::RngExt;
use robot_common::{PLANAR_XML, TEAM_XML, mj, rel_err, rng, uniform};

fn v3(v: &[f64]) -> Vector3<f64> {
    Vector3::new(v[0], v[1], v[2])
}

/// The object's pose at time t along p(t) = p + v t + a t^2 / 2,
/// R(t) = exp([w t + wdot t^2 / 2]) R, which has twist (v, w) and acceleration (a, wdot) at
/// t = 0 (the exponential's second derivative at 0 is [wdot] + [w]^2, as for the true motion).
fn object_pose_at(m: &RigidMotion, t: f64) -> Pose {
    let (v, w) = (m.twist.fixed_rows::<3>(0), m.twist.fixed_rows::<3>(3));
    let (a, wd) = (m.accel.fixed_rows::<3>(0), m.accel.fixed_rows::<3>(3));
    let phi = w * t + wd * (0.5 * t * t);
    Pose::new(so3_exp(&phi) * m.pose.rot, m.pose.pos + v * t + a * (0.5 * t * t))
}

/// Central differences of the grasp frame's trajectory: (twist, acceleration), world frame.
fn grasp_fd(m: &RigidMotion, g: &Pose, h: f64) -> (Vector6<f64>, Vector6<f64>) {
    let at = |t: f64| object_pose_at(m, t).compose(g);
    let (p, z, n) = (at(h), at(0.0), at(-h));
    let v = (p.pos - n.pos) / (2.0 * h);
    let w = so3_log(&(p.rot * n.rot.transpose())) / (2.0 * h);
    let a = (p.pos - z.pos * 2.0 + n.pos) / (h * h);
    // Angular acceleration: (w(h/2) - w(-h/2)) / h from the rotation increments.
    let wp = so3_log(&(p.rot * z.rot.transpose())) / h;
    let wn = so3_log(&(z.rot * n.rot.transpose())) / h;
    let wd = (wp - wn) / h;
    (Vector6::new(v.x, v.y, v.z, w.x, w.y, w.z), Vector6::new(a.x, a.y, a.z, wd.x, wd.y, wd.z))
}

/// `J qd` and `J qdd + Jdot qd` of the arm's grasp frame.
fn grasp_twist_acc(arm: &Arm, st: &mut ArmState, q: &[f64], qd: &[f64], qdd: &[f64]) -> (Vector6<f64>, Vector6<f64>) {
    arm.forward_kinematics(q, st).unwrap();
    arm.update_velocity(qd, st).unwrap();
    let mut j = Matrix6xX::zeros(arm.dof());
    arm.grasp_jacobian(st, &mut j).unwrap();
    let tw = &j * DVector::from_column_slice(qd);
    let ac = &j * DVector::from_column_slice(qdd) + arm.grasp_jdot_qdot(st).unwrap();
    (Vector6::from_column_slice(tw.as_slice()), ac.fixed_rows::<6>(0).into())
}

/// A random configuration inside the joint limits (or [-1.5, 1.5] for unlimited joints).
fn random_q(arm: &Arm, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    (0..arm.dof())
        .map(|i| match arm.joint(i).limits {
            Some((lo, hi)) => r.random_range(lo.max(-1.5)..hi.min(1.5)),
            None => r.random_range(-1.5..1.5),
        })
        .collect()
}

/// `dq/dt` and `d2q/dt2` at t = 0 of the IK solutions q(t) along the object trajectory
/// (warm-started at `q0`): central differences with steps h and h/2, Richardson-extrapolated
/// (error O(h^4)).
fn ik_derivatives(
    arm: &Arm,
    st: &mut ArmState,
    object: &RigidMotion,
    grasp: &Pose,
    q0: &[f64],
    opts: &ClosedChainOptions,
) -> (Vec<f64>, Vec<f64>) {
    let mut q_at = |t: f64| {
        let target = object_pose_at(object, t).compose(grasp);
        arm.solve_ik(st, &target, q0, &opts.ik).unwrap().q
    };
    let diffs = |h: f64, q_at: &mut dyn FnMut(f64) -> Vec<f64>| {
        let (p, n) = (q_at(h), q_at(-h));
        let d1: Vec<f64> = (0..q0.len()).map(|i| (p[i] - n[i]) / (2.0 * h)).collect();
        let d2: Vec<f64> = (0..q0.len()).map(|i| (p[i] - 2.0 * q0[i] + n[i]) / (h * h)).collect();
        (d1, d2)
    };
    let h = 2e-3;
    let (a1, a2) = diffs(h, &mut q_at);
    let (b1, b2) = diffs(h / 2.0, &mut q_at);
    let rich = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| (4.0 * y - x) / 3.0).collect::<Vec<f64>>();
    (rich(&a1, &b1), rich(&a2, &b2))
}

/// A random in-limit configuration whose grasp Jacobian has smallest singular value >= 0.05
/// (finite differences of IK solutions are meaningless next to a singularity).
fn well_conditioned_q(arm: &Arm, r: &mut rand_chacha::ChaCha8Rng) -> Vec<f64> {
    let mut st = arm.state();
    let mut j = Matrix6xX::zeros(arm.dof());
    loop {
        let q = random_q(arm, r);
        arm.forward_kinematics(&q, &mut st).unwrap();
        arm.grasp_jacobian(&st, &mut j).unwrap();
        if j.clone().svd(false, false).singular_values.min() >= 0.05 {
            return q;
        }
    }
}

fn tight() -> ClosedChainOptions {
    ClosedChainOptions {
        ik: IkOptions { position_tolerance: 1e-13, orientation_tolerance: 1e-13, ..IkOptions::default() },
        ..ClosedChainOptions::default()
    }
}

#[test]
fn spatial_arms_follow_a_moving_object() {
    let model = mj::load(TEAM_XML);
    let scene = build_scene(&model).unwrap();
    let arms: Vec<Arm> = scene.arms.iter().filter(|a| a.dof() != 3).cloned().collect();
    assert_eq!(arms.iter().map(Arm::dof).collect::<Vec<_>>(), vec![6, 7]);
    let opts = tight();
    let mut r = rng(51);
    let (mut e_pose, mut e_tw, mut e_acc, mut e_q, mut e_mn) = (0.0f64, 0.0f64, 0.0f64, 0.0f64, 0.0f64);
    for _ in 0..20 {
        // Grasps from random configurations; the object frame somewhere near the grasps.
        let mut states: Vec<ArmState> = arms.iter().map(Arm::state).collect();
        let qstar: Vec<Vec<f64>> = arms.iter().map(|a| well_conditioned_q(a, &mut r)).collect();
        let gposes: Vec<Pose> = arms
            .iter()
            .zip(&qstar)
            .zip(states.iter_mut())
            .map(|((a, q), st)| {
                a.forward_kinematics(q, st).unwrap();
                a.grasp_pose(st).unwrap()
            })
            .collect();
        let o = Pose::new(so3_exp(&v3(&uniform(&mut r, 3, 2.0))), (gposes[0].pos + gposes[1].pos) / 2.0);
        let grasps: Vec<Pose> = gposes.iter().map(|g| o.inverse().compose(g)).collect();
        let object = RigidMotion {
            pose: o,
            twist: Vector6::from_column_slice(&uniform(&mut r, 6, 0.8)),
            accel: Vector6::from_column_slice(&uniform(&mut r, 6, 2.0)),
        };
        let guesses: Vec<Vec<f64>> =
            qstar.iter().map(|q| q.iter().map(|x| x + r.random_range(-0.05..0.05)).collect()).collect();
        let out = closed_chain(&arms, &mut states, &object, &grasps, &guesses, &opts).unwrap();
        for (k, arm) in arms.iter().enumerate() {
            let m = &out[k];
            let st = &mut states[k];
            arm.forward_kinematics(&m.q, st).unwrap();
            let want = o.compose(&grasps[k]);
            let got = arm.grasp_pose(st).unwrap();
            e_pose = e_pose.max((got.pos - want.pos).norm()).max(so3_log(&(got.rot * want.rot.transpose())).norm());
            let (tw, ac) = grasp_twist_acc(arm, st, &m.q, &m.qd, &m.qdd);
            let (tw_fd, ac_fd) = grasp_fd(&object, &grasps[k], 1e-4);
            e_tw = e_tw.max(rel_err(tw.as_slice(), tw_fd.as_slice()));
            e_acc = e_acc.max(rel_err(ac.as_slice(), ac_fd.as_slice()));
            if arm.dof() == 6 {
                let (qd_fd, qdd_fd) = ik_derivatives(arm, st, &object, &grasps[k], &m.q, &opts);
                e_q = e_q.max(rel_err(&m.qd, &qd_fd)).max(rel_err(&m.qdd, &qdd_fd));
            } else {
                // Minimum-norm solutions, by an independent route.
                arm.forward_kinematics(&m.q, st).unwrap();
                let mut j6 = Matrix6xX::zeros(arm.dof());
                arm.grasp_jacobian(st, &mut j6).unwrap();
                let j = DMatrix::from_column_slice(6, arm.dof(), j6.as_slice());
                let chol = (&j * j.transpose()).cholesky().unwrap();
                let v = DVector::from_column_slice(m.grasp.twist.as_slice());
                let qd_mn = j.transpose() * chol.solve(&v);
                arm.update_velocity(&m.qd, st).unwrap();
                let b = DVector::from_column_slice((m.grasp.accel - arm.grasp_jdot_qdot(st).unwrap()).as_slice());
                let qdd_mn = j.transpose() * chol.solve(&b);
                e_mn = e_mn.max(rel_err(&m.qd, qd_mn.as_slice())).max(rel_err(&m.qdd, qdd_mn.as_slice()));
            }
        }
    }
    println!(
        "closed chain: pose {e_pose:.2e}, twist vs FD {e_tw:.2e}, accel vs FD {e_acc:.2e}, \
         6-dof q derivatives vs FD {e_q:.2e}, 7-dof vs min-norm {e_mn:.2e}"
    );
    assert!(e_pose < 1e-12);
    assert!(e_tw < 1e-7, "twist {e_tw:e}");
    assert!(e_acc < 1e-5, "accel {e_acc:e}");
    assert!(e_q < 1e-4, "q derivatives {e_q:e}");
    assert!(e_mn < 1e-9, "min norm {e_mn:e}");
}

#[test]
fn planar_arm_follows_a_planar_object() {
    let model = mj::load(PLANAR_XML);
    let arm = scene_arm(&model, 0).unwrap();
    let obj = build_object(&model, "object").unwrap();
    let ObjectKind::Planar { origin } = obj.kind else { panic!("planar object expected") };
    let opts = ClosedChainOptions { ik: IkOptions { task: TaskSpace::Planar, ..tight().ik }, ..tight() };
    let mut st = arm.state();
    let mut r = rng(52);
    let (mut e_pose, mut e_tw, mut e_q) = (0.0f64, 0.0f64, 0.0f64);
    for _ in 0..20 {
        let qstar: Vec<f64> = vec![r.random_range(-1.0..1.0), r.random_range(0.3..2.0), r.random_range(-1.5..1.5)];
        arm.forward_kinematics(&qstar, &mut st).unwrap();
        let g_world = arm.grasp_pose(&st).unwrap();
        let pm = PlanarMotion {
            x: Vector3::new(origin.x + 0.1, origin.z - 0.1, 0.3),
            v: v3(&uniform(&mut r, 3, 0.8)),
            a: v3(&uniform(&mut r, 3, 2.0)),
        };
        let object = pm.to_rigid(origin.y);
        let grasp = object.pose.inverse().compose(&g_world);
        let m = arm_motion(&arm, &mut st, &object, &grasp, &qstar, &opts).unwrap();
        let got = arm.grasp_pose(&st).unwrap();
        let want = object.pose.compose(&grasp);
        e_pose = e_pose.max((got.pos - want.pos).norm()).max(so3_log(&(got.rot * want.rot.transpose())).norm());
        let (tw, _) = grasp_twist_acc(&arm, &mut st, &m.q, &m.qd, &m.qdd);
        let (tw_fd, _) = grasp_fd(&object, &grasp, 1e-4);
        e_tw = e_tw.max(rel_err(tw.as_slice(), tw_fd.as_slice()));
        let (qd_fd, qdd_fd) = ik_derivatives(&arm, &mut st, &object, &grasp, &m.q, &opts);
        e_q = e_q.max(rel_err(&m.qd, &qd_fd)).max(rel_err(&m.qdd, &qdd_fd));
    }
    println!("planar closed chain: pose {e_pose:.2e}, twist vs FD {e_tw:.2e}, q derivatives vs FD {e_q:.2e}");
    assert!(e_pose < 1e-12 && e_tw < 1e-7 && e_q < 1e-4, "{e_pose:e} {e_tw:e} {e_q:e}");
}

#[test]
fn singular_configuration_and_bad_input_are_refused() {
    let model = mj::load(PLANAR_XML);
    let arm = scene_arm(&model, 0).unwrap();
    let mut st = arm.state();
    let opts =
        ClosedChainOptions { ik: IkOptions { task: TaskSpace::Planar, ..IkOptions::default() }, ..Default::default() };
    // Stretched straight: every joint moves the tip along z only, so vx is unreachable.
    arm.forward_kinematics(&[0.0; 3], &mut st).unwrap();
    let object = RigidMotion::at_rest(arm.grasp_pose(&st).unwrap());
    let err = arm_motion(&arm, &mut st, &object, &Pose::identity(), &[0.0; 3], &opts).unwrap_err();
    assert!(matches!(err, RobotError::Singular { .. }), "{err}");
    assert!(err.to_string().contains("a0"));
    // A 3-joint arm cannot hold a 6-D grasp.
    let err =
        arm_motion(&arm, &mut st, &object, &Pose::identity(), &[0.0; 3], &ClosedChainOptions::default()).unwrap_err();
    assert!(matches!(err, RobotError::Dimension { .. }), "{err}");
    // Mismatched slices.
    let err = closed_chain(std::slice::from_ref(&arm), &mut [], &object, &[Pose::identity()], &[vec![0.0; 3]], &opts)
        .unwrap_err();
    assert!(matches!(err, RobotError::Dimension { .. }));
}
