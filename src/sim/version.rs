//! Which MuJoCo this build links, and a smoke check that it loads and steps a model.

use std::ffi::CStr;

use mujoco_rs::mujoco_c::{mj_version, mj_versionString};
use mujoco_rs::prelude::*;

/// The MuJoCo version mujoco-rs was built for.
pub const EXPECTED_MUJOCO: &str = "3.17.0";

/// The version string of the MuJoCo library loaded at run time (e.g. `3.17.0`).
pub fn mujoco_version() -> String {
    // SAFETY: mj_versionString returns a pointer to a static, NUL-terminated string.
    unsafe { CStr::from_ptr(mj_versionString()).to_string_lossy().into_owned() }
}

/// MuJoCo's numeric version (3_017_000 for 3.17.0).
pub fn mujoco_version_number() -> i32 {
    // SAFETY: mj_version has no preconditions.
    unsafe { mj_version() }
}

/// Load an MJCF string and step it `steps` times; returns the simulated time (s).
///
/// # Errors
/// MuJoCo's compile error message when the model does not load.
pub fn smoke_step(xml: &str, steps: usize) -> Result<f64, String> {
    let model = MjModel::from_xml_string(xml).map_err(|e| e.to_string())?;
    let mut data = model.make_data();
    for _ in 0..steps {
        data.step();
    }
    Ok(data.time())
}
