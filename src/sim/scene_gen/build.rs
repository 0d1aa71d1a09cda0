//! Build a generated scene: compile it without a keyframe, solve each arm's inverse
//! kinematics with MuJoCo (damped least squares on `mj_kinematics`, `mj_comPos`,
//! `mj_jacSite`; a redundant arm's null space pulled towards the middle of its joint ranges),
//! write the `grasp` keyframe with every joint at least [`KEYFRAME_MARGIN`] inside its range,
//! and check the result loads with every weld held.

use mujoco_rs::prelude::*;
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};

use super::{KEYFRAME_MARGIN, SceneSpec};
use super::mjcf::write_mjcf;
use crate::sim::bridge::{self, TaskSpace};
use crate::sim::scene::{DEFAULT_MAX_CONDITION, Scene, SceneError};

/// Iterations of [`solve_ik`] that carry the null-space pull (a redundant arm's); the rest
/// converge the task alone.
const NULL_SPACE_ITERATIONS: usize = 300;

/// Gain of the null-space pull towards the middle of the joint ranges (per iteration).
const NULL_SPACE_GAIN: f64 = 0.1;

/// Damped least squares on arm `k`'s joints (in `data`) until its site `a{k}_ee` meets the grasp
/// frame `T_obj G_k` to 1e-13 (m and rad). An arm with more joints than the task dimension also
/// moves, in the first [`NULL_SPACE_ITERATIONS`] iterations, by `N (q_mid - q)`
/// ([`NULL_SPACE_GAIN`] times; `N = I - J^T (J J^T + lambda^2 I)^-1 J`, `q_mid` the middle of each
/// joint's range, the IK start for an unlimited joint), which keeps it away from its limits.
/// Returns the final `(position, orientation)` errors.
fn solve_ik(data: &mut MjData<&MjModel>, spec: &SceneSpec, k: usize, task: TaskSpace) -> (f64, f64) {
    let model = data.model();
    let name = |s: String, ty| model.name_to_id(ty, &s).expect("generated name");
    let site = name(format!("a{k}_ee"), MjtObjBase::mjOBJ_SITE);
    let obj = name("object".into(), MjtObjBase::mjOBJ_BODY);
    let n = spec.arms[k].arm.links.len();
    let joints: Vec<usize> = (1..=n).map(|j| name(format!("a{k}_j{j}"), MjtObjBase::mjOBJ_JOINT)).collect();
    let qadr: Vec<usize> = joints.iter().map(|&j| model.jnt_qposadr()[j] as usize).collect();
    let dadr: Vec<usize> = joints.iter().map(|&j| model.jnt_dofadr()[j] as usize).collect();
    let nv = model.nv() as usize;
    let links = &spec.arms[k].arm.links;
    let mid: Vec<f64> = links.iter().zip(&spec.arms[k].arm.guess).map(|(l, g)| l.range.map_or(*g, |r| 0.5 * (r[0] + r[1]))).collect();
    let redundant = n > task.dim();
    let mut errs = (f64::INFINITY, f64::INFINITY);
    for it in 0..1000 {
        data.kinematics();
        data.com_pos();
        let t_obj = Isometry3::from_parts(Translation3::from(Vector3::from(data.xpos()[obj])), bridge::quat_from_mj(&data.xquat()[obj]));
        let target = t_obj * spec.arms[k].grasp;
        let rs = bridge::mat3_from_mj(&data.site_xmat()[site]);
        let qs = UnitQuaternion::from_matrix(&rs);
        let ep = target.translation.vector - Vector3::from(data.site_xpos()[site]);
        let er = (target.rotation * qs.inverse()).scaled_axis();
        let e6 = nalgebra::Vector6::new(ep.x, ep.y, ep.z, er.x, er.y, er.z);
        let e = task.select(&e6);
        errs = match task {
            TaskSpace::Planar => ((ep.x * ep.x + ep.z * ep.z).sqrt(), er.y.abs()),
            TaskSpace::Spatial => (ep.norm(), er.norm()),
        };
        let pulling = redundant && it < NULL_SPACE_ITERATIONS;
        if errs.0 < 1e-13 && errs.1 < 1e-13 && !pulling {
            break;
        }
        let (jp, jr) = data.jac_site(true, true, site);
        let jac = bridge::task_jacobian(&jp, &jr, nv, &dadr, task);
        let lambda2 = if e.norm() > 1e-3 { 1e-4 } else { 1e-14 };
        let a = &jac * jac.transpose() + DMatrix::identity(jac.nrows(), jac.nrows()) * lambda2;
        let lu = a.lu();
        let Some(y) = lu.solve(&e) else { break };
        let mut dq: DVector<f64> = jac.transpose() * y;
        if pulling {
            let z = DVector::from_iterator(n, (0..n).map(|i| NULL_SPACE_GAIN * (mid[i] - data.qpos()[qadr[i]])));
            let Some(w) = lu.solve(&(&jac * &z)) else { break };
            dq += z - jac.transpose() * w;
        }
        let step = dq.amax();
        if step > 0.2 {
            dq *= 0.2 / step;
        }
        let qpos = data.qpos_mut();
        for (i, &adr) in qadr.iter().enumerate() {
            qpos[adr] += dq[i];
        }
    }
    errs
}

