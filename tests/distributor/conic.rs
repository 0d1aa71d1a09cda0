//! Tests of the `socp` method (src/distributor/conic.rs) and of `cap_scale_socp`, against
//! independent oracles: the KKT conditions built from the raw problem data (A_k = J_k W_k
//! J_k^T computed here), the closed form, and hand-solved cases.
//!
//! One child module per concern: `exact` (closed form, hand-solved), `feasibility`
//! (infeasible problems, `cap_scale_socp`), `random` (random and proptest problems),
//! `agreement` (with `dual` and `balanced`), `edge` (degenerate inputs); `helpers` holds the
//! shared KKT check and generators.

#![allow(clippy::needless_range_loop)]

mod agreement;
mod edge;
mod exact;
mod feasibility;
mod helpers;
mod random;
mod scaling;
