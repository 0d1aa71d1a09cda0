//! Generate the shipped MJCF scenes (`models/*.xml`) and ring scenes of N arms.
//!
//! Every scene follows the naming convention of [`super::scene`] (documented in
//! `models/README.md`); its keyframe `grasp` is found here by damped-least-squares inverse
//! kinematics with MuJoCo itself (`mj_kinematics`, `mj_comPos`, `mj_jacSite`), so that every weld
//! `a{k}_weld` is satisfied (residual below 1e-14 in practice). Units: m, kg, kg m^2, rad, s.
//!
//! Arm `k` holds the object at the grasp frame `G_k` (object frame): the site `a{k}_ee`
//! (pose `S` on the last link) must coincide with it, so the weld's `relpose` (pose of the
//! object in the last link's frame) is `S G_k^-1`, and the IK solves `T_link S = T_obj G_k`.

use std::fmt::Write as _;

use mujoco_rs::prelude::*;
use nalgebra::{DMatrix, DVector, Isometry3, Translation3, UnitQuaternion, Vector3};

use super::bridge::{self, TaskSpace};
use super::scene::{Scene, SceneError, DEFAULT_MAX_CONDITION};

/// Smallest and largest arm count of [`ring_scene`].
pub const RING_ARMS: std::ops::RangeInclusive<usize> = 3..=64;

/// A scene generator: the MJCF text of one scene.
pub type Generator = fn() -> Result<String, SceneError>;

/// The shipped scene files: `(file name under models/, generator)`.
pub const SHIPPED: [(&str, Generator); 4] = [
    ("planar_3arm.xml", planar_scene),
    ("tri_arm.xml", tri_arm_scene),
    ("quad_arm.xml", quad_arm_scene),
    ("ring8_arm.xml", ring8_scene),
];

/// [`ring_scene`] with 8 arms (`models/ring8_arm.xml`).
///
/// # Errors
/// As [`ring_scene`].
pub fn ring8_scene() -> Result<String, SceneError> {
    ring_scene(8)
}

/// One link of an arm: a body with one joint at its origin.
#[derive(Debug, Clone)]
struct Link {
    /// Pose of the link body in its parent's frame.
    pos: [f64; 3],
    quat: UnitQuaternion<f64>,
    /// Joint axis (hinge), link frame.
    axis: [f64; 3],
    mass: f64,
    /// Centre of mass (link frame) and principal inertia (kg m^2, axes of the link frame).
    com: [f64; 3],
    inertia: [f64; 3],
    armature: f64,
    damping: f64,
}

/// A serial arm: links, the grasp site on the last link, and an IK start configuration.
#[derive(Debug, Clone)]
struct ArmModel {
    links: Vec<Link>,
    /// Pose `S` of the site `a{k}_ee` in the last link's frame.
    site: Isometry3<f64>,
    guess: Vec<f64>,
}

fn rot_x(a: f64) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), a)
}

/// Solid cylinder of mass m, radius r, length l along `axis` (0 = x, 2 = z): principal inertia.
fn cylinder(m: f64, r: f64, l: f64, axis: usize) -> [f64; 3] {
    let t = m * (3.0 * r * r + l * l) / 12.0;
    let mut out = [t; 3];
    out[axis] = m * r * r / 2.0;
    out
}

