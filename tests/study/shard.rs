//! `--shard I/N` and `--shard auto` (Slurm job arrays, Kubernetes indexed Jobs).

use coload::study::{Shard, ShardError, parse_shard as parse};

fn env<'a>(vars: &'a [(&'a str, &'a str)]) -> impl Fn(&str) -> Option<String> + 'a {
    move |k| vars.iter().find(|(n, _)| *n == k).map(|(_, v)| (*v).to_owned())
}

fn err(arg: &str, count: Option<usize>, vars: &[(&str, &str)]) -> String {
    parse(Some(arg), count, &env(vars)).unwrap_err().to_string()
}

#[test]
fn explicit_shards_split_the_indices_without_overlap() {
    let s = parse(Some("1/3"), None, &env(&[])).unwrap();
    assert_eq!(s, Shard { index: 1, count: 3 });
    assert_eq!(s.to_string(), "1/3");
    let all: Vec<Shard> = (0..3).map(|i| parse(Some(&format!("{i}/3")), None, &env(&[])).unwrap()).collect();
    for point in 0..10 {
        assert_eq!(all.iter().filter(|s| s.takes(point)).count(), 1, "point {point}");
    }
    assert_eq!(parse(None, None, &env(&[])).unwrap(), Shard::default());
    assert!(err("3/3", None, &[]).contains("the index must be 0 to 2"));
    assert!(err("0/0", None, &[]).contains("the count N must be at least 1"));
    assert!(err("1of3", None, &[]).contains("give `I/N`"));
    assert_eq!(parse(Some("0/2"), Some(2), &env(&[])), Err(ShardError::CountWithoutAuto));
}

#[test]
fn auto_reads_slurm_arrays_from_any_start_and_step() {
    let slurm = |id: &str, count: &str, min: &str, step: &str| parse(Some("auto"), None, &env(&[("SLURM_ARRAY_TASK_ID", id), ("SLURM_ARRAY_TASK_COUNT", count), ("SLURM_ARRAY_TASK_MIN", min), ("SLURM_ARRAY_TASK_STEP", step)]));
    assert_eq!(slurm("2", "4", "0", "1").unwrap(), Shard { index: 2, count: 4 });
    // --array=1-4
    assert_eq!(slurm("4", "4", "1", "1").unwrap(), Shard { index: 3, count: 4 });
    // --array=0-6:2
    assert_eq!(slurm("6", "4", "0", "2").unwrap(), Shard { index: 3, count: 4 });
    assert!(slurm("5", "4", "0", "2").unwrap_err().to_string().contains("not on the array's grid"));
    assert!(slurm("7", "4", "0", "1").unwrap_err().to_string().contains("is task 7 of the array"));
    let e = err("auto", None, &[("SLURM_ARRAY_TASK_ID", "1")]);
    assert!(e.contains("SLURM_ARRAY_TASK_COUNT is not"), "{e}");
    let e = err("auto", None, &[("SLURM_ARRAY_TASK_ID", "x"), ("SLURM_ARRAY_TASK_COUNT", "4")]);
    assert!(e.contains("SLURM_ARRAY_TASK_ID=\"x\" is not a whole number"), "{e}");
    let e = err("auto", Some(3), &[("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_COUNT", "4")]);
    assert!(e.contains("--shard-count 3 disagrees with SLURM_ARRAY_TASK_COUNT=4"), "{e}");
}

#[test]
fn auto_reads_kubernetes_indexed_jobs_with_a_stated_count() {
    assert_eq!(parse(Some("auto"), Some(5), &env(&[("JOB_COMPLETION_INDEX", "4")])).unwrap(), Shard { index: 4, count: 5 });
    let e = err("auto", None, &[("JOB_COMPLETION_INDEX", "4")]);
    assert!(e.contains("give the Job's `completions` as --shard-count N"), "{e}");
    assert!(err("auto", Some(4), &[("JOB_COMPLETION_INDEX", "4")]).contains("not below --shard-count 4"));
    let e = err("auto", None, &[]);
    assert!(e.contains("neither SLURM_ARRAY_TASK_ID") && e.contains("JOB_COMPLETION_INDEX"), "{e}");
}
