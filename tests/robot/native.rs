//! The builder from MuJoCo models (`sim/native.rs`): the naming convention, lumping of
//! jointless side branches, actuator armature, disable flags, and every refusal naming the
//! body, joint or site concerned.
#![cfg(feature = "sim")]

use crate::common as robot_common;

use coload::sim::native::{ArmSpec, NativeBuildError, build_arm, build_object, build_scene, gravity, scene_arm};
use mujoco_rs::mujoco_c::mjtDisableBit;
use nalgebra::Vector3;
use robot_common::{TEAM_XML, mj};

/// A two-link arm `a0` with `extra` inserted inside the last link's body element.
fn two_link(extra_l2: &str, extra_world: &str) -> String {
    format!(
        r#"<mujoco><compiler angle="radian"/><worldbody>
        <body name="a0_base" pos="0 0 0.5">
          <body name="a0_l1"><joint name="a0_j1" axis="0 0 1"/><inertial mass="1" pos="0 0 0.1" diaginertia="0.01 0.01 0.01"/>
            <body name="a0_l2" pos="0 0 0.3"><joint name="a0_j2" axis="0 1 0"/><inertial mass="1" pos="0.1 0 0" diaginertia="0.01 0.01 0.01"/>
              <site name="a0_ee" pos="0.2 0 0"/>{extra_l2}
            </body>
          </body>
        </body>{extra_world}
        <body name="object" pos="0.5 0 0.5"><freejoint name="object_free"/><inertial mass="1" pos="0 0 0" diaginertia="0.01 0.01 0.01"/></body>
        </worldbody></mujoco>"#
    )
}

#[test]
fn scene_follows_the_naming_convention() {
    let model = mj::load(TEAM_XML);
    let scene = build_scene(&model).unwrap();
    let names: Vec<&str> = scene.arms.iter().map(|a| a.name()).collect();
    assert_eq!(names, ["a0", "a1", "a2"]);
    for arm in &scene.arms {
        let n = arm.dof();
        let want: Vec<String> = (1..=n).map(|j| format!("{}_j{j}", arm.name())).collect();
        assert_eq!(arm.joint_names(), want);
        assert_eq!(arm.links().last().unwrap().name, format!("{}_l{n}", arm.name()));
        assert_eq!(arm.mujoco_dofs().len(), n);
    }
    assert_eq!(scene.gravity, Vector3::new(0.3, -0.2, -9.81));
    assert_eq!(scene.object.name, "object");
    assert!((scene.object.mass - 2.0).abs() < 1e-15);
    // The jointless tool under a0_l6 is lumped into it.
    let l6 = scene.arms[0].links().last().unwrap();
    assert!((l6.mass - (0.365 + 0.4)).abs() < 1e-12, "{}", l6.mass);
    // a0_j2's actuator adds armature 0.05 and damping 0.2 through gear 2.
    let j2 = scene.arms[0].joint(1);
    assert!((j2.armature - (0.12 + 0.05 * 4.0)).abs() < 1e-15 && (j2.damping - (1.5 + 0.2 * 4.0)).abs() < 1e-15);
    // a0_j3 has ref = 0.3.
    assert_eq!(scene.arms[0].joint(2).qpos0, 0.3);
}

