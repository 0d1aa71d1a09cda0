//! `coload run` on the invalid experiments in `tests/data/experiments/`: each must exit with
//! status 2, write nothing, and print one message naming the file, the exact line (and
//! column), the field and the fix. One valid minimal experiment must run and write a
//! `completed` summary. Fixture scene paths are relative to the fixture's folder.

#![cfg(feature = "sim")]


use crate::common::{fixture, run, stderr};

/// Run an invalid fixture and check the common part of every error: exit status 2, no output
/// folder, and a message that starts `coload: error: <fixture path>:LINE:COLUMN: `. Returns
/// the message after that prefix.
fn rejected(test: &str, name: &str, line: usize, column: usize) -> String {
    let (out, out_dir, _tmp) = run(test, name, &[]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "{name}: expected exit 2; stderr: {err}");
    assert!(!out_dir.exists(), "{name}: nothing may be written for a bad experiment ({} exists)", out_dir.display());
    let prefix = format!("coload: error: {}:{line}:{column}: ", fixture(name).display());
    assert!(err.starts_with(&prefix), "{name}: expected the prefix\n  {prefix}\ngot\n  {err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{name}: one line of message expected: {err}");
    err[prefix.len()..].trim_end().to_owned()
}

fn assert_has(msg: &str, words: &[&str]) {
    for w in words {
        assert!(msg.contains(w), "message lacks {w:?}: {msg}");
    }
}

#[test]
fn unknown_top_level_key_lists_the_valid_keys() {
    // `durations: 2.0` is line 5, column 1.
    let msg = rejected("top", "unknown_top_level_key.yaml", 5, 1);
    assert_has(&msg, &["unknown field `durations`", "expected one of"]);
    for key in [
        "name", "description", "scene", "duration", "timestep", "seed", "object", "arms", "trajectory", "distributor",
        "control", "record", "mujoco",
    ] {
        assert!(msg.contains(&format!("`{key}`")), "valid key `{key}` not listed: {msg}");
    }
}

#[test]
fn unknown_nested_key_names_its_block() {
    // `ki: 1.0` under control.feedback.position is line 11, column 7.
    let msg = rejected("nested", "unknown_nested_key.yaml", 11, 7);
    assert_has(&msg, &["control.feedback.position", "unknown field `ki`", "`kp`", "`kd`"]);
}

#[test]
fn unknown_arm_lists_the_scene_arms() {
    // `a7:` is line 8, column 3.
    let msg = rejected("arm", "unknown_arm.yaml", 8, 3);
    assert_has(&msg, &["`arms.a7`", "tri_arm.xml", "no arm `a7`", "a0, a1, a2", "`all`"]);
}

#[test]
fn wrong_per_joint_list_length_gives_the_joint_count() {
    // a1's `torque_limit:` (5 numbers for 6 joints) is line 8, column 5.
    let msg = rejected("length", "wrong_list_length.yaml", 8, 5);
    assert_has(&msg, &["`arms.a1.torque_limit`", "arm `a1` has 6 joints", "one number or a list of 6"]);
}

#[test]
fn negative_power_cap_is_refused() {
    // a2's `power_cap: -5.0` is line 10, column 5 (after its `weight` line, not `all`'s cap).
    let msg = rejected("cap", "negative_power_cap.yaml", 10, 5);
    assert_has(&msg, &["`arms.a2.power_cap`", "-5", "0 or within"]);
}

#[test]
fn zero_duration_is_refused() {
    // `duration: 0` is line 5, column 1.
    let msg = rejected("duration", "zero_duration.yaml", 5, 1);
    assert_has(&msg, &["`duration`", "is 0 s", "greater than zero"]);
}

#[test]
fn waypoint_times_must_increase() {
    // The second waypoint's `time: 1.0` is line 10, column 7 (after `- `).
    let msg = rejected("waypoints", "waypoint_times_not_increasing.yaml", 10, 7);
    assert_has(&msg, &["`trajectory.waypoints[1].time`", "is 1 s", "previous waypoint's time 1.5 s", "strictly increasing"]);
}

#[test]
fn planar_scene_refuses_a_non_planar_trajectory() {
    // `trajectory:` is line 5, column 1.
    let msg = rejected("planar", "planar_scene_non_planar_trajectory.yaml", 5, 1);
    assert_has(&msg, &["`trajectory`", "planar_3arm.xml", "is planar", "only in x and z", "only about y"]);
}