/// A UR5e-class 6R arm from its public DH parameters (d1 = 0.1625, a2 = -0.425, a3 = -0.3922,
/// d4 = 0.1333, d5 = 0.0997, d6 = 0.0996 m; alpha = pi/2, 0, 0, pi/2, -pi/2, 0), link masses
/// (3.761, 8.058, 2.846, 1.37, 1.3, 0.365 kg) and centres of mass (in the DH frames), and
/// inertias of solid cylinders of the link's size. Body `l_i` is DH frame `i-1` turned by
/// `theta_i` about z; link `i+1` sits at `Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i)`.
/// The grasp site is the flange frame pushed 0.05 m along its z (a short rigid tool).
fn ur5e_class() -> ArmModel {
    use std::f64::consts::FRAC_PI_2 as H;
    let d = [0.1625, 0.0, 0.0, 0.1333, 0.0997, 0.0996];
    let a = [0.0, -0.425, -0.3922, 0.0, 0.0, 0.0];
    let alpha = [H, 0.0, 0.0, H, -H, 0.0];
    let mass = [3.761, 8.058, 2.846, 1.37, 1.3, 0.365];
    let com_dh = [[0.0, -0.02561, 0.00193], [0.2125, 0.0, 0.11336], [0.15, 0.0, 0.0265], [0.0, -0.0018, 0.01634], [0.0, 0.0018, 0.01634], [0.0, 0.0, -0.001159]];
    let inertia = [cylinder(mass[0], 0.06, 0.15, 2), cylinder(mass[1], 0.06, 0.425, 0), cylinder(mass[2], 0.045, 0.3922, 0),
        cylinder(mass[3], 0.045, 0.12, 2), cylinder(mass[4], 0.045, 0.12, 2), cylinder(mass[5], 0.0375, 0.03, 2)];
    let links = (0..6).map(|i| {
        let (pos, quat) = if i == 0 { ([0.0; 3], UnitQuaternion::identity()) } else { ([a[i - 1], 0.0, d[i - 1]], rot_x(alpha[i - 1])) };
        // DH frame i in the link frame: Trans_z(d_i) Trans_x(a_i) Rot_x(alpha_i).
        let c = Vector3::new(a[i], 0.0, d[i]) + rot_x(alpha[i]) * Vector3::from(com_dh[i]);
        let big = i < 3;
        Link { pos, quat, axis: [0.0, 0.0, 1.0], mass: mass[i], com: [c.x, c.y, c.z], inertia: inertia[i],
            armature: if big { 0.1 } else { 0.05 }, damping: if big { 1.0 } else { 0.5 } }
    }).collect();
    let site = Isometry3::from_parts(Translation3::new(0.0, 0.0, d[5] + 0.05), UnitQuaternion::identity());
    ArmModel { links, site, guess: vec![0.0, -1.2, 1.8, -2.2, -1.5, 0.0] }
}

/// A planar 3R arm in the x-z plane (hinges along y, links along their z): lengths 0.4, 0.35,
/// 0.12 m, masses 2.0, 1.5, 0.5 kg (slender rods), armature 0.05 kg m^2, damping 0.5 N m s/rad.
fn planar_3r(guess: [f64; 3]) -> ArmModel {
    let len = [0.4, 0.35, 0.12];
    let mass = [2.0, 1.5, 0.5];
    let links = (0..3).map(|i| Link {
        pos: if i == 0 { [0.0; 3] } else { [0.0, 0.0, len[i - 1]] },
        quat: UnitQuaternion::identity(),
        axis: [0.0, 1.0, 0.0],
        mass: mass[i],
        com: [0.0, 0.0, len[i] / 2.0],
        inertia: cylinder(mass[i], 0.03, len[i], 2),
        armature: 0.05,
        damping: 0.5,
    }).collect();
    ArmModel { links, site: Isometry3::translation(0.0, 0.0, len[2]), guess: guess.to_vec() }
}

/// Shape of the held object: a box or a flat cylinder (uniform density).
#[derive(Debug, Clone)]
enum Shape {
    /// Half sizes (m).
    Box([f64; 3]),
    /// Radius and half height (m).
    Disk(f64, f64),
}

#[derive(Debug, Clone)]
struct Placement {
    /// Base pose in the world.
    base: Isometry3<f64>,
    /// Grasp frame `G_k` in the object frame.
    grasp: Isometry3<f64>,
    arm: ArmModel,
}

#[derive(Debug, Clone)]
struct SceneSpec {
    name: String,
    shape: Shape,
    mass: f64,
    object_pos: [f64; 3],
    planar: bool,
    arms: Vec<Placement>,
}

