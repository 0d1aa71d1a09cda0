//! What every command shares: the output format, writing to standard output, the progress
//! bar, the stop flag of the signals, and the `--method` parser.

use clap::ValueEnum;

use coload::distributor::Method;

/// `--format`: JSON (for scripts) or a table (for people).
#[derive(Clone, Copy, ValueEnum, PartialEq, Eq)]
pub(crate) enum Format {
    Json,
    Table,
}

/// Write to standard output; a closed pipe (`coload run .. | head`) is not an error, any other
/// failure is (a full disk, a closed descriptor: exit 2, so that a script does not take a
/// missing output for success).
pub(crate) fn emit(text: &str) -> anyhow::Result<()> {
    use std::io::Write;
    let mut out = std::io::stdout().lock();
    match out.write_all(text.as_bytes()).and_then(|()| out.flush()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(anyhow::anyhow!("cannot write to standard output: {e}")),
        _ => Ok(()),
    }
}

/// A progress bar on stderr drawn with `template`: hidden with `quiet`, when stderr is not a
/// terminal, or when `CI` is set.
pub(crate) fn progress_bar(quiet: bool, template: &str) -> indicatif::ProgressBar {
    use std::io::IsTerminal;
    let bar = indicatif::ProgressBar::hidden();
    if !quiet && std::io::stderr().is_terminal() && std::env::var_os("CI").is_none() {
        bar.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        bar.set_style(indicatif::ProgressStyle::with_template(template).expect("static template").progress_chars("=> "));
    }
    bar
}

pub(crate) fn parse_method(s: &str) -> Result<Method, String> {
    s.parse()
}

/// SIGINT (Ctrl-C), SIGTERM (timeout, kill, Slurm, container stops) and SIGHUP set the
/// returned flag to the signal's number (the runs stop cleanly after their current step); a
/// second one of the same kind while finishing falls through to the default action
/// (terminate).
#[cfg(feature = "sim")]
pub(crate) fn stop_flag() -> std::sync::Arc<std::sync::atomic::AtomicUsize> {
    use std::sync::Arc;
    use std::sync::atomic::{AtomicBool, AtomicUsize};

    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    let stop = Arc::new(AtomicUsize::new(0));
    let armed = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM, SIGHUP] {
        // In this order: the first signal finds `armed` false (no default action), then arms it.
        let _ = signal_hook::flag::register_conditional_default(sig, armed.clone())
            .and_then(|_| signal_hook::flag::register(sig, armed.clone()))
            .and_then(|_| signal_hook::flag::register_usize(sig, stop.clone(), sig as usize));
    }
    stop
}
