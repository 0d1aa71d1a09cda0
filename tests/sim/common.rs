//! Helpers shared by the `sim` tests that run the harness: paths in the checkout, the
//! `coload` binary, fresh output folders, and Python's independent MCAP reader (`.pytools`).
#![cfg(feature = "sim")]

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

/// The checkout (`CARGO_MANIFEST_DIR`).
pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The shipped experiment `experiments/{name}.yaml`.
pub fn experiment(name: &str) -> PathBuf {
    root().join("experiments").join(format!("{name}.yaml"))
}

/// A command running the `coload` binary built for these tests.
pub fn coload() -> Command {
    Command::new(env!("CARGO_BIN_EXE_coload"))
}

/// A fresh, empty folder for one test in the system's temporary folder, named after this
/// process and `tag`. Tests run in parallel, so every test of the binary needs its own tag.
pub fn out_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("coload_sim_{}_{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// The Python of `.pytools/`, installed (once per process) by `scripts/install_pytools.sh`.
pub fn python() -> &'static Path {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let out = Command::new("bash").arg(root().join("scripts/install_pytools.sh")).output().expect("install_pytools.sh");
        assert!(out.status.success(), "install_pytools.sh: {}", String::from_utf8_lossy(&out.stderr));
        root().join(".pytools/bin/python")
    })
}

/// Python's reader on `file`: its JSON report (panics with the problems on failure).
pub fn python_check(file: &Path) -> serde_json::Value {
    let out = Command::new(python()).arg(root().join("scripts/check_mcap.py")).arg(file).output().unwrap();
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap_or(serde_json::Value::Null);
    assert!(out.status.success(), "check_mcap.py failed on {}: {}\n{}", file.display(), report, String::from_utf8_lossy(&out.stderr));
    report
}

/// Wait until `file` holds at least `bytes` bytes while `child` (the run writing it) runs,
/// failing the test after `limit`, or at once with the run's stderr if it ended first.
pub fn wait_for_size(child: &mut std::process::Child, file: &Path, bytes: u64, limit: std::time::Duration) {
    let t0 = std::time::Instant::now();
    while std::fs::metadata(file).map_or(0, |m| m.len()) < bytes {
        if let Ok(Some(status)) = child.try_wait() {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                let _ = std::io::Read::read_to_string(&mut e, &mut err);
            }
            panic!("the run writing {} ended ({status}) before the file reached {bytes} bytes: {err}", file.display());
        }
        let len = std::fs::metadata(file).map_or(0, |m| m.len());
        assert!(t0.elapsed() < limit, "{} did not reach {bytes} bytes in {limit:?} ({len} bytes; the run is still going)", file.display());
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// `coload run` of the circle for 600 s of sim time into `dir`, in the background (a run to
/// signal, kill or contend with).
pub fn spawn_long_run(dir: &Path) -> std::process::Child {
    coload()
        .args(["run", experiment("tri_arm_circle").to_str().unwrap(), "--quiet", "--out", dir.to_str().unwrap(), "--duration", "600"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap()
}
