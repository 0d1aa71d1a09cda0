//! Short versions of every shipped experiment, run through the library exactly as `coload run`
//! does, with the figures issue 4 asks for: tracking, planned-vs-transmitted wrenches (MuJoCo's
//! weld forces are the oracle), the native model against `mj_inverse`, and the caps.
#![cfg(feature = "sim")]

use std::path::{Path, PathBuf};

use coload::distributor::Method;
use coload::experiment::Experiment;
use coload::report::summary::{RunStatus, RunSummary};
use coload::sim::run::McapObserver;
use coload::sim::run::{Observer, RunOptions, run};
use coload::sim::run::plan;

use crate::common::{coload, experiment, out_dir, root};

/// Run `file` for `duration` s (None: as written), optionally with another method, recording
/// to MCAP in a fresh folder.
fn run_short(file: &Path, duration: Option<f64>, method: Option<Method>, tag: &str) -> (RunSummary, PathBuf) {
    let mut exp = Experiment::load(file).unwrap_or_else(|e| panic!("{e}"));
    if let Some(d) = duration {
        exp.spec.duration = d;
    }
    if let Some(m) = method {
        exp.spec.distributor.method = m;
    }
    let dir = out_dir(tag);
    let plan = plan(exp, Some(&dir)).unwrap_or_else(|e| panic!("{e}"));
    let mut obs = McapObserver::new(dir.join("run.mcap"));
    let summary = run(&plan, Some(&mut obs as &mut dyn Observer), RunOptions::default()).unwrap();
    println!("{}", coload::report::summary::render_table(&summary));
    (summary, dir)
}

fn assert_agreement(s: &RunSummary) {
    assert_eq!(s.status, RunStatus::Completed, "{:?}", s.reason);
    assert!(s.model_agreement.as_ref().unwrap().max_rel_error <= 1e-8, "model agreement {:e}", s.model_agreement.as_ref().unwrap().max_rel_error);
    assert!(s.model_agreement.as_ref().unwrap().ticks > 0 && s.wrench_agreement.as_ref().unwrap().ticks > 0);
    assert!(s.wrench_agreement.as_ref().unwrap().rms_rel_error <= 0.02, "wrench agreement rms {:e}", s.wrench_agreement.as_ref().unwrap().rms_rel_error);
}

#[test]
fn tri_arm_circle_meets_the_issue_figures() {
    // 3 s: the 2 s ramp and one second at full speed (0.079 m/s, 0.079 m/s^2 centripetal).
    let (s, dir) = run_short(&experiment("tri_arm_circle"), Some(3.0), None, "circle");
    assert_agreement(&s);
    assert!(s.tracking.as_ref().unwrap().position_rms_m <= 1e-3, "position rms {}", s.tracking.as_ref().unwrap().position_rms_m);
    assert!(s.tracking.as_ref().unwrap().orientation_rms_rad <= 0.01, "orientation rms {}", s.tracking.as_ref().unwrap().orientation_rms_rad);
    assert_eq!(s.steps, 3000);
    assert!((s.sim_time_s - 3.0).abs() < 1e-9);
    assert_eq!(s.wrench_agreement.as_ref().unwrap().ticks, 300);
    assert_eq!(s.solver.method, "dual");
    assert_eq!(s.solver.infeasible_steps, 0);
    let (med, p99, max) = (s.solver.median_ns.unwrap(), s.solver.p99_ns.unwrap(), s.solver.max_ns.unwrap());
    assert!(med > 0 && med <= p99 && p99 <= max);
    // The object moved: the arms worked against gravity and motion.
    for a in &s.arms {
        let (peak, mean, energy) = (a.power_peak.unwrap(), a.power_mean.unwrap(), a.energy.unwrap());
        assert!(peak > mean && mean > 0.0 && energy > 0.0, "{a:?}");
    }
    assert!(s.files.iter().any(|f| f == "run.mcap"));
    assert!(dir.join("run.mcap").is_file());
}

