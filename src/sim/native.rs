//! Build the native robot model ([`crate::robot`]) once from a loaded MuJoCo model's arrays.
//!
//! - An arm is the chain of bodies strictly below a base body (fixed to the world: it and its
//!   ancestors have no joints and are not mocap) down to and including an end body. Every
//!   chain body may have hinge and slide joints only. Bodies hanging off the chain without
//!   joints (a flange, a tool, fingers without joints) are lumped rigidly into the chain body
//!   they hang from (mass, centre of mass and inertia combined by the parallel-axis theorem);
//!   a side branch with a joint is refused. The grasp frame is a site on the end body.
//! - Joint armature and damping include the contribution of an actuator that names the joint
//!   (`actuator_armature`, `actuator_damping`, scaled by `gear^2`, as MuJoCo applies them).
//!   Springs (joint stiffness), polynomial damping and gravity compensation are refused.
//!   `opt.disableflags` `mjDSBL_GRAVITY` and `mjDSBL_DAMPER` zero gravity and damping.
//! - The object is a body with a free joint, or a planar body with slide x, slide z and
//!   hinge y (joints in that order, world-aligned, anchor at the body origin, `ref = 0`).
//!
//! Naming convention of the scenes ([`build_scene`]): arm `k` has bodies `a{k}_base`,
//! `a{k}_l1` .. `a{k}_l{n}`, joints `a{k}_j1` .. `a{k}_j{n}`, the grasp site `a{k}_ee` on
//! `a{k}_l{n}`; the object body is `object`. [`build_arm`] takes explicit names instead.

use mujoco_rs::mujoco_c::{mjtDisableBit, mjtTrn};
use mujoco_rs::prelude::*;
use nalgebra::{Matrix3, Vector3};
use thiserror::Error;

use crate::robot::{Arm, Joint, JointKind, Link, ObjectKind, Pose, RigidObject, RobotError};

/// Why a native model could not be built from a MuJoCo model.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum NativeBuildError {
    /// No body has this name.
    #[error("the MuJoCo model has no body named `{name}`")]
    UnknownBody { name: String },
    /// No site has this name.
    #[error("the MuJoCo model has no site named `{name}`")]
    UnknownSite { name: String },
    /// The end body does not hang below the base body.
    #[error("body `{end}` is not a descendant of body `{base}`")]
    NotDescendant { end: String, base: String },
    /// The base body, or one of its ancestors, has joints or is a mocap body.
    #[error("base body `{base}` is not fixed to the world: body `{body}` {reason}")]
    BaseNotFixed { base: String, body: String, reason: &'static str },
    /// A chain body has a ball or free joint.
    #[error("joint `{joint}` of body `{body}` is a {kind} joint; arm links take hinge and slide joints only")]
    UnsupportedJoint { body: String, joint: String, kind: &'static str },
    /// A feature the native model does not reproduce (springs, polynomial damping, gravcomp).
    #[error("{item}: {reason} is not supported by the native model")]
    Unsupported { item: String, reason: &'static str },
    /// A side branch of the chain has a joint (so it cannot be lumped).
    #[error(
        "body `{branch}` hangs off arm link `{link}` and has joint `{joint}`; only jointless side branches can be lumped"
    )]
    BranchWithJoints { link: String, branch: String, joint: String },
    /// The grasp site is not on the end body.
    #[error("site `{site}` is on body `{body}`, not on the end body `{end}`")]
    SiteNotOnEndBody { site: String, body: String, end: String },
    /// The object's joints are neither one free joint nor the planar triple.
    #[error("object body `{body}`: {reason}")]
    ObjectJoints { body: String, reason: String },
    /// No body follows the `a{k}_base` convention.
    #[error("the model has no arm bodies named `a{{k}}_base`")]
    NoArms,
    /// The native model rejected the extracted parameters.
    #[error(transparent)]
    Robot(#[from] RobotError),
}

/// Explicit body and site names of one arm.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ArmSpec<'a> {
    /// The arm's name in messages (e.g. `a0`).
    pub name: &'a str,
    /// The fixed base body (not part of the chain).
    pub base_body: &'a str,
    /// The last link (carries the grasp frame).
    pub end_body: &'a str,
    /// A site on the end body marking the grasp frame; `None`: the end body's frame.
    pub grasp_site: Option<&'a str>,
}

