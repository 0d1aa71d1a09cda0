//! The step's boundary with MuJoCo's actuators and state: the torques to `ctrl`, the check of
//! the state after `mj_step2`, and the figures of the scene the run's warnings need.

use mujoco_rs::mujoco_c::{mjMAXVAL, mjtWarning};
use mujoco_rs::prelude::*;
use nalgebra::DVector;

use crate::experiment::spec::Feedback;
use crate::sim::run::plan::RunPlan;
use crate::sim::scene::Scene;

/// How far past its range (relative to the range's larger bound) a control must be to count
/// as clamped: a distribution that holds a torque limit exactly lands on it up to rounding
/// (`tau/limit` = 1 + 1e-15 on `tri_panda`), which is not the actuator overriding the plan.
pub(super) const CLAMP_TOLERANCE: f64 = 1e-9;

/// `ctrl = tau / (gear gain)` for every arm joint, clamped to a limited range; `clamped[k]` is
/// set when a value of arm k was clamped by more than [`CLAMP_TOLERANCE`] of the range.
/// Returns whether any was.
///
/// # Errors
/// A control that is not finite or beyond MuJoCo's `mjMAXVAL` (1e10), which MuJoCo would
/// silently replace by zero (`mjWARN_BADCTRL`): the run stops before `mj_step2`, so MuJoCo
/// never steps with it (the controls before it in `ctrl` are this step's, never integrated).
pub(super) fn write_ctrl(plan: &RunPlan, data: &mut MjData<Box<MjModel>>, torques: &[DVector<f64>], clamped: &mut [bool]) -> Result<bool, String> {
    // One pass: each control is checked as it is written. On an error the step stops before
    // `mj_step2`, so MuJoCo never integrates the partly written controls (nor does a tick or
    // a frame record them).
    let mut any = false;
    let ctrl = data.ctrl_mut();
    for ((p, tau), c) in plan.arms.iter().zip(torques).zip(clamped.iter_mut()) {
        *c = false;
        for (j, (drv, &x)) in p.drives.iter().zip(tau.as_slice()).enumerate() {
            let mut u = x / drv.scale;
            if u.is_nan() || u.abs() > mjMAXVAL {
                return Err(format!(
                    "arm `{}` joint {j}: torque {x:.3e} is not finite or beyond what MuJoCo accepts ({mjMAXVAL:e}); \
                     the control diverged (lower the feedback gains, or check the trajectory and the object)",
                    p.name
                ));
            }
            if let Some((lo, hi)) = drv.range {
                let v = u.clamp(lo, hi);
                *c |= (v - u).abs() > CLAMP_TOLERANCE * lo.abs().max(hi.abs());
                u = v;
            }
            ctrl[drv.ctrl] = u;
        }
        any |= *c;
    }
    Ok(any)
}

/// Why the state after `mj_step2` has diverged, if it has: a non-finite `qpos`/`qvel`, or
/// MuJoCo's bad-acceleration warning (auto-reset is off, so the state is kept as it is).
pub(super) fn mujoco_divergence(data: &MjData<Box<MjModel>>) -> Option<&'static str> {
    if !(crate::distributor::error::all_finite(data.qpos()) && crate::distributor::error::all_finite(data.qvel())) {
        Some("non-finite state")
    } else if data.warning()[mjtWarning::mjWARN_BADQACC as usize].number > 0 {
        Some("MuJoCo reported a bad acceleration (mjWARN_BADQACC)")
    } else {
        None
    }
}

/// The largest time constant (s) of the scene's welds (`solref[0]` when positive, MuJoCo's
/// "time constant" form); `None` when every weld uses the direct (negative) form.
pub(super) fn weld_time_constant(scene: &Scene) -> Option<f64> {
    let model = scene.model();
    scene
        .layout()
        .arms
        .iter()
        .map(|a| model.eq_solref()[a.weld][0])
        .filter(|t| *t > 0.0)
        .reduce(f64::max)
}

/// The hint of a divergence when the experiment sets MuJoCo's constraint-solver budget
/// (`mujoco:` `solver`, `iterations`, `tolerance`, `ls_iterations`, `ls_tolerance`): a solver
/// stopped short leaves the welds soft, and the arms then drift from the object. Empty when
/// none is set (the scene's values).
pub(super) fn solver_hint(m: &crate::experiment::mujoco::MujocoSpec) -> String {
    let mut set = Vec::new();
    if let Some(s) = m.solver {
        set.push(format!("solver {}", crate::report::summary::name(&s)));
    }
    if let Some(i) = m.iterations {
        set.push(format!("iterations {i}"));
    }
    if let Some(t) = m.tolerance {
        set.push(format!("tolerance {t:e}"));
    }
    if let Some(i) = m.ls_iterations {
        set.push(format!("ls_iterations {i}"));
    }
    if let Some(t) = m.ls_tolerance {
        set.push(format!("ls_tolerance {t:e}"));
    }
    if set.is_empty() {
        return String::new();
    }
    format!(
        "; the experiment sets MuJoCo's solver ({}): a solver stopped short leaves the welds soft and the arms drift from the object; try the scene's values (remove them from `mujoco:`)",
        set.join(", ")
    )
}

/// Why the feedback is likely unstable at step `dt` (`None` when it is not): a PD loop sampled
/// at `dt` is stable only while `kp dt^2` and `kd dt` are well below 1. The sentence of the
/// `unstable_gains` warning and of a divergence's hint ([`gains_hint`]).
pub(super) fn unstable_gains(feedback: &Feedback, dt: f64) -> Option<String> {
    let Feedback::Pd { position, orientation } = feedback else { return None };
    let kp = position.kp.max(orientation.kp);
    let kd = position.kd.max(orientation.kd);
    let (a, b) = (kp * dt * dt, kd * dt);
    (a > 0.5 || b > 1.0).then(|| {
        format!(
            "the feedback is unstable at this timestep: kp dt^2 = {a:.3} and kd dt = {b:.3} \
             (a sampled PD loop needs both well below 1): lower control.feedback or the timestep"
        )
    })
}

/// [`unstable_gains`] as the tail of a divergence message (`; ...`), empty when the gains are
/// stable.
pub(super) fn gains_hint(feedback: &Feedback, dt: f64) -> String {
    unstable_gains(feedback, dt).map_or_else(String::new, |why| format!("; {why}"))
}
