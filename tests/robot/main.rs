//! The native kinematics and dynamics (`src/robot/`, and `sim/native.rs`, which builds them
//! from MuJoCo models), checked against MuJoCo, finite differences and analytic cases.
//! Modules that need MuJoCo are compiled with the `sim` feature only.
//!
//! `cargo test --test robot` runs them all; `cargo test --test robot ik::` one module.

mod common;

mod closed_chain;
mod control;
mod dynamics;
mod ik;
mod kinematics;
mod native;
mod object;
