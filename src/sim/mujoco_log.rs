//! Where MuJoCo's own messages go. MuJoCo's default handler prints every warning and error to
//! the console (stderr) and also appends it to `MUJOCO_LOG.TXT` in the current working
//! directory; a tool that writes its results into `--out` must not leave stray files wherever
//! it was started, so the file is turned off and the console kept.
//!
//! The run itself does not rely on these messages: it reads MuJoCo's warning counters
//! (`mjWARN_BADQACC`) and checks every control before MuJoCo sees it (`sim/run.rs`).

use mujoco_rs::wrappers::mj_logging::{log_config, set_log_config};

/// Keep MuJoCo's messages on stderr only (no `MUJOCO_LOG.TXT`). Call once, at the start of
/// the program, before any thread uses MuJoCo.
pub fn log_to_console_only() {
    let mut config = log_config();
    config.set_logto_file(false);
    config.set_logto_console(true);
    // SAFETY: called from `main` before any MuJoCo model, data or thread exists.
    unsafe { set_log_config(config) };
}
