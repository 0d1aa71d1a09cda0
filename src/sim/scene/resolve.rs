//! The naming convention of a scene (module docs of [`super`], `models/README.md`) resolved
//! into its [`Layout`]: the object body and its joints, then each arm's bodies, joints,
//! actuators, site and weld, every missing or misfitting element named with the file.

use mujoco_rs::mujoco_c::{mjtEq, mjtJoint, mjtTrn};
use mujoco_rs::prelude::*;

use super::{ArmLayout, Layout, Names, ObjectJoints, ObjectLayout, SceneError, all_names, obj_name};
use crate::sim::bridge::TaskSpace;

/// Resolve the naming convention of `model` (see the module documentation).
pub(super) fn resolve(model: &MjModel, file: &str) -> Result<Layout, SceneError> {
    let f = || file.to_owned();
    let body = MjtObjBase::mjOBJ_BODY;
    let nbody = model.nbody() as usize;
    let missing = |what: &'static str, name: String, ty: MjtObjBase, kind: &'static str, n: usize| {
        SceneError::Missing { file: f(), what, name, kind, available: all_names(model, ty, n) }
    };
    let invalid = |element: &'static str, name: &str, reason: String| SceneError::Invalid { file: f(), element, name: name.to_owned(), reason };

    // Arm count: a0_base, a1_base, ... contiguous.
    let mut n_arms = 0;
    while model.name_to_id(body, &format!("a{n_arms}_base")).is_some() {
        n_arms += 1;
    }
    if n_arms == 0 {
        return Err(SceneError::NoArms { file: f(), bodies: all_names(model, body, nbody) });
    }
    for b in 0..nbody {
        let k = model.id_to_name(body, b).and_then(|s| s.strip_prefix('a')?.strip_suffix("_base")?.parse::<usize>().ok());
        if k.is_some_and(|k| k >= n_arms) {
            return Err(missing("arm base body", format!("a{n_arms}_base"), body, "body", nbody));
        }
    }

    let obj = model.name_to_id(body, "object").ok_or_else(|| missing("object body", "object".into(), body, "body", nbody))?;
    let (object_joints, task) = resolve_object(model, obj, file)?;
    let ob_parent = model.body_parentid()[obj];
    if ob_parent != 0 {
        return Err(invalid("body", "object", "must be a child of the world body".into()));
    }

    let mut arms = Vec::with_capacity(n_arms);
    for k in 0..n_arms {
        arms.push(resolve_arm(model, k, obj, task.dim(), file)?);
    }
    let grasp_key = model.name_to_id(MjtObjBase::mjOBJ_KEY, "grasp")
        .ok_or_else(|| missing("keyframe", "grasp".into(), MjtObjBase::mjOBJ_KEY, "keyframe", model.nkey() as usize))?;
    Ok(Layout {
        arms,
        object: ObjectLayout { body: obj, joints: object_joints, mass: model.body_mass()[obj] },
        task,
        grasp_key,
        nq: model.nq() as usize,
        nv: model.nv() as usize,
        nu: model.nu() as usize,
        neq: model.neq() as usize,
        nbody,
    })
}

fn resolve_object(model: &MjModel, obj: usize, file: &str) -> Result<(ObjectJoints, TaskSpace), SceneError> {
    let joint = MjtObjBase::mjOBJ_JOINT;
    let adr = model.body_jntadr()[obj];
    let num = model.body_jntnum()[obj] as usize;
    let ids: Vec<usize> = if adr < 0 { vec![] } else { (adr as usize..adr as usize + num).collect() };
    let names = Names(ids.iter().map(|&j| obj_name(model, joint, j)).collect());
    let bad = |reason: &str| SceneError::Invalid {
        file: file.to_owned(), element: "body", name: "object".into(),
        reason: format!("{reason} (its joints: {names})"),
    };
    let ty = |j: usize| model.jnt_type()[j];
    if ids.len() == 1 && ty(ids[0]) == mjtJoint::mjJNT_FREE {
        let j = ids[0];
        return Ok((ObjectJoints::Free {
            joint: j,
            name: obj_name(model, joint, j),
            qpos_adr: model.jnt_qposadr()[j] as usize,
            dof_adr: model.jnt_dofadr()[j] as usize,
        }, TaskSpace::Spatial));
    }
    let expect = [
        ("object_x", mjtJoint::mjJNT_SLIDE, "slide", [1.0, 0.0, 0.0]),
        ("object_z", mjtJoint::mjJNT_SLIDE, "slide", [0.0, 0.0, 1.0]),
        ("object_ry", mjtJoint::mjJNT_HINGE, "hinge", [0.0, 1.0, 0.0]),
    ];
    if ids.len() != 3 {
        return Err(bad("needs one free joint, or slides `object_x`, `object_z` and hinge `object_ry`"));
    }
    let mut out = [0usize; 3];
    for (i, (name, t, kind, axis)) in expect.iter().enumerate() {
        let j = *ids.iter().find(|&&j| model.id_to_name(joint, j) == Some(*name)).ok_or_else(|| bad(&format!("planar object: no joint `{name}`")))?;
        let a = model.jnt_axis()[j];
        let axis_ok = (0..3).all(|c| (a[c] - axis[c]).abs() < 1e-9);
        if ty(j) != *t || !axis_ok || model.jnt_pos()[j].iter().any(|p| p.abs() > 1e-12) {
            return Err(bad(&format!("planar object: joint `{name}` must be a {kind} along {axis:?} at the body origin")));
        }
        out[i] = j;
    }
    if model.body_quat()[obj] != [1.0, 0.0, 0.0, 0.0] {
        return Err(bad("planar object: the body must not be rotated relative to the world"));
    }
    Ok((ObjectJoints::Planar {
        joints: out,
        qpos_adr: out.map(|j| model.jnt_qposadr()[j] as usize),
        dof_adr: out.map(|j| model.jnt_dofadr()[j] as usize),
    }, TaskSpace::Planar))
}

