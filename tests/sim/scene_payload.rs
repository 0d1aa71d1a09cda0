//! The payload of generated scenes (`scene_gen::Payload`, `coload scene --payload-mass
//! --payload-size`): the mass and the box's inertia against MuJoCo's own inertia of the same
//! box geom, grasp points on its faces, the welds held, and bad values refused naming the flag.
#![cfg(feature = "sim")]

use coload::sim::scene::{Scene, SceneError};
use coload::sim::scene_gen::{Payload, scene_by_name};
use mujoco_rs::prelude::*;

use super::common::{coload, out_dir};

/// MuJoCo's body mass and principal inertia of a free box geom of full size `size` and mass
/// `mass` (`inertiafromgeom`: MuJoCo computes them from the geom, not from our formula).
fn mujoco_box(mass: f64, size: [f64; 3]) -> (f64, [f64; 3]) {
    let xml = format!(
        "<mujoco><worldbody><body name=\"b\"><freejoint/><geom type=\"box\" size=\"{} {} {}\" mass=\"{mass}\"/></body></worldbody></mujoco>",
        size[0] / 2.0,
        size[1] / 2.0,
        size[2] / 2.0
    );
    let m = MjModel::from_xml_string(&xml).unwrap();
    (m.body_mass()[1], m.body_inertia()[1])
}

#[test]
fn every_generator_takes_the_payload_mass_and_box_with_mujocos_inertia() {
    let size = [0.3, 0.2, 0.1];
    let (mass, inertia) = mujoco_box(5.0, size);
    for (name, arms) in [("planar", None), ("tri", None), ("quad", None), ("ring", Some(5))] {
        let payload = Payload { mass: Some(5.0), size: Some(size) };
        let xml = scene_by_name(name, arms, &payload, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
        let scene = Scene::from_xml(&xml, name, 1e6).unwrap();
        let model = scene.model();
        let ob = scene.layout().object.body;
        assert_eq!(model.body_mass()[ob], mass, "{name}");
        for (i, &want) in inertia.iter().enumerate() {
            let got = model.body_inertia()[ob][i];
            assert!((got - want).abs() <= 1e-12 * want, "{name}: inertia[{i}] {got} against MuJoCo's {want}");
        }
        // Every grasp site on the box's surface (a face: one coordinate at its half size).
        let sites: Vec<usize> = (0..model.nsite() as usize)
            .filter(|&s| model.id_to_name(MjtObjBase::mjOBJ_SITE, s).is_some_and(|n| n.starts_with("object_grasp_")))
            .collect();
        assert_eq!(sites.len(), scene.n_arms());
        for s in sites {
            let p = model.site_pos()[s];
            let on_face = (0..3).map(|i| p[i].abs() / (size[i] / 2.0)).fold(0.0, f64::max);
            assert!((on_face - 1.0).abs() < 1e-12, "{name}: grasp site at {p:?} is not on the box's surface");
        }
        // The welds hold at the keyframe (residual as MuJoCo measures it).
        let data = scene.grasp_data().unwrap();
        for (p, r) in scene.weld_residuals(&data) {
            assert!(p < 1e-10 && r < 1e-10, "{name}: weld residual {p:e} m, {r:e}");
        }
    }
    // The mass alone keeps the scene's shape.
    let xml = scene_by_name("ring", Some(4), &Payload { mass: Some(12.5), size: None }, &[]).unwrap();
    let scene = Scene::from_xml(&xml, "ring4", 1e6).unwrap();
    assert_eq!(scene.layout().object.mass, 12.5);
    assert!(xml.contains("type=\"cylinder\""), "the ring keeps its disk");
}

fn refused(name: &str, arms: Option<usize>, payload: Payload) -> String {
    match scene_by_name(name, arms, &payload, &[]) {
        Err(e @ SceneError::BadRequest { .. }) => e.to_string(),
        other => panic!("{payload:?} accepted or failed otherwise: {other:?}"),
    }
}

#[test]
fn bad_payloads_are_refused_naming_the_flag() {
    for m in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        let msg = refused("tri", None, Payload { mass: Some(m), size: None });
        assert!(msg.contains("--payload-mass") && msg.contains("positive, finite"), "{msg}");
    }
    for s in [[0.0, 0.2, 0.1], [0.3, -0.2, 0.1], [0.3, 0.2, f64::NAN], [f64::INFINITY, 0.2, 0.1]] {
        let msg = refused("ring", Some(4), Payload { mass: None, size: Some(s) });
        assert!(msg.contains("--payload-size") && msg.contains("positive, finite"), "{msg}");
    }
    // Too small a box for 64 arms: the bases would overlap.
    let msg = refused("ring", Some(64), Payload { mass: None, size: Some([0.3, 0.2, 0.1]) });
    assert!(msg.contains("--payload-size") && msg.contains("at least 0.45 m"), "{msg}");
}

#[test]
fn payloads_outside_what_the_distributor_and_mujoco_take_are_refused_naming_the_flag() {
    // Weight past the distributor's 1e15 N per wrench entry (the run would stop at its first
    // step, naming `object_wrench[2]`, not the flag).
    let msg = refused("tri", None, Payload { mass: Some(1e300), size: None });
    assert!(msg.contains("--payload-mass 1e300 kg") && msg.contains("at most 1.019e14 kg"), "{msg}");
    // The largest mass allowed is generated.
    assert!(scene_by_name("tri", None, &Payload { mass: Some(1e14), size: None }, &[]).is_ok());
    // Mass or inertia under MuJoCo's floor (MuJoCo's own error named neither flag).
    let msg = refused("tri", None, Payload { mass: Some(1e-300), size: None });
    assert!(msg.contains("--payload-mass / --payload-size") && msg.contains("1e-300 kg") && msg.contains("mjMINVAL"), "{msg}");
    let msg = refused("ring", Some(4), Payload { mass: None, size: Some([1e-300; 3]) });
    assert!(msg.contains("--payload-mass / --payload-size") && msg.contains("heavier or larger"), "{msg}");
    // A box the arms cannot reach: the flag, the arm and the way out, not a bare IK failure.
    let msg = refused("planar", None, Payload { mass: None, size: Some([1.0, 1.0, 1.0]) });
    assert!(msg.contains("--payload-size 1,1,1") && msg.contains("cannot reach") && msg.contains("coload scene planar"), "{msg}");
}

#[test]
fn coload_scene_writes_the_payload_and_refuses_bad_flags() {
    let dir = out_dir("scene_payload_cli");
    let file = dir.join("ring4.xml");
    let out = coload().args(["scene", "ring", "--arms", "4", "--payload-mass", "5", "--payload-size", "0.3,0.2,0.1", "-o", file.to_str().unwrap()]).output().unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let scene = Scene::load(&file).unwrap();
    assert_eq!(scene.layout().object.mass, 5.0);
    for (args, words) in [
        (vec!["--payload-size", "0.3,0.2"], vec!["--payload-size", "three lengths", "not 2 numbers"]),
        (vec!["--payload-mass", "-1"], vec!["--payload-mass", "positive, finite", "-1"]),
        (vec!["--payload-mass", "nan"], vec!["--payload-mass", "NaN"]),
        (vec!["--payload-mass", "heavy"], vec!["--payload-mass", "heavy"]),
    ] {
        let out = coload().args(["scene", "tri"]).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "{args:?} accepted");
        for w in words {
            assert!(err.contains(w), "{args:?}: {err:?} lacks {w:?}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}
