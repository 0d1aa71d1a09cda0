//! The command line's grammar (clap): the subcommands and their arguments. Each command's
//! work is in its own file beside this one; the library does the rest.

use std::path::PathBuf;

use clap::{Parser, Subcommand};

use coload::distributor::Method;

use crate::output::{Format, parse_method};

#[derive(Parser)]
#[command(name = "coload", version, about = "Optimal load distribution among cooperating robot arms")]
pub(crate) struct Cli {
    #[command(subcommand)]
    pub(crate) command: Command,
}

#[derive(Subcommand)]
pub(crate) enum Command {
    /// Distribute an object wrench among arms (problem file: JSON or YAML).
    Distribute {
        /// Problem file (see README, "Problem files").
        file: PathBuf,
        /// Method: unconstrained, paper, dual, socp, balanced, equal.
        #[arg(long, short, default_value = "dual", value_parser = parse_method)]
        method: Method,
        /// Output format.
        #[arg(long, short, value_enum, default_value = "json")]
        format: Format,
    },
    /// Single- and multi-arm manipulability and force ellipsoids (1)-(20) of a problem's arms.
    Ellipsoid {
        /// Problem file (the same format as `distribute`).
        file: PathBuf,
        /// Output format.
        #[arg(long, short, value_enum, default_value = "json")]
        format: Format,
    },
    /// Write an MJCF scene of arms holding an object (planar, tri, quad, or ring with --arms N;
    /// UR5e- or Panda-class arms with --arm), with a `grasp` keyframe in which every weld is
    /// satisfied.
    #[cfg(feature = "sim")]
    Scene {
        /// planar (3 planar 3-joint arms), tri (3 arms), quad (4), ring (N); also tri_panda,
        /// mixed_ur5e_panda (the shipped teams).
        kind: String,
        /// Number of arms (ring: 3..=64).
        #[arg(long, allow_negative_numbers = true, value_parser = parse_count)]
        arms: Option<usize>,
        /// Arm type of the spatial scenes: one for every arm (`panda`) or a comma list, one per
        /// arm in order (`ur5e,ur5e,panda`). Types: ur5e (6 joints, the default), panda (7).
        #[arg(long, value_name = "TYPE[,TYPE..]")]
        arm: Option<String>,
        /// Mass of the held object (kg, positive; default: the scene's, ring N: N kg).
        #[arg(long, value_name = "KG", allow_negative_numbers = true)]
        payload_mass: Option<f64>,
        /// Make the held object a uniform box of this full size (m, three positive numbers,
        /// object frame x,y,z); the grasp points move onto its faces (models/README.md).
        #[arg(long, value_name = "X,Y,Z", value_delimiter = ',', allow_negative_numbers = true)]
        payload_size: Option<Vec<f64>>,
        /// Output file (default: standard output).
        #[arg(long, short)]
        out: Option<PathBuf>,
    },
    /// Check the native kinematics and dynamics against MuJoCo at random consistent states.
    #[cfg(feature = "sim")]
    Validate {
        /// Scene file (MJCF following models/README.md).
        model: PathBuf,
        /// Number of random states.
        #[arg(long, default_value_t = 20, allow_negative_numbers = true, value_parser = parse_samples)]
        samples: usize,
        /// Seed of the random states.
        #[arg(long, default_value_t = 0, allow_negative_numbers = true, value_parser = parse_seed)]
        seed: u64,
        /// Output format.
        #[arg(long, short, value_enum, default_value = "json")]
        format: Format,
    },
    /// Run an experiment: MuJoCo steps the scene while the distributor supplies the torques.
    /// Writes DIR/summary.json (and DIR/run.mcap) and prints the summary.
    #[cfg(feature = "sim")]
    Run {
        /// Experiment file (YAML, see experiments/README.md).
        experiment: PathBuf,
        /// Output folder (default: the experiment's `record.out`, else runs/<name>).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Override the experiment's duration (s), e.g. for a quick check.
        #[arg(long, allow_negative_numbers = true)]
        duration: Option<f64>,
        /// Override the experiment's distributor method.
        #[arg(long, short, value_parser = parse_method)]
        method: Option<Method>,
        /// Override any experiment key by its dotted path (repeatable, applied in order after
        /// --duration and --method): `--set arms.a1.power_cap=300`, `--set object.mass=2.2`,
        /// `--set trajectory.waypoints.0.position=[0,0,0.1]`. VALUE is a YAML scalar or flow list.
        #[arg(long = "set", value_name = "KEY=VALUE", value_parser = coload::experiment::Override::from_assignment)]
        set: Vec<coload::experiment::Override>,
        /// Output format of the printed summary.
        #[arg(long, short, value_enum, default_value = "table")]
        format: Format,
        /// No progress bar.
        #[arg(long, short)]
        quiet: bool,
        /// Exit 7 when the run completed with warnings (infeasible caps, caps or torque limits
        /// exceeded, clamped actuators, iteration limits, a short settle or a fast start,
        /// gains unstable at the timestep; the summary's `warnings`).
        #[arg(long)]
        strict: bool,
    },
    /// Run every point of a study (studies/README.md) in parallel: DIR/study.json, then
    /// DIR/runs/<point>/ for each point (summary.json, point.json, series.csv, run.mcap).
    /// Started again with the same command, it skips complete points and redoes the rest.
    #[cfg(feature = "sim")]
    Sweep(SweepArgs),
    /// List an MCAP file's channels, schemas, message counts, time range and metadata; says
    /// whether it was finished (a killed run's file is not: see `recover`).
    Inspect {
        /// The MCAP file (e.g. runs/NAME/run.mcap).
        file: PathBuf,
        /// Output format.
        #[arg(long, short, value_enum, default_value = "table")]
        format: Format,
        /// Also read every chunk: check its CRC, decompress it, and check the message counts
        /// and time ranges against the summary (exit 1 if anything is wrong).
        #[arg(long)]
        verify: bool,
    },
    /// Turn the MCAP file of a killed run (or a damaged one) into a readable, indexed one holding
    /// every complete, intact chunk; corrupt chunks are skipped and listed (exit 1). The input is
    /// not modified.
    Recover {
        /// The damaged MCAP file.
        input: PathBuf,
        /// Where to write the repaired file.
        output: PathBuf,
        /// Output format of the report.
        #[arg(long, short, value_enum, default_value = "table")]
        format: Format,
    },
    /// Results and report of a study: merge the folders `coload sweep` wrote (shards of one
    /// study), check every point ran exactly once, and write results.csv, results.jsonl,
    /// report.md, report.html, paired.tex and figures/ (see studies/README.md).
    Report {
        /// Study folder(s) (`coload sweep --out DIR`; several for shards written apart).
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output folder (default: the first study folder).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Report a study with missing or duplicated points, saying so at the top.
        #[arg(long)]
        partial: bool,
    },
    /// Solver time against the number of arms on seeded random capped problems: median and
    /// 99th percentile per method and N, written to DIR/scaling.csv, DIR/scaling.md and a
    /// log-log figure DIR/scaling.png and .svg.
    Scaling(ScalingArgs),
    /// Print the versions of coload and of the MuJoCo library it runs with.
    Version,
}

