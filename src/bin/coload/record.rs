//! `coload inspect` and `coload recover`: reading and repairing a run's MCAP file.

use std::path::Path;
use std::process::ExitCode;

use crate::output::{Format, emit};

/// List the file's channels, schemas, counts, time range and metadata; with `verify`, read
/// every chunk too (exit 1 when anything is wrong).
pub(crate) fn inspect(file: &Path, format: Format, verify: bool) -> anyhow::Result<ExitCode> {
    let mut report = coload::record::inspect(file)?;
    if verify {
        report.verification = Some(coload::record::verify(file)?);
    }
    match format {
        Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n"))?,
        Format::Table => emit(&report.to_string())?,
    }
    Ok(if report.verification.as_ref().is_some_and(|v| !v.ok()) { ExitCode::from(1) } else { ExitCode::SUCCESS })
}

/// Write the complete, intact chunks of `input` to a readable, indexed `output`. Exit 1 when
/// corrupt chunks were skipped (listed in the report); the rest was kept.
pub(crate) fn recover(input: &Path, output: &Path, format: Format) -> anyhow::Result<ExitCode> {
    let report = coload::record::recover(input, output)?;
    match format {
        Format::Json => emit(&(serde_json::to_string_pretty(&report)? + "\n"))?,
        Format::Table => emit(&report.to_string())?,
    }
    Ok(if report.dropped.is_empty() { ExitCode::SUCCESS } else { ExitCode::from(1) })
}
