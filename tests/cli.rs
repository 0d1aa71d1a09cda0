//! The `coload` binary on the files in `tests/data/`: output shape, exit status, and error
//! messages that name the file and the field.

use std::path::PathBuf;
use std::process::{Command, Output};

fn coload(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_coload")).args(args).output().expect("run coload")
}

fn data(name: &str) -> String {
    let p: PathBuf = [env!("CARGO_MANIFEST_DIR"), "tests", "data", name].iter().collect();
    p.to_string_lossy().into_owned()
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_slice(&out.stdout)
        .unwrap_or_else(|e| panic!("stdout is not JSON ({e}): {}", String::from_utf8_lossy(&out.stdout)))
}

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn distribute_json_has_every_documented_key() {
    let out = coload(&["distribute", &data("planar.json"), "--method", "unconstrained"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v = json(&out);
    for key in [
        "status", "method", "wrenches", "torques", "powers", "total_power", "multipliers",
        "active_set", "cap_scale_needed", "internal_wrench", "iterations", "solve_time_ns",
    ] {
        assert!(v.get(key).is_some(), "missing key {key}");
    }
    assert_eq!(v["status"], "optimal");
    assert_eq!(v["method"], "unconstrained");
    assert_eq!(v["wrenches"].as_array().unwrap().len(), 3);
    assert_eq!(v["wrenches"][0].as_array().unwrap().len(), 3);
    // The wrenches sum to the object wrench (22).
    for r in 0..3 {
        let s: f64 = (0..3).map(|k| v["wrenches"][k][r].as_f64().unwrap()).sum();
        let want = [0.0, 9.81, 0.0][r];
        assert!((s - want).abs() < 1e-9, "row {r}: {s}");
    }
}

#[test]
fn unconstrained_on_a_capped_problem_still_reports_the_cap_scale() {
    let out = coload(&["distribute", &data("infeasible.json"), "--method", "unconstrained"]);
    assert_eq!(out.status.code(), Some(0));
    let v = json(&out);
    // Identical unit arms: s* = |alpha|^2 / N^2 / P_max = 9.81^2 / 9.
    let s = v["cap_scale_needed"].as_f64().expect("cap_scale_needed");
    assert!((s - 9.81f64.powi(2) / 9.0).abs() < 1e-6, "{s}");
}

#[test]
fn infeasible_caps_exit_3_with_the_scale_needed() {
    let out = coload(&["distribute", &data("infeasible.json"), "--method", "dual"]);
    assert_eq!(out.status.code(), Some(3), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["status"], "infeasible");
    let s = v["cap_scale_needed"].as_f64().unwrap();
    assert!((s - 9.81f64.powi(2) / 9.0).abs() < 1e-6, "{s}");
}

#[test]
fn singular_arm_exits_3_and_names_the_arm() {
    let out = coload(&["distribute", &data("singular.json")]);
    assert_eq!(out.status.code(), Some(3));
    let v = json(&out);
    assert_eq!(v["status"], "singular");
    assert!(v["notes"][0].as_str().unwrap().contains("stretched"));
}

#[test]
fn table_format_has_one_row_per_arm() {
    let out = coload(&["distribute", &data("planar.json"), "--method", "unconstrained", "--format", "table"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    for arm in ["left", "right", "top"] {
        assert_eq!(text.lines().filter(|l| l.starts_with(arm)).count(), 1, "{text}");
    }
    assert!(text.contains("util"));
}

#[test]
fn shipped_example_runs_with_every_method() {
    let file: PathBuf = [env!("CARGO_MANIFEST_DIR"), "experiments", "distribute", "tri_arm.yaml"].iter().collect();
    for m in ["unconstrained", "paper", "dual", "socp", "balanced", "equal"] {
        let out = coload(&["distribute", file.to_str().unwrap(), "--method", m]);
        assert_eq!(out.status.code(), Some(0), "{m}: {}", stderr(&out));
        assert_eq!(json(&out)["method"], m);
    }
}

fn bad(file: &str, needles: &[&str]) {
    let out = coload(&["distribute", &data(file)]);
    assert_eq!(out.status.code(), Some(2), "{file}: {}", String::from_utf8_lossy(&out.stdout));
    let err = stderr(&out);
    assert!(err.contains(file), "{file}: message does not name the file: {err}");
    for n in needles {
        assert!(err.contains(n), "{file}: message lacks `{n}`: {err}");
    }
    assert!(out.stdout.is_empty());
}

#[test]
fn bad_input_names_the_file_and_the_field() {
    bad("bad_nan.yaml", &["left", "bias[1]", "finite"]);
    bad("bad_bias_length.json", &["left", "bias", "3 entries"]);
    bad("bad_negative_cap.json", &["left", "power_cap", "is -3; a power cap must be 0 or within [1e-15, 1e15]"]);
    bad("bad_zero_weight.json", &["left", "weight[1]", "> 0"]);
    bad("bad_unknown_key.json", &["powercap", "power_cap"]);
    bad("bad_syntax.json", &[":2:74"]);
    bad("bad_underactuated.json", &["short", "2 columns", "n_k >= m"]);
    bad("bad_ragged.json", &["left", "row 1"]);
}

#[test]
fn missing_file_and_unknown_method_exit_2() {
    let out = coload(&["distribute", "/nonexistent/problem.json"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("/nonexistent/problem.json"));
    let out = coload(&["distribute", &data("planar.json"), "--method", "magic"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("valid methods"));
}

#[test]
fn a_full_standard_output_exits_2_and_a_closed_pipe_exits_0() {
    use std::process::Stdio;
    // A full disk (Linux's /dev/full refuses every write with ENOSPC): the output never
    // arrived, so the exit says so (it used to be 0, with a line on stderr only).
    match std::fs::OpenOptions::new().write(true).open("/dev/full") {
        Ok(full) => {
            let out = Command::new(env!("CARGO_BIN_EXE_coload")).args(["distribute", &data("planar.json")]).stdout(full).output().expect("run coload");
            assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
            assert!(stderr(&out).contains("cannot write to standard output"), "{}", stderr(&out));
        }
        Err(e) => eprintln!("SKIP the full-disk half: /dev/full cannot be opened here ({e})"),
    }
    // A reader that stops early (`coload .. | head`) is not an error.
    let mut child = Command::new(env!("CARGO_BIN_EXE_coload"))
        .args(["distribute", &data("planar.json")])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("run coload");
    drop(child.stdout.take()); // the read end closed before coload writes
    let out = child.wait_with_output().expect("wait");
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
}

#[test]
fn ellipsoid_json_and_table() {
    let out = coload(&["ellipsoid", &data("planar.json")]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["m"], 3);
    assert_eq!(v["arms"].as_array().unwrap().len(), 3);
    // The erratum: W_m = det(M)^(-1/2), i.e. V_mm = D(m) W_m.
    let wm = v["team"]["measure_wm"].as_f64().unwrap();
    let vol = v["team"]["manipulability"]["volume"].as_f64().unwrap();
    assert!((vol - 4.0 / 3.0 * std::f64::consts::PI * wm).abs() < 1e-12 * vol.max(1.0));
    let out = coload(&["ellipsoid", &data("planar.json"), "--format", "table"]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.lines().any(|l| l.starts_with("team")), "{text}");
}

#[test]
fn ellipsoid_of_a_singular_arm_exits_3_naming_it() {
    let out = coload(&["ellipsoid", &data("singular.json")]);
    assert_eq!(out.status.code(), Some(3));
    assert!(stderr(&out).contains("stretched"));
    assert!(stderr(&out).contains("singular.json"));
}

#[cfg(feature = "sim")]
#[test]
fn a_negative_count_or_seed_is_named_not_taken_for_a_flag() {
    // clap's default read `-3` as an unknown flag and suggested `-- -3`, which does not work.
    let out = coload(&["scene", "ring", "--arms", "-3"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("`-3` is not a count: give a whole number"), "{}", stderr(&out));
    let out = coload(&["validate", "models/tri_arm.xml", "--seed", "-1"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("`-1` is not a seed"), "{}", stderr(&out));
    // --samples: 0 and -3 get the same wording, which states the minimum.
    for bad in ["0", "-3"] {
        let out = coload(&["validate", "models/tri_arm.xml", "--samples", bad]);
        assert_eq!(out.status.code(), Some(2));
        assert!(stderr(&out).contains(&format!("`{bad}` is not a number of samples: give a whole number, 1 or more")), "{}", stderr(&out));
    }
}

#[cfg(feature = "sim")]
#[test]
fn scene_ring_writes_a_loadable_scene() {
    let out_path = std::env::temp_dir().join(format!("coload_ring5_{}.xml", std::process::id()));
    let out = coload(&["scene", "ring", "--arms", "5", "--out", out_path.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let scene = coload::sim::scene::Scene::load(&out_path).expect("generated scene loads");
    assert_eq!(scene.n_arms(), 5);
    let _ = std::fs::remove_file(&out_path);
    // Bad requests exit 2 with a message that says what to do.
    let out = coload(&["scene", "ring"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("--arms"), "{}", stderr(&out));
    let out = coload(&["scene", "ring", "--arms", "65"]);
    assert_eq!(out.status.code(), Some(2));
    let out = coload(&["scene", "hexapod"]);
    assert_eq!(out.status.code(), Some(2));
}

#[cfg(feature = "sim")]
#[test]
fn validate_prints_the_documented_json_and_exits_0() {
    let model: PathBuf = [env!("CARGO_MANIFEST_DIR"), "models", "planar_3arm.xml"].iter().collect();
    let out = coload(&["validate", model.to_str().unwrap(), "--samples", "3", "--seed", "7"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v = json(&out);
    assert_eq!(v["samples"], 3);
    for q in ["jacobian", "jdot_qdot", "bias", "object_wrench", "mass_matrix"] {
        let e = v["max_rel_error"][q].as_f64().unwrap_or_else(|| panic!("missing {q}"));
        assert!(e < 1e-9, "{q}: {e}");
    }
    let out = coload(&["validate", &data("planar.json")]);
    assert_eq!(out.status.code(), Some(2));
    assert!(stderr(&out).contains("planar.json"));
}

#[test]
fn paper_names_the_accepted_subset_by_arm_name() {
    let file: PathBuf = [env!("CARGO_MANIFEST_DIR"), "experiments", "distribute", "tri_arm.yaml"].iter().collect();
    let out = coload(&["distribute", file.to_str().unwrap(), "--method", "paper"]);
    assert_eq!(out.status.code(), Some(0), "{}", stderr(&out));
    let v = json(&out);
    let notes: Vec<&str> = v["notes"].as_array().unwrap().iter().map(|n| n.as_str().unwrap()).collect();
    assert!(notes.iter().any(|n| n.contains("accepted subset {a2}")), "{notes:?}");
    assert_eq!(v["active_set"][0], "a2:power");
}

/// MuJoCo's own warnings reach stderr and nowhere else: its default handler also appends them
/// to `MUJOCO_LOG.TXT` in the working directory (`sim/mujoco_log.rs` turns that off).
#[cfg(feature = "sim")]
#[test]
fn mujoco_warnings_go_to_stderr_not_to_a_log_file_in_the_working_directory() {
    let dir = std::env::temp_dir().join(format!("coload_cli_mjlog_{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let shipped: PathBuf = [env!("CARGO_MANIFEST_DIR"), "models", "tri_arm.xml"].iter().collect();
    let xml = std::fs::read_to_string(shipped).unwrap().replacen("<key name=\"grasp\" qpos=\"0 0 0.5", "<key name=\"grasp\" qpos=\"nan 0 0.5", 1);
    assert!(xml.contains("qpos=\"nan 0 0.5"), "the keyframe was not edited");
    let scene = dir.join("nan_keyframe.xml");
    std::fs::write(&scene, xml).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_coload")).current_dir(&dir).args(["validate", scene.to_str().unwrap()]).output().unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let err = stderr(&out);
    assert!(err.contains("NaN"), "MuJoCo's warning about the NaN is on stderr: {err}");
    assert!(err.contains("keyframe `grasp`") && err.contains("qpos[0]"), "{err}");
    assert!(!dir.join("MUJOCO_LOG.TXT").exists(), "MuJoCo wrote MUJOCO_LOG.TXT into the working directory");
    let _ = std::fs::remove_dir_all(&dir);
}

/// An error is printed once: the causes that a message already holds are not repeated.
#[test]
fn error_messages_do_not_repeat_their_cause() {
    let out = coload(&["distribute", "/nonexistent/problem.json"]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert_eq!(err.matches("No such file or directory").count(), 1, "{err}");
    let dir = std::env::temp_dir().join(format!("coload_cli_dup_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("dup.json");
    let arm = r#"{"name": "x", "jacobian": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0, 0, 0]}"#;
    std::fs::write(&file, format!(r#"{{"object_wrench": [0, 9.81, 0], "arms": [{arm}, {arm}]}}"#)).unwrap();
    let out = coload(&["distribute", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = stderr(&out);
    assert!(err.contains("dup.json") && err.contains("`x`"), "{err}");
    assert_eq!(err.matches("must be unique").count(), 1, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `ellipsoid` checks a problem file's settings as `distribute` does.
#[test]
fn ellipsoid_refuses_bad_settings() {
    let dir = std::env::temp_dir().join(format!("coload_cli_ell_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("bad_settings.json");
    let arm = r#"{"jacobian": [[1, 0, 0], [0, 1, 0], [0, 0, 1]], "bias": [0, 0, 0]}"#;
    std::fs::write(&file, format!(r#"{{"object_wrench": [0, 9.81, 0], "arms": [{arm}, {arm}], "settings": {{"tolerance": 0.5}}}}"#)).unwrap();
    for cmd in ["distribute", "ellipsoid"] {
        let out = coload(&[cmd, file.to_str().unwrap()]);
        assert_eq!(out.status.code(), Some(2), "{cmd}: {}", stderr(&out));
        let err = stderr(&out);
        assert!(err.contains("bad_settings.json") && err.contains("`tolerance`"), "{cmd}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_problem_file_key_misspelt_gets_did_you_mean_and_the_location_once() {
    let dir = std::env::temp_dir().join(format!("coload_cli_misspelt_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("p.yaml");
    let eye = "[[1,0,0,0,0,0],[0,1,0,0,0,0],[0,0,1,0,0,0],[0,0,0,1,0,0],[0,0,0,0,1,0],[0,0,0,0,0,1]]";
    std::fs::write(&file, format!("object_wrench: [0, 0, 19.62, 0, 0, 0]\narms:\n  - jacobian: {eye}\n    bias: [0, 0, 0, 0, 0, 0]\n    powr_cap: 3\n")).unwrap();
    let out = coload(&["distribute", file.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let e = stderr(&out);
    assert!(e.contains("p.yaml:5:5: arms[0]: unknown field `powr_cap`") && e.contains("; did you mean `power_cap`?"), "{e}");
    assert!(!e.contains(" at line 5 column 5"), "the location is given once: {e}");
    let json = dir.join("p.json");
    std::fs::write(&json, r#"{"object_wrench": [0, 0, 1, 0, 0, 0], "armz": []}"#).unwrap();
    let e = stderr(&coload(&["distribute", json.to_str().unwrap()]));
    assert!(e.contains("unknown field `armz`") && e.contains("did you mean `arms`?"), "{e}");
}

#[cfg(feature = "sim")]
#[test]
fn an_experiment_and_a_problem_file_given_to_the_other_command_say_so() {
    let root = env!("CARGO_MANIFEST_DIR");
    let out = coload(&["distribute", &format!("{root}/experiments/tri_arm_circle.yaml")]);
    assert_eq!(out.status.code(), Some(2));
    let e = stderr(&out);
    assert!(e.contains("this looks like an experiment file") && e.contains("`coload run` reads those"), "{e}");
    let dir = std::env::temp_dir().join(format!("coload_cli_swapped_{}", std::process::id()));
    let out = coload(&["run", &format!("{root}/experiments/distribute/tri_arm.yaml"), "--out", dir.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let e = stderr(&out);
    assert!(e.contains("this looks like a distribution problem file") && e.contains("`coload distribute` reads those"), "{e}");
    // An experiment given to `validate`, which takes an MJCF scene.
    let out = coload(&["validate", &format!("{root}/experiments/tri_arm_circle.yaml")]);
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    let e = stderr(&out);
    assert!(e.contains("cannot read the scene file: it is not MJCF (XML): it starts with `# The default demo") && e.contains("coload run"), "{e}");
}
