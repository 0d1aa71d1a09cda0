//! `code_version` in `study.json`: `coload <version> <git describe>`, the describe part set by
//! build.rs from the checkout's git, so two builds never mix in one study folder.

use std::process::Command;

use crate::common::{fresh, root, study_json, sweep};

/// `git ARGS` in the checkout, when git and a `.git` are there.
fn git(args: &[&str]) -> Option<String> {
    let o = Command::new("git").arg("-C").arg(root()).args(args).output().ok()?;
    o.status.success().then(|| String::from_utf8_lossy(&o.stdout).trim().to_owned())
}

#[test]
fn a_sweep_records_the_commit_it_was_built_from() {
    if !root().join(".git").exists() {
        eprintln!("SKIPPED: {} has no .git, so the build records `unknown` as its commit", root().display());
        return;
    }
    let Some(head) = git(&["rev-parse", "HEAD"]) else {
        eprintln!("SKIPPED: `git rev-parse HEAD` fails in {} (git missing?)", root().display());
        return;
    };
    let out = fresh("version");
    let dir = fresh("version_study");
    let file = dir.join("study.yaml");
    let base = root().join("experiments/tri_arm_capped.yaml");
    std::fs::write(&file, format!("base: {}\nset:\n  duration: 0.02\ngrid:\n  distributor.method: [dual]\n", base.display())).unwrap();
    sweep(&file, &out, &["--jobs", "1", "--no-report"], 0);
    let version = study_json(&out)["code_version"].as_str().unwrap().to_owned();
    let describe = version.strip_prefix(concat!("coload ", env!("CARGO_PKG_VERSION"), " ")).unwrap_or_else(|| panic!("code_version {version:?}"));
    assert_ne!(describe, "unknown", "build.rs did not set COLOAD_GIT_DESCRIBE");
    // `git describe --always --dirty`: [TAG-N-g]HASH[-dirty], HASH abbreviating HEAD's.
    let clean = describe.strip_suffix("-dirty").unwrap_or(describe);
    let hash = clean.rsplit_once("-g").map_or(clean, |(_, h)| h);
    assert!(hash.len() >= 7 && head.starts_with(hash), "code_version {version:?} names no abbreviation of HEAD {head}");
}