#[test]
fn tri_arm_capped_respects_the_cap_where_it_binds() {
    let file = experiment("tri_arm_capped");
    let (capped, _) = run_short(&file, Some(4.0), None, "capped");
    assert_agreement(&capped);
    let a1 = capped.arms.iter().find(|a| a.name == "a1").unwrap();
    let cap = a1.power_cap.unwrap();
    // The cap binds (the peak sits on it) and no feasible step exceeds it.
    assert!(a1.power_peak.unwrap() >= cap * 0.999 && a1.power_peak.unwrap() <= cap * (1.0 + 1e-6), "a1 peak {} cap {cap}", a1.power_peak.unwrap());
    for a in &capped.arms {
        assert_eq!(a.time_over_cap_s, Some(0.0), "{} over its cap", a.name);
    }
    assert_eq!(capped.solver.infeasible_steps, 0);
    // Unconstrained on the same path exceeds a1's cap for part of the run: the cap matters.
    let (free, _) = run_short(&file, Some(4.0), Some(Method::Unconstrained), "capped_free");
    let a1_free = free.arms.iter().find(|a| a.name == "a1").unwrap();
    assert!(a1_free.power_peak.unwrap() > cap * 1.01, "unconstrained a1 peak {} vs cap {cap}", a1_free.power_peak.unwrap());
    assert!(a1_free.time_over_cap_s.unwrap() > 0.1, "unconstrained time over cap {:?}", a1_free.time_over_cap_s);
    // The capped optimum costs more total energy than the unconstrained minimum, but not much.
    assert!(capped.total.energy.unwrap() >= free.total.energy.unwrap() * (1.0 - 1e-9));
    assert!(capped.total.energy.unwrap() <= free.total.energy.unwrap() * 1.05);
}

#[test]
fn planar_3arm_lift_tracks_and_agrees() {
    let (s, _) = run_short(&experiment("planar_3arm_lift"), Some(2.0), None, "planar");
    assert_agreement(&s);
    assert!(s.tracking.as_ref().unwrap().position_rms_m <= 1e-3 && s.tracking.as_ref().unwrap().orientation_rms_rad <= 0.01, "{:?}", s.tracking);
}

#[test]
fn quad_arm_waypoints_tracks_and_agrees() {
    let (s, _) = run_short(&experiment("quad_arm_waypoints"), Some(2.0), None, "quad");
    assert_agreement(&s);
    assert_eq!(s.arms.len(), 4);
    assert!(s.tracking.as_ref().unwrap().position_rms_m <= 1e-3 && s.tracking.as_ref().unwrap().orientation_rms_rad <= 0.01, "{:?}", s.tracking);
}

#[test]
fn ring8_lift_tracks_and_agrees() {
    let (s, _) = run_short(&experiment("ring8_lift"), Some(1.0), None, "ring8");
    assert_agreement(&s);
    assert_eq!(s.arms.len(), 8);
    assert!(s.tracking.as_ref().unwrap().position_rms_m <= 1e-3 && s.tracking.as_ref().unwrap().orientation_rms_rad <= 0.01, "{:?}", s.tracking);
}

#[test]
fn mujoco_model_controller_gives_the_same_run() {
    let file = experiment("tri_arm_circle");
    let mut exp = Experiment::load(&file).unwrap();
    exp.spec.duration = 0.5;
    exp.spec.control.model = coload::experiment::spec::ModelChoice::Mujoco;
    let dir = out_dir("mujoco_model");
    let plan = plan(exp, Some(&dir)).unwrap();
    let mj = run(&plan, None, RunOptions::default()).unwrap();
    let (native, _) = run_short(&file, Some(0.5), None, "native_model");
    assert_eq!(mj.status, RunStatus::Completed, "{:?}", mj.reason);
    assert_eq!(mj.model, "mujoco");
    // MuJoCo compared with itself is not a measurement: no figure, and a note saying why.
    assert!(mj.model_agreement.is_none(), "{:?}", mj.model_agreement);
    assert!(mj.model_agreement_note.as_deref().is_some_and(|n| n.contains("measures nothing")));
    // The two models agree to ~1e-15, so the runs agree far below the tracking error.
    for (a, b) in mj.arms.iter().zip(&native.arms) {
        assert!((a.energy.unwrap() - b.energy.unwrap()).abs() <= 1e-9 * b.energy.unwrap(), "{}: {:?} vs {:?}", a.name, a.energy, b.energy);
    }
    assert!((mj.tracking.as_ref().unwrap().position_rms_m - native.tracking.as_ref().unwrap().position_rms_m).abs() < 1e-9);
}

