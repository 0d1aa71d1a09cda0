//! How `coload run` ends when the world intervenes (issue 9, part 4): SIGTERM and SIGHUP are
//! handled like Ctrl-C (summary and finished MCAP, exit 128 + the signal); two runs into one
//! folder are refused while the first holds it; a disk that fills up mid-run gives status
//! `disk_full` and exit 8, prints the figures anyway, names the recording's failure and when,
//! and leaves an earlier `summary.json` whole (the summary is written atomically).
#![cfg(feature = "sim")]

use std::process::Command;
use std::time::Duration;

use crate::common::{coload, experiment, out_dir, python_check, spawn_long_run, wait_for_size};


fn signal_finishes_the_run(sig: &str, code: i32, name: &str) {
    let dir = out_dir(&format!("sig{sig}"));
    let file = dir.join("run.mcap");
    let mut child = spawn_long_run(&dir);
    wait_for_size(&mut child, &file, 300_000, Duration::from_secs(120));
    assert!(Command::new("kill").args([&format!("-{sig}"), &child.id().to_string()]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(code), "SIG{sig}: {}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    assert!(summary["reason"].as_str().unwrap().contains(name), "{}", summary["reason"]);
    let py = python_check(&file);
    assert_eq!(py["has_summary"], true, "the recording is finished");
}

#[test]
fn sigterm_finishes_the_run_like_ctrl_c() {
    signal_finishes_the_run("TERM", 143, "SIGTERM");
}

#[test]
fn sighup_finishes_the_run_like_ctrl_c() {
    signal_finishes_the_run("HUP", 129, "SIGHUP");
}

#[test]
fn a_signal_during_a_long_settle_stops_it_there() {
    // 1000 s of settle (10^6 steps, tens of seconds of wall time): the signal lands in the
    // settle, which used to run to its end before the run loop looked at the signal.
    let dir = out_dir("sigsettle");
    let mut child = coload()
        .args(["run", experiment("tri_arm_capped").to_str().unwrap(), "--quiet", "--out", dir.to_str().unwrap(), "--duration", "0.1", "--set", "control.settle=1000"])
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    std::thread::sleep(Duration::from_millis(1500));
    assert!(child.try_wait().unwrap().is_none(), "the run ended before the signal");
    assert!(Command::new("kill").args(["-TERM", &child.id().to_string()]).status().unwrap().success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(out.status.code(), Some(143), "{}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["status"], "interrupted");
    assert_eq!(summary["stopped_while_settling"], true, "{summary}");
    assert!(summary["reason"].as_str().unwrap().contains("SIGTERM while settling"), "{}", summary["reason"]);
    let py = python_check(&dir.join("run.mcap"));
    assert_eq!(py["has_summary"], true, "the recording is finished");
}

#[test]
fn a_second_run_into_a_folder_in_use_is_refused() {
    let dir = out_dir("busy");
    let file = dir.join("run.mcap");
    let mut first = spawn_long_run(&dir);
    wait_for_size(&mut first, &file, 100_000, Duration::from_secs(120));
    let out = coload()
        .args(["run", experiment("tri_arm_capped").to_str().unwrap(), "--quiet", "--duration", "0.1", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let size_after = std::fs::metadata(&file).unwrap().len();
    assert_eq!(out.status.code(), Some(2), "{}", String::from_utf8_lossy(&out.stdout));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("another coload run") && err.contains(&format!("process {}", first.id())) && err.contains("--out"), "{err}");
    // The first run's recording is intact and still growing: the second touched nothing.
    wait_for_size(&mut first, &file, size_after + 50_000, Duration::from_secs(120));
    first.kill().unwrap();
    let _ = first.wait();
    // Once the first has ended, the folder can be used again.
    let out = coload()
        .args(["run", experiment("tri_arm_capped").to_str().unwrap(), "--quiet", "--duration", "0.05", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(0), "{}", String::from_utf8_lossy(&out.stderr));
}

/// `unshare -rm` (util-linux): a private mount namespace in which a small tmpfs can be mounted
/// without privileges. `None` when this machine does not allow it.
fn unshare_works() -> Option<()> {
    let ok = Command::new("unshare").args(["-rm", "sh", "-c", "d=$(mktemp -d) && mount -t tmpfs -o size=64k none $d"]).status().ok()?.success();
    ok.then_some(())
}

#[test]
fn a_disk_that_fills_up_mid_run_is_disk_full_with_the_figures_printed() {
    if unshare_works().is_none() {
        eprintln!("SKIPPED a_disk_that_fills_up_mid_run: `unshare -rm` with a tmpfs mount is not allowed on this machine");
        return;
    }
    let dir = out_dir("tmpfs");
    let mnt = dir.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    // Inside a 1 MiB tmpfs: a short run that fits (its summary is the "earlier good one"),
    // then a 20 s run (about 7 MB of MCAP) into the same folder; the results are copied out
    // before the namespace (and its tmpfs) goes away.
    let bin = env!("CARGO_BIN_EXE_coload");
    let circle = experiment("tri_arm_circle");
    let script = format!(
        "set -e; mount -t tmpfs -o size=1m none {m}; \
         {bin} run {c} --quiet --duration 0.05 --out {m}/run > /dev/null; cp {m}/run/summary.json {d}/before.json; \
         set +e; {bin} run {c} --quiet --duration 20 --format json --out {m}/run > {d}/stdout.json 2> {d}/stderr.txt; echo $? > {d}/code; \
         cp {m}/run/summary.json {d}/after.json; {bin} inspect {m}/run/run.mcap --format json > {d}/inspect.json",
        m = mnt.display(),
        d = dir.display(),
        c = circle.display()
    );
    let st = Command::new("unshare").args(["-rm", "sh", "-c", &script]).status().unwrap();
    assert!(st.success(), "the script failed");
    let code = std::fs::read_to_string(dir.join("code")).unwrap();
    let stderr = std::fs::read_to_string(dir.join("stderr.txt")).unwrap();
    assert_eq!(code.trim(), "8", "exit code of a full disk; stderr: {stderr}");
    // The figures are printed whatever happened to the files.
    let printed: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("stdout.json")).unwrap()).expect("the summary is printed as JSON");
    assert_eq!(printed["status"], "disk_full");
    let reason = printed["reason"].as_str().unwrap();
    assert!(reason.contains("No space left") && reason.contains("recording failed at t = ") && reason.contains("disk is full"), "{reason}");
    assert!(printed["steps"].as_u64().unwrap() > 0 && printed["tracking"].is_object());
    // summary.json is whole: the new one if it fitted, else the earlier one untouched.
    let after: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("after.json")).unwrap()).expect("summary.json is valid JSON");
    let before: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("before.json")).unwrap()).unwrap();
    assert!(after == before || after["status"] == "disk_full", "{after}");
    if after == before {
        assert!(stderr.contains("cannot write the summary"), "{stderr}");
    }
    // The recording up to the failure is readable.
    let ins: serde_json::Value = serde_json::from_slice(&std::fs::read(dir.join("inspect.json")).unwrap()).unwrap_or(serde_json::Value::Null);
    assert!(ins.is_object(), "inspect read the cut recording");
}

