//! A killed sweep leaves complete points and removable partial ones; the same command
//! again skips the complete points and redoes the rest, so every point completes once.
//! Ctrl-C stops every worker and removes the partial points itself.

use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{fresh, partials, point_dirs, stdout, study, sweep};

const STUDY: &str = "base: BASE\nset: {duration: 1.5}\nbaseline: none\ngrid:\n  arms.a1.power_cap: [300, 330, 360]\n";

fn start(file: &Path, out: &Path, jobs: &str) -> Child {
    Command::new(env!("CARGO_BIN_EXE_coload"))
        .args(["sweep", &file.to_string_lossy(), "--out", &out.to_string_lossy(), "--jobs", jobs])
        .env("CI", "1")
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap()
}

/// Wait until `cond` holds, failing after two minutes (a guard against a hang, not a timing).
fn wait(what: &str, child: &mut Child, cond: impl Fn() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        if let Ok(Some(status)) = child.try_wait() {
            panic!("the sweep ended ({status}) before {what}");
        }
        assert!(t0.elapsed() < Duration::from_secs(120), "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(20));
    }
}

fn complete(out: &Path) -> Vec<String> {
    point_dirs(out).into_iter().filter(|d| out.join("runs").join(d).join("point.json").is_file()).collect()
}

#[test]
fn a_killed_sweep_resumes_and_every_point_completes_once() {
    let file = study("killed", STUDY);
    let out = fresh("killed_out");
    let mut child = start(&file, &out, "1");
    // One point complete and the next one under way.
    wait("a complete point and a partial one", &mut child, || complete(&out).len() == 1 && partials(&out).len() == 1 && out.join("runs/.partial").join(&partials(&out)[0]).join(".coload.lock").is_file());
    child.kill().unwrap(); // SIGKILL: nothing is cleaned up
    child.wait().unwrap();
    let first = complete(&out);
    assert_eq!(first.len(), 1, "{:?}", point_dirs(&out));
    let left = partials(&out);
    assert_eq!(left.len(), 1, "{left:?}");
    assert!(left[0].ends_with(&format!("-{}", child.id())), "{left:?}: a partial folder names its process");
    let kept = std::fs::read(out.join("runs").join(&first[0]).join("point.json")).unwrap();
    // The same command again.
    let o = sweep(&file, &out, &["--jobs", "1"], 0);
    assert!(stdout(&o).contains("sweep: 3 points: 3 completed; 1 were complete before this sweep"), "{}", stdout(&o));
    assert_eq!(complete(&out).len(), 3);
    assert_eq!(point_dirs(&out).len(), 3);
    assert!(partials(&out).is_empty(), "{:?}", partials(&out));
    // The complete point was not run again.
    assert_eq!(std::fs::read(out.join("runs").join(&first[0]).join("point.json")).unwrap(), kept);
}

#[test]
fn ctrl_c_stops_every_worker_and_leaves_only_complete_points() {
    let file = study("sigint", STUDY);
    let out = fresh("sigint_out");
    let mut child = start(&file, &out, "2");
    wait("two points under way", &mut child, || partials(&out).len() == 2 && partials(&out).iter().all(|p| out.join("runs/.partial").join(p).join(".coload.lock").is_file()));
    let kill = Command::new("kill").args(["-INT", &child.id().to_string()]).status().expect("kill(1)");
    assert!(kill.success());
    let o = child.wait_with_output().unwrap();
    assert_eq!(o.status.code(), Some(130), "{}\n{}", stdout(&o), String::from_utf8_lossy(&o.stderr));
    assert!(stdout(&o).contains("interrupted"), "{}", stdout(&o));
    assert!(partials(&out).is_empty(), "{:?}", partials(&out));
    assert_eq!(point_dirs(&out), complete(&out), "only complete points are left");
    assert!(complete(&out).len() < 3);
    sweep(&file, &out, &["--resume", "--jobs", "2"], 0);
    assert_eq!(complete(&out).len(), 3);
}
