//! `coload run --set KEY=VALUE` (repeatable): any experiment key by its dotted path, a YAML
//! scalar or flow list as the value, checked exactly as the file is; every error names the
//! override (`--set arms.a9.power_cap=300: ... its arms are a0, a1, a2`), not a line of the
//! file, and nothing is written. The summary records the overrides in the order applied.

#![cfg(feature = "sim")]


use crate::common::{fixture, run, stderr};

/// Run with `args`, expect exit 2, nothing written, and one line of message; returns it.
#[track_caller]
fn refused(test: &str, name: &str, args: &[&str]) -> String {
    let (out, out_dir, _tmp) = run(test, name, args);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{args:?}: expected exit 2; stderr: {err}");
    assert!(!out_dir.exists(), "{args:?}: nothing may be written for a bad override");
    assert_eq!(err.trim_end().lines().count(), 1, "{args:?}: one line of message expected: {err}");
    assert!(!err.contains(&format!("{}:", fixture(name).display())), "{args:?}: the file's lines are not to blame: {err}");
    err.trim_end().to_owned()
}

#[track_caller]
fn assert_has(msg: &str, words: &[&str]) {
    for w in words {
        assert!(msg.contains(w), "message lacks {w:?}: {msg}");
    }
}

fn summary(out_dir: &std::path::Path) -> serde_json::Value {
    let text = std::fs::read_to_string(out_dir.join("summary.json")).expect("summary.json written");
    serde_json::from_str(&text).expect("summary.json is JSON")
}

#[test]
fn an_arm_the_scene_lacks_names_the_override_and_the_scene_arms() {
    let err = refused("a9", "minimal.yaml", &["--set", "arms.a9.power_cap=300"]);
    let want = "coload: error: --set arms.a9.power_cap=300: `arms.a9`: scene ";
    assert!(err.starts_with(want), "expected\n  {want}\ngot\n  {err}");
    assert_has(&err, &["tri_arm.xml has no arm `a9`", "its arms are a0, a1, a2", &format!("(in {})", fixture("minimal.yaml").display())]);
}

#[test]
fn bad_keys_and_values_name_the_override() {
    // A key the file lacks, in a section the file lacks: the valid keys of that block.
    let err = refused("cup", "minimal.yaml", &["--set", "arms.a1.power_cup=3"]);
    assert!(err.starts_with("coload: error: --set arms.a1.power_cup=3: `arms.a1.power_cup`: unknown field `power_cup`"), "{err}");
    assert_has(&err, &["`power_cap`", "`torque_limit`", "`weight`"]);
    // A value out of range, found by the checks after the parse.
    let err = refused("neg", "minimal.yaml", &["--set", "arms.a1.power_cap=-3"]);
    assert!(err.starts_with("coload: error: --set arms.a1.power_cap=-3: `arms.a1.power_cap`: is -3"), "{err}");
    // A value of the wrong type, with the unit the key wants.
    let err = refused("type", "minimal.yaml", &["--set", "object.mass=heavy"]);
    assert_has(&err, &["--set object.mass=heavy: `object.mass`", "\"heavy\"", "a number (kg)"]);
    // A list item the file does not have.
    let err = refused("item", "set_waypoints.yaml", &["--set", "trajectory.waypoints.5.time=1"]);
    assert_has(&err, &["--set trajectory.waypoints.5.time=1: ", "has 2 items; there is no item 5"]);
    // A list item made invalid, found when the trajectory is built against the scene.
    let err = refused("order", "set_waypoints.yaml", &["--set", "trajectory.waypoints.1.time=0.01"]);
    assert!(err.starts_with("coload: error: --set trajectory.waypoints.1.time=0.01: `trajectory.waypoints[1].time`: is 0.01 s"), "{err}");
    assert_has(&err, &["previous waypoint's time 0.02 s"]);
    // The path as that message names it (`[1]`) works in --set too: the same check fires.
    let err = refused("order_brackets", "set_waypoints.yaml", &["--set", "trajectory.waypoints[1].time=0.01"]);
    assert!(err.starts_with("coload: error: --set trajectory.waypoints[1].time=0.01: `trajectory.waypoints[1].time`: is 0.01 s"), "{err}");
    // Not YAML.
    let err = refused("yaml", "minimal.yaml", &["--set", "seed=[1"]);
    assert_has(&err, &["--set seed=[1: `seed`", "is not a YAML value"]);
}