/// The native models of a scene that follows the naming convention.
#[derive(Debug, Clone, PartialEq)]
pub struct NativeScene {
    /// Arms ordered by `k`.
    pub arms: Vec<Arm>,
    /// The held object.
    pub object: RigidObject,
    /// Gravitational acceleration (m/s^2), world frame.
    pub gravity: Vector3<f64>,
}

fn body_name(m: &MjModel, id: usize) -> String {
    m.id_to_name(MjtObjBase::mjOBJ_BODY, id).map_or_else(|| format!("body #{id}"), str::to_owned)
}

fn joint_name(m: &MjModel, id: usize) -> String {
    m.id_to_name(MjtObjBase::mjOBJ_JOINT, id).map_or_else(|| format!("joint #{id}"), str::to_owned)
}

fn body_id(m: &MjModel, name: &str) -> Result<usize, NativeBuildError> {
    m.name_to_id(MjtObjBase::mjOBJ_BODY, name).ok_or_else(|| NativeBuildError::UnknownBody { name: name.to_owned() })
}

fn parent(m: &MjModel, id: usize) -> usize {
    m.body_parentid()[id] as usize
}

/// The body's pose in its parent frame (MuJoCo `body_pos`, `body_quat`).
fn local_pose(m: &MjModel, id: usize) -> Pose {
    Pose::from_pos_quat(m.body_pos()[id], m.body_quat()[id])
}

/// Gravity (m/s^2, world frame): `opt.gravity`, or zero when `mjDSBL_GRAVITY` is set.
pub fn gravity(model: &MjModel) -> Vector3<f64> {
    let opt = model.opt();
    if opt.disableflags & (mjtDisableBit::mjDSBL_GRAVITY as i32) != 0 {
        Vector3::zeros()
    } else {
        Vector3::from(opt.gravity)
    }
}

/// Mass, centre of mass and inertia about it, in some common frame.
#[derive(Clone, Copy)]
struct MassProps {
    m: f64,
    c: Vector3<f64>,
    i: Matrix3<f64>,
}

impl MassProps {
    /// Body `id`'s own inertial data, in the frame `frame` (the body's pose in that frame).
    fn of_body(m: &MjModel, id: usize, frame: &Pose) -> MassProps {
        let ip = frame.compose(&Pose::from_pos_quat(m.body_ipos()[id], m.body_iquat()[id]));
        let d = Matrix3::from_diagonal(&Vector3::from(m.body_inertia()[id]));
        MassProps { m: m.body_mass()[id], c: ip.pos, i: ip.rot * d * ip.rot.transpose() }
    }

    /// Combine two rigidly joined bodies (parallel-axis theorem).
    fn combine(&self, o: &MassProps) -> MassProps {
        let m = self.m + o.m;
        if m <= 0.0 {
            return MassProps { m: 0.0, c: self.c, i: self.i + o.i };
        }
        let c = (self.c * self.m + o.c * o.m) / m;
        let shift = |p: &MassProps| {
            let d = p.c - c;
            p.i + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * p.m
        };
        MassProps { m, c, i: shift(self) + shift(o) }
    }
}

fn check_gravcomp(m: &MjModel, id: usize) -> Result<(), NativeBuildError> {
    if m.body_gravcomp()[id] != 0.0 {
        return Err(NativeBuildError::Unsupported { item: format!("body `{}`", body_name(m, id)), reason: "gravcomp" });
    }
    Ok(())
}

