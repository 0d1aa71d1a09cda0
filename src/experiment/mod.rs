//! Experiments: what one run does (scene, object, arms, trajectory, method, control, recording),
//! read from YAML, and the object reference trajectories. The control law the YAML configures
//! is `robot::control`.
//! Nothing here calls MuJoCo; `sim/run.rs` executes an experiment.
//!
//! - [`spec`]: the YAML schema (every key documented in `experiments/README.md`).
//! - [`load`]: reading a file and the checks that need no scene; errors with line and column.
//! - [`locate`]: line and column of a key path in a block-style text.
//! - [`overrides`]: values given outside the file (`--duration`, `--method`), applied to the
//!   YAML tree before the typed parse, errors naming them.
//! - [`trajectory`]: object reference trajectories (hold, waypoints, random waypoints,
//!   circle, Lissajous), analytic pose, twist, acceleration.
//! - [`draws`]: the seeded, portable random numbers of `seed`.
//! - [`perturb`]: `object.perturb`, a payload belief drawn from `seed`.

pub mod draws;
pub mod load;
pub mod locate;
pub mod overrides;
pub mod perturb;
mod shape;
pub mod spec;
pub mod trajectory;

pub use load::{Experiment, ExperimentError};
pub use overrides::{Override, Overrides};
