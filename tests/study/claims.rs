//! The report's section "Methods at the same point" and the caps claims (`claims.json`,
//! `src/report/study/same_point.rs`, `claims.rs`): on a small real sweep (dual, socp and
//! paper at one binding cap on a1, 0.3 s, and their unconstrained twin) the claims hold and
//! the per-tick power differences are the ones the series hold (recomputed here from the
//! `series.csv` files); hand-edited copies make each claim fail, naming the worst case. And
//! the shipped `studies/caps_vs_unconstrained.yaml`, shortened, holds all four claims end to end
//! (the fourth with the motors' default limits, which never bind there); `studies/torque_limits.yaml`, shortened to 2.2 s,
//! holds all four, comparing `dual` with `socp` only (`paper` ignores the limits), and an edit
//! that puts `dual` over a limit fails the fourth.

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use serde_json::Value;

use crate::common::{coload, fresh, root, stderr, study, study_json, sweep};

const SMALL: &str = "base: BASE\nset:\n  duration: 0.3\ngrid:\n  distributor.method: [dual, socp, paper]\n  arms.a1.power_cap: [250]\n";

/// The small study swept once per process (read-only: copy it to edit it).
fn small() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let file = study("claims_small", SMALL);
        let out = fresh("claims_small_out");
        sweep(&file, &out, &["--jobs", "1", "--quiet"], 0);
        out
    })
}

fn read_json(p: &Path) -> Value {
    serde_json::from_slice(&std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))).unwrap()
}

/// The verdicts of `claims.json` in order.
fn verdicts(claims: &Value) -> Vec<String> {
    claims["claims"].as_array().unwrap().iter().map(|c| c["verdict"].as_str().unwrap().to_owned()).collect()
}

/// Each claim's `checked` count, in order.
fn checked_counts(claims: &Value) -> Vec<u64> {
    claims["claims"].as_array().unwrap().iter().map(|c| c["checked"].as_u64().unwrap()).collect()
}

/// The id of the point with `method`.
fn id_of(out: &Path, method: &str) -> String {
    let s = study_json(out);
    s["points"].as_array().unwrap().iter().find(|p| p["method"] == method).unwrap()["id"].as_str().unwrap().to_owned()
}

/// `(t, P_arm)` of a run's series, parsed here (independently of the report's reader).
fn powers(out: &Path, id: &str, arm: &str) -> Vec<(f64, f64)> {
    let text = std::fs::read_to_string(out.join("runs").join(id).join("series.csv")).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let k = head.iter().position(|h| *h == format!("{arm}.power")).unwrap();
    lines.map(|l| l.split(',').collect::<Vec<_>>()).map(|c| (c[0].parse().unwrap(), c[k].parse().unwrap())).collect()
}

fn copy(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).unwrap();
    for e in std::fs::read_dir(from).unwrap().flatten() {
        if e.file_type().unwrap().is_dir() {
            copy(&e.path(), &to.join(e.file_name()));
        } else {
            std::fs::copy(e.path(), to.join(e.file_name())).unwrap();
        }
    }
}

fn edit_summary(out: &Path, id: &str, f: impl FnOnce(&mut Value)) {
    let p = out.join("runs").join(id).join("summary.json");
    let mut v = read_json(&p);
    f(&mut v);
    std::fs::write(&p, serde_json::to_string_pretty(&v).unwrap()).unwrap();
}

fn report(out: &Path) -> Value {
    let o = coload(&["report", &out.to_string_lossy()]);
    assert_eq!(o.status.code(), Some(0), "coload report: {}", stderr(&o));
    read_json(&out.join("claims.json"))
}

