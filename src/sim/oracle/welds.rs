//! The wrenches the welds transmit to the object in a running simulation (the measurement
//! `F_transmitted` of `wrench_agreement`), from their `efc_force` rows.

use mujoco_rs::mujoco_c::{mjtConstraint, mjtDisableBit};
use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
use nalgebra::{DVector, Vector3};

use super::OracleError;
use crate::sim::bridge::{self, WeldGeometry};
use crate::sim::scene::{obj_name, Scene};

/// The wrench `F_k` (m-vector, world frame at `O`, `[force; moment]`) that each weld `a{k}_weld`
/// transmits to the object in `data`, from the weld's 6 `efc_force` rows and the body poses
/// (`xpos`, `xquat`) of the same pipeline pass (see `bridge::weld_rows_to_object_wrench`).
///
/// `data` must belong to `scene`'s model (equality enabled) and have run `mj_forward` or
/// `mj_step`. A weld that is inactive (`eq_active` false or equality disabled) transmits zero.
/// With the object's weight as the only other load, `sum_k F_k = w_obj`.
///
/// # Errors
/// [`OracleError::ModelMismatch`] for data of another model; [`OracleError::NoWeldRows`] when
/// the constraint pipeline has not run; [`OracleError::WeldRows`] for an unexpected row layout.
pub fn weld_wrenches<M: ModelType>(scene: &Scene, data: &MjData<M>) -> Result<Vec<DVector<f64>>, OracleError> {
    let lay = scene.layout();
    let file = || scene.file.clone();
    let model = data.model();
    let sizes = [(model.nq() as usize, lay.nq), (model.nv() as usize, lay.nv), (model.neq() as usize, lay.neq), (model.nbody() as usize, lay.nbody)];
    if sizes.iter().any(|(a, b)| a != b) {
        return Err(OracleError::ModelMismatch { file: file(), reason: format!("(nq, nv, neq, nbody) differ: {sizes:?}") });
    }
    let m = lay.task.dim();
    let off = mjtDisableBit::mjDSBL_EQUALITY as i32 | mjtDisableBit::mjDSBL_CONSTRAINT as i32;
    let disabled = model.opt().disableflags & off != 0;
    let (types, ids) = (data.efc_type(), data.efc_id());
    // SAFETY: efc_force is filled by the constraint solver of mj_forward / mj_step; rows are
    // only read when the constraint rows exist (nefc > 0), which that same pass created.
    let force = unsafe { data.efc_force() };
    let (xpos, xquat) = (data.xpos(), data.xquat());
    let ob = lay.object.body;
    let o = Vector3::from(xpos[ob]);
    // Each equality's first row and row count, in one pass over the rows (a scan per weld made
    // this O(N nefc), i.e. O(N^2)).
    let neq = model.neq() as usize;
    let (mut first, mut count) = (vec![usize::MAX; neq], vec![0usize; neq]);
    for r in 0..types.len() {
        if types[r] == mjtConstraint::mjCNSTR_EQUALITY && let Some(e) = usize::try_from(ids[r]).ok().filter(|&e| e < neq) {
            first[e] = first[e].min(r);
            count[e] += 1;
        }
    }
    let mut out = Vec::with_capacity(lay.arms.len());
    for arm in &lay.arms {
        let wname = || obj_name(model, MjtObjBase::mjOBJ_EQUALITY, arm.weld);
        if model.eq_obj1id()[arm.weld] as usize != arm.ee_body || model.eq_obj2id()[arm.weld] as usize != ob {
            return Err(OracleError::ModelMismatch { file: file(), reason: format!("weld `{}` joins other bodies", wname()) });
        }
        if disabled || !data.eq_active()[arm.weld] {
            out.push(DVector::zeros(m));
            continue;
        }
        let (r0, n) = (first[arm.weld], count[arm.weld]);
        if n == 0 {
            return Err(OracleError::NoWeldRows { file: file(), weld: wname() });
        }
        // Six consecutive rows: the count, and every row of the block belonging to this weld.
        let consecutive = r0 + 6 <= types.len() && (r0..r0 + 6).all(|r| types[r] == mjtConstraint::mjCNSTR_EQUALITY && ids[r] as usize == arm.weld);
        if n != 6 || !consecutive || force.len() < r0 + 6 {
            return Err(OracleError::WeldRows { file: file(), weld: wname(), rows: n });
        }
        let efc: [f64; 6] = force[r0..r0 + 6].try_into().expect("six rows");
        let eq = &model.eq_data()[arm.weld];
        let g = WeldGeometry {
            q0: xquat[arm.ee_body],
            q1: xquat[ob],
            x1: xpos[ob],
            anchor: [eq[0], eq[1], eq[2]],
            relquat: [eq[6], eq[7], eq[8], eq[9]],
            torquescale: eq[10],
        };
        out.push(lay.task.select(&bridge::weld_rows_to_object_wrench(&efc, &g, &o)));
    }
    Ok(out)
}
