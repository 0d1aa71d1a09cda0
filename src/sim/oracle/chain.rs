//! MuJoCo's `mj_jac` and `mj_jacDot` formulas on one arm's dof chain (the oracle's `J_k` and
//! `Jdot_k qdot_k`): the same numbers as the library calls, visiting the chain's dofs only.

use mujoco_rs::prelude::*;
use mujoco_rs::wrappers::mj_model::traits::ModelType;
use nalgebra::DMatrix;

use crate::robot::TaskSpace;

/// The task Jacobian `[jacp; jacr]` (rows of `task`, m x cols.len()) of the world point `point`
/// attached to body `body`, columns `cols` (dof addresses), written into `out` (m x cols.len()):
/// MuJoCo's `mj_jac` (engine_support.c: offset from the root's `subtree_com`, the welded
/// body's dof chain walked through `dof_parentid`, `jacp = cdof_lin + cdof_ang x offset`,
/// `jacr = cdof_ang`) on the same `cdof`, restricted to those columns; a column off the chain is
/// zero, as in `mj_jac`. It visits the chain only (O(chain length x cols)), where `mj_jac`
/// first clears its two 3 x nv outputs. Needs `mj_kinematics` and `mj_comPos` (here
/// `mj_inverse`) at the state.
///
/// # Panics
/// When `out` is not m x cols.len() or an index is out of range (programming errors).
pub fn chain_jacobian<M: ModelType>(model: &MjModel, data: &MjData<M>, body: usize, point: &[f64; 3], cols: &[usize], task: TaskSpace, out: &mut DMatrix<f64>) {
    let rows = task.rows();
    let m = rows.len();
    assert_eq!(out.shape(), (m, cols.len()), "chain_jacobian: out must be m x cols");
    out.as_mut_slice().fill(0.0);
    let com = data.subtree_com()[model.body_rootid()[body] as usize];
    let offset = [point[0] - com[0], point[1] - com[1], point[2] - com[2]];
    let cdof = data.cdof();
    let out = out.as_mut_slice();
    for (d, c) in chain_columns(model, body, cols) {
        put_rows(&jacobian_column(&cdof[d], &offset), rows, &mut out[c * m..(c + 1) * m]);
    }
}

/// `mj_jac`'s column `[jacp; jacr]` of the dof whose `cdof` is `v` (rot:lin) at the point
/// `offset` from the root's `subtree_com`: `mju_cross(tmp, cdof, offset)`, then
/// `jacp = cdof[3..6] + tmp`, `jacr = cdof[0..3]`.
#[inline(always)]
fn jacobian_column(v: &[f64; 6], offset: &[f64; 3]) -> [f64; 6] {
    let tmp = cross3(&[v[0], v[1], v[2]], offset);
    [v[3] + tmp[0], v[4] + tmp[1], v[5] + tmp[2], v[0], v[1], v[2]]
}

/// `a x b` in `mji_cross`'s order of operations.
#[inline(always)]
fn cross3(a: &[f64; 3], b: &[f64; 3]) -> [f64; 3] {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}

/// The task rows `rows` of the spatial column `col` (`[linear; angular]`) into `out` (m).
#[inline(always)]
fn put_rows(col: &[f64; 6], rows: &[usize], out: &mut [f64]) {
    if rows.len() == 6 {
        // All six rows, in order.
        out.copy_from_slice(col);
    } else {
        for (o, &r) in out.iter_mut().zip(rows) {
            *o = col[r];
        }
    }
}

/// The dofs on `body`'s chain (its welded body's last dof, then `dof_parentid` up to the root)
/// that are in `cols`, as `(dof, position in cols)`, from the last dof up. An arm's `cols` are
/// its chain in order, so each is found at a cursor moving down `cols`; others by a search.
fn chain_columns<'a>(model: &'a MjModel, body: usize, cols: &'a [usize]) -> impl Iterator<Item = (usize, usize)> + 'a {
    let welded = model.body_weldid()[body] as usize;
    let dofnum = model.body_dofnum()[welded] as usize;
    let parent = model.dof_parentid();
    let mut i: i64 = if dofnum == 0 { -1 } else { (model.body_dofadr()[welded] as usize + dofnum - 1) as i64 };
    let mut cursor = cols.len();
    std::iter::from_fn(move || {
        while i >= 0 {
            let d = i as usize;
            i = i64::from(parent[d]);
            let c = if cursor > 0 && cols[cursor - 1] == d {
                cursor -= 1;
                Some(cursor)
            } else {
                cols.iter().position(|&x| x == d)
            };
            if let Some(c) = c {
                return Some((d, c));
            }
        }
        None
    })
}