#[test]
fn explicit_names_and_refusals() {
    let model = mj::load(&two_link("", ""));
    let ok =
        build_arm(&model, &ArmSpec { name: "x", base_body: "a0_base", end_body: "a0_l2", grasp_site: None }).unwrap();
    assert_eq!(ok.dof(), 2);
    assert_eq!(ok.base().pos, Vector3::new(0.0, 0.0, 0.5));
    // A sub-chain (base a0_l1 is not fixed: it has a joint).
    let err =
        build_arm(&model, &ArmSpec { name: "x", base_body: "a0_l1", end_body: "a0_l2", grasp_site: None }).unwrap_err();
    assert!(matches!(err, NativeBuildError::BaseNotFixed { .. }) && err.to_string().contains("a0_l1"), "{err}");
    let err = build_arm(&model, &ArmSpec { name: "x", base_body: "a0_base", end_body: "object", grasp_site: None })
        .unwrap_err();
    assert!(matches!(err, NativeBuildError::NotDescendant { .. }), "{err}");
    let err =
        build_arm(&model, &ArmSpec { name: "x", base_body: "nope", end_body: "a0_l2", grasp_site: None }).unwrap_err();
    assert!(err.to_string().contains("nope"));
    // Ending the chain at a0_l1 leaves the jointed a0_l2 as a side branch.
    let err = build_arm(&model, &ArmSpec { name: "x", base_body: "a0_base", end_body: "a0_l1", grasp_site: None })
        .unwrap_err();
    assert!(matches!(err, NativeBuildError::BranchWithJoints { .. }), "{err}");
    let team = mj::load(TEAM_XML);
    let err =
        build_arm(&team, &ArmSpec { name: "a0", base_body: "a0_base", end_body: "a0_l6", grasp_site: Some("a1_ee") })
            .unwrap_err();
    assert!(matches!(err, NativeBuildError::SiteNotOnEndBody { .. }) && err.to_string().contains("a1_ee"), "{err}");
    let err =
        build_arm(&model, &ArmSpec { name: "x", base_body: "a0_base", end_body: "a0_l2", grasp_site: Some("zz") })
            .unwrap_err();
    assert!(matches!(err, NativeBuildError::UnknownSite { .. }), "{err}");
}

#[test]
fn unsupported_features_are_refused_by_name() {
    let branch = r#"<body name="finger"><joint name="finger_j" type="slide" axis="1 0 0"/><inertial mass="0.1" pos="0 0 0" diaginertia="1e-4 1e-4 1e-4"/></body>"#;
    let err = scene_arm(&mj::load(&two_link(branch, "")), 0).unwrap_err();
    assert!(matches!(err, NativeBuildError::BranchWithJoints { .. }) && err.to_string().contains("finger_j"), "{err}");

    let ball =
        two_link("", "").replace(r#"<joint name="a0_j2" axis="0 1 0"/>"#, r#"<joint name="a0_j2" type="ball"/>"#);
    let err = scene_arm(&mj::load(&ball), 0).unwrap_err();
    assert!(matches!(err, NativeBuildError::UnsupportedJoint { .. }) && err.to_string().contains("a0_j2"), "{err}");

    let spring = two_link("", "")
        .replace(r#"<joint name="a0_j2" axis="0 1 0"/>"#, r#"<joint name="a0_j2" axis="0 1 0" stiffness="3"/>"#);
    let err = scene_arm(&mj::load(&spring), 0).unwrap_err();
    assert!(matches!(err, NativeBuildError::Unsupported { .. }) && err.to_string().contains("a0_j2"), "{err}");

    let gc = two_link("", "")
        .replace(r#"<body name="a0_l2" pos="0 0 0.3">"#, r#"<body name="a0_l2" pos="0 0 0.3" gravcomp="1">"#);
    let err = scene_arm(&mj::load(&gc), 0).unwrap_err();
    assert!(err.to_string().contains("a0_l2") && err.to_string().contains("gravcomp"), "{err}");

    let ball_obj =
        two_link("", "").replace(r#"<freejoint name="object_free"/>"#, r#"<joint name="object_ball" type="ball"/>"#);
    let err = build_object(&mj::load(&ball_obj), "object").unwrap_err();
    assert!(matches!(err, NativeBuildError::ObjectJoints { .. }), "{err}");

    let err = build_scene(&mj::load(&two_link("", "").replace("a0_", "b0_"))).unwrap_err();
    assert!(matches!(err, NativeBuildError::NoArms), "{err}");
}

#[test]
fn disable_flags_zero_gravity_and_damping() {
    let mut model = mj::load(TEAM_XML);
    model.opt_mut().disableflags |= mjtDisableBit::mjDSBL_GRAVITY as i32 | mjtDisableBit::mjDSBL_DAMPER as i32;
    assert_eq!(gravity(&model), Vector3::zeros());
    let scene = build_scene(&model).unwrap();
    assert!(scene.arms.iter().all(|a| (0..a.dof()).all(|i| a.joint(i).damping == 0.0)));
    assert!(scene.arms.iter().all(|a| *a.gravity() == Vector3::zeros()));
}
