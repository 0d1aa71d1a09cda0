//! Why recording, inspecting or recovering an MCAP file failed: an `Err` that names the file
//! and, where there is one, the channel (topic) and the field.

use std::path::PathBuf;

use thiserror::Error;

/// A failure of the recording layer. Every variant names the file it concerns.
///
/// I/O failures keep the operating system's error as [`std::error::Error::source`] and show it
/// in the message (`run.mcap: No space left on device (os error 28)`).
#[derive(Debug, Error)]
#[non_exhaustive]
pub enum RecordError {
    /// Creating, writing, flushing or reading the file failed in the operating system.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },

    /// The `mcap` crate refused an operation for a reason other than I/O.
    #[error("{}: MCAP: {source}", path.display())]
    Mcap {
        path: PathBuf,
        #[source]
        source: mcap::McapError,
    },

    /// A message's log time is earlier than the previous message's: the file must be in
    /// time order.
    #[error(
        "{}: channel `{topic}`: log_time {log_time_ns} ns is earlier than the previous message's \
         {previous_ns} ns; messages must be written in time order",
        path.display()
    )]
    OutOfOrder { path: PathBuf, topic: String, log_time_ns: u64, previous_ns: u64 },

    /// A number in a JSON message is NaN or infinite (JSON has no such numbers; serde_json
    /// would silently write `null`).
    #[error(
        "{}: channel `{topic}`: field `{field}` is {value}; JSON values must be finite",
        path.display()
    )]
    NonFinite { path: PathBuf, topic: String, field: String, value: f64 },

    /// A message could not be serialised (JSON) or encoded (protobuf).
    #[error("{}: channel `{topic}`: cannot encode the message: {reason}", path.display())]
    Encode { path: PathBuf, topic: String, reason: String },

    /// A channel handle is unknown to this recorder, or of the other encoding.
    #[error("{}: channel `{topic}`: {reason}", path.display())]
    Channel { path: PathBuf, topic: String, reason: String },

    /// `recover`'s output names the input file itself (the same path, a symlink to it, a hard
    /// link: the same device and inode).
    #[error(
        "{}: is the same file as the input {} (same device and inode); recover writes a new \
         file: give an output path that is not the input, a link to it or a symlink to it",
        output.display(),
        input.display()
    )]
    SameFile { input: PathBuf, output: PathBuf },

    /// The file is not an MCAP file (no magic, no header) or cannot be read at all.
    #[error("{}: not a readable MCAP file: {reason}", path.display())]
    NotMcap { path: PathBuf, reason: String },
}

impl RecordError {
    /// Wraps an `mcap` error for `path`, unwrapping I/O errors so that the OS error is shown.
    pub(crate) fn from_mcap(path: &std::path::Path, err: mcap::McapError) -> Self {
        match err {
            mcap::McapError::Io(source) => RecordError::Io { path: path.to_path_buf(), source },
            source => RecordError::Mcap { path: path.to_path_buf(), source },
        }
    }

    /// Wraps an I/O error for `path`.
    pub(crate) fn io(path: &std::path::Path, source: std::io::Error) -> Self {
        RecordError::Io { path: path.to_path_buf(), source }
    }
}