#[test]
fn gains_unstable_at_the_timestep_are_warned_even_when_the_run_completes() {
    // kp dt^2 = 1000 at 1 ms: too short to diverge in 0.02 s, so the run completes, with
    // meaningless powers; the summary says why before anyone reads them, and --strict fails.
    let dir = out_dir("unstable_gains");
    let o = coload()
        .args(["run", experiment("tri_arm_circle").to_str().unwrap(), "--quiet", "--format", "json", "--strict"])
        .args(["--set", "control.feedback.position.kp=1e9", "--duration", "0.02", "--set", "record.mcap=false", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(s["status"], "completed", "{s}");
    assert_eq!(o.status.code(), Some(7), "--strict with a warning");
    let w = s["warnings"].as_array().unwrap();
    let gains = w.iter().find(|w| w["kind"] == "unstable_gains").unwrap_or_else(|| panic!("no unstable_gains warning: {w:?}"));
    assert_eq!(gains["steps"], 0);
    let msg = gains["message"].as_str().unwrap();
    assert!(msg.contains("control.feedback: the feedback is unstable at this timestep: kp dt^2 = 1000.000"), "{msg}");
    assert!(msg.contains("lower control.feedback or the timestep"), "{msg}");
    // The shipped gains are not warned.
    let o = coload()
        .args(["run", experiment("tri_arm_circle").to_str().unwrap(), "--quiet", "--format", "json"])
        .args(["--duration", "0.02", "--set", "record.mcap=false", "--out", dir.join("ok").to_str().unwrap()])
        .output()
        .unwrap();
    let s: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(s["warnings"].as_array().unwrap().iter().all(|w| w["kind"] != "unstable_gains"), "{s}");
}