/// Refuse a keyframe with a limited joint less than [`KEYFRAME_MARGIN`] inside its range,
/// naming the joint, its value and its range.
fn check_margin(model: &MjModel, key: &[f64], file: &str) -> Result<(), SceneError> {
    for j in 0..model.njnt() as usize {
        if !model.jnt_limited()[j] {
            continue;
        }
        let q = key[model.jnt_qposadr()[j] as usize];
        let [lo, hi] = model.jnt_range()[j];
        if !(q >= lo + KEYFRAME_MARGIN && q <= hi - KEYFRAME_MARGIN) {
            let name = crate::sim::scene::obj_name(model, MjtObjBase::mjOBJ_JOINT, j);
            return Err(SceneError::Generated {
                file: file.to_owned(),
                reason: format!("the inverse kinematics left joint `{name}` at {q:.4} rad, less than {KEYFRAME_MARGIN} rad inside its range [{lo}, {hi}]: the arm cannot reach its grasp comfortably (move the base or resize the payload)"),
            });
        }
    }
    Ok(())
}

/// Build `spec`: compile without a keyframe, solve each arm's IK from its guess, write the
/// keyframe, and check the result loads as a [`Scene`] with every weld residual below 1e-10.
/// Smallest principal inertia (kg m^2) and mass (kg) of a generated object: MuJoCo refuses
/// a moving body below its `mjMINVAL` (1e-15), and the generator writes numbers below 1e-15
/// as 0; a hundred times that leaves the written value room.
const MIN_OBJECT_INERTIA: f64 = 1e-13;

/// Refuse an object whose weight the distributor could not take, or whose mass or inertia
/// MuJoCo would refuse, naming the flags (`Payload`'s mass and size; the scenes' own objects
/// pass).
fn check_object(spec: &SceneSpec) -> Result<(), SceneError> {
    let bad = |reason: String| Err(SceneError::BadRequest { reason });
    let m = spec.mass;
    // The generated scenes' gravity (`mjcf.rs`): 9.81 m/s^2.
    let max_mass = crate::distributor::MAX_MAGNITUDE / 9.81;
    if m > max_mass {
        return bad(format!(
            "--payload-mass {} kg: its weight ({:.3e} N) is past the {:e} N the distributor accepts in a wrench entry; at most {max_mass:.3e} kg",
            crate::experiment::overrides::as_typed(m),
            m * 9.81,
            crate::distributor::MAX_MAGNITUDE
        ));
    }
    let inertia = spec.shape.inertia(m);
    let smallest = inertia.iter().copied().fold(m, f64::min);
    if smallest.is_nan() || smallest < MIN_OBJECT_INERTIA {
        return bad(format!(
            "--payload-mass / --payload-size: the payload's mass {} kg and principal inertia [{}] kg m^2 go below \
             {MIN_OBJECT_INERTIA:e}, under MuJoCo's floor for a moving body (mjMINVAL, 1e-15) once written; use a \
             heavier or larger payload",
            crate::experiment::overrides::as_typed(m),
            inertia.iter().map(|x| format!("{x:.3e}")).collect::<Vec<_>>().join(", ")
        ));
    }
    Ok(())
}

