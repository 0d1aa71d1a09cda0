//! Bad studies: each error names the file, the line (and column), the field and the fix.

use coload::study::prepare;

use crate::common::{fresh, point_dirs, study, stderr, sweep};

fn error(tag: &str, body: &str, max: Option<usize>) -> String {
    let file = study(tag, body);
    match prepare(&file, &fresh(&format!("{tag}_out")), max) {
        Ok(s) => panic!("{tag}: accepted ({} points)", s.points.len()),
        Err(e) => {
            let text = e.to_string();
            assert!(text.contains(&file.display().to_string()), "{tag}: the error does not name the file: {text}");
            text
        }
    }
}

#[test]
fn an_unknown_key_is_refused_with_its_place_and_the_valid_keys() {
    let e = error("unknown", "base: BASE\ngird:\n  arms.a1.power_cap: [300]\n", None);
    assert!(e.contains(":2:1: `gird`: unknown key `gird`, expected one of `description`, `base`"), "{e}");
    assert!(e.contains("`grid`") && e.contains("`zip`") && e.contains("`max_points`"), "{e}");
    assert!(e.contains("; did you mean `grid`?"), "{e}");
    let e = error("unknown_seed", "base: BASE\nseed: {from: 1, cuont: 3}\n", None);
    assert!(e.contains(":2:17: `seed`: unknown key `cuont`, expected one of `from`, `count`; did you mean `count`?"), "{e}");
}

#[test]
fn zip_lists_of_different_lengths_name_both() {
    let e = error("zip_len", "base: BASE\nzip:\n  trajectory.period: [2, 4, 8]\n  trajectory.radius: [0.05, 0.04]\n", None);
    assert!(e.contains(":4:"), "{e}");
    assert!(e.contains("`zip.trajectory.radius`: has 2 values but `zip.trajectory.period` (line 3) has 3"), "{e}");
}

#[test]
fn a_bad_axis_value_names_the_point_and_the_override() {
    let e = error("bad_value", "base: BASE\ngrid:\n  distributor.method: [dual]\n  arms.a1.power_cap: [300, -5, fast]\n", None);
    // Every bad point is listed, before anything runs.
    // (and their unconstrained twins, points 4 and 5).
    assert!(e.contains("4 of 6 points cannot run; nothing was run"), "{e}");
    assert!(e.contains("point 4 (unconstrained_cap-a1--5-"), "{e}");
    assert!(e.contains("point 1 (dual_cap-a1--5-"), "{e}");
    assert!(e.contains("grid.arms.a1.power_cap[1] (line 4): `arms.a1.power_cap`: is -5; a power cap must be 0 or within"), "{e}");
    assert!(e.contains("point 2 (dual_cap-a1-fast-"), "{e}");
    assert!(e.contains("grid.arms.a1.power_cap[2] (line 4): `arms.a1.power_cap`"), "{e}");
    let e = error("bad_key", "base: BASE\ngrid:\n  distributor.metod: [dual]\n", None);
    assert!(e.contains("grid.distributor.metod[0] (line 3)") && e.contains("metod"), "{e}");
}

