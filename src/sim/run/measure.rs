//! The measurements of a recorded tick of `coload run` against MuJoCo (see `run.rs`): the
//! controller's `J_k`, `C_k` and `w_obj` against the oracle's at the same state and commanded
//! acceleration ([`oracle_terms`], before `mj_step2`: `Oracle::step_terms`, `mj_jac`'s formula on
//! each arm's dof chain and `mj_inverse`'s with equality constraints off, read from the
//! simulation's own position and velocity stages), and, after `mj_step2`, the planned `F_k`
//! against the wrench each weld transmitted in the step (`weld_wrenches`).

use mujoco_rs::prelude::*;
use nalgebra::Vector6;

use crate::sim::controller::{ControlError, Controller, commanded_qacc};
use crate::sim::oracle::{Oracle, OracleTerms, weld_wrenches};
use super::ArmTick;
use crate::experiment::spec::ModelChoice;
use crate::sim::run::plan::RunPlan;
use crate::distributor::Distribution;
use crate::norms::rel_err;
use crate::norms::worse;
use super::tally::Accumulators;
use crate::robot::Pose;

/// The oracle's terms of a recorded tick, between `mj_step1` and `mj_step2`: MuJoCo's
/// acceleration `qacc_cmd` (nv) commanded by the controller (each arm's `qddot`, the object's
/// `accel` at `O` in the frame of `pose`), then `Oracle::step_terms` on the simulation's `data`
/// (kept in the oracle for [`measure`]). With `control.model: mujoco` the controller's terms
/// are already MuJoCo's of this state, to the last bit (`tests/sim/oracle_terms.rs`), so only
/// `qacc_cmd` is built: a second pass would compare MuJoCo with itself (see [`measure`]).
pub(crate) fn oracle_terms(
    plan: &RunPlan,
    data: &MjData<Box<MjModel>>,
    oracle: &mut Oracle,
    ctl: &Controller,
    accel: &Vector6<f64>,
    pose: &Pose,
    qacc_cmd: &mut [f64],
) -> Result<(), ControlError> {
    commanded_qacc(plan.scene.layout(), &ctl.arms, &pose.rot, accel, qacc_cmd);
    if compares_models(plan) {
        oracle.step_terms(data, qacc_cmd)?;
    }
    Ok(())
}

/// Whether a tick compares the controller's model with MuJoCo's: with `control.model: native`
/// only (the summary's `model_agreement`; with `mujoco` it would compare MuJoCo with itself).
pub(crate) fn compares_models(plan: &RunPlan) -> bool {
    plan.experiment.spec.control.model == ModelChoice::Native
}

/// The measurements of a recorded tick after `mj_step2`, against the oracle's terms of
/// [`oracle_terms`] (`snap`; `None` with `control.model: mujoco`, whose terms are MuJoCo's: the
/// model errors are then 0, as the comparison gave, and `tally` gets no model figure): fills
/// `ticks` (the observer's per-arm records; `None` without an observer, when only `tally`
/// reads the figures), updates `tally`, returns the stacked wrench error and the object-wrench
/// error.
pub(crate) fn measure(
    plan: &RunPlan,
    data: &MjData<Box<MjModel>>,
    snap: Option<&OracleTerms>,
    ctl: &Controller,
    d: &Distribution,
    mut ticks: Option<&mut [ArmTick]>,
    tally: &mut Accumulators,
) -> Result<(f64, f64), ControlError> {
    let welds = weld_wrenches(&plan.scene, data)?;
    let (mut num, mut den) = (0.0, 0.0);
    let (mut jac_e, mut bias_e) = (0.0f64, 0.0f64);
    for (k, (t, sent)) in ctl.arms.iter().zip(&welds).enumerate() {
        let planned = d.wrench(k);
        num += (sent - &planned).norm_squared();
        den += planned.norm_squared();
        let (bias_rel_error, jacobian_rel_error) = match snap {
            Some(snap) => (rel_err(&t.bias, snap.biases[k].as_slice()), rel_err(t.jacobian.as_slice(), snap.jacobians[k].as_slice())),
            None => (0.0, 0.0),
        };
        jac_e = worse(jac_e, jacobian_rel_error);
        bias_e = worse(bias_e, bias_rel_error);
        let Some(tick) = ticks.as_deref_mut().and_then(|ticks| ticks.get_mut(k)) else { continue };
        tick.q.clone_from(&t.q);
        tick.qd.clone_from(&t.qd);
        tick.qdd.clone_from(&t.qdd);
        tick.tau.clear();
        tick.tau.extend_from_slice(d.torques[k].as_slice());
        tick.power = d.powers[k];
        tick.power_cap = plan.arms[k].power_cap;
        tick.utilisation = tick.power_cap.filter(|c| *c > 0.0).map(|c| tick.power / c);
        tick.planned.clear();
        tick.planned.extend_from_slice(planned.as_slice());
        tick.transmitted.clear();
        tick.transmitted.extend_from_slice(sent.as_slice());
        (tick.bias_rel_error, tick.jacobian_rel_error) = (bias_rel_error, jacobian_rel_error);
    }
    let obj_e = snap.map_or(0.0, |snap| rel_err(ctl.object_wrench.as_slice(), snap.object_wrench.as_slice()));
    if snap.is_some() {
        tally.push_model(jac_e, bias_e, obj_e);
    }
    let wrench_err = if den > 0.0 { (num / den).sqrt() } else { num.sqrt() };
    tally.wrench.push(wrench_err);
    Ok((wrench_err, obj_e))
}