#[test]
fn a_run_that_blows_up_stops_as_diverged() {
    // Lifting the planar plate 10 cm with a 10 deg tilt drives arm a0 through a singular
    // configuration; the tracking error passes the thresholds.
    let text = std::fs::read_to_string(experiment("planar_3arm_lift"))
        .unwrap()
        .replace("position: [0.0, 0.0, 0.05], rotation_deg: [0.0, 5.0, 0.0]", "position: [0.0, 0.0, 0.10], rotation_deg: [0.0, 10.0, 0.0]");
    assert!(text.contains("0.10], rotation_deg: [0.0, 10.0"));
    let file = experiment("planar_3arm_lift");
    let mut exp = Experiment::parse(&file, text).unwrap();
    // The reach check refuses this lift before the run (a0 out of reach at t = 0.91 s); run it anyway.
    exp.spec.control.reach_check = false;
    let dir = out_dir("diverge");
    let plan = plan(exp, Some(&dir)).unwrap();
    let mut obs = McapObserver::new(dir.join("run.mcap"));
    let s = run(&plan, Some(&mut obs as &mut dyn Observer), RunOptions::default()).unwrap();
    assert_eq!(s.status, RunStatus::Diverged, "{:?}", s.reason);
    let t = s.stopped_at_s.expect("stopping time");
    assert!(t > 0.1 && t < 4.0, "stopped at {t}");
    assert!(s.reason.as_deref().unwrap_or("").contains("divergence"), "{:?}", s.reason);
    // Nothing lost: the recording is finished and readable up to the stop.
    let ins = coload::record::inspect(dir.join("run.mcap")).unwrap();
    assert!(ins.has_summary);
    let last = ins.time_range.unwrap().last_ns as f64 * 1e-9;
    assert!(last <= t + 1e-9 && last > t - 0.02, "last message {last} vs stop {t}");
}

#[test]
fn step_counts_past_the_limits_are_errors_before_anything_runs() {
    // Once `duration: 1e9` aborted the process reserving memory for 1e12 steps, and a huge
    // `control.settle` ran for ever.
    let base = std::fs::read_to_string(experiment("tri_arm_circle")).unwrap();
    let file = experiment("tri_arm_circle");
    for (edit, field) in [
        (base.replace("duration: 10.0", "duration: 1.0e9"), "`duration`"),
        (base.replace("timestep: 0.001", "timestep: 1.0e-300"), "`duration`"),
        (base.replace("  model: native", "  model: native\n  settle: 1.0e9"), "`control.settle`"),
    ] {
        assert_ne!(edit, base);
        let exp = Experiment::parse(&file, edit).unwrap();
        let err = plan(exp, Some(&out_dir("limits"))).expect_err("must be refused").to_string();
        assert!(err.contains(field) && err.contains("steps, more than"), "{err}");
        assert!(err.len() < 400, "a readable message: {err}");
    }
    // The limit itself is allowed: 1e8 steps is planned (not run).
    let exp = Experiment::parse(&file, base.replace("duration: 10.0", "duration: 1.0e5")).unwrap();
    assert_eq!(plan(exp, Some(&out_dir("limits_ok"))).unwrap().steps, coload::sim::run::MAX_STEPS);
}

#[test]
fn torques_beyond_what_mujoco_accepts_stop_the_run_and_leave_no_log_file() {
    // Gains of 1e14 1/s^2 turn round-off pose errors into torques of ~1e16 N m. MuJoCo would
    // replace such a control by zero (mjWARN_BADCTRL) and append a warning to MUJOCO_LOG.TXT in
    // the working directory; the run must stop as diverged first, naming the arm and torque.
    let dir = out_dir("huge_gains");
    // Divergence thresholds out of reach, so that the torque check (not the tracking check,
    // which stops such a run earlier by default) is what ends it.
    let text = std::fs::read_to_string(experiment("tri_arm_circle"))
        .unwrap()
        .replace("kp: 400.0, kd: 40.0", "kp: 1.0e14, kd: 40.0")
        .replace("  model: native\n", "  model: native\n  divergence: {position_error_m: 1.0e30, orientation_error_rad: 1.0e30}\n");
    assert_eq!(text.matches("kp: 1.0e14").count(), 2);
    assert!(text.contains("1.0e30"));
    let scene = root().join("models/tri_arm.xml");
    let text = text.replace("scene: ../models/tri_arm.xml", &format!("scene: {}", scene.display()));
    let file = dir.join("huge_gains.yaml");
    std::fs::write(&file, text).unwrap();
    let out = coload()
        .current_dir(&dir)
        .args(["run", file.to_str().unwrap(), "--duration", "0.2", "--format", "json", "--out"])
        .arg(dir.join("out"))
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(5), "exit code of a diverged run; stderr: {}", String::from_utf8_lossy(&out.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&out.stdout).expect("the summary on stdout is JSON");
    assert_eq!(summary["status"], "diverged");
    let reason = summary["reason"].as_str().unwrap();
    assert!(reason.contains("arm `a") && reason.contains("torque") && reason.contains("1e10"), "{reason}");
    assert!(!dir.join("MUJOCO_LOG.TXT").exists(), "MuJoCo wrote a log file into the working directory");
    let ins = coload::record::inspect(dir.join("out/run.mcap")).unwrap();
    assert!(ins.has_summary, "the recording is finished");
}