#[test]
fn too_many_points_are_refused_unless_allowed() {
    let caps: Vec<String> = (0..40).map(|i| (200 + i).to_string()).collect();
    let body = format!("base: BASE\nbaseline: none\ngrid:\n  arms.a1.power_cap: [{}]\n  trajectory.period: [{}]\n", caps.join(", "), (1..=30).map(|i| i.to_string()).collect::<Vec<_>>().join(", "));
    let e = error("too_many", &body, None);
    assert!(e.contains("expands to 1200 points (grid.arms.a1.power_cap 40 x grid.trajectory.period 30), more than the limit of 1000; raise it with `--max-points 1200`"), "{e}");
    let file = study("allowed", &body);
    let s = prepare(&file, &fresh("allowed_out"), Some(1200)).unwrap();
    assert_eq!(s.points.len(), 1200);
    // The baseline twins count too.
    let e = error("too_many_twins", "base: BASE\nmax_points: 3\ngrid:\n  arms.a1.power_cap: [300, 330]\n", None);
    assert!(e.contains("expands to 4 points") && e.contains("+ 2 baseline twins"), "{e}");
    // Points alone over the limit: the count (and the suggested limit) includes their twins,
    // so the suggestion works (4 points + 2 twins: `--max-points 4` used to be suggested).
    let body = "base: BASE\ngrid:\n  distributor.method: [dual, socp]\n  arms.a1.power_cap: [300, 330]\n";
    let e = error("over_with_twins", &format!("max_points: 3\n{body}"), None);
    assert!(e.contains("expands to 6 points (grid.distributor.method 2 x grid.arms.a1.power_cap 2 = 4, + 2 baseline twins), more than the limit of 3; raise it with `--max-points 6`"), "{e}");
    let file = study("over_with_twins_allowed", body);
    assert_eq!(prepare(&file, &fresh("over_with_twins_out"), Some(6)).unwrap().points.len(), 6);
}

#[test]
fn repeated_values_and_keys_on_two_axes_are_refused() {
    let e = error("repeat", "base: BASE\ngrid:\n  arms.a1.power_cap: [300, 330, 300.0]\n", None);
    assert!(e.contains("grid.arms.a1.power_cap[2]`: repeats item 0"), "{e}");
    let e = error("twice", "base: BASE\nseed: [1, 2]\ngrid:\n  seed: [3]\n", None);
    assert!(e.contains(":2:1: `seed`: `seed` is already an axis (`grid.seed`, line 4)"), "{e}");
    let e = error("owned", "base: BASE\nset:\n  record.out: /tmp/x\n", None);
    assert!(e.contains("`set.record.out`: `record.out` cannot be set by a study"), "{e}");
    let e = error("ring_range", "base: BASE\nscene: {ring: [3, 2]}\n", None);
    assert!(e.contains(":2:") && e.contains("`scene.ring[1]`: is 2; ring scenes have 3 to 64 arms"), "{e}");
}

#[test]
fn a_per_arm_axis_missing_in_a_scene_names_the_point_and_nothing_runs() {
    // Ring scenes of 3 arms have a0..a2: a3's cap exists only in ring-4.
    let file = study("ring_arm", "base: BASE\nbaseline: none\nset: {duration: 0.05, trajectory: {type: hold}}\nscene: {ring: [3, 4]}\ngrid:\n  arms.a3.power_cap: [300]\n");
    let out = fresh("ring_arm_out");
    let o = sweep(&file, &out, &["--jobs", "2"], 2);
    let e = stderr(&o);
    assert!(e.contains("1 of 2 points cannot run; nothing was run"), "{e}");
    assert!(e.contains("point 0 (ring-3_cap-a3-300-") && e.contains("grid.arms.a3.power_cap[0] (line 6)"), "{e}");
    assert!(e.contains("has no arm `a3`; its arms are"), "{e}");
    assert!(point_dirs(&out).is_empty(), "{:?}", point_dirs(&out));
    // The scenes were generated once, where the overrides point; nothing else was written,
    // so the fixed study sweeps into the same folder.
    assert!(out.join("scenes/ring-3.xml").is_file() && out.join("scenes/ring-4.xml").is_file());
    assert!(!out.join("study.json").exists());
    let fixed = study("ring_arm_fixed", "base: BASE\nbaseline: none\nset: {duration: 0.02, trajectory: {type: hold}}\nscene: {ring: [3, 4]}\ngrid:\n  arms.a2.power_cap: [300]\n");
    sweep(&fixed, &out, &["--jobs", "2"], 0);
    assert_eq!(point_dirs(&out).len(), 2);
    let study = crate::common::study_json(&out);
    assert_eq!(study["points"][1]["params"]["scene"], "ring:4");
}