/// The lumped mass properties of `link` and its jointless side branches (not `next`, the
/// next chain body), in `link`'s body frame.
fn lumped(m: &MjModel, link: usize, next: Option<usize>) -> Result<MassProps, NativeBuildError> {
    check_gravcomp(m, link)?;
    let mut total = MassProps::of_body(m, link, &Pose::identity());
    for b in (link + 1)..m.nbody() as usize {
        // Walk up from b; collect the pose of b in link's frame if link is an ancestor and
        // the path does not pass through `next`.
        let mut pose = local_pose(m, b);
        let mut cur = b;
        let mut hangs = false;
        while cur != 0 {
            let p = parent(m, cur);
            if p == link {
                hangs = Some(cur) != next;
                break;
            }
            pose = local_pose(m, p).compose(&pose);
            cur = p;
        }
        if !hangs {
            continue;
        }
        if m.body_jntnum()[b] > 0 {
            let j = m.body_jntadr()[b] as usize;
            return Err(NativeBuildError::BranchWithJoints {
                link: body_name(m, link),
                branch: body_name(m, b),
                joint: joint_name(m, j),
            });
        }
        check_gravcomp(m, b)?;
        total = total.combine(&MassProps::of_body(m, b, &pose));
    }
    Ok(total)
}

fn joint_of(m: &MjModel, body: usize, jid: usize) -> Result<Joint, NativeBuildError> {
    let name = joint_name(m, jid);
    let kind = match m.jnt_type()[jid] {
        MjtJoint::mjJNT_HINGE => JointKind::Hinge,
        MjtJoint::mjJNT_SLIDE => JointKind::Slide,
        MjtJoint::mjJNT_BALL => return Err(unsupported_joint(m, body, &name, "ball")),
        MjtJoint::mjJNT_FREE => return Err(unsupported_joint(m, body, &name, "free")),
    };
    let item = || format!("joint `{name}`");
    if m.jnt_stiffness()[jid] != 0.0 || m.jnt_stiffnesspoly()[jid].iter().any(|&s| s != 0.0) {
        return Err(NativeBuildError::Unsupported { item: item(), reason: "joint stiffness (a spring)" });
    }
    let dof = m.jnt_dofadr()[jid] as usize;
    if m.dof_dampingpoly()[dof].iter().any(|&s| s != 0.0) {
        return Err(NativeBuildError::Unsupported { item: item(), reason: "polynomial damping" });
    }
    let mut armature = m.dof_armature()[dof];
    let mut damping = m.dof_damping()[dof];
    let act = m.jnt_actuatorid()[jid];
    if act >= 0 {
        let a = act as usize;
        let trn = m.actuator_trntype()[a];
        if trn == mjtTrn::mjTRN_JOINT || trn == mjtTrn::mjTRN_JOINTINPARENT {
            if m.actuator_dampingpoly()[a].iter().any(|&s| s != 0.0) {
                return Err(NativeBuildError::Unsupported { item: item(), reason: "polynomial actuator damping" });
            }
            let gear = m.actuator_gear()[m.actuator_outadr()[a] as usize][0];
            armature += m.actuator_armature()[a] * gear * gear;
            damping += m.actuator_damping()[a] * gear * gear;
        }
    }
    if m.opt().disableflags & (mjtDisableBit::mjDSBL_DAMPER as i32) != 0 {
        damping = 0.0;
    }
    let r = m.jnt_range()[jid];
    Ok(Joint {
        name,
        kind,
        axis: Vector3::from(m.jnt_axis()[jid]),
        anchor: Vector3::from(m.jnt_pos()[jid]),
        qpos0: m.qpos0()[m.jnt_qposadr()[jid] as usize],
        armature,
        damping,
        limits: if m.jnt_limited()[jid] { Some((r[0], r[1])) } else { None },
    })
}

fn unsupported_joint(m: &MjModel, body: usize, joint: &str, kind: &'static str) -> NativeBuildError {
    NativeBuildError::UnsupportedJoint { body: body_name(m, body), joint: joint.to_owned(), kind }
}