#[test]
fn claims_hold_on_a_small_sweep_and_the_differences_are_the_series() {
    let out = small();
    let claims = read_json(&out.join("claims.json"));
    assert_eq!(verdicts(&claims), ["held", "held", "held", "held"], "{claims:#}");
    let checked = checked_counts(&claims);
    // The motors' force ranges (150 / 28 N m) are every arm's default torque limits; they never
    // bind here, so paper stays in the comparisons.
    assert_eq!(checked, [2, 3, 3, 2], "2 comparisons (socp, paper against dual), 3 capped runs, 3 pairs, 2 limited dual/socp runs");
    // The largest per-tick relative power difference of a1, recomputed from the series.
    let (dual, socp) = (id_of(out, "dual"), id_of(out, "socp"));
    let (a, b) = (powers(out, &dual, "a1"), powers(out, &socp, "a1"));
    assert_eq!(a.len(), b.len());
    let peak = a.iter().chain(&b).map(|p| p.1).fold(0.0, f64::max);
    let want = a.iter().zip(&b).map(|(x, y)| (x.1 - y.1).abs() / x.1.max(y.1).max(1e-9 * peak)).fold(0.0, f64::max);
    let c = claims["comparisons"].as_array().unwrap().iter().find(|c| c["compared"] == socp.as_str()).unwrap();
    assert_eq!(c["reference"], dual.as_str());
    assert_eq!(c["ticks"].as_u64(), Some(a.len() as u64));
    let got = c["power_max_rel_diff"]["a1"].as_f64().unwrap();
    assert!((got - want).abs() <= 1e-12 * want.max(1e-300), "a1: report {got:e}, recomputed {want:e}");
    // The cap binds on a1 (250 under its 306 unconstrained peak): the methods agree closely.
    assert!(got < 1e-4, "dual and socp differ by {got:e} on a1");
    // The beliefs are the scene's: no model-error figure.
    assert!(!out.join("figures/model_error.png").exists());
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Methods at the same point") && md.contains("- **held**: the min-power capped methods"), "{md}");
    let html = std::fs::read_to_string(out.join("report.html")).unwrap();
    assert!(html.contains("<h2 id=\"methods-at-the-same-point\">") && html.contains("class=\"claim held\""));
}

#[test]
fn each_claim_fails_on_an_edited_copy_naming_the_worst_case() {
    let out = fresh("claims_edited");
    copy(small(), &out);
    let (dual, socp, paper, base) = (id_of(&out, "dual"), id_of(&out, "socp"), id_of(&out, "paper"), id_of(&out, "unconstrained"));
    // 1: socp's energy 1e-4 relative above dual's (paper untouched).
    edit_summary(&out, &socp, |v| {
        let e = v["total"]["energy"].as_f64().unwrap();
        v["total"]["energy"] = (e * 1.0001).into();
    });
    // 2: paper over a1's cap on a feasible step for 3 ms.
    edit_summary(&out, &paper, |v| v["arms"][1]["time_over_cap_feasible_s"] = 0.003.into());
    // 3: the baseline 1 % above the capped run of least energy.
    let energies: Vec<f64> = [&dual, &socp, &paper].iter().map(|id| read_json(&out.join("runs").join(id).join("summary.json"))["total"]["energy"].as_f64().unwrap()).collect();
    let lowest = energies.iter().copied().fold(f64::INFINITY, f64::min);
    edit_summary(&out, &base, |v| v["total"]["energy"] = (lowest * 1.01).into());
    let claims = report(&out);
    assert_eq!(verdicts(&claims), ["not_held", "not_held", "not_held", "held"], "{claims:#}");
    let worst: Vec<&str> = claims["claims"].as_array().unwrap().iter().map(|c| c["worst"].as_str().unwrap()).collect();
    assert!(worst[0].contains(&socp) && worst[0].contains(&dual), "{}", worst[0]);
    assert!(worst[1].contains(&paper) && worst[1].contains("arm a1") && worst[1].contains("0.00300 s"), "{}", worst[1]);
    assert!(worst[2].contains(&base), "{}", worst[2]);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert_eq!(md.matches("- **NOT HELD**").count(), 3, "{md}");
}

#[test]
fn a_power_edit_in_one_series_shows_as_its_relative_difference() {
    let out = fresh("claims_series");
    copy(small(), &out);
    let (dual, socp) = (id_of(&out, "dual"), id_of(&out, "socp"));
    // Double a0's power at one tick of socp's series: the difference there is 1/2 relative.
    let path = out.join("runs").join(&socp).join("series.csv");
    let text = std::fs::read_to_string(&path).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_owned).collect();
    let k = lines[0].split(',').position(|h| h == "a0.power").unwrap();
    let mut cells: Vec<String> = lines[10].split(',').map(str::to_owned).collect();
    let p: f64 = cells[k].parse().unwrap();
    assert!(p > 1.0, "a0 carries load: {p}");
    cells[k] = (2.0 * p).to_string();
    lines[10] = cells.join(",");
    std::fs::write(&path, lines.join("\n") + "\n").unwrap();
    let claims = report(&out);
    let c = claims["comparisons"].as_array().unwrap().iter().find(|c| c["compared"] == socp.as_str()).unwrap();
    assert_eq!(c["reference"], dual.as_str());
    let got = c["power_max_rel_diff"]["a0"].as_f64().unwrap();
    assert!((got - 0.5).abs() < 1e-3, "a0: {got}");
    // The summaries are untouched: the energy claim still holds.
    assert_eq!(verdicts(&claims)[0], "held");
}