/// `coload scaling`'s arguments.
#[derive(clap::Args)]
pub(crate) struct ScalingArgs {
    /// Output folder (created; the four files are replaced).
    #[arg(long, short)]
    pub(crate) out: PathBuf,
    /// Methods, comma-separated (default: all).
    #[arg(long, value_delimiter = ',', value_parser = parse_method)]
    pub(crate) methods: Option<Vec<Method>>,
    /// Numbers of arms, comma-separated.
    #[arg(long, value_delimiter = ',', default_value = "3,4,8,16,32,64")]
    pub(crate) arms: Vec<usize>,
    /// Problems timed per method and N.
    #[arg(long, default_value_t = 200)]
    pub(crate) samples: usize,
    /// Seed of the first problem (the others: seed + 1, seed + 2, ...).
    #[arg(long, default_value_t = 1)]
    pub(crate) seed: u64,
    /// No progress bar.
    #[arg(long, short)]
    pub(crate) quiet: bool,
}

/// `coload sweep`'s arguments.
#[cfg(feature = "sim")]
#[derive(clap::Args)]
pub(crate) struct SweepArgs {
    /// Study file (YAML, see studies/README.md).
    pub(crate) study: PathBuf,
    /// Output folder (new, empty, or holding this study's earlier sweep).
    #[arg(long, short)]
    pub(crate) out: PathBuf,
    /// Worker threads (default, or 0: the available cores).
    #[arg(long, short)]
    pub(crate) jobs: Option<usize>,
    /// Run only the points whose index is I mod N (`I/N`), or `auto`: from a Slurm job
    /// array (SLURM_ARRAY_TASK_ID, SLURM_ARRAY_TASK_COUNT) or a Kubernetes indexed Job
    /// (JOB_COMPLETION_INDEX with --shard-count).
    #[arg(long)]
    pub(crate) shard: Option<String>,
    /// The shard count of `--shard auto` with JOB_COMPLETION_INDEX.
    #[arg(long)]
    pub(crate) shard_count: Option<usize>,
    /// Demand that OUT already holds this study's sweep (a matching OUT is resumed
    /// without the flag too; this only refuses to start a new one).
    #[arg(long)]
    pub(crate) resume: bool,
    /// Allow a study of more points than its limit (max_points, default 1000).
    #[arg(long)]
    pub(crate) max_points: Option<usize>,
    /// No progress bar.
    #[arg(long, short)]
    pub(crate) quiet: bool,
    /// Do not write the report at the end (a Slurm array's tasks: the dependent report job
    /// writes it once every shard has finished).
    #[arg(long)]
    pub(crate) no_report: bool,
}

/// A count (`--arms`): a whole number, said so for `-3` or `2.5` (the scene generator checks its range).
#[cfg(feature = "sim")] // (`scene` and `validate` only)
fn parse_count(s: &str) -> Result<usize, String> {
    s.trim().parse().map_err(|_| format!("`{s}` is not a count: give a whole number"))
}

/// `--samples`: a whole number 1 or more (0 is refused here, not later with another wording).
#[cfg(feature = "sim")] // (`scene` and `validate` only)
fn parse_samples(s: &str) -> Result<usize, String> {
    match s.trim().parse::<usize>() {
        Ok(n) if n >= 1 => Ok(n),
        _ => Err(format!("`{s}` is not a number of samples: give a whole number, 1 or more")),
    }
}

/// A seed: a whole number from 0 to 2^64 - 1.
#[cfg(feature = "sim")] // (`scene` and `validate` only)
fn parse_seed(s: &str) -> Result<u64, String> {
    s.trim().parse().map_err(|_| format!("`{s}` is not a seed: give a whole number from 0 to 18446744073709551615"))
}
