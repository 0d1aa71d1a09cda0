//! Helpers shared by the test modules that run the `coload` binary on experiment fixtures.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// `tests/data/experiments/NAME`.
pub fn fixture(name: &str) -> PathBuf {
    [env!("CARGO_MANIFEST_DIR"), "tests", "data", "experiments", name].iter().collect()
}

/// A fresh, empty temporary folder for one test (`temp_dir()/coload-experiment-PID-TEST`;
/// TEST unique within this test binary), removed again when dropped.
pub struct TempDir(pub PathBuf);

impl TempDir {
    pub fn new(test: &str) -> TempDir {
        let dir = std::env::temp_dir().join(format!("coload-experiment-{}-{test}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("create the temporary folder");
        TempDir(dir)
    }
}

impl Drop for TempDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// `coload run FIXTURE --out TMP/out -q ARGS..`, from inside `TMP` (so that nothing lands in
/// the source tree even if `--out` were ignored). Returns the output, the `--out` folder and
/// the guard of `TMP`.
pub fn run(test: &str, name: &str, args: &[&str]) -> (Output, PathBuf, TempDir) {
    let tmp = TempDir::new(test);
    let out_dir = tmp.0.join("out");
    let out = Command::new(env!("CARGO_BIN_EXE_coload"))
        .arg("run")
        .arg(fixture(name))
        .arg("--out")
        .arg(&out_dir)
        .arg("-q")
        .args(args)
        .current_dir(&tmp.0)
        .output()
        .expect("run coload");
    (out, out_dir, tmp)
}

/// The process's standard error as text.
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}