#[test]
fn the_reference_point_is_the_point_that_tracks_the_trajectory() {
    // P 0.1 m off the box's origin: with the +-5 deg yaw oscillation, a controller that moved
    // the origin along the trajectory instead would leave P off by up to 0.1 * 0.087 = 8.7 mm.
    let mut exp = Experiment::load(&experiment("tri_arm_circle")).unwrap();
    exp.spec.duration = 3.0;
    exp.spec.object.reference_point = Some([0.1, 0.0, 0.05]);
    let dir = out_dir("reference");
    let plan = plan(exp, Some(&dir)).unwrap();
    let s = run(&plan, None, RunOptions::default()).unwrap();
    assert_agreement(&s);
    assert!(s.tracking.as_ref().unwrap().position_max_m < 1e-4, "P tracking max {}", s.tracking.as_ref().unwrap().position_max_m);
    assert!(s.tracking.as_ref().unwrap().orientation_max_rad < 1e-3);
}

#[test]
fn infeasible_caps_follow_the_policy_and_are_counted() {
    // Caps of 200 (N m)^2 per arm, while holding the box needs about 330 per arm: no
    // distribution meets them on any step.
    let text = std::fs::read_to_string(experiment("tri_arm_circle")).unwrap().replace("power_cap: 2000.0", "power_cap: 200.0");
    assert!(text.contains("power_cap: 200.0"));
    let file = experiment("tri_arm_circle");
    // Policy `balanced` (default): the run goes on with the balanced distribution; every step
    // is counted as infeasible, and as over the cap (the torques applied exceed it), on
    // infeasible steps.
    let mut exp = Experiment::parse(&file, text.clone()).unwrap();
    exp.spec.duration = 0.5;
    let dir = out_dir("infeasible_balanced");
    let s = run(&plan(exp, Some(&dir)).unwrap(), None, RunOptions::default()).unwrap();
    assert_eq!(s.status, RunStatus::Completed, "{:?}", s.reason);
    assert_eq!(s.solver.infeasible_steps, s.steps, "every step infeasible");
    let caps = s.caps.as_ref().unwrap();
    assert_eq!(caps.infeasible_steps, s.steps);
    assert_eq!(caps.infeasible_time_s, 0.5, "time from the step count");
    assert!(caps.cap_scale_max.unwrap() > 1.5, "{caps:?}");
    assert!(s.warnings.iter().any(|w| w.kind == coload::report::summary::WarningKind::CapsInfeasible && w.steps == s.steps), "{:?}", s.warnings);
    assert!(s.tracking.as_ref().unwrap().position_rms_m < 1e-3, "the balanced distribution still carries the box");
    for a in &s.arms {
        assert!(a.power_peak.unwrap() > 200.0, "{}: the caps cannot be met ({:?})", a.name, a.power_peak);
        assert_eq!(a.time_over_cap_s, Some(0.5), "every step exceeds the cap");
        assert_eq!(a.time_over_cap_infeasible_s, Some(0.5), "on infeasible steps");
        assert_eq!(a.time_over_cap_feasible_s, Some(0.0));
    }
    // The balanced distribution loads every arm to the same fraction s* of its cap.
    let ratios: Vec<f64> = s.arms.iter().map(|a| a.power_peak.unwrap() / a.power_cap.unwrap()).collect();
    assert!(ratios.iter().all(|r| (r - ratios[0]).abs() < 0.05 * ratios[0]), "{ratios:?}");
    // Policy `stop`: the run ends as failed at the first infeasible step, naming s*.
    let mut exp = Experiment::parse(&file, text.replace("distributor:\n  method: dual", "distributor:\n  method: dual\n  on_infeasible: stop")).unwrap();
    assert_eq!(exp.spec.distributor.on_infeasible, coload::experiment::spec::InfeasiblePolicy::Stop);
    exp.spec.duration = 0.5;
    let dir = out_dir("infeasible_stop");
    let s = run(&plan(exp, Some(&dir)).unwrap(), None, RunOptions::default()).unwrap();
    assert_eq!(s.status, RunStatus::Failed);
    let reason = s.reason.unwrap();
    assert!(reason.contains("caps infeasible") && reason.contains("cap scale needed"), "{reason}");
    assert_eq!(s.stopped_at_s, Some(0.0));
}

