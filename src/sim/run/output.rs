//! A run's output folder: locked for the run, so that two runs never write into one folder,
//! and the summary written atomically (a temporary file, flushed, then renamed over
//! `summary.json`), so that a full disk or a crash never leaves a truncated or empty summary
//! in place of an earlier good one.

use std::fs::{File, OpenOptions, TryLockError};
use std::io::Write;
use std::path::{Path, PathBuf};

use crate::report::summary::RunSummary;

/// Name of the lock file inside the folder.
pub const LOCK_FILE: &str = ".coload.lock";

/// Why the output folder cannot be used.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum OutputError {
    /// The folder (or its lock file) could not be created.
    #[error("{}: cannot create the output folder: {source}", dir.display())]
    Create { dir: PathBuf, source: std::io::Error },
    /// The path names a file, not a folder.
    #[error("{}: is a file, not a folder; give the run a folder with --out (it writes summary.json and run.mcap into it)", dir.display())]
    NotAFolder { dir: PathBuf },
    /// Another run holds the folder.
    #[error(
        "{}: another coload run is writing into this folder{holder}; wait for it, or give this run its own folder with --out",
        dir.display()
    )]
    Busy { dir: PathBuf, holder: String },
    /// The summary could not be written.
    #[error("{}: cannot write the summary: {source}", path.display())]
    Summary { path: PathBuf, source: std::io::Error },
}

impl OutputError {
    /// Whether the error is a full disk (or quota).
    pub fn is_disk_full(&self) -> bool {
        match self {
            OutputError::Create { source, .. } | OutputError::Summary { source, .. } => super::is_disk_full(source),
            OutputError::Busy { .. } | OutputError::NotAFolder { .. } => false,
        }
    }
}

/// A locked output folder; the lock is released when this is dropped (or the process dies).
#[derive(Debug)]
pub struct OutputDir {
    dir: PathBuf,
    _lock: File,
}

impl OutputDir {
    /// Create `dir` if needed and lock it for this process.
    ///
    /// # Errors
    /// [`OutputError::Busy`] when another run holds it (naming its process id), `NotAFolder`
    /// when `dir` is a file, `Create` when it cannot be made.
    pub fn lock(dir: &Path) -> Result<OutputDir, OutputError> {
        let create = |source| OutputError::Create { dir: dir.to_owned(), source };
        if dir.exists() && !dir.is_dir() {
            return Err(OutputError::NotAFolder { dir: dir.to_owned() });
        }
        std::fs::create_dir_all(dir).map_err(create)?;
        let path = dir.join(LOCK_FILE);
        let mut file = OpenOptions::new().read(true).write(true).create(true).truncate(false).open(&path).map_err(create)?;
        match file.try_lock() {
            Ok(()) => {}
            Err(TryLockError::WouldBlock) => {
                let holder = std::fs::read_to_string(&path)
                    .ok()
                    .and_then(|s| s.trim().parse::<u32>().ok())
                    .map_or_else(String::new, |pid| format!(" (process {pid})"));
                return Err(OutputError::Busy { dir: dir.to_owned(), holder });
            }
            Err(TryLockError::Error(e)) => return Err(create(e)),
        }
        // The holder's pid, for the message another run prints (best effort).
        let _ = file.set_len(0).and_then(|()| writeln!(file, "{}", std::process::id())).and_then(|()| file.flush());
        Ok(OutputDir { dir: dir.to_owned(), _lock: file })
    }

    /// The folder.
    pub fn path(&self) -> &Path {
        &self.dir
    }

    /// Write `summary` to `DIR/summary.json` atomically.
    ///
    /// # Errors
    /// [`OutputError::Summary`]; the earlier `summary.json`, if any, is then left as it was.
    pub fn write_summary(&self, summary: &RunSummary) -> Result<PathBuf, OutputError> {
        let path = self.dir.join("summary.json");
        let json = serde_json::to_string_pretty(summary).map_err(|e| OutputError::Summary { path: path.clone(), source: std::io::Error::other(e) })?;
        write_atomic(&path, format!("{json}\n").as_bytes()).map_err(|source| OutputError::Summary { path: path.clone(), source })?;
        Ok(path)
    }
}

/// Write `bytes` to `path` through a temporary file in the same folder, flushed to disk, then
/// renamed over `path`. On error the temporary file is removed and `path` is untouched.
///
/// # Errors
/// The I/O error (a full disk is `StorageFull`).
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().map_or_else(|| "out".into(), |n| n.to_string_lossy().into_owned());
    let tmp = path.with_file_name(format!(".{name}.tmp-{}", std::process::id()));
    let result = (|| {
        let mut f = File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        std::fs::rename(&tmp, path)
    })();
    if result.is_err() {
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_second_lock_is_refused_and_released_on_drop() {
        let dir = std::env::temp_dir().join(format!("coload-lock-{}", std::process::id()));
        let first = OutputDir::lock(&dir).unwrap();
        let e = OutputDir::lock(&dir).unwrap_err();
        assert!(matches!(e, OutputError::Busy { .. }), "{e}");
        assert!(e.to_string().contains(&format!("process {}", std::process::id())), "{e}");
        drop(first);
        OutputDir::lock(&dir).unwrap();
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn atomic_write_replaces_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("coload-atomic-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("summary.json");
        write_atomic(&p, b"one").unwrap();
        write_atomic(&p, b"two").unwrap();
        assert_eq!(std::fs::read(&p).unwrap(), b"two");
        assert_eq!(std::fs::read_dir(&dir).unwrap().count(), 1);
        // A folder that does not exist: an error, and nothing is left behind.
        assert!(write_atomic(&dir.join("no/such/summary.json"), b"x").is_err());
        let _ = std::fs::remove_dir_all(&dir);
    }
}
