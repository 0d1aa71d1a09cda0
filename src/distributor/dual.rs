//! `dual`: the exact power-capped optimum (39) by Newton's method on the concave dual
//! (THEORY.md, case 2). Polynomial in N: each step costs O(N m^3 + N^2 m + N^3).
//!
//! Problem (39) in the variables of `reduced.rs`, with effective caps `c_k = P_k,max - r_k`:
//! minimise `sum_k f_k^T A_k f_k` s.t. `sum_k f_k = alpha`, `f_k^T A_k f_k <= c_k` (capped k).
//!
//! **Dual.** With `u_k = 1 + lambda_k` (`u_k = 1` for uncapped arms), stationarity
//! `2 u_k A_k f_k + nu = 0` and `sum f_k = alpha` give `f_k = A_k^-1 z / u_k`, `nu = -2 z`,
//! `z = M(u)^-1 alpha`, `M(u) = sum_k A_k^-1 / u_k`, and the dual function
//! `d(lambda) = phi(u) - sum_k lambda_k c_k` with `phi(u) = alpha^T M(u)^-1 alpha`
//! (THEORY.md case 2; (29) at `u = 1`). `d` is concave; maximise it over `lambda >= 0`.
//!
//! **Derivatives of phi** (shared with `balanced.rs`, where `u = mu`). Write `L_i = f_i^T A_i
//! f_i = z^T A_i^-1 z / u_i^2` (arm i's load). From `dM/du_i = -A_i^-1 / u_i^2`:
//! - `d phi / du_i = -alpha^T M^-1 (dM/du_i) M^-1 alpha = z^T A_i^-1 z / u_i^2 = L_i`, so the
//!   dual gradient is `L_i - c_i` (THEORY.md: `P_i(lambda) - P_i,max`);
//! - `dz/du_j = -M^-1 (dM/du_j) z = M^-1 f_j / u_j`, hence
//!   `H_ij = dL_i/du_j = 2 f_i^T M^-1 f_j / (u_i u_j) - 2 delta_ij L_i / u_i`.
//! - Concavity: with `v = sum_i x_i f_i / u_i`, `x^T H x = 2 (v^T M^-1 v - sum_i x_i^2 L_i / u_i)`.
//!   By (28) with `A_i -> u_i A_i`, `v^T M^-1 v` is the least `sum_i g_i^T u_i A_i g_i` over
//!   splits `sum g_i = v`, and `g_i = x_i f_i / u_i` is one split, of value
//!   `sum_i x_i^2 L_i / u_i`: so `H <= 0`. Equality needs that split to be optimal, i.e.
//!   `x` proportional to `u`: `phi` is homogeneous of degree 1 (`M(t u) = M(u) / t`), `H u = 0`,
//!   and `H` is definite on any subset of arms that leaves one arm out.
//!
//! **Algorithm.** Projected Newton for bound constraints (Bertsekas, SIAM J. Control Optim.
//! 20(2), 1982): arms at `lambda_k = 0` whose gradient points outward are held (direction
//! `-lambda_k`), the rest take a Newton step on their block of `-H`; Armijo backtracking along
//! the projected arc `max(0, lambda + t p)`. The step first tried is Newton on the equivalent
//! equations `P_k^-1/2 = c_k^-1/2` (exact in one step for identical arms, where `P_k^-1/2` is
//! affine in `lambda_k`; fewer steps in general), the plain one if that is not an ascent
//! direction. Start: `lambda_k = sqrt(L0_k / c_k) - 1` from the unconstrained loads `L0`.
//! When every arm is capped and free, the block is singular along `u` (homogeneity); along
//! that ray `d` is linear with slope `d(lambda) - sum c_k < 0` for a feasible problem (weak
//! duality: `d <= p* <= sum c`), so the exact line search is `u <- u / min_k u_k`, and the arm
//! reaching `lambda = 0` is held for that step. Stop: natural KKT residual
//! `max_k |lambda_k - max(0, lambda_k + (L_k - c_k) / c_k)| <= tol` (primal feasibility and
//! complementarity relative to the caps; stationarity and `sum f = alpha` hold by construction).
//!
//! **Policies.** Fast path: the unconstrained optimum (36) when it meets every cap.
//! Feasibility is decided first (`balanced.rs`): the balanced dual multipliers `mu` certify
//! infeasibility when `g(mu) = phi(mu) + mu . r > 1 + tol`, i.e. `phi(mu) > sum mu_k c_k`, so
//! `d` grows without bound along `1 + lambda = t mu` (THEORY.md "Feasibility"); the status is
//! then `infeasible` with `s*` and the balanced distribution that test computed (the
//! dispatcher's infeasible policy, which other capped methods leave to the dispatcher). Arms
//! with an effective cap `c_k <= tol P_k,max` (zero caps) carry `f_k = 0` and leave the dual
//! (their multiplier is unbounded; reported as 0 with a note). If Newton
//! fails while `s* >= 1 - 100 tol` (the feasible set is numerically one point) the balanced
//! distribution is returned.
//!
//! # Files
//! | file | what |
//! |---|---|
//! | `dual/phi.rs` | the evaluator of `phi(u)` and its derivatives (shared with `balanced.rs`) |
//! | `dual/newton.rs` | the projected Newton iteration and its dense N x N Cholesky solves |
//! | `dual/solve.rs` | `dual_into`: fast path, feasibility certificate, zero caps, fallbacks |

mod newton;
mod phi;
mod solve;

pub(crate) use newton::{FLAT, chol_regularised, chol_solve};
pub(crate) use phi::Phi;
pub(crate) use solve::dual_into;