/// The shipped `studies/<name>.yaml` with every point shortened to `duration` s (its `set:`
/// gains the duration; its base resolved from this checkout), swept into a fresh folder
/// `<tag>/out`, which is returned.
fn sweep_shortened(name: &str, duration: f64, tag: &str) -> PathBuf {
    let text = std::fs::read_to_string(root().join(format!("studies/{name}.yaml"))).unwrap();
    assert!(text.contains("base: ../experiments/") && text.contains("\nset:\n"), "the shipped study {name} changed shape");
    let exp = root().join("experiments");
    let text = text.replace("base: ../experiments/", &format!("base: {}/", exp.display())).replace("\nset:\n", &format!("\nset:\n  duration: {duration}\n"));
    let dir = fresh(tag);
    let file = dir.join(format!("{tag}.yaml"));
    std::fs::write(&file, text).unwrap();
    let out = dir.join("out");
    sweep(&file, &out, &["--jobs", "1", "--quiet"], 0);
    out
}

#[test]
fn shortened_caps_study_holds_its_four_claims() {
    let out = sweep_shortened("caps_vs_unconstrained", 0.6, "caps_short");
    let claims = read_json(&out.join("claims.json"));
    assert_eq!(verdicts(&claims), ["held", "held", "held", "held"], "{claims:#}");
    let checked = checked_counts(&claims);
    // 6 caps: paper and socp against dual at each; 18 capped runs; 18 pairs; the dual and socp
    // runs (12) with the motors' default limits, less those with infeasible caps (named, not
    // checked).
    assert_eq!(checked[..3], [12, 18, 18]);
    assert!((1..12).contains(&checked[3]), "{checked:?}");
    // The infeasible caps (20 and 5) were infeasible on some steps, so claim 2 had work.
    let rows = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    let infeasible: u64 = rows.lines().map(|l| serde_json::from_str::<Value>(l).unwrap()["infeasible_steps"].as_u64().unwrap_or(0)).sum();
    assert!(infeasible > 0, "no infeasible step in the shortened study");
}

/// `studies/torque_limits.yaml` shortened to 2.2 s (the limits first bind at 1.81 s, on a1,
/// in an unconstrained run), as a sweep.
fn torque_study() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| sweep_shortened("torque_limits", 2.2, "torque_short"))
}

#[test]
fn shortened_torque_limits_study_holds_four_claims_without_paper_in_the_comparisons() {
    let out = torque_study();
    let claims = read_json(&out.join("claims.json"));
    assert_eq!(verdicts(&claims), ["held", "held", "held", "held"], "{claims:#}");
    let checked = checked_counts(&claims);
    // 2 caps: socp against dual at each (paper left out); 6 capped runs; 6 pairs; 4 limited
    // dual/socp runs.
    assert_eq!(checked, [2, 6, 6, 4], "{claims:#}");
    for c in claims["comparisons"].as_array().unwrap() {
        assert!(c["reference_method"] != "paper" && c["compared_method"] != "paper", "paper compared although it went over a limit: {c}");
    }
    // The limits bind in the shortened study: `paper` (which ignores them) goes over one,
    // and the limits cost energy beyond the caps (dual above its unconstrained twin).
    let rows: Vec<Value> = std::fs::read_to_string(out.join("results.jsonl")).unwrap().lines().map(|l| serde_json::from_str(l).unwrap()).collect();
    let paper: Vec<&Value> = rows.iter().filter(|r| r["method"] == "paper").collect();
    assert_eq!(paper.len(), 2);
    for id in paper.iter().map(|r| r["point"].as_str().unwrap()) {
        let s = read_json(&out.join("runs").join(id).join("summary.json"));
        let over: f64 = s["arms"].as_array().unwrap().iter().map(|a| a["time_over_torque_limit_s"].as_f64().unwrap()).sum();
        assert!(over > 0.0, "{id}: paper never over a limit, so the limits do not bind");
    }
    // `dual` holds the limits and they bind: the largest torque utilisation in its series is 1.
    for id in rows.iter().filter(|r| r["method"] == "dual").map(|r| r["point"].as_str().unwrap()) {
        let text = std::fs::read_to_string(out.join("runs").join(id).join("series.csv")).unwrap();
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let cols: Vec<usize> = (0..head.len()).filter(|&i| head[i].ends_with(".torque_utilisation")).collect();
        assert_eq!(cols.len(), 3, "{head:?}");
        let peak = lines.flat_map(|l| {
            let c: Vec<&str> = l.split(',').collect();
            cols.iter().map(move |&i| c[i].parse::<f64>().unwrap()).collect::<Vec<_>>()
        }).fold(0.0, f64::max);
        assert!(peak > 1.0 - 1e-9 && peak <= 1.0 + 1e-9, "{id}: dual's peak torque utilisation {peak}");
    }
}