/// World pose of a static body (it and its ancestors have no joints and are not mocap).
fn static_world_pose(m: &MjModel, id: usize, base_name: &str) -> Result<Pose, NativeBuildError> {
    let mut pose = Pose::identity();
    let mut cur = id;
    while cur != 0 {
        let fail =
            |reason| NativeBuildError::BaseNotFixed { base: base_name.to_owned(), body: body_name(m, cur), reason };
        if m.body_jntnum()[cur] > 0 {
            return Err(fail("has joints"));
        }
        if m.body_mocapid()[cur] >= 0 {
            return Err(fail("is a mocap body"));
        }
        pose = local_pose(m, cur).compose(&pose);
        cur = parent(m, cur);
    }
    Ok(pose)
}

/// Build one arm from explicit body (and site) names; see the module docs.
///
/// # Errors
/// [`NativeBuildError`] naming the body, joint or site that does not fit.
pub fn build_arm(model: &MjModel, spec: &ArmSpec<'_>) -> Result<Arm, NativeBuildError> {
    let m = model;
    let base = body_id(m, spec.base_body)?;
    let end = body_id(m, spec.end_body)?;
    let base_pose = static_world_pose(m, base, spec.base_body)?;
    let mut chain = Vec::new();
    let mut cur = end;
    while cur != base {
        if cur == 0 {
            return Err(NativeBuildError::NotDescendant { end: spec.end_body.into(), base: spec.base_body.into() });
        }
        chain.push(cur);
        cur = parent(m, cur);
    }
    chain.reverse();
    let mut links = Vec::with_capacity(chain.len());
    let mut dofs = Vec::new();
    let mut qposadr = Vec::new();
    for (i, &b) in chain.iter().enumerate() {
        let nj = m.body_jntnum()[b] as usize;
        let adr = m.body_jntadr()[b].max(0) as usize;
        let mut joints = Vec::with_capacity(nj);
        for jid in adr..adr + nj {
            joints.push(joint_of(m, b, jid)?);
            dofs.push(m.jnt_dofadr()[jid] as usize);
            qposadr.push(m.jnt_qposadr()[jid] as usize);
        }
        let mp = lumped(m, b, chain.get(i + 1).copied())?;
        let lp = local_pose(m, b);
        links.push(Link {
            name: body_name(m, b),
            pos: lp.pos,
            rot: lp.rot,
            joints,
            mass: mp.m,
            com: mp.c,
            inertia: mp.i,
        });
    }
    let grasp = match spec.grasp_site {
        None => Pose::identity(),
        Some(site) => {
            let sid = m
                .name_to_id(MjtObjBase::mjOBJ_SITE, site)
                .ok_or_else(|| NativeBuildError::UnknownSite { name: site.to_owned() })?;
            let sb = m.site_bodyid()[sid] as usize;
            if sb != end {
                return Err(NativeBuildError::SiteNotOnEndBody {
                    site: site.to_owned(),
                    body: body_name(m, sb),
                    end: spec.end_body.to_owned(),
                });
            }
            Pose::from_pos_quat(m.site_pos()[sid], m.site_quat()[sid])
        }
    };
    Ok(Arm::new(spec.name, base_pose, links, grasp, gravity(m))?.with_mujoco_indices(dofs, qposadr)?)
}