#[test]
fn missing_scene_file_is_named() {
    // `scene:` is line 3, column 1.
    let msg = rejected("scene", "missing_scene.yaml", 3, 1);
    assert_has(&msg, &["`scene`", "no scene file at", "no_such_scene.xml", "relative to the experiment's folder"]);
}

#[test]
fn a_scene_that_is_a_folder_says_so() {
    // `scene:` is line 3, column 1.
    let msg = rejected("scene_folder", "scene_is_a_folder.yaml", 3, 1);
    assert_has(&msg, &["`scene`", "models is a folder, not an MJCF file", "name the scene's .xml file"]);
}

#[test]
fn an_output_path_that_is_a_file_says_so() {
    let tmp = crate::common::TempDir::new("out_is_a_file");
    let file = tmp.0.join("taken");
    std::fs::write(&file, "not a folder").unwrap();
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_coload"))
        .args(["run", fixture("minimal.yaml").to_str().unwrap(), "-q", "--duration", "0.01", "--out", file.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(2), "{}", stderr(&out));
    assert_has(&stderr(&out), &["taken: is a file, not a folder", "--out"]);
    assert_eq!(std::fs::read_to_string(&file).unwrap(), "not a folder", "the file is left alone");
}

#[test]
fn extreme_numbers_are_echoed_as_typed_not_in_all_their_digits() {
    // `{}` of 1e-320 is a 320-character decimal; of 1e300, 301 digits.
    for (arg, words) in [("1e-320", vec!["--duration 1e-320", "1e-320 s is shorter than one step of 0.001 s"]), ("1e300", vec!["--duration 1e300", "1.000e300 s"])] {
        let (out, _, _tmp) = run("extreme_numbers", "minimal.yaml", &["--duration", arg]);
        assert_eq!(out.status.code(), Some(2), "{arg}");
        let err = stderr(&out);
        assert_has(&err, &words);
        assert!(err.len() < 400, "{arg}: {} characters: {err}", err.len());
    }
}

#[test]
fn invalid_method_lists_the_methods() {
    // `method: minimum_power`: the value is at line 6, column 11.
    let msg = rejected("method", "invalid_method.yaml", 6, 11);
    assert_has(&msg, &["distributor.method", "`minimum_power`"]);
    for m in ["unconstrained", "paper", "dual", "socp", "balanced", "equal"] {
        assert!(msg.contains(&format!("`{m}`")), "method `{m}` not listed: {msg}");
    }
}

#[test]
fn feedback_is_none_or_gains() {
    // `feedback: off`: the value is at line 6, column 13.
    let msg = rejected("feedback", "bad_feedback.yaml", 6, 13);
    assert_has(&msg, &["control.feedback", "\"off\"", "`none`", "position: {kp, kd}", "orientation: {kp, kd}"]);
}

#[test]
fn inertia_must_be_positive_definite() {
    // `inertia:` under `object` is line 7, column 3.
    let msg = rejected("inertia", "non_positive_definite_inertia.yaml", 7, 3);
    assert_has(&msg, &["`object.inertia`", "not a positive definite inertia", "[ixx, iyy, izz, ixy, ixz, iyz]", "kg m^2"]);
}

#[test]
fn inertia_must_satisfy_the_triangle_inequality() {
    // Positive definite (it passes the check above), but 0.01 + 0.01 < 0.05.
    let msg = rejected("inertia_triangle", "inertia_breaks_triangle.yaml", 7, 3);
    assert_has(&msg, &["`object.inertia`", "principal moments [0.01, 0.01, 0.05] kg m^2", "triangle inequality I1 + I2 >= I3", "leave `object.inertia` out"]);
}

#[test]
fn a_plate_on_the_edge_of_the_triangle_inequality_in_a_rotated_frame_is_accepted() {
    // A thin plate has I1 + I2 = I3 exactly; rotated, its entries carry rounding. Oracle: the
    // moments by construction, [0.01, 0.02, 0.03] (I1 + I2 = I3), in a tilted frame.
    let q = coload::robot::math::so3_exp(&nalgebra::Vector3::new(0.3, -0.5, 0.9));
    let i = q * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(0.01, 0.02, 0.03)) * q.transpose();
    let text = |i: [f64; 6]| format!("name: plate\nscene: ../../../models/tri_arm.xml\nduration: 1.0\nobject:\n  mass: 2.0\n  inertia: {i:?}\n");
    let row = [i[(0, 0)], i[(1, 1)], i[(2, 2)], i[(0, 1)], i[(0, 2)], i[(1, 2)]];
    let file = fixture("plate.yaml");
    coload::experiment::Experiment::parse(&file, text(row)).unwrap_or_else(|e| panic!("{e}"));
    // 1 % past the edge is refused.
    let past = q * nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(0.01, 0.02, 0.0303)) * q.transpose();
    let row = [past[(0, 0)], past[(1, 1)], past[(2, 2)], past[(0, 1)], past[(0, 2)], past[(1, 2)]];
    let e = coload::experiment::Experiment::parse(&file, text(row)).unwrap_err().to_string();
    assert!(e.contains("`object.inertia`") && e.contains("triangle inequality"), "{e}");
}

