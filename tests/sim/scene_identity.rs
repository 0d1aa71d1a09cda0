//! A scene's identity and size (issue 9, part 4): `scene_sha256` is the hash of the model as
//! MuJoCo compiled it, so a change inside an included file changes it and the same content at
//! another path does not; a scene of more bodies than coload accepts is refused before
//! MuJoCo's compiler (which takes minutes on 100k bodies) sees it.
#![cfg(feature = "sim")]

use std::path::{Path, PathBuf};

use coload::sim::scene::MAX_BODIES;
use coload::sim::scene::{Scene, SceneError};

use crate::common::{out_dir, root};

/// `models/tri_arm.xml` split in two: its `<worldbody>` in `body.xml`, included by `main.xml`.
fn split_scene(dir: &Path) -> (PathBuf, PathBuf) {
    let xml = std::fs::read_to_string(root().join("models/tri_arm.xml")).unwrap();
    let (a, rest) = xml.split_once("<worldbody>").unwrap();
    let (body, b) = rest.split_once("</worldbody>").unwrap();
    let main = dir.join("main.xml");
    let inc = dir.join("body.xml");
    std::fs::write(&main, format!("{a}<worldbody><include file=\"body.xml\"/></worldbody>{b}")).unwrap();
    std::fs::write(&inc, format!("<mujoco>{body}</mujoco>")).unwrap();
    (main, inc)
}

#[test]
fn the_hash_follows_what_mujoco_compiled_not_the_top_file() {
    let dir = out_dir("scene_hash");
    let whole = Scene::load(root().join("models/tri_arm.xml")).unwrap();
    let (main, inc) = split_scene(&dir);
    let split = Scene::load(&main).unwrap();
    assert_eq!(split.sha256(), whole.sha256(), "the same model from two files hashes the same");
    assert_eq!(Scene::load(&main).unwrap().sha256(), split.sha256(), "loading twice gives the same hash");
    // A change inside the included file only (one geom's size): the top file is unchanged.
    let top_before = std::fs::read(&main).unwrap();
    let text = std::fs::read_to_string(&inc).unwrap();
    let i = text.find("size=\"").unwrap() + 6;
    let changed = format!("{}9{}", &text[..i], &text[i..]);
    std::fs::write(&inc, changed).unwrap();
    let after = Scene::load(&main).unwrap();
    assert_eq!(std::fs::read(&main).unwrap(), top_before);
    assert_ne!(after.sha256(), split.sha256(), "a change inside an included file changes the hash");
    assert_eq!(after.sha256().len(), 64);
}

#[test]
fn a_scene_of_too_many_bodies_is_refused_before_mujoco_compiles_it() {
    let dir = out_dir("scene_big");
    let n = 100_000;
    let mut xml = String::from("<mujoco><worldbody>");
    for i in 0..n {
        xml.push_str(&format!("<body name=\"b{i}\"><geom size=\"0.01\"/></body>"));
    }
    xml.push_str("</worldbody></mujoco>");
    let path = dir.join("big.xml");
    std::fs::write(&path, &xml).unwrap();
    let e = Scene::load(&path).unwrap_err();
    assert!(matches!(e, SceneError::Invalid { .. }), "{e}");
    let msg = e.to_string();
    assert!(msg.contains("100000 bodies") && msg.contains(&MAX_BODIES.to_string()) && msg.contains("big.xml"), "{msg}");
    // Through an include and a replicate, too.
    std::fs::write(dir.join("top.xml"), "<mujoco><worldbody><include file=\"rep.xml\"/></worldbody></mujoco>").unwrap();
    std::fs::write(dir.join("rep.xml"), "<mujoco><replicate count=\"200\" offset=\"0.1 0 0\"><body><geom size=\"0.01\"/><replicate count=\"100\" offset=\"0 0.1 0\"><body><geom size=\"0.01\"/></body></replicate></body></replicate></mujoco>").unwrap();
    let msg = Scene::load(dir.join("top.xml")).unwrap_err().to_string();
    assert!(msg.contains("20200 bodies"), "{msg}");
    let e = Scene::from_xml(&xml, "generated", 1e6).unwrap_err().to_string();
    assert!(e.contains("100000 bodies"), "{e}");
}
