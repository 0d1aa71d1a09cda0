//! The only code that touches MuJoCo (through mujoco-rs). Feature `sim`.
//!
//! MuJoCo's orderings (Jacobians as `jacp`/`jacr`, `cvel` as `[rot; lin]`, free-joint velocity
//! with the angular part in the body frame, quaternions `(w, x, y, z)`) are converted to ours
//! (`[linear; angular]`, world frame at the object reference point) in `bridge.rs` only.

pub mod bridge;
pub mod controller;
pub mod mujoco_log;
pub mod native;
pub mod oracle;
pub mod reach;
pub mod run;
pub mod scene;
pub mod scene_gen;
pub mod validate;
pub mod version;

/// The run plan (`sim::run::plan`), under its earlier path.
pub use run::plan as run_setup;