#[test]
fn minimal_experiment_runs_and_writes_a_completed_summary() {
    let (out, out_dir, _tmp) = run("minimal", "minimal.yaml", &["--duration", "0.05", "--format", "json"]);
    assert_eq!(out.status.code(), Some(0), "stderr: {}", stderr(&out));
    let text = std::fs::read_to_string(out_dir.join("summary.json")).expect("summary.json written into --out");
    let s: serde_json::Value = serde_json::from_str(&text).expect("summary.json is JSON");
    assert_eq!(s["status"], "completed", "{s}");
    assert_eq!(s["name"], "minimal");
    assert!(s.get("reason").is_none(), "a completed run has no reason: {s}");
    let dt = s["timestep_s"].as_f64().expect("timestep_s");
    let steps = s["steps"].as_u64().expect("steps");
    assert_eq!(steps, (0.05 / dt).round() as u64, "--duration 0.05 sets the step count");
    assert!((s["sim_time_s"].as_f64().unwrap() - 0.05).abs() < 1e-9, "{s}");
    assert_eq!(s["arms"].as_array().map(Vec::len), Some(3), "tri_arm has three arms");
    assert_eq!(s["solver"]["method"], "dual", "the default method");
    // The fixture turns the MCAP off: only the summary is written.
    assert_eq!(s["files"], serde_json::json!(["summary.json"]));
    assert!(!out_dir.join("run.mcap").exists());
    // --format json prints the same summary on stdout.
    let printed: serde_json::Value = serde_json::from_slice(&out.stdout).expect("stdout is JSON");
    assert_eq!(printed["status"], "completed");
}

// Positions that need more than serde's own report.

#[test]
fn wrong_list_length_inherited_from_all_points_at_all() {
    // `all`'s `torque_limit: [150, 150]` is line 7, column 5; a0 only sets its power_cap (line 9).
    let msg = rejected("inherited", "wrong_list_length_in_all.yaml", 7, 5);
    assert_has(&msg, &["`arms.all.torque_limit`", "6 joints"]);
}

#[test]
fn unknown_trajectory_key_points_at_the_key() {
    // `speed: 2.0` is line 9, column 3.
    let msg = rejected("trajkey", "unknown_trajectory_key.yaml", 9, 3);
    assert_has(&msg, &["trajectory", "unknown field `speed`", "`radius`", "`period`"]);
}

#[test]
fn empty_output_folder_is_refused() {
    // The key `out:` is line 6, column 3.
    let msg = rejected("empty_out", "empty_out.yaml", 6, 3);
    assert_has(&msg, &["`record.out`", "empty", "runs/<name>"]);
}

#[test]
fn paper_beyond_its_arm_limit_is_refused_before_the_run() {
    // `method: paper` is line 6, column 3.
    let msg = rejected("paper_limit", "paper_too_many_arms.yaml", 6, 3);
    assert_has(&msg, &["`distributor.method`", "N = 3", "paper_max_arms = 2", "`dual`"]);
}

#[test]
fn method_flag_is_blamed_not_the_files_method_line() {
    // The file says `method: dual` (line 7); `--method paper` is what the scene refuses.
    let (out, out_dir, _tmp) = run("paper_flag", "paper_by_flag.yaml", &["--method", "paper"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(!out_dir.exists());
    let want = "coload: error: --method paper: `distributor.method`: `paper` visits up to 2^N subsets";
    assert!(err.starts_with(want), "expected\n  {want}\ngot\n  {err}");
    assert_has(&err, &["N = 3", "paper_max_arms = 2", &format!("(in {})", fixture("paper_by_flag.yaml").display())]);
    assert!(!err.contains(".yaml:7:"), "the file's line is not to blame: {err}");
    // `--duration 0` names the flag too.
    let (out, _, _tmp) = run("duration_flag", "minimal.yaml", &["--duration", "0"]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(err.starts_with("coload: error: --duration 0: `duration`: is 0 s"), "{err}");
}
