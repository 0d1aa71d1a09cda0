//! Everything that steps or queries MuJoCo (`src/sim/`; the `sim` feature): scenes, the oracle,
//! validation of the native model, and real runs of `coload run` with their MCAP files.
//!
//! `cargo test --test sim` runs them all; `cargo test --test sim run_mcap::` one module.
#![cfg(feature = "sim")]

mod body_order;
mod common;
mod joint_limits;
mod mujoco_options;
mod oracle_terms;
mod oracle_welds;
mod reach;
mod run_accounting;
mod run_hook;
mod run_experiments;
mod run_mcap;
mod run_mcap_layout;
mod run_mcap_viz;
mod run_parallel;
mod run_stops;
mod scene_arms;
mod scene_errors;
mod scene_identity;
mod scene_load;
mod scene_payload;
mod settle;
mod smoke;
mod validate;