/// A number for MJCF: shortest round-trip text; |x| < 1e-15 (rounding noise) written as 0.
fn fmt_num(x: f64) -> String {
    if x.abs() < 1e-15 { "0".into() } else if (1e-4..1e7).contains(&x.abs()) { format!("{x}") } else { format!("{x:e}") }
}

fn fmt_v(v: &[f64]) -> String {
    v.iter().map(|&x| fmt_num(x)).collect::<Vec<_>>().join(" ")
}

fn fmt_q(q: &UnitQuaternion<f64>) -> String {
    fmt_v(&bridge::quat_to_mj(q))
}

fn fmt_iso(t: &Isometry3<f64>) -> String {
    format!("pos=\"{}\" quat=\"{}\"", fmt_v(t.translation.vector.as_slice()), fmt_q(&t.rotation))
}

impl Shape {
    /// Principal inertia of a uniform solid of mass m (kg m^2).
    fn inertia(&self, m: f64) -> [f64; 3] {
        match *self {
            Shape::Box([x, y, z]) => [m * (y * y + z * z) / 3.0, m * (x * x + z * z) / 3.0, m * (x * x + y * y) / 3.0],
            Shape::Disk(r, h) => cylinder(m, r, 2.0 * h, 2),
        }
    }
}

/// The MJCF text of `spec`, with keyframe qpos `key` (nq numbers) when given; `flip[k]` negates
/// weld k's relpose quaternion (the same rotation) so that MuJoCo's error quaternion
/// `q_obj^-1 q_link relquat` is `+1`, not `-1`, at the keyframe.
fn write_mjcf(spec: &SceneSpec, key: Option<&[f64]>, flip: &[bool]) -> String {
    let mut s = String::new();
    let w = &mut s;
    let _ = writeln!(w, "<!-- Generated by coload (src/sim/scene_gen.rs); regenerate, do not edit. -->");
    let _ = writeln!(w, "<mujoco model=\"{}\">", spec.name);
    let _ = writeln!(w, "  <compiler angle=\"radian\" autolimits=\"true\"/>");
    let _ = writeln!(w, "  <option timestep=\"0.001\" integrator=\"implicitfast\" gravity=\"0 0 -9.81\"/>");
    let _ = writeln!(w, "  <default>\n    <geom contype=\"0\" conaffinity=\"0\" rgba=\"0.6 0.6 0.7 1\"/>\n    <site size=\"0.01\" rgba=\"1 0.2 0.2 1\"/>\n  </default>");
    let _ = writeln!(w, "  <worldbody>\n    <light pos=\"0 0 4\" dir=\"0 0 -1\" directional=\"true\"/>");
    let _ = writeln!(w, "    <geom name=\"floor\" type=\"plane\" size=\"0 0 0.05\" rgba=\"0.85 0.85 0.85 1\"/>");
    for (k, p) in spec.arms.iter().enumerate() {
        let _ = writeln!(w, "    <body name=\"a{k}_base\" {}>", fmt_iso(&p.base));
        let _ = writeln!(w, "      <geom type=\"cylinder\" size=\"0.07 0.02\" pos=\"0 0 0.02\" rgba=\"0.3 0.3 0.3 1\"/>");
        let n = p.arm.links.len();
        for (i, l) in p.arm.links.iter().enumerate() {
            let ind = "  ".repeat(i + 3);
            let _ = writeln!(w, "{ind}<body name=\"a{k}_l{}\" pos=\"{}\" quat=\"{}\">", i + 1, fmt_v(&l.pos), fmt_q(&l.quat));
            let _ = writeln!(w, "{ind}  <inertial pos=\"{}\" mass=\"{}\" diaginertia=\"{}\"/>", fmt_v(&l.com), fmt_num(l.mass), fmt_v(&l.inertia));
            let _ = writeln!(w, "{ind}  <joint name=\"a{k}_j{}\" type=\"hinge\" axis=\"{}\" armature=\"{}\" damping=\"{}\"/>", i + 1, fmt_v(&l.axis), fmt_num(l.armature), fmt_num(l.damping));
            // Visual capsule from this joint to the next one (or to the grasp site).
            let next = if i + 1 < n { p.arm.links[i + 1].pos } else { let t = p.arm.site.translation.vector; [t.x, t.y, t.z] };
            let _ = writeln!(w, "{ind}  <geom type=\"capsule\" fromto=\"0 0 0 {}\" size=\"0.035\"/>", fmt_v(&next));
            if i + 1 == n {
                let _ = writeln!(w, "{ind}  <site name=\"a{k}_ee\" {}/>", fmt_iso(&p.arm.site));
            }
        }
        for i in (0..n).rev() {
            let _ = writeln!(w, "{}</body>", "  ".repeat(i + 3));
        }
        let _ = writeln!(w, "    </body>");
    }
    let _ = writeln!(w, "    <body name=\"object\" pos=\"{}\">", fmt_v(&spec.object_pos));
    if spec.planar {
        for (name, ty, axis) in [("object_x", "slide", "1 0 0"), ("object_z", "slide", "0 0 1"), ("object_ry", "hinge", "0 1 0")] {
            let _ = writeln!(w, "      <joint name=\"{name}\" type=\"{ty}\" axis=\"{axis}\" armature=\"0\" damping=\"0\"/>");
        }
    } else {
        let _ = writeln!(w, "      <freejoint name=\"object_free\"/>");
    }
    let _ = writeln!(w, "      <inertial pos=\"0 0 0\" mass=\"{}\" diaginertia=\"{}\"/>", fmt_num(spec.mass), fmt_v(&spec.shape.inertia(spec.mass)));
    let geom = match spec.shape {
        Shape::Box(h) => format!("type=\"box\" size=\"{}\"", fmt_v(&h)),
        Shape::Disk(r, h) => format!("type=\"cylinder\" size=\"{} {}\"", fmt_num(r), fmt_num(h)),
    };
    let _ = writeln!(w, "      <geom {geom} rgba=\"0.9 0.6 0.2 1\"/>");
    for (k, p) in spec.arms.iter().enumerate() {
        let _ = writeln!(w, "      <site name=\"object_grasp_a{k}\" {}/>", fmt_iso(&p.grasp));
    }
    let _ = writeln!(w, "    </body>\n  </worldbody>\n  <equality>");
    for (k, p) in spec.arms.iter().enumerate() {
        let rel = p.arm.site * p.grasp.inverse();
        let mut quat = bridge::quat_to_mj(&rel.rotation);
        if flip.get(k) == Some(&true) {
            quat = quat.map(|x| -x);
        }
        let _ = writeln!(w, "    <weld name=\"a{k}_weld\" body1=\"a{k}_l{}\" body2=\"object\" relpose=\"{} {}\" solref=\"0.002 1\" solimp=\"0.99 0.999 0.001 0.5 2\"/>",
            p.arm.links.len(), fmt_v(rel.translation.vector.as_slice()), fmt_v(&quat));
    }
    let _ = writeln!(w, "  </equality>\n  <actuator>");
    for (k, p) in spec.arms.iter().enumerate() {
        for j in 1..=p.arm.links.len() {
            let _ = writeln!(w, "    <motor name=\"a{k}_m{j}\" joint=\"a{k}_j{j}\" gear=\"1\"/>");
        }
    }
    let _ = writeln!(w, "  </actuator>");
    if let Some(q) = key {
        let _ = writeln!(w, "  <keyframe>\n    <key name=\"grasp\" qpos=\"{}\"/>\n  </keyframe>", fmt_v(q));
    }
    let _ = writeln!(w, "</mujoco>");
    s
}

