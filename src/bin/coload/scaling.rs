//! `coload scaling`: solver time against the number of arms, as CSV, Markdown and a figure.

use std::process::ExitCode;

use crate::cli::ScalingArgs;
use crate::output::{emit, progress_bar};

/// Time every method at every N on seeded random problems and write DIR/scaling.{csv,md,png,svg}.
pub(crate) fn scaling(args: &ScalingArgs) -> anyhow::Result<ExitCode> {
    use coload::report::scaling::{self, ScalingOptions};

    let defaults = ScalingOptions::default();
    let opts = ScalingOptions {
        methods: args.methods.clone().unwrap_or(defaults.methods),
        arms: args.arms.clone(),
        samples: args.samples,
        seed: args.seed,
        ..defaults
    };
    opts.check()?;
    let bar = progress_bar(args.quiet, "scaling [{bar:40}] {pos}/{len} (method, N)  {elapsed} (eta {eta})");
    bar.set_length((opts.methods.len() * opts.arms.len()) as u64);
    let rows = scaling::measure(&opts, |done, _| bar.set_position(done as u64)).map_err(scaling::ScalingError::from)?;
    bar.finish_and_clear();
    let w = scaling::write(&args.out, &rows, &opts)?;
    emit(&scaling::to_markdown(&rows, &opts.methods, &opts.arms))?;
    emit(&format!("wrote {}, {}, {}, {}\n", w.csv.display(), w.markdown.display(), w.png.display(), w.svg.display()))?;
    Ok(ExitCode::SUCCESS)
}
