//! Bad scenes are errors naming the file and the body / joint / element, never a panic or a
//! MuJoCo abort: a missing file, a directory, malformed MJCF, no naming convention, missing or
//! miswired elements, a singular keyframe.
#![cfg(feature = "sim")]

use std::path::PathBuf;

use coload::sim::scene::{Scene, SceneError};

fn shipped(file: &str) -> String {
    std::fs::read_to_string(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models").join(file)).unwrap()
}

/// Write `xml` to a temporary file named `name` and load it.
fn load_text(name: &str, xml: &str) -> (String, SceneError) {
    // One folder per call: tests run in parallel, and a folder shared between them could be
    // removed by one test between another's create_dir_all and write.
    let dir = std::env::temp_dir().join(format!("coload_scene_errors_{}_{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, xml).unwrap();
    let err = Scene::load(&path).expect_err("must fail");
    std::fs::remove_file(&path).ok();
    std::fs::remove_dir(&dir).ok();
    (path.display().to_string(), err)
}

fn assert_mentions(err: &SceneError, words: &[&str]) {
    let msg = err.to_string();
    println!("{msg}");
    for w in words {
        assert!(msg.contains(w), "message {msg:?} lacks {w:?}");
    }
}

#[test]
fn missing_file_and_directory() {
    let e = Scene::load("/nonexistent/dir/scene.xml").unwrap_err();
    assert!(matches!(e, SceneError::NotFound { .. }));
    assert_mentions(&e, &["/nonexistent/dir/scene.xml", "does not exist"]);
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models");
    let e = Scene::load(&dir).unwrap_err();
    assert!(matches!(e, SceneError::Unreadable { .. }));
    assert_mentions(&e, &["models", "not a regular file"]);
}

#[test]
fn malformed_mjcf_is_a_parse_error_with_the_file_name() {
    let (file, e) = load_text("broken.xml", "<mujoco><worldbody><body><geom type='nonsense'/></body></worldbody></mujoco>");
    assert!(matches!(e, SceneError::Parse { .. }));
    assert_mentions(&e, &[&file, "nonsense"]);
    let (file, e) = load_text("truncated.xml", "<mujoco><worldbody><body name='x'>");
    assert!(matches!(e, SceneError::Parse { .. }));
    assert_mentions(&e, &[&file]);
}

#[test]
fn an_xml_syntax_error_names_the_element_and_line_in_full() {
    // tinyxml2's messages run past the 100 bytes mujoco-rs reads (they ended in
    // `XMLElement nam`); the scene loader asks MuJoCo again with room for all of it.
    let (file, e) = load_text("cut.xml", "<mujoco>\n  <worldbody>\n    <body name=\"a\">\n      <geom type=\"sphere\" size=\"0.1\" nam");
    assert!(matches!(e, SceneError::Parse { .. }));
    assert_mentions(&e, &[&file, "XML_ERROR_PARSING_ATTRIBUTE", "Line number=4", "XMLElement name=geom"]);
    let (_, e) = load_text("mismatch.xml", "<mujoco>\n<worldbody>\n<body name=\"a\"><geom type=\"sphere\" size=\"0.1\"/></bod>\n</worldbody>\n</mujoco>\n");
    assert_mentions(&e, &["XML_ERROR_MISMATCHED_ELEMENT", "Line number=3", "XMLElement name=body"]);
}

#[test]
fn a_scene_without_the_naming_convention_lists_its_bodies() {
    let xml = "<mujoco><worldbody><body name='box' pos='0 0 1'><freejoint/><geom type='box' size='.1 .1 .1'/></body></worldbody></mujoco>";
    let (file, e) = load_text("plain.xml", xml);
    assert!(matches!(e, SceneError::NoArms { .. }));
    assert_mentions(&e, &[&file, "a0_base", "box"]);
}

#[test]
fn missing_elements_are_named_with_the_available_names() {
    let tri = shipped("tri_arm.xml");
    // Joint a1_j3 renamed (and its actuator follows): the joint is missing.
    let (file, e) = load_text("no_joint.xml", &tri.replace("\"a1_j3\"", "\"a1_jx\""));
    assert_mentions(&e, &[&file, "arm joint `a1_j3`", "a1_jx", "a0_j1"]);
    // Weld a2_weld renamed.
    let (file, e) = load_text("no_weld.xml", &tri.replace("\"a2_weld\"", "\"a2_grip\""));
    assert_mentions(&e, &[&file, "weld equality `a2_weld`", "a2_grip"]);
    // Actuator a0_m4 renamed.
    let (file, e) = load_text("no_motor.xml", &tri.replace("\"a0_m4\"", "\"a0_motor4\""));
    assert_mentions(&e, &[&file, "actuator `a0_m4`", "a0_motor4"]);
    // Site a0_ee renamed.
    let (file, e) = load_text("no_site.xml", &tri.replace("\"a0_ee\"", "\"a0_tcp\""));
    assert_mentions(&e, &[&file, "end-effector site `a0_ee`", "a0_tcp"]);
    // Keyframe renamed.
    let (file, e) = load_text("no_key.xml", &tri.replace("name=\"grasp\"", "name=\"home\""));
    assert_mentions(&e, &[&file, "keyframe `grasp`", "home"]);
    // Object renamed (welds follow).
    let (file, e) = load_text("no_object.xml", &tri.replace("\"object\"", "\"payload\""));
    assert_mentions(&e, &[&file, "object body `object`", "payload"]);
    // A gap in the arm numbering: a1 renamed to a7.
    let (file, e) = load_text("gap.xml", &tri.replace("\"a1_", "\"a7_"));
    assert_mentions(&e, &[&file, "a1_base"]);
}

#[test]
fn miswired_elements_are_invalid_with_a_reason() {
    let tri = shipped("tri_arm.xml");
    let (file, e) = load_text("weld_body.xml", &tri.replace("body1=\"a1_l6\"", "body1=\"a1_l5\""));
    assert!(matches!(e, SceneError::Invalid { .. }));
    assert_mentions(&e, &[&file, "a1_weld", "a1_l6", "object"]);
    let (file, e) = load_text("motor_joint.xml", &tri.replace("joint=\"a2_j2\"", "joint=\"a2_j3\""));
    assert_mentions(&e, &[&file, "a2_m2", "a2_j2"]);
    let planar = shipped("planar_3arm.xml");
    let (file, e) = load_text("planar_axis.xml", &planar.replace("name=\"object_z\" type=\"slide\" axis=\"0 0 1\"", "name=\"object_z\" type=\"slide\" axis=\"0 1 0\""));
    assert_mentions(&e, &[&file, "object", "object_z"]);
    // An arm with fewer joints than the task dimension.
    let few = planar.replace("<body name=\"a2_l3\"", "<body name=\"a2_tool\"").replace("\"a2_j3\"", "\"a2_wrist\"");
    let few = few.replace("<motor name=\"a2_m3\" joint=\"a2_wrist\" gear=\"1\"/>", "").replace("body1=\"a2_l3\"", "body1=\"a2_l2\"");
    let (file, e) = load_text("few_joints.xml", &few);
    assert!(matches!(e, SceneError::Underactuated { .. }), "{e}");
    assert_mentions(&e, &[&file, "a2", "2 joints"]);
}

#[test]
fn a_singular_keyframe_names_the_arm() {
    let planar = shipped("planar_3arm.xml");
    // Arm a0 straight up (all joints 0): its three joint axes and O are coplanar with the arm
    // line, so the planar Jacobian [x, z, ry] at O loses rank.
    let start = planar.find("qpos=\"").unwrap() + 6;
    let end = start + planar[start..].find('"').unwrap();
    let mut q: Vec<String> = planar[start..end].split(' ').map(str::to_owned).collect();
    // The object's three coordinates come first (the object is the first body), then a0's.
    for v in q.iter_mut().skip(3).take(3) {
        *v = "0".into();
    }
    let stretched = format!("{}{}{}", &planar[..start], q.join(" "), &planar[end..]);
    let (file, e) = load_text("singular.xml", &stretched);
    assert!(matches!(e, SceneError::SingularKeyframe { .. }), "{e}");
    assert_mentions(&e, &[&file, "`a0`", "grasp"]);
    // Editing the keyframe also broke a0's weld, the likelier cause in a hand-edited scene.
    assert_mentions(&e, &["also breaks the weld of arm `a0`", "order of the joints"]);
    // A looser limit does not rescue an exactly singular arm, and a tight one refuses the
    // regular shipped scene.
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("models/tri_arm.xml");
    let e = Scene::load_with(&path, 2.0).unwrap_err();
    assert!(matches!(e, SceneError::SingularKeyframe { .. }));
    assert_mentions(&e, &["tri_arm.xml", "a0"]);
    assert!(!e.to_string().contains("also breaks"), "the shipped keyframe holds every weld: {e}");
}

#[test]
fn non_finite_keyframe_is_an_error_not_a_hang() {
    // A NaN in the grasp keyframe once sent the keyframe's condition check (an SVD of NaNs)
    // into an endless loop.
    for bad in ["nan", "inf"] {
        let xml = shipped("tri_arm.xml").replacen("<key name=\"grasp\" qpos=\"0 0 0.5", &format!("<key name=\"grasp\" qpos=\"{bad} 0 0.5"), 1);
        assert!(xml.contains(&format!("qpos=\"{bad} ")), "the keyframe was not edited");
        let (file, e) = load_text(&format!("keyframe_{bad}.xml"), &xml);
        assert_mentions(&e, &[&file, "keyframe `grasp`", "qpos[0]", "finite"]);
    }
}

#[test]
fn a_keyframe_that_breaks_a_weld_is_an_error_naming_the_arm() {
    // The box 10 cm above where the arms hold it: every weld is off by 0.1 m.
    let xml = shipped("tri_arm.xml").replacen("qpos=\"0 0 0.5 1 0 0 0 ", "qpos=\"0 0 0.6 1 0 0 0 ", 1);
    assert!(xml.contains("qpos=\"0 0 0.6 1 0 0 0 "), "the keyframe was not edited");
    let (file, e) = load_text("weld_off.xml", &xml);
    assert_mentions(&e, &[&file, "keyframe `grasp`", "arm `a0`", "1.000e-1 m", "satisfy every weld"]);
}