#[test]
fn dual_over_a_torque_limit_fails_the_fourth_claim() {
    let out = fresh("torque_edited");
    copy(torque_study(), &out);
    let dual = study_json(&out)["points"].as_array().unwrap().iter().find(|p| p["method"] == "dual").unwrap()["id"].as_str().unwrap().to_owned();
    edit_summary(&out, &dual, |v| v["arms"][2]["time_over_torque_limit_s"] = 0.004.into());
    let claims = report(&out);
    assert_eq!(verdicts(&claims)[3], "not_held", "{claims:#}");
    let worst = claims["claims"][3]["worst"].as_str().unwrap();
    assert!(worst.contains(&dual) && worst.contains("arm a2") && worst.contains("0.00400 s"), "{worst}");
}

#[test]
fn a_paper_run_within_the_limits_is_compared_and_its_other_optimum_shows() {
    // Pretend paper's runs never went over a limit: they join the comparisons, and since they
    // did solve the problem without the box, their energy differs from dual's (claim 1 fails).
    let out = fresh("torque_paper_kept");
    copy(torque_study(), &out);
    let s = study_json(&out);
    let paper: Vec<String> = s["points"].as_array().unwrap().iter().filter(|p| p["method"] == "paper").map(|p| p["id"].as_str().unwrap().to_owned()).collect();
    for id in &paper {
        edit_summary(&out, id, |v| {
            for a in v["arms"].as_array_mut().unwrap() {
                a["time_over_torque_limit_s"] = 0.0.into();
            }
        });
    }
    let claims = report(&out);
    let compared: Vec<&str> = claims["comparisons"].as_array().unwrap().iter().map(|c| c["compared_method"].as_str().unwrap()).collect();
    assert_eq!(compared.iter().filter(|m| **m == "paper").count(), 2, "{compared:?}");
    assert_eq!(verdicts(&claims)[0], "not_held", "{claims:#}");
    assert!(paper.iter().any(|id| claims["claims"][0]["worst"].as_str().unwrap().contains(id.as_str())), "{claims:#}");
}

#[test]
fn a_clamped_baseline_is_named_not_checked_by_the_third_claim() {
    // A baseline whose actuators clamped (its plan was not applied, the states part) may use
    // more energy than the capped run: claim 3 names the pair instead of failing on it.
    let out = fresh("torque_clamped_base");
    copy(torque_study(), &out);
    let s = study_json(&out);
    let points = s["points"].as_array().unwrap();
    let dual = points.iter().find(|p| p["method"] == "dual").unwrap();
    let base = dual["baseline"].as_str().unwrap().to_owned();
    let dual = dual["id"].as_str().unwrap().to_owned();
    let e = read_json(&out.join("runs").join(&dual).join("summary.json"))["total"]["energy"].as_f64().unwrap();
    edit_summary(&out, &base, |v| {
        v["total"]["energy"] = (e * 1.3).into();
        v["arms"][0]["clamped_steps"] = 7.into();
    });
    let claims = report(&out);
    assert_eq!(verdicts(&claims)[2], "held", "{claims:#}");
    let worst = claims["claims"][2]["worst"].as_str().unwrap();
    assert!(worst.contains("not checked (actuators clamped") && worst.contains(&dual), "{worst}");
    // Without the clamp the same energies fail the claim.
    edit_summary(&out, &base, |v| v["arms"][0]["clamped_steps"] = 0.into());
    assert_eq!(verdicts(&report(&out))[2], "not_held");
}
