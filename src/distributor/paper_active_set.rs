//! `paper`: the active-set algorithm of the paper, (40)-(49) and the flowchart (Fig. 2),
//! reproduced faithfully in the paper's null-space variables.
//!
//! # The parametrisation (40)-(41)
//! Stack `f = [f_1; ...; f_N]` (Nm), `W = [I ... I]` (m x Nm), `Q = blockdiag(A_k)` and
//! `R_k = A_k` in diagonal block k (40). Every `f` with `W f = alpha` is `f = f_0 + B y`:
//!
//! - `f_0 = W^+ alpha = W^T (W W^T)^-1 alpha`; since `W W^T = N I`, every block is `alpha / N`.
//! - `B` (Nm x (N-1)m, **erratum**: the paper prints m columns) is an orthonormal basis of
//!   `null(W)`. We build it in closed form as `B = H_N (x) I_m`, with `H_N` (N x (N-1)) the
//!   normalised Helmert contrasts: column `j = 1..N-1` has `1/sqrt(j(j+1))` in rows `1..j`,
//!   `-j/sqrt(j(j+1))` in row `j+1` and zeros below. Its columns are orthonormal and
//!   orthogonal to the all-ones vector, so `B^T B = I` and `W B = (1^T H_N) (x) I_m = 0`.
//!   The paper instead normalises independent columns of `I - W^+ W`; any basis of `null(W)`
//!   gives the same `f = f_0 + B y0` from (45), orthonormality only keeps `H(lambda)` below
//!   as well conditioned as `Q` itself. Block `B_k` is rows `k m .. (k+1) m` of `B`.
//!
//! With `y` in R^{(N-1)m} the caps are `g_i(y) = (f_0 + B y)^T R_i (f_0 + B y) - P_i,max`
//! (41), `P_i,max` being the effective cap [`Reduced::cap`] (`P_i,max - r_i`).
//!
//! # For given multipliers (42)-(48)
//! The Lagrangian (42) is quadratic in `y`; its stationary point (43) is
//! `y0(lambda) = -H(lambda)^-1 b(lambda)` (45)/(48) with
//! `H(lambda) = B^T (Q + sum_k lambda_k R_k) B = sum_k (1 + lambda_k) B_k^T A_k B_k` and
//! `b(lambda) = sum_k (1 + lambda_k) B_k^T A_k f_{0,k}`, solved with a Cholesky factorisation
//! of `H(lambda)`. Then `f = f_0 + B y0`. (The closed form of THEORY.md is *not* used here.)
//!
//! # The search (flowchart, Fig. 2)
//! For `k = 0, 1, ..., N_c` (`N_c` = number of arms with a cap; an uncapped arm can never be
//! active, its `lambda` is 0), for each of the `C(N_c, k)` subsets `S` of capped arms in
//! lexicographic order of arm index: set `lambda_i = 0` outside `S`, solve the k equations
//! `g_i(y0(lambda)) = 0, i in S` for `lambda_S` (step 3), and accept the **first** candidate
//! (step 4) with
//! - `lambda_i >= -lambda_tol` for `i in S` (tiny negatives are reported as 0),
//! - `g_i <= tol * scale_i` for every capped arm outside `S` (inside `S` it is 0 by
//!   construction, to the root-finding tolerance),
//! - `H(lambda) = B^T (Q + sum lambda_k R_k) B` positive definite: its Cholesky factorisation
//!   succeeds (the one used to compute `y0`).
//!
//! Then `f* = f_0 + B y0` (step 7). If no subset passes (step 9) the status is
//! [`Status::Infeasible`] with `f` empty (the dispatcher in `mod.rs` fills in the balanced
//! distribution and `s*`). Because the objective is strictly convex, any candidate that passes
//! is a KKT point and hence *the* global optimum (43)-(44), (47)/(49), so the first passing
//! subset is as good as any later one.
//!
//! # How the k equations are solved (the paper leaves this open)
//! Damped Newton on `lambda_S` with the analytic Jacobian. Implicit differentiation of
//! `H(lambda) y0 = -b(lambda)` gives `H dy0/dlambda_j = -B_j^T A_j f_j`, hence
//!
//! `dg_i/dlambda_j = 2 f_i^T A_i B_i dy0/dlambda_j = -2 u_i^T H^-1 u_j`, `u_j = B_j^T A_j f_j`,
//!
//! a symmetric negative semidefinite k x k matrix `J = -2 U^T H^-1 U` (it is the Hessian of
//! the concave dual function `d(lambda) = min_y L(y, lambda)` whose gradient is `g`). The
//! Newton step solves `(-J) dlambda = g` by Cholesky (with a growing Levenberg-Marquardt
//! shift `mu I` if `-J` is numerically singular), and a backtracking line search halves the
//! step until `||g / scale||_2` decreases by the Armijo factor `1 - 1e-4 t` and `H(lambda)`
//! stays positive definite (outside that domain `y0` is a saddle, not a minimiser, and the
//! candidate would fail step 4 anyway). Iterations stop when `max_i |g_i| / scale_i <= tol`
//! ([`Settings::tolerance`]). When the residual is below `sqrt(tol)` but stops improving (the
//! line search fails, the residual does not halve within 10 steps, or
//! [`Settings::max_iterations`] steps are used up) the root is accepted at that
//! floating-point floor, and the note of an accepted subset says so; this happens with zero
//! caps, whose multipliers grow to ~1e9 and make `H(lambda)` badly conditioned. Otherwise the
//! subset is declared rootless: line search stalled, iteration limit, or a multiplier beyond
//! `1e12` in magnitude. `scale_i` is `P_i,max` for a positive cap, and the
//! unconstrained total load `f^T Q f` at `lambda = 0` for a zero or negative cap (1 if that
//! is 0 too).
//!
//! Starting points, tried in order until one converges: `lambda_S = 0`, then the "scaling"
//! guess `lambda_i = sqrt(P_i(0) / P_i,max) - 1` (exact if arm i's share of the common
//! stationarity vector did not change with `lambda_i`, as for one weak arm among strong ones).
//!
//! # Several roots (the paper leaves this open)
//! On the convex set where `H(lambda)` is positive definite, `g` restricted to `lambda_S` is
//! the gradient of the concave `d`, which is strictly concave for `|S| < N` whenever every
//! `f_j`, `j in S`, is nonzero (true for `alpha != 0` and `1 + lambda_j != 0`): the columns
//! `u_j = h_j (x) A_j f_j` of `U` are then independent because any N-1 rows `h_j` of `H_N`
//! are. So each subset has **at most one** root in that domain, and the
//! iterates never leave it: several starting points can only find the same root, and roots
//! with `H` indefinite (which step 4 rejects anyway) are never produced. The first converged
//! root is therefore taken; roots with some `lambda_i < 0` are rejected by step 4.
//!
//! `S` = all N arms (every arm capped) is special: `y0` depends only on the ratios of the
//! weights `1 + lambda_k`, so `g` is constant along the ray `(1 + lambda) -> t (1 + lambda)`
//! and `J` is singular in that direction. The Newton step is then the minimum-norm
//! (pseudo-inverse) step, and a converged root is moved along its ray to the representative
//! with `min_k lambda_k = 0` (the smallest multipliers; it satisfies `lambda >= 0` iff any
//! representative does). That representative also solves the subset without the arm whose
//! `lambda` is 0, which was tried before, so this level can only supply the answer if that
//! solve failed numerically, or when all N caps bind at the optimum: then the objective
//! equals `sum_k P_k,max`, its largest value on the feasible set, so the feasible set is a
//! single point (`s* = 1`) and the N equations in effectively N-1 unknowns are consistent.
//! Otherwise they have no root and the least-squares iteration stalls.
//!
//! # Shortcuts and edge cases
//! - A negative effective cap (`r_i > P_i,max`, beyond `-tol * scale_i`) makes `g_i > 0`
//!   for every `f`, so every subset fails step 4: the search is skipped and the status is
//!   `infeasible` (0 subsets). A cap negative only by rounding (`P_i,max = 0` minus a residual
//!   `r_i` of order 1e-16) is treated like a zero cap.
//! - A zero cap with `alpha != 0` has no KKT point (Slater fails: `f_i = 0` forces `nu = 0`);
//!   Newton drives `lambda_i` up geometrically (about x1.5 per step) until `P_i <= tol *
//!   scale_i` and the other equations of the subset have converged, so the result is optimal
//!   to the tolerance (total power within about `sqrt(tol)` relative) and the reported
//!   `lambda_i` is large (1e5 to 1e10), not a true multiplier.
//! - `N = 1`: `B` has no columns, `f = f_0 = alpha`; accepted at `k = 0` if the cap holds,
//!   otherwise the `k = 1` equation does not depend on `lambda` and the status is infeasible.
//!
//! # Cost
//! Each function evaluation factors the (N-1)m x (N-1)m matrix `H(lambda)`; the search visits
//! up to `2^N_c` subsets (the dispatcher refuses N > [`Settings::paper_max_arms`]).
//! `iterations` counts subsets tried plus Newton steps.
//!
//! # Files
//! | file | what |
//! |---|---|
//! | `paper_active_set/search.rs` | [`paper`]: the search over subsets, step 4 and step 7 |
//! | `paper_active_set/null_space.rs` | `f = f_0 + B y`, `y0(lambda)` and the Jacobian (40)-(48) |
//! | `paper_active_set/newton.rs` | the damped Newton solve of one subset's cap equations |

mod newton;
mod null_space;
mod search;

#[cfg(doc)]
use super::reduced::Reduced;
#[cfg(doc)]
use super::status::{Settings, Status};

pub use search::paper;
