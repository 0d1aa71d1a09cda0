//! The only code that touches MuJoCo (through mujoco-rs). Feature `sim`.

pub mod version;
