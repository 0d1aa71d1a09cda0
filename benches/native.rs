//! The native arm model (`src/robot`) against MuJoCo on the same arms, side by side in one
//! run, one core, deterministic inputs: `cargo bench --bench native`.
//!
//! Scene: the shipped `models/tri_arm.xml` (three UR5e-class 6-joint arms and a free box,
//! nv = 24) at keyframe `grasp`, plus `a0_only`, the same file cut down to arm `a0` alone
//! (nv = 6), so that MuJoCo's whole-model passes can be compared per arm. The point of the
//! Jacobian is the object reference point `O` (the object body's origin at the keyframe),
//! attached to each arm's last link. Joint velocities and accelerations are fixed vectors.
//!
//! - `native/fk_jac_rnea/{a0, 3_arms}`: `forward_kinematics` + `point_jacobian` at `O` +
//!   `inverse_dynamics` (which includes the velocity pass), for arm `a0`, or for each of the
//!   three arms in turn.
//! - `mujoco/kin_jac_rne/{a0_only, tri_arm}`: `mj_kinematics` + `mj_comPos` + `mj_comVel` +
//!   `mj_jac` at `O` (once per arm) + `mj_rne(flg_acc = 1)`; on `tri_arm` MuJoCo processes
//!   all three arms and the object in every pass.
//! - `native/mass_matrix/{a0, 3_arms}`: `forward_kinematics` + `mass_matrix` (CRBA).
//! - `mujoco/crb_fullM/{a0_only, tri_arm}`: `mj_kinematics` + `mj_comPos` + `mj_makeM` (CRB
//!   plus armature) + `mj_fullM` (dense nv x nv).
//!
//! Before timing, the setup checks that both sides compute the same Jacobian, bias-free
//! torques and mass matrix (so the comparison is of equal work). Target: native within 2x
//! of MuJoCo per arm (`native/*/a0` vs `mujoco/*/a0_only`). Replaces the former ignored
//! timing test `tests/robot_perf.rs` (speed targets live in benchmarks, not tests).
#![cfg(feature = "sim")]

use std::hint::black_box;
use std::time::Duration;

use coload::robot::{Arm, ArmState};
use coload::sim::native::scene_arm;
use coload::sim::scene::Scene;
use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use mujoco_rs::mujoco_c::{mj_comPos, mj_comVel, mj_fullM, mj_jac, mj_kinematics, mj_makeM, mj_rne};
use mujoco_rs::prelude::*;
use nalgebra::{DMatrix, Matrix6xX, Vector3};

const SCENE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/models/tri_arm.xml");
const QD: [f64; 6] = [0.5, -0.3, 0.2, 0.9, -0.4, 0.1];
const QDD: [f64; 6] = [1.0, 2.0, -1.0, 0.5, 0.3, -2.0];

/// One arm's native model and workspace, its joint inputs, and its MuJoCo indices.
struct NativeArm {
    arm: Arm,
    st: ArmState,
    q: Vec<f64>,
    jac: Matrix6xX<f64>,
    tau: Vec<f64>,
    mass: DMatrix<f64>,
}

impl NativeArm {
    fn new(arm: Arm, qpos: &[f64]) -> NativeArm {
        let q = arm.mujoco_qpos().iter().map(|&a| qpos[a]).collect();
        let (st, n) = (arm.state(), arm.dof());
        NativeArm { st, q, jac: Matrix6xX::zeros(n), tau: vec![0.0; n], mass: DMatrix::zeros(n, n), arm }
    }

    fn fk_jac_rnea(&mut self, point: &Vector3<f64>) {
        let a = &self.arm;
        a.forward_kinematics(black_box(&self.q), &mut self.st).unwrap();
        a.point_jacobian(&self.st, a.end_link(), black_box(point), &mut self.jac).unwrap();
        a.inverse_dynamics(&mut self.st, black_box(&QD), black_box(&QDD), &mut self.tau).unwrap();
    }

    fn mass_matrix(&mut self) {
        self.arm.forward_kinematics(black_box(&self.q), &mut self.st).unwrap();
        self.arm.mass_matrix(&mut self.st, &mut self.mass).unwrap();
    }
}

/// A MuJoCo model with its data at the grasp configuration, arm velocities and
/// accelerations set, and output buffers.
struct MjSide<'m> {
    model: &'m MjModel,
    data: MjData<&'m MjModel>,
    /// (end body id) of each arm whose Jacobian is taken.
    bodies: Vec<i32>,
    jp: Vec<f64>,
    jr: Vec<f64>,
    rne: Vec<f64>,
    full: Vec<f64>,
}