/// Issue 14's figures on the shipped real-arm experiments, 3 s (the 2 s ramp and a second at
/// full speed; the limits bind from about 1.9 s): tracking within 1e-5 m RMS, planned and
/// transmitted wrenches within 1e-4 RMS, the native model within 1e-12 of MuJoCo, the cap
/// and the Panda wrists' 12 N m limits (the motors' force ranges, the default `torque_limit`)
/// binding and held exactly, no actuator clamp, no joint at its limit and no warning.
#[test]
fn real_arm_experiments_meet_the_issue_figures_with_caps_and_torque_limits_binding() {
    for (name, panda) in [("tri_panda_circle", &[0usize, 1, 2][..]), ("mixed_ur5e_panda_circle", &[2usize][..])] {
        let (s, _) = run_short(&experiment(name), Some(3.0), None, name);
        assert_eq!(s.status, RunStatus::Completed, "{name}: {:?}", s.reason);
        let t = s.tracking.as_ref().unwrap();
        assert!(t.position_rms_m <= 1e-5, "{name}: position rms {:e}", t.position_rms_m);
        let w = s.wrench_agreement.as_ref().unwrap();
        assert!(w.rms_rel_error <= 1e-4, "{name}: wrench rms {:e}", w.rms_rel_error);
        let m = s.model_agreement.as_ref().unwrap();
        assert!(m.max_rel_error <= 1e-12 && m.ticks > 0, "{name}: model {:e}", m.max_rel_error);
        // a1's cap binds and holds.
        let a1 = &s.arms[1];
        assert!((a1.peak_over_cap.unwrap() - 1.0).abs() < 1e-6, "{name}: a1 peak/cap {:?}", a1.peak_over_cap);
        for (k, a) in s.arms.iter().enumerate() {
            let u = a.torque_utilisation_peak.unwrap_or_else(|| panic!("{name} {}: no default torque limit", a.name));
            assert!(u <= 1.0 + 1e-9, "{name} {}: tau/limit {u}", a.name);
            if panda.contains(&k) {
                assert!(u > 1.0 - 1e-9, "{name} {}: the Panda's wrist limit does not bind ({u})", a.name);
            } else {
                assert!(u < 0.7, "{name} {}: a UR5e arm near its limits ({u})", a.name);
            }
            assert_eq!((a.time_over_torque_limit_s, a.clamped_steps), (Some(0.0), 0), "{name} {}", a.name);
            assert_eq!(a.time_at_joint_limit_s, Some(0.0), "{name} {}: at a joint limit", a.name);
        }
        assert!(s.warnings.is_empty(), "{name}: {:?}", s.warnings);
    }
}

/// An experiment `torque_limit` above what an arm's motors deliver (tri_arm's UR5e-class
/// motors: 150 N m on joints 1-3, 28 N m on joints 4-6) is warned before anything else,
/// naming the arm, the joints and both values; limits at or under the motors' ranges (here
/// the default: the ranges themselves) are not.
#[test]
fn a_torque_limit_above_the_motor_is_warned_with_the_joints() {
    use coload::experiment::spec::PerJoint;
    use coload::report::summary::WarningKind;
    let mut exp = Experiment::load(&experiment("tri_arm_circle")).unwrap_or_else(|e| panic!("{e}"));
    exp.spec.duration = 0.2;
    exp.spec.arms.entry("a0".into()).or_default().torque_limit =
        Some(PerJoint::Each(vec![100.0, 200.0, 150.0, 28.0, 40.0, 28.0]));
    let dir = out_dir("motor_shortfall");
    let p = plan(exp, Some(&dir)).unwrap_or_else(|e| panic!("{e}"));
    let names: Vec<(String, f64, f64)> = p.arms[0].motor_shortfall.iter().map(|m| (m.joint.clone(), m.limit, m.motor)).collect();
    assert_eq!(names.len(), 2, "{names:?}");
    assert_eq!((names[0].1, names[0].2), (200.0, 150.0));
    assert_eq!((names[1].1, names[1].2), (40.0, 28.0));
    assert!(p.arms[1..].iter().all(|a| a.motor_shortfall.is_empty()));
    let s = run(&p, None, RunOptions::default()).unwrap();
    let w = &s.warnings[0];
    assert_eq!(w.kind, WarningKind::TorqueLimitAboveMotor, "{:?}", s.warnings);
    for part in [format!("a0 `{}` limit 200 > motor 150", names[0].0), format!("a0 `{}` limit 40 > motor 28", names[1].0)] {
        assert!(w.message.contains(&part), "{} lacks {part}", w.message);
    }
    // The default limits are the motors' own: no such warning.
    let mut exp = Experiment::load(&experiment("tri_arm_circle")).unwrap();
    exp.spec.duration = 0.2;
    let p = plan(exp, Some(&out_dir("motor_default"))).unwrap();
    assert!(p.arms.iter().all(|a| a.motor_shortfall.is_empty()));
}