/// Damped least squares on arm `k`'s joints (in `data`) until its site `a{k}_ee` meets the grasp
/// frame `T_obj G_k` to 1e-13 (m and rad). Returns the final `(position, orientation)` errors.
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
    let mut errs = (f64::INFINITY, f64::INFINITY);
    for _ in 0..500 {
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
        if errs.0 < 1e-13 && errs.1 < 1e-13 {
            break;
        }
        let (jp, jr) = data.jac_site(true, true, site);
        let jac = bridge::task_jacobian(&jp, &jr, nv, &dadr, task);
        let lambda2 = if e.norm() > 1e-3 { 1e-4 } else { 1e-14 };
        let a = &jac * jac.transpose() + DMatrix::identity(jac.nrows(), jac.nrows()) * lambda2;
        let Some(y) = a.lu().solve(&e) else { break };
        let mut dq: DVector<f64> = jac.transpose() * y;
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

/// Build `spec`: compile without a keyframe, solve each arm's IK from its guess, write the
/// keyframe, and check the result loads as a [`Scene`] with every weld residual below 1e-10.
fn build(spec: &SceneSpec) -> Result<String, SceneError> {
    let file = format!("generated scene `{}`", spec.name);
    let gen_err = |reason: String| SceneError::Generated { file: file.clone(), reason };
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
    // Wrap hinge angles into (-pi, pi] for readability (the same configuration).
    let mut key = data.qpos().to_vec();
    for j in 0..model.njnt() as usize {
        if model.jnt_type()[j] == mujoco_rs::mujoco_c::mjtJoint::mjJNT_HINGE {
            let a = model.jnt_qposadr()[j] as usize;
            key[a] = key[a].sin().atan2(key[a].cos());
        }
    }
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

/// Spatial arms on a circle of radius `radius` around the object, arm `k` at angle
/// `2 pi k / n`, each base's x axis pointing away from the object (so its DH -x points at it).
/// `reach(u)` is the distance from the object centre to the grasp point along the horizontal
/// unit `u`; the grasp frame's z points into the object and its x points down.
fn ring_of_arms(n: usize, radius: f64, reach: impl Fn(Vector3<f64>) -> f64) -> Vec<Placement> {
    (0..n).map(|k| {
        let phi = 2.0 * std::f64::consts::PI * k as f64 / n as f64;
        let u = Vector3::new(phi.cos(), phi.sin(), 0.0);
        let yaw = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), phi);
        let base = Isometry3::from_parts(Translation3::new(radius * u.x, radius * u.y, 0.0), yaw);
        let z = -u;
        let x = Vector3::new(0.0, 0.0, -1.0);
        let rot = nalgebra::Rotation3::from_basis_unchecked(&[x, z.cross(&x), z]);
        let grasp = Isometry3::from_parts(Translation3::from(reach(u) * u), UnitQuaternion::from_rotation_matrix(&rot));
        Placement { base, grasp, arm: ur5e_class() }
    }).collect()
}