impl<'m> MjSide<'m> {
    fn new(model: &'m MjModel, qpos: &[f64], arms: &[Arm]) -> MjSide<'m> {
        let nv = model.nv() as usize;
        let mut data = model.make_data();
        data.qpos_mut().copy_from_slice(qpos);
        for a in arms {
            for (i, &d) in a.mujoco_dofs().iter().enumerate() {
                data.qvel_mut()[d] = QD[i];
                data.qacc_mut()[d] = QDD[i];
            }
        }
        let bodies = arms
            .iter()
            .map(|a| {
                let end = format!("{}_l{}", a.name(), a.links().len());
                model.name_to_id(MjtObjBase::mjOBJ_BODY, &end).unwrap() as i32
            })
            .collect();
        MjSide { model, data, bodies, jp: vec![0.0; 3 * nv], jr: vec![0.0; 3 * nv], rne: vec![0.0; nv], full: vec![0.0; nv * nv] }
    }

    fn kin_jac_rne(&mut self, point: &[f64; 3]) {
        // SAFETY: jp/jr hold 3 x nv, rne nv entries; body ids are valid; data belongs to model.
        unsafe {
            let (m, d) = (self.model.ffi(), self.data.ffi_mut());
            mj_kinematics(m, d);
            mj_comPos(m, d);
            mj_comVel(m, d);
            for &b in &self.bodies {
                mj_jac(m, d, self.jp.as_mut_ptr(), self.jr.as_mut_ptr(), black_box(point), b);
                black_box((&self.jp, &self.jr));
            }
            mj_rne(m, d, 1, self.rne.as_mut_ptr());
        }
    }

    fn crb_full_m(&mut self) {
        // SAFETY: full holds nv x nv entries; data belongs to model.
        unsafe {
            let (m, d) = (self.model.ffi(), self.data.ffi_mut());
            mj_kinematics(m, d);
            mj_comPos(m, d);
            mj_makeM(m, d);
            mj_fullM(m, d, self.full.as_mut_ptr());
        }
    }
}

/// `tri_arm.xml` cut down to arm `a0`: the object body (written first since the scenes put
/// it before the arms, README "Scale in N") and arms `a1`, `a2` removed, so nv = 6.
fn a0_only_xml() -> String {
    let xml = std::fs::read_to_string(SCENE).unwrap();
    let o = xml.find(r#"<body name="object""#).unwrap();
    let o_end = o + xml[o..].find("</body>").unwrap() + "</body>".len();
    let a = xml.find(r#"<body name="a1_base""#).unwrap();
    format!("{}{}</worldbody>\n</mujoco>\n", &xml[..o], &xml[o_end..a])
}

fn close(a: f64, b: f64, what: &str) {
    assert!((a - b).abs() <= 1e-9 * (1.0 + b.abs()), "{what}: native {a} vs MuJoCo {b}");
}

/// Both sides compute the same quantities at the benchmark inputs.
fn check_agreement(nat: &mut NativeArm, mj: &mut MjSide<'_>, point: &Vector3<f64>) {
    let nv = mj.model.nv() as usize;
    let p = [point.x, point.y, point.z];
    nat.fk_jac_rnea(point);
    nat.mass_matrix();
    assert_eq!(mj.bodies.len(), 1, "check one arm at a time");
    mj.kin_jac_rne(&p);
    mj.crb_full_m();
    let dofs = nat.arm.mujoco_dofs().to_vec();
    for (i, &di) in dofs.iter().enumerate() {
        for r in 0..3 {
            close(nat.jac[(r, i)], mj.jp[r * nv + di], "jacp");
            close(nat.jac[(3 + r, i)], mj.jr[r * nv + di], "jacr");
        }
        let j = nat.arm.joint(i);
        close(nat.tau[i] - j.armature * QDD[i] - j.damping * QD[i], mj.rne[di], "rne");
        for (k, &dk) in dofs.iter().enumerate() {
            close(nat.mass[(i, k)], mj.full[di * nv + dk], "M");
        }
    }
}

fn benches(c: &mut Criterion) {
    let scene = Scene::load(SCENE).unwrap();
    let tri = scene.model();
    let grasp = scene.grasp_data().unwrap();
    let qpos = grasp.qpos().to_vec();
    let obj = scene.layout().object.body;
    // SAFETY: xpos holds 3 x nbody entries and obj is a valid body id.
    let o: [f64; 3] = unsafe { *grasp.ffi().xpos.add(3 * obj).cast::<[f64; 3]>() };
    let point = Vector3::from(o);
    drop(grasp);

    let arms: Vec<Arm> = (0..scene.n_arms()).map(|k| scene_arm(tri, k).unwrap()).collect();
    let single = MjModel::from_xml_string(&a0_only_xml()).unwrap();
    assert_eq!(single.nv(), 6);
    let single_arm = scene_arm(&single, 0).unwrap();
    // The same arm up to its MuJoCo indices (the object's free joint comes first in tri_arm).
    let reindexed = single_arm.clone().with_mujoco_indices(arms[0].mujoco_dofs().to_vec(), arms[0].mujoco_qpos().to_vec()).unwrap();
    assert_eq!(reindexed, arms[0], "a0 differs between tri_arm and a0_only");
    let a0_qpos: Vec<f64> = arms[0].mujoco_qpos().iter().map(|&a| qpos[a]).collect();

    let mut nat_a0 = NativeArm::new(single_arm.clone(), &a0_qpos);
    let mut nat_all: Vec<NativeArm> = arms.iter().map(|a| NativeArm::new(a.clone(), &qpos)).collect();
    let mut mj_single = MjSide::new(&single, &a0_qpos, std::slice::from_ref(&single_arm));
    let mut mj_tri = MjSide::new(tri, &qpos, &arms);

    check_agreement(&mut nat_a0, &mut mj_single, &point);
    for k in 0..arms.len() {
        let mut one = MjSide::new(tri, &qpos, std::slice::from_ref(&arms[k]));
        // Velocities of all arms, as in `mj_tri`.
        one.data.qvel_mut().copy_from_slice(mj_tri.data.qvel());
        one.data.qacc_mut().copy_from_slice(mj_tri.data.qacc());
        check_agreement(&mut nat_all[k], &mut one, &point);
    }

    let set = |g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>| {
        g.warm_up_time(Duration::from_millis(500)).measurement_time(Duration::from_secs(2)).sample_size(50);
    };
    let p = [point.x, point.y, point.z];

    let mut g = c.benchmark_group("native");
    set(&mut g);
    g.bench_function(BenchmarkId::new("fk_jac_rnea", "a0"), |b| {
        b.iter(|| {
            nat_a0.fk_jac_rnea(&point);
            black_box((&nat_a0.jac, &nat_a0.tau));
        })
    });
    g.bench_function(BenchmarkId::new("fk_jac_rnea", "3_arms"), |b| {
        b.iter(|| {
            for a in &mut nat_all {
                a.fk_jac_rnea(&point);
                black_box((&a.jac, &a.tau));
            }
        })
    });
    g.bench_function(BenchmarkId::new("mass_matrix", "a0"), |b| {
        b.iter(|| {
            nat_a0.mass_matrix();
            black_box(&nat_a0.mass);
        })
    });
    g.bench_function(BenchmarkId::new("mass_matrix", "3_arms"), |b| {
        b.iter(|| {
            for a in &mut nat_all {
                a.mass_matrix();
                black_box(&a.mass);
            }
        })
    });
    g.finish();

    let mut g = c.benchmark_group("mujoco");
    set(&mut g);
    g.bench_function(BenchmarkId::new("kin_jac_rne", "a0_only"), |b| {
        b.iter(|| {
            mj_single.kin_jac_rne(&p);
            black_box(&mj_single.rne);
        })
    });
    g.bench_function(BenchmarkId::new("kin_jac_rne", "tri_arm"), |b| {
        b.iter(|| {
            mj_tri.kin_jac_rne(&p);
            black_box(&mj_tri.rne);
        })
    });
    g.bench_function(BenchmarkId::new("crb_fullM", "a0_only"), |b| {
        b.iter(|| {
            mj_single.crb_full_m();
            black_box(&mj_single.full);
        })
    });
    g.bench_function(BenchmarkId::new("crb_fullM", "tri_arm"), |b| {
        b.iter(|| {
            mj_tri.crb_full_m();
            black_box(&mj_tri.full);
        })
    });
    g.finish();
}

criterion_group!(native, benches);
criterion_main!(native);
