//! The end of a run: the summary from the accumulators and the way the run stopped, and how a
//! recording error becomes a status (a full disk is `disk_full`, anything else `failed`).

use std::error::Error;

use super::EarlyStop;
use crate::experiment::spec::ModelChoice;
use crate::report::summary::{Belief, PayloadSummary, RunStatus, RunSummary, Total, steps_to_time};
use crate::sim::run::plan::RunPlan;

use super::step::Stepper;

/// Whether `e` (or one of its causes) says the disk is full (`ENOSPC`, `EDQUOT`, or the text
/// of either when an error was carried across a thread as a string).
pub fn is_disk_full(e: &(dyn Error + 'static)) -> bool {
    let mut cur: Option<&(dyn Error + 'static)> = Some(e);
    while let Some(err) = cur {
        if let Some(io) = err.downcast_ref::<std::io::Error>()
            && (io.kind() == std::io::ErrorKind::StorageFull
                || io.kind() == std::io::ErrorKind::QuotaExceeded
                || matches!(io.raw_os_error(), Some(28 | 122)))
        {
            return true;
        }
        let text = err.to_string();
        if text.contains("No space left on device") || text.contains("Disk quota exceeded") || text.contains("storage full") {
            return true;
        }
        cur = err.source();
    }
    false
}

/// The stop of a recording error at step `step`: `disk_full` when the disk is full.
pub(super) fn recording_stop(e: &(dyn Error + 'static), step: usize, context: String) -> EarlyStop {
    let status = if is_disk_full(e) { RunStatus::DiskFull } else { RunStatus::Failed };
    let tail = if status == RunStatus::DiskFull { "; the disk is full: the recording holds the chunks written before this and no index (free some space, then `coload recover` makes it whole)" } else { "" };
    EarlyStop { status, reason: format!("{context}: {e}{tail}"), step, settling: false, recording: true }
}

/// The note on `model_agreement` when it is not measured.
fn model_note(plan: &RunPlan) -> Option<String> {
    (plan.experiment.spec.control.model == ModelChoice::Mujoco)
        .then(|| "control.model: mujoco: the controller's model is MuJoCo's own, so comparing it with MuJoCo measures nothing".to_owned())
}

/// The summary of the run held by `s`, which stopped as `early_stop` (`None`: completed) after
/// `wall_s` seconds of wall time.
pub(super) fn summarise(s: &Stepper<'_>, early_stop: Option<EarlyStop>, (setup_s, wall_s): (f64, f64), weld_time_constant: Option<f64>) -> RunSummary {
    let plan = s.plan;
    let spec = &plan.experiment.spec;
    let dt = plan.dt;
    let tally = &s.tally;
    let sim_time = steps_to_time(s.steps_done, dt);
    let (status, reason, stopped_at, settling) = match early_stop {
        Some(e) => (e.status, Some(e.reason), Some(if e.settling { 0.0 } else { steps_to_time(e.step, dt) }), e.settling),
        None => (RunStatus::Completed, None, None, false),
    };
    let mujoco_model = spec.control.model == ModelChoice::Mujoco;
    RunSummary {
        name: spec.name.clone(),
        experiment: plan.experiment.file.display().to_string(),
        scene: plan.experiment.scene_name().unwrap_or_else(|| plan.scene.file.clone()),
        scene_sha256: plan.scene.sha256().to_owned(),
        status,
        reason,
        stopped_at_s: stopped_at,
        stopped_while_settling: settling,
        steps: s.steps_done,
        timestep_s: dt,
        sim_time_s: sim_time,
        wall_time_s: wall_s,
        setup_time_s: setup_s,
        realtime_factor: (wall_s > 0.0 && s.steps_done > 0).then(|| sim_time / wall_s),
        model: match spec.control.model {
            ModelChoice::Native => "native".into(),
            ModelChoice::Mujoco => "mujoco".into(),
        },
        mujoco: plan.mujoco,
        seed: spec.seed,
        overrides: plan.experiment.overrides.clone(),
        drawn_waypoints: spec.trajectory.as_ref().and_then(crate::experiment::trajectory::drawn_waypoints),
        belief: (!mujoco_model).then(|| {
            let (b, s) = (&plan.native.object, &plan.scene_object);
            let PayloadSummary { mass, com, inertia } = PayloadSummary::new(b.mass, &b.com, &b.inertia);
            Belief { mass, com, inertia, scene: PayloadSummary::new(s.mass, &s.com, &s.inertia) }
        }),
        warnings: motor_warnings(plan).into_iter().chain(gain_warning(plan)).chain(tally.warnings(dt, spec.control.settle, weld_time_constant)).collect(),
        tracking: tally.tracking(),
        wrench_agreement: tally.wrench_agreement(),
        model_agreement: if mujoco_model { None } else { tally.model_agreement() },
        model_agreement_note: model_note(plan),
        caps: tally.caps(dt),
        torque_limits: tally.torque_limits(dt),
        arms: tally.arm_summaries(dt),
        total: Total { energy: tally.total_energy(dt), power_peak: (!tally.solve_ns.is_empty()).then_some(tally.total_peak) },
        solver: tally.solver(spec.distributor.method.as_str()),
        files: vec!["summary.json".into()],
    }
}

/// The `torque_limit_above_motor` warning (`MotorShortfall`), when any joint's limit exceeds
/// its motor.
fn motor_warnings(plan: &RunPlan) -> Option<crate::report::warnings::Warning> {
    use crate::report::warnings::{Warning, WarningKind};
    let joints: Vec<String> = plan
        .arms
        .iter()
        .flat_map(|a| {
            a.motor_shortfall.iter().map(move |m| {
                // Six significant digits, trailing zeros dropped (`150`, `28.5`).
                let v = |x: f64| crate::report::study::table::trimmed(x, 6);
                format!("{} `{}` limit {} > motor {}", a.name, m.joint, v(m.limit), v(m.motor))
            })
        })
        .collect();
    (!joints.is_empty()).then(|| Warning {
        kind: WarningKind::TorqueLimitAboveMotor,
        steps: 0,
        message: format!(
            "torque_limit above what the motor delivers (scene force/control range, N m): {}; MuJoCo saturates the motor there, below \
             the distributor's limit, so a planned torque past the motor is not applied (counted as actuator_clamped); lower \
             arms.<arm>.torque_limit to the motor's range (or leave it out: the motors' ranges are the default), or raise the \
             motor's forcerange in the scene",
            joints.join(", ")
        ),
    })
}

/// The `unstable_gains` warning, when the feedback's gains are unstable at the timestep
/// (`actuate::unstable_gains`): known before the first step, and said even when the run is too
/// short to diverge (a 0.3 s run at `kp dt^2 = 1000` completed with powers of 1e13 and no word).
fn gain_warning(plan: &RunPlan) -> Option<crate::report::warnings::Warning> {
    use crate::report::warnings::{Warning, WarningKind};
    let why = super::actuate::unstable_gains(&plan.experiment.spec.control.feedback, plan.dt)?;
    Some(Warning { kind: WarningKind::UnstableGains, steps: 0, message: format!("control.feedback: {why}") })
}

#[cfg(test)]
mod tests {
    use super::is_disk_full;

    #[test]
    fn disk_full_is_found_in_the_chain_and_in_text() {
        let e = std::io::Error::from_raw_os_error(28);
        assert!(is_disk_full(&e));
        #[derive(Debug)]
        struct Wrap(std::io::Error);
        impl std::fmt::Display for Wrap {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("writing chunk")
            }
        }
        impl std::error::Error for Wrap {
            fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
                Some(&self.0)
            }
        }
        assert!(is_disk_full(&Wrap(std::io::Error::from_raw_os_error(28))));
        assert!(!is_disk_full(&Wrap(std::io::Error::from_raw_os_error(13))));
        let s: Box<dyn std::error::Error + Send + Sync> = "writer thread: No space left on device (os error 28)".into();
        assert!(is_disk_full(&*s));
    }
}