/// Three planar 3R arms in the x-z plane holding a 2 kg plate (0.5 x 0.1 x 0.04 m) at (0, 0, 0.6):
/// `a0` from the left edge, `a1` from the right edge, `a2` from below.
pub fn planar_scene() -> Result<String, SceneError> {
    use std::f64::consts::FRAC_PI_2 as H;
    let grasp = |x: f64, z: f64, phi: f64| Isometry3::from_parts(Translation3::new(x, 0.0, z), UnitQuaternion::from_axis_angle(&Vector3::y_axis(), phi));
    let arms = vec![
        Placement { base: Isometry3::translation(-0.6, 0.0, 0.0), grasp: grasp(-0.25, 0.0, H), arm: planar_3r([0.3, 0.9, 0.4]) },
        Placement { base: Isometry3::translation(0.6, 0.0, 0.0), grasp: grasp(0.25, 0.0, -H), arm: planar_3r([-0.3, -0.9, -0.4]) },
        Placement { base: Isometry3::translation(0.0, 0.0, 0.0), grasp: grasp(0.0, -0.02, 0.0), arm: planar_3r([0.6, -1.2, 0.6]) },
    ];
    build(&SceneSpec { name: "planar_3arm".into(), shape: Shape::Box([0.25, 0.05, 0.02]), mass: 2.0, object_pos: [0.0, 0.0, 0.6], planar: true, arms })
}

