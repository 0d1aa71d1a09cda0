//! Experiments: what one run does (scene, object, arms, trajectory, method, control, recording),
//! read from YAML, and the object reference trajectories. The control law the YAML configures
//! is `robot::control`.
//! Nothing here calls MuJoCo; `sim/run.rs` executes an experiment.
//!
//! - [`spec`]: the YAML schema (every key documented in `experiments/README.md`).
//! - `load`: reading a file and the checks that need no scene; errors with line and column.
//! - `overrides`: values given outside the file (`--duration`, `--method`), applied to the
//!   YAML tree before the typed parse, errors naming them.
//! - [`trajectory`]: object reference trajectories (hold, waypoints, random waypoints,
//!   circle, Lissajous), analytic pose, twist, acceleration.
//! - `draws`: the seeded, portable random numbers of `seed`.
//! - `inertia`: whether `object.inertia` is a rigid body's (positive definite, triangle
//!   inequality of the principal moments).
//! - [`perturb`]: `object.perturb`, a payload belief drawn from `seed`.
//! - [`mujoco`]: the `mujoco:` block, MuJoCo's solver and integrator options.

pub(crate) mod draws;
pub(crate) mod inertia;
pub(crate) mod load;
pub mod mujoco;
pub(crate) mod overrides;
pub(crate) mod perturb;
mod shape;
pub mod spec;
pub mod trajectory;

pub use load::{Experiment, ExperimentError, GeneratedScene, Position};
pub use overrides::{Override, Overrides};
pub use perturb::{MAX_INERTIA_DRAWS, Payload, PerturbError, PerturbSpec, perturb};