/// [`chain_jacobian`] into `jacobian` (m x cols.len()) and, in the same walk up the chain,
/// `Jdot qdot` (rows of `task`, m, into `out`) of the world point `point` attached to body `body`,
/// summed over the dofs `cols` (`scratch`: m x cols.len(), the `Jdot` columns on return;
/// m/s^2 and rad/s^2, world frame): MuJoCo's `mj_jacDot` (engine_support.c, 3.17) column by
/// column, `jacr = cdof_dot_ang` and
/// `jacp = cdof_dot_lin + cdof_dot_ang x offset + cdof_ang x pvel_lin` with `offset` the point
/// relative to the root's `subtree_com` and `pvel_lin = cvel_lin - offset x cvel_ang` the point's
/// velocity (`mju_transformSpatial`), each column times `qvel` and added in the order of `cols`,
/// as nalgebra's product of `mj_jacDot`'s output with `qvel` in [`Oracle::evaluate`]. A dof
/// off the chain adds nothing. Hinge and slide dofs only (an arm's, which the scene layout
/// enforces: a ball or free joint's `cdof_dot` would need `mj_jacDot`'s quaternion
/// correction). Needs `mj_kinematics`, `mj_comPos` and `mj_comVel` at the state (`mj_step1`).
///
/// # Panics
/// When a buffer has the wrong shape or an index is out of range (programming errors).
#[allow(clippy::too_many_arguments)] // the arguments of `chain_jacobian` plus the three outputs
pub(super) fn chain_motion<M: ModelType>(
    model: &MjModel,
    data: &MjData<M>,
    body: usize,
    point: &[f64; 3],
    cols: &[usize],
    task: TaskSpace,
    jacobian: &mut DMatrix<f64>,
    scratch: &mut DMatrix<f64>,
    out: &mut [f64],
) {
    let rows = task.rows();
    let m = rows.len();
    assert_eq!(out.len(), m, "chain_motion: out must have m entries");
    assert_eq!(jacobian.shape(), (m, cols.len()), "chain_motion: jacobian must be m x cols");
    assert_eq!(scratch.shape(), (m, cols.len()), "chain_motion: scratch must be m x cols");
    jacobian.as_mut_slice().fill(0.0);
    scratch.as_mut_slice().fill(0.0);
    let com = data.subtree_com()[model.body_rootid()[body] as usize];
    let offset = [point[0] - com[0], point[1] - com[1], point[2] - com[2]];
    let cv = &data.cvel()[body];
    // mju_transformSpatial(pvel, cvel, 0, point, com): lin - (point - com) x rot.
    let dxw = cross3(&offset, &[cv[0], cv[1], cv[2]]);
    let pvel = [cv[3] - dxw[0], cv[4] - dxw[1], cv[5] - dxw[2]];
    let (cdof, cdof_dot) = (data.cdof(), data.cdof_dot());
    let (jac_out, cols_out) = (jacobian.as_mut_slice(), scratch.as_mut_slice());
    // One walk up the chain: `mj_jac`'s column and `mj_jacDot`'s (a dof off the chain keeps
    // its zeros).
    for (d, c) in chain_columns(model, body, cols) {
        let (v, vd) = (&cdof[d], &cdof_dot[d]);
        put_rows(&jacobian_column(v, &offset), rows, &mut jac_out[c * m..(c + 1) * m]);
        let t1 = cross3(&[vd[0], vd[1], vd[2]], &offset);
        let t2 = cross3(&[v[0], v[1], v[2]], &pvel);
        let col = [vd[3] + t1[0] + t2[0], vd[4] + t1[1] + t2[1], vd[5] + t1[2] + t2[2], vd[0], vd[1], vd[2]];
        put_rows(&col, rows, &mut cols_out[c * m..(c + 1) * m]);
    }
    // Times qvel, added in the order of `cols` (nalgebra's column-by-column product).
    let qvel = data.qvel();
    if m == 6 {
        // The same sums on a fixed-size accumulator (unrolled, no bounds checks).
        let mut acc = [0.0; 6];
        for (col, &c) in cols_out.chunks_exact(6).zip(cols) {
            let qd = qvel[c];
            for (a, &v) in acc.iter_mut().zip(col) {
                *a += v * qd;
            }
        }
        out.copy_from_slice(&acc);
        return;
    }
    out.fill(0.0);
    for (col, &c) in cols_out.chunks_exact(m).zip(cols) {
        let qd = qvel[c];
        for (o, &v) in out.iter_mut().zip(col) {
            *o += v * qd;
        }
    }
}