/// Three UR5e-class arms, bases 120 degrees apart on a 0.75 m circle, holding a 2 kg,
/// 0.3 x 0.3 x 0.2 m box (centre at 0.5 m) at its side faces.
pub fn tri_arm_scene() -> Result<String, SceneError> {
    let half = [0.15, 0.15, 0.1];
    let reach = move |u: Vector3<f64>| (0..2).map(|i| if u[i].abs() > 1e-12 { half[i] / u[i].abs() } else { f64::INFINITY }).fold(f64::INFINITY, f64::min);
    let arms = ring_of_arms(3, 0.75, reach);
    build(&SceneSpec { name: "tri_arm".into(), shape: Shape::Box(half), mass: 2.0, object_pos: [0.0, 0.0, 0.5], planar: false, arms })
}

/// Four UR5e-class arms, bases 90 degrees apart on a 0.85 m circle, holding a 4 kg,
/// 0.5 x 0.5 x 0.03 m plate (centre at 0.5 m) at its edge midpoints.
pub fn quad_arm_scene() -> Result<String, SceneError> {
    let arms = ring_of_arms(4, 0.85, |_| 0.25);
    build(&SceneSpec { name: "quad_arm".into(), shape: Shape::Box([0.25, 0.25, 0.015]), mass: 4.0, object_pos: [0.0, 0.0, 0.5], planar: false, arms })
}

/// `n_arms` UR5e-class arms evenly on a ring around a disk 0.03 m thick at 0.5 m height, for
/// scaling studies. Every arm sees the same local geometry (its base 0.6 m from the disk's
/// rim), the ring radius grows so neighbouring bases stay at least 0.45 m apart
/// (`R = max(0.75, 0.45 N / (2 pi))`, disk radius `R - 0.6`), and the mass is 1 kg per arm.
///
/// # Errors
/// [`SceneError::BadRequest`] when `n_arms` is outside 3..=64.
pub fn ring_scene(n_arms: usize) -> Result<String, SceneError> {
    if !RING_ARMS.contains(&n_arms) {
        return Err(SceneError::BadRequest { reason: format!("ring scenes have {} to {} arms, not {n_arms}", RING_ARMS.start(), RING_ARMS.end()) });
    }
    let radius = (0.45 * n_arms as f64 / (2.0 * std::f64::consts::PI)).max(0.75);
    let r = radius - 0.6;
    let arms = ring_of_arms(n_arms, radius, |_| r);
    build(&SceneSpec { name: format!("ring_{n_arms}"), shape: Shape::Disk(r, 0.015), mass: n_arms as f64, object_pos: [0.0, 0.0, 0.5], planar: false, arms })
}

/// The scene called `name`, for the CLI (`coload scene NAME [--arms N]`): `planar` (3 arms),
/// `tri` (3), `quad` (4), or `ring` (N from `n_arms`, required). The file-name forms
/// `planar_3arm`, `tri_arm`, `quad_arm` are accepted too.
///
/// # Errors
/// [`SceneError::BadRequest`] for an unknown name, a ring without `n_arms`, or an arm count the
/// named scene does not have; generation errors as for the scene itself.
pub fn scene_by_name(name: &str, n_arms: Option<usize>) -> Result<String, SceneError> {
    let fixed = |n: usize, f: Generator| match n_arms {
        Some(k) if k != n => Err(SceneError::BadRequest { reason: format!("scene `{name}` has {n} arms, not {k}") }),
        _ => f(),
    };
    match name {
        "planar" | "planar_3arm" => fixed(3, planar_scene),
        "tri" | "tri_arm" => fixed(3, tri_arm_scene),
        "quad" | "quad_arm" => fixed(4, quad_arm_scene),
        "ring" => ring_scene(n_arms.ok_or_else(|| SceneError::BadRequest { reason: "scene `ring` needs an arm count (--arms N)".into() })?),
        _ => Err(SceneError::BadRequest { reason: format!("unknown scene `{name}`: use planar, tri, quad or ring") }),
    }
}
