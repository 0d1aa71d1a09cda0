//! Merging a study's folders: shards written apart report as one; a missing or duplicated
//! point, or a folder of another study, is an error that lists them (`--partial` reports
//! what is there and says so at the top).

use super::common::*;
use super::complete::{report, reported};

/// A copy of the fixture study holding only the runs of points `keep` (indices).
fn shard(tag: &str, keep: &[usize]) -> std::path::PathBuf {
    let dir = out_dir(tag);
    std::fs::copy(study().join("study.json"), dir.join("study.json")).unwrap();
    for p in points().iter().filter(|p| keep.contains(&p.index)) {
        copy_dir(&study().join("runs").join(&p.id), &dir.join("runs").join(&p.id));
    }
    dir
}

fn stderr(o: &std::process::Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn shards_written_apart_report_as_the_whole_study() {
    let (a, b) = (shard("shard_a", &[0, 2]), shard("shard_b", &[1, 3]));
    let out = out_dir("shards_out");
    let o = report(&[&a, &b], &out, &[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let whole = std::fs::read_to_string(reported().join("results.csv")).unwrap();
    assert_eq!(std::fs::read_to_string(out.join("results.csv")).unwrap(), whole, "the same rows as one folder's");
    assert_eq!(std::fs::read(out.join("paired.tex")).unwrap(), std::fs::read(reported().join("paired.tex")).unwrap());
}

#[test]
fn a_missing_point_is_listed_and_refused_unless_partial() {
    let gone = &points()[3];
    let dir = shard("missing", &[0, 1, 2]);
    // A run that had not finished (no point.json) and the sweep's scratch folder are not runs.
    std::fs::create_dir_all(dir.join("runs/.partial/x-1")).unwrap();
    let out = out_dir("missing_out");
    let o = report(&[&dir], &out, &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains("1 of 4 points did not run") && e.contains(&gone.id) && e.contains("--partial"), "{e}");
    assert!(!out.join("results.csv").exists(), "nothing is written for a study that is not whole");
    let o = report(&[&dir], &out, &["--partial"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("partial report"), "{}", stderr(&o));
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let first = md.lines().find(|l| !l.is_empty() && !l.starts_with('#')).unwrap();
    assert!(first.starts_with("**PARTIAL REPORT") && first.contains(&gone.id), "{first}");
    assert!(std::fs::read_to_string(out.join("report.html")).unwrap().contains("id=\"partial\""));
    let (_, rows) = read_csv(&out.join("results.csv"));
    assert_eq!(rows.len(), 3);
}

#[test]
fn a_point_that_ran_twice_is_listed() {
    let (a, b) = (shard("dup_a", &[0, 1, 2, 3]), shard("dup_b", &[1]));
    let o = report(&[&a, &b], &out_dir("dup_out"), &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    let id = &points()[1].id;
    assert!(e.contains("1 points ran more than once") && e.contains(id) && e.contains(&b.display().to_string()), "{e}");
    // The same folder given twice is one folder, not a duplicate.
    let o = report(&[&a, &a], &out_dir("dup_same"), &[]);
    assert!(o.status.success(), "{}", stderr(&o));
}

#[test]
fn folders_of_different_studies_are_refused_naming_both() {
    let a = shard("other_a", &[0, 1]);
    let b = shard("other_b", &[2, 3]);
    let other = "0".repeat(64);
    std::fs::write(b.join("study.json"), serde_json::to_string(&study_json(&other)).unwrap()).unwrap();
    let o = report(&[&a, &b], &out_dir("other_out"), &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains(&a.join("study.json").display().to_string()) && e.contains(&b.join("study.json").display().to_string()), "{e}");
    assert!(e.contains(SHA) && e.contains(&other) && e.contains("different studies"), "{e}");
}

#[test]
fn a_run_of_another_study_is_refused() {
    let dir = shard("foreign", &[0, 1, 2, 3]);
    let p = dir.join("runs").join(&points()[2].id).join("point.json");
    let text = std::fs::read_to_string(&p).unwrap().replace(SHA, &"1".repeat(64));
    std::fs::write(&p, text).unwrap();
    let o = report(&[&dir], &out_dir("foreign_out"), &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains(&points()[2].id) && e.contains("belongs to study"), "{e}");
}

#[test]
fn a_folder_without_a_study_says_what_it_needs() {
    let dir = out_dir("no_study");
    let o = report(&[&dir], &out_dir("no_study_out"), &[]);
    assert_eq!(o.status.code(), Some(2));
    let e = stderr(&o);
    assert!(e.contains(&dir.join("study.json").display().to_string()) && e.contains("coload sweep --out"), "{e}");
}