fn resolve_arm(model: &MjModel, k: usize, obj: usize, task_dim: usize, file: &str) -> Result<ArmLayout, SceneError> {
    let (body, joint, site, act, eq) = (MjtObjBase::mjOBJ_BODY, MjtObjBase::mjOBJ_JOINT, MjtObjBase::mjOBJ_SITE, MjtObjBase::mjOBJ_ACTUATOR, MjtObjBase::mjOBJ_EQUALITY);
    let missing = |what: &'static str, name: String, ty: MjtObjBase, kind: &'static str, n: i64| SceneError::Missing {
        file: file.to_owned(), what, name, kind, available: all_names(model, ty, n as usize),
    };
    let invalid = |element: &'static str, name: &str, reason: String| SceneError::Invalid { file: file.to_owned(), element, name: name.to_owned(), reason };
    let arm = format!("a{k}");
    let base = model.name_to_id(body, &format!("{arm}_base")).expect("counted");
    if model.body_jntnum()[base] != 0 || model.body_dofnum()[base] != 0 || model.body_weldid()[base] != 0 {
        return Err(invalid("body", &format!("{arm}_base"), "an arm base must be fixed to the world (no joints on it or its parents)".into()));
    }
    let mut links = Vec::new();
    while let Some(b) = model.name_to_id(body, &format!("{arm}_l{}", links.len() + 1)) {
        links.push(b);
    }
    if links.is_empty() {
        return Err(missing("arm link body", format!("{arm}_l1"), body, "body", model.nbody()));
    }
    let (mut joints, mut joint_names, mut qpos_adr, mut dof_adr, mut actuators, mut ranges) = (vec![], vec![], vec![], vec![], vec![], vec![]);
    for (i, &b) in links.iter().enumerate() {
        let lname = format!("{arm}_l{}", i + 1);
        let parent = if i == 0 { base } else { links[i - 1] };
        if model.body_parentid()[b] as usize != parent {
            return Err(invalid("body", &lname, format!("its parent must be `{}`", obj_name(model, body, parent))));
        }
        let jname = format!("{arm}_j{}", i + 1);
        let j = model.name_to_id(joint, &jname).ok_or_else(|| missing("arm joint", jname.clone(), joint, "joint", model.njnt()))?;
        let t = model.jnt_type()[j];
        if model.jnt_bodyid()[j] as usize != b || model.body_jntnum()[b] != 1 || !(t == mjtJoint::mjJNT_HINGE || t == mjtJoint::mjJNT_SLIDE) {
            return Err(invalid("joint", &jname, format!("must be the only joint of body `{lname}` and a hinge or slide")));
        }
        let mname = format!("{arm}_m{}", i + 1);
        let a = model.name_to_id(act, &mname).ok_or_else(|| missing("actuator", mname.clone(), act, "actuator", model.nu()))?;
        if model.actuator_trntype()[a] != mjtTrn::mjTRN_JOINT || model.actuator_trnid()[a][0] as usize != j {
            return Err(invalid("actuator", &mname, format!("must drive joint `{jname}` through a joint transmission")));
        }
        let r = model.jnt_range()[j];
        if model.jnt_limited()[j] && !(r[0].is_finite() && r[1].is_finite() && r[0] <= r[1]) {
            return Err(invalid("joint", &jname, format!("its range [{}, {}] must be finite with lower <= upper", r[0], r[1])));
        }
        ranges.push(model.jnt_limited()[j].then_some((r[0], r[1])));
        joints.push(j);
        joint_names.push(jname);
        qpos_adr.push(model.jnt_qposadr()[j] as usize);
        dof_adr.push(model.jnt_dofadr()[j] as usize);
        actuators.push(a);
    }
    if links.len() < task_dim {
        return Err(SceneError::Underactuated { file: file.to_owned(), arm, joints: links.len(), task_dim });
    }
    let ee_body = *links.last().expect("non-empty");
    let ee_name = obj_name(model, body, ee_body);
    let sname = format!("{arm}_ee");
    let ee_site = model.name_to_id(site, &sname).ok_or_else(|| missing("end-effector site", sname.clone(), site, "site", model.nsite()))?;
    if model.site_bodyid()[ee_site] as usize != ee_body {
        return Err(invalid("site", &sname, format!("must be on body `{ee_name}`")));
    }
    let wname = format!("{arm}_weld");
    let weld = model.name_to_id(eq, &wname).ok_or_else(|| missing("weld equality", wname.clone(), eq, "equality", model.neq()))?;
    let ok = model.eq_type()[weld] == mjtEq::mjEQ_WELD
        && model.eq_objtype()[weld] == MjtObjBase::mjOBJ_BODY
        && model.eq_obj1id()[weld] as usize == ee_body
        && model.eq_obj2id()[weld] as usize == obj;
    if !ok {
        return Err(invalid("equality", &wname, format!("must be a weld with body1 = `{ee_name}` and body2 = `object`")));
    }
    Ok(ArmLayout { name: arm, base_body: base, links, joints, joint_names, qpos_adr, dof_adr, ee_body, ee_site, actuators, weld, ranges })
}
