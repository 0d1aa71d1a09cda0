//! `dual` with torque limits: the exact minimum of `sum_k tau_k^T W_k tau_k` with
//! `tau_k = C_k + J_k^T F_k` (21) subject to `sum_k F_k = w_obj` (22), the power caps
//! `tau_k^T W_k tau_k <= P_k,max` (39) and the boxes `|tau_k,j| <= t_k,j` (THEORY.md, "Torque
//! limits and caps together"). Problems without torque limits never come here: they keep the
//! cap-only dual of `dual.rs` (same answers, same figures).
//!
//! In the variables of `reduced.rs` (`f_k = F_k + o_k`, effective caps `c_k = P_k,max - r_k`)
//! the torque is `tau_k = d_k + J_k^T f_k`, `d_k = C_k - J_k^T o_k`, so each limit is two
//! linear rows in `f_k`; only the m balance rows couple the arms. Convex; the optimum is unique
//! (`A_k` definite).
//!
//! **Scaling** (`dual_limits/data.rs`). Everything is solved in `x_k = f_k / phi` with the
//! objective divided by `pi` (`phi` the largest `|f_k|` and `pi` the power of the cap-only
//! optimum), rows divided by their limit, caps by `pi`: every number is O(1) whatever the
//! units, and the tolerances below are absolute in these units (rows: a fraction of the limit).
//!
//! **Algorithm** (`dual_limits/solve.rs`).
//! 0. **Warm start** (a `Distributor` solving consecutive steps; not the one-shot
//!    `distribute`): when the previous answer of this shape came from an active set that
//!    holds at least one constraint, the problem is scaled by the previous forces, and Newton
//!    on the previous set starts from the previous answer (forces and every multiplier,
//!    re-expressed in the new scales), or, when the two previous answers share that set,
//!    from their linear extrapolation (a smooth trajectory: the start's error is second
//!    order in the step, which saves one Newton step with held caps). If the set verifies
//!    (step 2's test, at most 3 passes) that point is the answer; the cap-only dual is not
//!    run. Otherwise, or after the fast path (no constraint held), the cold route below.
//!    The optimum is unique, so warm and cold answers agree to round-off (2.4e-14 relative
//!    in the wrenches, 1e-13 in the multipliers in `tests/distributor/dual_limits/warm.rs`),
//!    not bit for bit.
//! 1. The cap-only optimum of `dual.rs` (`f0`, `nu0`, `lambda0`). If it meets every limit
//!    (`|tau| <= t (1 + 10 tol)`) it is the answer (torque multipliers 0): the fast path.
//!    If the caps alone are infeasible the answer is `dual`'s own infeasible answer (`s*`,
//!    the balanced distribution, which ignores the limits; `torque_scale_needed` absent).
//! 2. Active set (`dual_limits/kkt.rs`, `dual_limits/newton.rs`): for a guess of the held
//!    rows and caps, Newton on the KKT equations of that set (exact in one step without held
//!    caps; per arm products with the reduction's `A_k^-1` and a q x q factorisation, q the
//!    arm's held constraints, then one m x m system in `nu`: the Schur complement
//!    `sum_k P_k`), then verification: every other row and cap holds to `10 tol`, every held
//!    multiplier is `>= -10 tol` (clamped to 0). Failing that, every violated constraint is
//!    added and every wrong-sign one dropped, up to 8 sets. Guesses, in order: the previous
//!    step's set from `f0` (when step 0 did not verify), the rows `f0` violates plus the caps
//!    `f0` holds (cold).
//! 3. If no guess verifies: the interior point (`dual_limits/ipm.rs`, Mehrotra
//!    predictor-corrector, per arm m x m, one m x m Schur complement per iteration, stop at
//!    residuals and complementarity `<= 1e-2 * 10 tol`), whose multipliers and slacks give the
//!    active set (held when the multiplier exceeds the slack) for step 2.
//! 4. The accepted set is solved once more by Newton from `f0` (the canonical start), so the
//!    cold answer depends only on the problem and the set: two cold solves of one problem
//!    agree bit for bit whichever guess found the set.
//!
//! Stopping rule: Newton stops at a KKT residual of `1e-3 tol` (scaled units; relative to the
//! O(1) scale of every term), or when it stagnates below `tol`. Cost: cold, the cap-only dual,
//! then per Newton step O(N (m^2 + q m^2 + q^3)) + O(m^3); one step without held caps, 2-5
//! with; warm, no cap-only dual and about 2 Newton steps with held caps (1 without).
//! The interior point costs O(N (n_k m^2 + m^3)) per iteration, 10-30 iterations.
//!
//! **Infeasible limits.** When no set verifies and the interior point does not converge, the
//! torque scale decides: `s_tau = min s` subject to `|tau_k,j| <= s t_k,j`, the balance and
//! the caps as given (the caps are feasible here: step 1 handled the rest), solved as an SOCP
//! without regularisation by Clarabel (`conic::torque_scale`, the formulation `socp` uses for
//! its own diagnosis). `torque_scale_needed` is the largest `|tau| / t` at that minimiser (an
//! achievable scale, the minimum to Clarabel's accuracy), the status `infeasible`, and the
//! wrenches that minimiser (it meets the caps and overloads the limits least) — the same
//! policy as `socp`. Arms with a zero cap carry `f_k = 0`; their torque `d_k` alone may
//! already exceed the limits (then `s_tau` is at least its ratio). Only if Clarabel fails does
//! the interior point's scale mode (`s` a variable, an (m + 1) x (m + 1) Schur complement,
//! the power weighted by `1e-7` to keep every per-arm block definite) stand in.
//!
//! Why not the interior point (session 6's choice, which left about 1 in 25 random
//! infeasible problems at `iteration_limit`, and more on tighter limits): with the power
//! weighted by `w = 1e-7`, the `s` row of its Newton system is a Schur complement of size
//! O(w) formed as the difference of terms of size O(D), `D = z / sigma` of the held rows
//! (-> infinity as the iteration converges): a relative error of about `D eps / w`, 1e-6 at
//! `D = 1e3`, so the iteration stalls (its round-off floor) before the scale is certified,
//! and the points it stops at miss the caps by about 1e-6 relative. A larger weight moves the
//! minimiser by `w` times the power spread. The regularisation is the cause; Clarabel's
//! homogeneous embedding needs none. Checked on 60+ random infeasible problems against an
//! independent SOCP written from the raw data (`tests/distributor/dual_limits/infeasible.rs`).
//!
//! **Allocation.** The scaled problem, the points, the active sets, the per-arm Newton blocks
//! (fixed size: at most m held constraints per arm, padded to m x m) and the verdicts live in
//! the `Distributor`'s workspace (`Warm`), sized by the first solve of a shape: the active-set
//! path allocates nothing after that. A warm solve (step 0) allocates nothing at all, with or
//! without caps; on the cold route without caps the cap-only optimum is the closed form (36),
//! written in place, and with caps the cap-only dual (`dual.rs`) allocates its own scratch.
//! The interior point and the infeasible answer allocate
//! (`tests/distributor/distributor_reuse.rs` counts).
//!
//! # Files
//! | file | what |
//! |---|---|
//! | `dual_limits/data.rs` | the scaled problem, rows, points and the conversions back |
//! | `dual_limits/kkt.rs` | active sets, verification, the active-set loop |
//! | `dual_limits/newton.rs` | Newton on a fixed active set (two passes per iteration) |
//! | `dual_limits/ipm.rs` | the interior point (power mode; torque-scale mode as fallback) |
//! | `dual_limits/solve.rs` | `dual_limited`: the policies above and the warm state |

mod data;
mod ipm;
mod kkt;
mod newton;
mod solve;

pub(crate) use solve::{Warm, dual_limited};
