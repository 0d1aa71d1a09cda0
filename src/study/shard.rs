//! Sharding a sweep over processes or machines: shard `I/N` runs the points whose index is
//! `I` mod `N`. `--shard auto` takes `I` and `N` from a Slurm job array
//! (`SLURM_ARRAY_TASK_ID`, `SLURM_ARRAY_TASK_COUNT`, and `SLURM_ARRAY_TASK_MIN` /
//! `SLURM_ARRAY_TASK_STEP` so that `--array=1-4` or `--array=0-6:2` work too) or from a
//! Kubernetes indexed Job (`JOB_COMPLETION_INDEX`, with the count given as `--shard-count`).

use std::fmt;

/// One shard of a sweep.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    /// `I`, from 0.
    pub index: usize,
    /// `N`, at least 1.
    pub count: usize,
}

impl Default for Shard {
    fn default() -> Self {
        Shard { index: 0, count: 1 }
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Shard {
    /// Whether point `i` belongs to this shard.
    pub fn takes(&self, i: usize) -> bool {
        i % self.count == self.index
    }
}

/// Why `--shard` cannot be used.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ShardError {
    /// Not `I/N` or `auto`.
    #[error("--shard `{given}`: give `I/N` (shard I of N, 0 <= I < N, e.g. `0/4`) or `auto`")]
    Malformed { given: String },
    /// `I >= N` or `N = 0`.
    #[error("--shard {index}/{count}: {}", if *count == 0 { "the count N must be at least 1".to_owned() } else { format!("the index must be 0 to {} (shards count from 0)", count - 1) })]
    OutOfRange { index: usize, count: usize },
    /// `auto` without any of the variables.
    #[error("--shard auto: neither SLURM_ARRAY_TASK_ID (a Slurm job array, `sbatch --array=0-3`) nor JOB_COMPLETION_INDEX (a Kubernetes indexed Job) is set; give --shard I/N instead")]
    NoEnvironment,
    /// A variable is missing, not a number, or the variables disagree.
    #[error("--shard auto: {message}")]
    Environment { message: String },
    /// `--shard-count` without `--shard auto`.
    #[error("--shard-count is the shard count of --shard auto with JOB_COMPLETION_INDEX; with --shard I/N the count is N")]
    CountWithoutAuto,
}

/// Parse `--shard` (`None`: the whole study) with `--shard-count`; `env` reads a variable.
///
/// # Errors
/// [`ShardError`], naming the variable or the value.
pub fn parse(arg: Option<&str>, shard_count: Option<usize>, env: &dyn Fn(&str) -> Option<String>) -> Result<Shard, ShardError> {
    let Some(arg) = arg else {
        return if shard_count.is_some() { Err(ShardError::CountWithoutAuto) } else { Ok(Shard::default()) };
    };
    if arg.trim() == "auto" {
        return auto(shard_count, env);
    }
    if shard_count.is_some() {
        return Err(ShardError::CountWithoutAuto);
    }
    let malformed = || ShardError::Malformed { given: arg.to_owned() };
    let (i, n) = arg.split_once('/').ok_or_else(malformed)?;
    let index: usize = i.trim().parse().map_err(|_| malformed())?;
    let count: usize = n.trim().parse().map_err(|_| malformed())?;
    checked(index, count)
}

fn checked(index: usize, count: usize) -> Result<Shard, ShardError> {
    if count == 0 || index >= count {
        return Err(ShardError::OutOfRange { index, count });
    }
    Ok(Shard { index, count })
}

fn number(env: &dyn Fn(&str) -> Option<String>, var: &str) -> Result<Option<usize>, ShardError> {
    match env(var) {
        None => Ok(None),
        Some(v) => v.trim().parse().map(Some).map_err(|_| ShardError::Environment { message: format!("{var}={v:?} is not a whole number") }),
    }
}

fn auto(shard_count: Option<usize>, env: &dyn Fn(&str) -> Option<String>) -> Result<Shard, ShardError> {
    let bad = |message: String| ShardError::Environment { message };
    if let Some(id) = number(env, "SLURM_ARRAY_TASK_ID")? {
        let count = number(env, "SLURM_ARRAY_TASK_COUNT")?
            .ok_or_else(|| bad(format!("SLURM_ARRAY_TASK_ID={id} is set but SLURM_ARRAY_TASK_COUNT is not (Slurm sets both in a job array; an older Slurm without the count: give --shard {id}/N)")))?;
        let min = number(env, "SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
        let step = number(env, "SLURM_ARRAY_TASK_STEP")?.unwrap_or(1).max(1);
        if id < min || (id - min) % step != 0 {
            return Err(bad(format!("SLURM_ARRAY_TASK_ID={id} is not on the array's grid (SLURM_ARRAY_TASK_MIN={min}, SLURM_ARRAY_TASK_STEP={step})")));
        }
        let index = (id - min) / step;
        if let Some(n) = shard_count
            && n != count
        {
            return Err(bad(format!("--shard-count {n} disagrees with SLURM_ARRAY_TASK_COUNT={count}; leave --shard-count out in a Slurm array")));
        }
        if index >= count {
            return Err(bad(format!(
                "SLURM_ARRAY_TASK_ID={id} is task {index} of the array (from SLURM_ARRAY_TASK_MIN={min}, step {step}), but SLURM_ARRAY_TASK_COUNT={count}; use a contiguous array such as `--array=0-{}`",
                count.saturating_sub(1)
            )));
        }
        return checked(index, count);
    }
    if let Some(index) = number(env, "JOB_COMPLETION_INDEX")? {
        let count = shard_count.ok_or_else(|| bad(format!("JOB_COMPLETION_INDEX={index} is set; give the Job's `completions` as --shard-count N")))?;
        if index >= count {
            return Err(bad(format!("JOB_COMPLETION_INDEX={index} is not below --shard-count {count}")));
        }
        return checked(index, count);
    }
    Err(ShardError::NoEnvironment)
}