/// Build the held object from the body `body`; see the module docs.
///
/// # Errors
/// [`NativeBuildError::ObjectJoints`] when its joints are neither one free joint nor the
/// planar slide x, slide z, hinge y; jointed descendants; unknown body.
pub fn build_object(model: &MjModel, body: &str) -> Result<RigidObject, NativeBuildError> {
    let m = model;
    let id = body_id(m, body)?;
    let bad = |reason: String| NativeBuildError::ObjectJoints { body: body.to_owned(), reason };
    let nj = m.body_jntnum()[id] as usize;
    let adr = m.body_jntadr()[id].max(0) as usize;
    let types: Vec<MjtJoint> = (adr..adr + nj).map(|j| m.jnt_type()[j]).collect();
    let kind = if types == [MjtJoint::mjJNT_FREE] {
        ObjectKind::Free
    } else if types == [MjtJoint::mjJNT_SLIDE, MjtJoint::mjJNT_SLIDE, MjtJoint::mjJNT_HINGE] {
        let world = static_world_pose(m, parent(m, id), body)?.compose(&local_pose(m, id));
        if (world.rot - Matrix3::identity()).norm() > 1e-9 {
            return Err(bad("a planar object's body frame must be world-aligned".into()));
        }
        for (k, want) in [Vector3::x(), Vector3::z(), Vector3::y()].iter().enumerate() {
            let j = adr + k;
            let axis = Vector3::from(m.jnt_axis()[j]);
            if (axis - want).norm() > 1e-9 {
                return Err(bad(format!("joint `{}` must have axis {:?}", joint_name(m, j), want.as_slice())));
            }
            if m.qpos0()[m.jnt_qposadr()[j] as usize] != 0.0 {
                return Err(bad(format!("joint `{}` must have ref = 0", joint_name(m, j))));
            }
        }
        if Vector3::from(m.jnt_pos()[adr + 2]).norm() > 0.0 {
            return Err(bad("the hinge must pass through the body origin (pos = 0 0 0)".into()));
        }
        ObjectKind::Planar { origin: world.pos }
    } else {
        return Err(bad(format!("joints {types:?}: need one free joint, or slide x, slide z, hinge y")));
    };
    let mp = lumped(m, id, None).map_err(|e| match e {
        NativeBuildError::BranchWithJoints { branch, joint, .. } => {
            bad(format!("descendant body `{branch}` has joint `{joint}`"))
        }
        e => e,
    })?;
    Ok(RigidObject::new(body, mp.m, mp.c, mp.i, kind)?)
}

/// Arm `k` of a scene that follows the naming convention (`a{k}_base`, `a{k}_l1..l{n}`,
/// site `a{k}_ee`), named `a{k}`.
///
/// # Errors
/// Missing `a{k}_base`, `a{k}_l1` or `a{k}_ee`, and every [`build_arm`] error.
pub fn scene_arm(model: &MjModel, k: usize) -> Result<Arm, NativeBuildError> {
    let base = format!("a{k}_base");
    body_id(model, &base)?;
    let mut n = 0;
    while model.name_to_id(MjtObjBase::mjOBJ_BODY, &format!("a{k}_l{}", n + 1)).is_some() {
        n += 1;
    }
    let end = format!("a{k}_l{}", n.max(1));
    let name = format!("a{k}");
    let site = format!("a{k}_ee");
    build_arm(model, &ArmSpec { name: &name, base_body: &base, end_body: &end, grasp_site: Some(&site) })
}

/// Every arm `a{k}` (ordered by `k`) and the body `object` of a conventional scene.
///
/// # Errors
/// [`NativeBuildError::NoArms`], and every [`scene_arm`] / [`build_object`] error.
pub fn build_scene(model: &MjModel) -> Result<NativeScene, NativeBuildError> {
    let mut ks: Vec<usize> = (0..model.nbody() as usize)
        .filter_map(|b| {
            let name = model.id_to_name(MjtObjBase::mjOBJ_BODY, b)?;
            name.strip_prefix('a')?.strip_suffix("_base")?.parse().ok()
        })
        .collect();
    ks.sort_unstable();
    if ks.is_empty() {
        return Err(NativeBuildError::NoArms);
    }
    let arms = ks.iter().map(|&k| scene_arm(model, k)).collect::<Result<Vec<_>, _>>()?;
    Ok(NativeScene { arms, object: build_object(model, "object")?, gravity: gravity(model) })
}
