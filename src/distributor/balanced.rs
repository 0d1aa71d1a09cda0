//! `balanced`: the smallest common cap scale `s*` (THEORY.md "Feasibility") and the
//! distribution that attains it, the one that minimises the largest load ratio.
//!
//! **Problem.** With `p_k = P_k,max` and residuals `r_k` (`reduced.rs`, so `P_k = f_k^T A_k f_k
//! + r_k`): `s* = min t >= 0` s.t. `sum_k f_k = alpha`, `f_k^T A_k f_k + r_k <= t p_k` for capped
//! arms; uncapped arms are unconstrained. `s* > 1` means (39) is infeasible.
//!
//! **Dual.** Lagrangian `t + sum mu_k (f_k^T A_k f_k + r_k - t p_k) + nu^T (alpha - sum f_k)`:
//! minimising over `t` forces `sum_k mu_k p_k = 1`; over an uncapped arm's `f_k` (a linear
//! term) forces `nu = 0`; over a capped arm's, `2 mu_k A_k f_k = nu`. So, with
//! `phi(mu) = alpha^T M(mu)^-1 alpha`, `M(mu) = sum_k A_k^-1 / mu_k` (as in `dual.rs`, `u = mu`):
//! `s* = max { g(mu) = phi(mu) + sum_k mu_k r_k : mu >= 0, sum_k mu_k p_k = 1 }`, where
//! `phi = 0` as soon as one arm has `mu_k = 0` or is uncapped (that arm carries `alpha` for free).
//! `g` is concave and homogeneous of degree 1, `dg/dmu_i = P_i` (the power of arm i at
//! `f_i = A_i^-1 z / mu_i`, `z = M^-1 alpha`), Hessian as in `dual.rs`; `g(mu) <= s* <= max_i
//! P_i / p_i` brackets `s*` at every `mu` (duality gap).
//!
//! **Two regimes.** Let `rho = max_k r_k / p_k` (capped arms) and `J` its arg-max. Every arm
//! has ratio `>= r_k / p_k`, so `s* >= rho`; on the boundary of the simplex `g = mu . r <= rho`.
//! - (a) `s* > rho`: the maximiser is interior, every capped arm has `mu_k > 0` and ratio `s*`,
//!   and `g` is strictly concave on the simplex (its Hessian vanishes only along `mu`), so
//!   `mu` and `f` are unique. Solved by Newton on the simplex.
//! - (b) `s* = rho`: arms `J` must carry `f_k = 0` (ratio `r_k / p_k = rho`) and the others
//!   must carry `alpha` at ratio `<= rho`. This happens iff the team without `J` reaches
//!   `s*_{-J} <= rho`, and always when an arm is uncapped. The minimiser is then not unique;
//!   we return the one obtained by recursing on the team without `J` (progressive filling):
//!   the lexicographic min-max distribution (minimise the largest ratio, then the largest
//!   among the remaining arms, ...). With uncapped arms this makes every capped arm carry
//!   `f_k = 0` (its least possible power `r_k`) and the uncapped arms share `alpha` at least
//!   power (36). The multipliers are `mu_k = 1 / (|J| p_k)` on `J`, 0 elsewhere; `nu = 0`.
//!
//! Regime test: any `mu` with `g(mu) > rho` proves (a); we try the Newton starting point, and
//! only if it fails do we solve the team without `J` (at most N nested levels: polynomial).
//! When (a) holds only through that sub-team, the maximiser sits near the vertex of `J`
//! (`mu = (1 - e) v_J + e mu_-J + ...`, `g = rho + e (s*_-J - rho) + O(e^2)`), a two-scale
//! point that Newton from a generic start can miss by sliding into the face along a wrong
//! direction; there the start is the best point of that segment (golden section on `log e`).
//!
//! **Newton on the simplex.** Maximise `g` s.t. `p . mu = 1`, `mu > 0`: the step solves
//! `-H d = grad - sigma p`, `p . d = 0`. `H` is singular along `mu` (homogeneity), but
//! `K = -H + kappa p p^T` is positive definite (`p . mu = 1 != 0`) and equals `-H` on
//! `p . d = 0`: `d = K^-1 grad - sigma K^-1 p`, `sigma = p.K^-1 grad / p.K^-1 p`. As in
//! `dual.rs` the step tried first is Newton on the equivalent equations
//! `(P_i / p_i)^-1/2 = s^-1/2` (fewer steps), the plain one if it is not an ascent direction;
//! then a fraction-to-boundary rule and Armijo backtracking. Start: `mu_k ~ sqrt(L0_k / p_k)`
//! with `L0_k` the unconstrained loads (36), exact when all `A_k` are proportional and `r = 0`.
//! Stop: relative duality gap `(max_i P_i / p_i - g(mu)) / max_i P_i / p_i <= tol`; the
//! reported `s*` is the upper end (the largest ratio of the returned `f`), the lower end
//! `g(mu)` is what `dual` uses to certify infeasibility.
//!
//! **Edge cases.** No capped arm: `cap_scale` is `None`, `balanced` returns (36) with a note.
//! A capped arm with `p_k = 0`: it must carry `f_k = 0`; if its residual `r_k > 0` (beyond
//! round-off, `1e-9` of its bias power `C_k^T W_k C_k`), no scale works: `s*` is infinite,
//! reported as `None` (JSON has no infinity) with status `infeasible` and a note, and the
//! other arms are balanced among themselves. Likewise when only zero-cap arms remain to carry
//! a non-zero `alpha` (then `f` is (36)). `alpha = 0`: `f = 0`, `s* = rho`.
//!
//! # Files
//! | file | what |
//! |---|---|
//! | `balanced/solve.rs` | [`balanced`], `cap_scale_with`: zero caps, infinite `s*`, the answer |
//! | `balanced/team.rs` | the recursion over sub-teams: regime test, regime (b), starting points |
//! | `balanced/simplex.rs` | regime (a): Newton on the simplex |

mod simplex;
mod solve;
mod team;

pub use solve::balanced;
pub(crate) use solve::{balanced_with, cap_scale_with, solve_with};