#[test]
fn an_assignment_without_an_equals_sign_is_refused_with_the_form() {
    let (out, out_dir, _tmp) = run("noeq", "minimal.yaml", &["--set", "arms.a1.power_cap"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!out_dir.exists());
    assert_has(&err, &["--set", "`arms.a1.power_cap` has no `=`", "KEY=VALUE", "--set arms.a1.power_cap=300"]);
}

#[test]
fn overrides_apply_in_order_and_the_summary_records_them() {
    // minimal.yaml has no `arms:` and no `trajectory:`: valid keys are added.
    let args = [
        "--duration", "0.02",
        "--set", "arms.a1.power_cap=300",
        "--set", "arms.all.power_cap=2000",
        "--set", "trajectory={type: waypoints, waypoints: [{time: 0.01, position: [0, 0, 0.001]}]}",
        "--set", "trajectory.waypoints.0.time=0.015",
        "--set", "distributor.method=socp",
        "--set", "distributor.method=unconstrained",
    ];
    let (out, out_dir, _tmp) = run("ok", "minimal.yaml", &args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    let s = summary(&out_dir);
    assert_eq!(s["status"], "completed");
    assert_eq!(s["solver"]["method"], "unconstrained", "the later override wins");
    let caps: Vec<f64> = s["arms"].as_array().unwrap().iter().map(|a| a["power_cap"].as_f64().unwrap()).collect();
    assert_eq!(caps, [2000.0, 300.0, 2000.0], "a1's own cap over `all`'s");
    let recorded = s["overrides"].as_array().expect("overrides is a list");
    let keys: Vec<&str> = recorded.iter().map(|o| o["key"].as_str().unwrap()).collect();
    assert_eq!(
        keys,
        ["duration", "arms.a1.power_cap", "arms.all.power_cap", "trajectory", "trajectory.waypoints.0.time", "distributor.method", "distributor.method"]
    );
    assert_eq!(recorded[0], serde_json::json!({"key": "duration", "value": "0.02", "origin": "--duration 0.02"}));
    assert_eq!(recorded[1], serde_json::json!({"key": "arms.a1.power_cap", "value": "300", "origin": "--set arms.a1.power_cap=300"}));
    // Without overrides the list is there and empty.
    let (out, out_dir, _tmp) = run("none", "minimal.yaml", &[]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    assert_eq!(summary(&out_dir)["overrides"], serde_json::json!([]));
}

#[test]
fn the_seeded_belief_and_waypoints_reach_the_run_and_the_summary() {
    use coload::experiment::{Payload, PerturbSpec, perturb};
    use nalgebra::{Matrix3, Vector3};
    let args = [
        "--duration", "0.05",
        "--set", "seed=3",
        "--set", "object.perturb={mass: 0.2, com: 0.01, inertia: 0.1}",
        "--set", "trajectory={type: random_waypoints, count: 2, segment_time: 0.02, radius: 0.002, rotation: 0.01}",
    ];
    let (out, out_dir, _tmp) = run("belief", "minimal.yaml", &args);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    let s = summary(&out_dir);
    assert_eq!((s["status"].as_str(), s["seed"].as_u64()), (Some("completed"), Some(3)));
    let b = &s["belief"];
    let f = |v: &serde_json::Value| v.as_f64().unwrap();
    let v3 = |v: &serde_json::Value| Vector3::new(f(&v[0]), f(&v[1]), f(&v[2]));
    let m3 = |v: &serde_json::Value| {
        let i: Vec<f64> = (0..6).map(|k| f(&v[k])).collect();
        Matrix3::new(i[0], i[3], i[4], i[3], i[1], i[5], i[4], i[5], i[2])
    };
    // The scene's payload (tri_arm's 2 kg box), and the belief drawn from it with seed 3.
    let scene = Payload { mass: f(&b["scene"]["mass"]), com: v3(&b["scene"]["com"]), inertia: m3(&b["scene"]["inertia"]) };
    assert_eq!(scene.mass, 2.0);
    let want = perturb(&scene, &PerturbSpec { mass: 0.2, com: 0.01, inertia: 0.1 }, 3).unwrap();
    assert_eq!(f(&b["mass"]), want.mass);
    assert_eq!(v3(&b["com"]), want.com);
    assert!((m3(&b["inertia"]) - want.inertia).norm() == 0.0, "{b}");
    assert!((f(&b["mass"]) - 2.0).abs() > 1e-6, "the belief differs from the scene");
    // Without a perturbation the belief is the scene's payload.
    let (out, out_dir, _tmp) = run("no_belief", "minimal.yaml", &["--duration", "0.02"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    let s = summary(&out_dir);
    let scene = s["belief"]["scene"].clone();
    let mut own = s["belief"].clone();
    own.as_object_mut().unwrap().remove("scene");
    assert_eq!(own, scene);
    // With MuJoCo's model the controller holds no belief: refused, naming the key.
    let err = refused("mujoco", "minimal.yaml", &["--set", "control.model=mujoco", "--set", "object.perturb.mass=0.1"]);
    assert_has(&err, &["--set object.perturb.mass=0.1: `object.perturb`", "control.model: mujoco"]);
}
