//! The only code that touches MuJoCo (through mujoco-rs). Feature `sim`.
//!
//! MuJoCo's orderings (Jacobians as `jacp`/`jacr`, `cvel` as `[rot; lin]`, free-joint velocity
//! with the angular part in the body frame, quaternions `(w, x, y, z)`) are converted to ours
//! (`[linear; angular]`, world frame at the object reference point) in `bridge.rs` only.

pub(crate) mod bridge;
pub(crate) mod controller;
pub(crate) mod mujoco_log;
pub mod native;
pub mod oracle;
pub mod reach;
pub mod run;
pub mod scene;
pub mod scene_gen;
pub mod validate;
pub mod version;

pub use mujoco_log::log_to_console_only;