pub(super) fn build(spec: &SceneSpec) -> Result<String, SceneError> {
    let file = format!("generated scene `{}`", spec.name);
    let gen_err = |reason: String| SceneError::Generated { file: file.clone(), reason };
    check_object(spec)?;
    let model = MjModel::from_xml_string(&write_mjcf(spec, None, &[])).map_err(|e| gen_err(format!("MuJoCo rejected it: {e}")))?;
    let task = if spec.planar { TaskSpace::Planar } else { TaskSpace::Spatial };
    let mut data = model.try_make_data().map_err(|e| gen_err(e.to_string()))?;
    for (k, p) in spec.arms.iter().enumerate() {
        let adr = model.jnt_qposadr()[model.name_to_id(MjtObjBase::mjOBJ_JOINT, &format!("a{k}_j1")).expect("generated")] as usize;
        data.qpos_mut()[adr..adr + p.arm.guess.len()].copy_from_slice(&p.arm.guess);
        let (pos_err, rot_err) = solve_ik(&mut data, spec, k, task);
        if !(pos_err < 1e-12 && rot_err < 1e-12) {
            return Err(SceneError::IkFailed { file, arm: format!("a{k}"), pos_err, rot_err });
        }
    }
    // Wrap hinge angles into (-pi, pi] for readability (the same configuration); a joint with
    // a range goes to the turn of it nearest the range's middle instead (a Panda's joint 6
    // ranges to 3.75 rad, past pi).
    let mut key = data.qpos().to_vec();
    for j in 0..model.njnt() as usize {
        if model.jnt_type()[j] == mujoco_rs::mujoco_c::mjtJoint::mjJNT_HINGE {
            let a = model.jnt_qposadr()[j] as usize;
            let wrapped = key[a].sin().atan2(key[a].cos());
            key[a] = if model.jnt_limited()[j] {
                let r = model.jnt_range()[j];
                let mid = 0.5 * (r[0] + r[1]);
                let turns = ((mid - wrapped) / std::f64::consts::TAU).round();
                if turns == 0.0 { wrapped } else { wrapped + turns * std::f64::consts::TAU }
            } else {
                wrapped
            };
        }
    }
    check_margin(&model, &key, &file)?;
    // Choose each relpose quaternion's sign (wrapping above can flip the sign of the composed
    // link quaternion, so this comes after it).
    data.qpos_mut().copy_from_slice(&key);
    data.kinematics();
    let body = |s: &str| model.name_to_id(MjtObjBase::mjOBJ_BODY, s).expect("generated");
    let obj = body("object");
    let flip: Vec<bool> = spec.arms.iter().enumerate().map(|(k, p)| {
        let link = body(&format!("a{k}_l{}", p.arm.links.len()));
        let rel = (p.arm.site * p.grasp.inverse()).rotation;
        let e = bridge::quat_from_mj(&data.xquat()[obj]).inverse() * bridge::quat_from_mj(&data.xquat()[link]) * rel;
        e.w < 0.0
    }).collect();
    let xml = write_mjcf(spec, Some(&key), &flip);
    let scene = Scene::from_xml(&xml, &file, DEFAULT_MAX_CONDITION)?;
    let data = scene.grasp_data()?;
    for (k, (p, r)) in scene.weld_residuals(&data).into_iter().enumerate() {
        if !(p < 1e-10 && r < 1e-10) {
            return Err(SceneError::IkFailed { file, arm: format!("a{k}"), pos_err: p, rot_err: r });
        }
    }
    Ok(xml)
}
