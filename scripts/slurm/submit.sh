#!/usr/bin/env bash
# Submit a coload sweep as a Slurm job array of SHARDS tasks and a dependent report job.
# usage: scripts/slurm/submit.sh STUDY OUT [SHARDS] [-- extra sbatch flags...]
# Prints the two job ids (array, report). COLOAD selects the binary (default: `coload` on PATH,
# else target/release/coload of this checkout). OUT must be on a file system every node sees.
# The jobs' Slurm output files go to LOGS (default OUT.logs, beside OUT: a sweep refuses an OUT
# that holds files other than its own), the jobs' working folder.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
[ $# -ge 2 ] || { echo "usage: $0 STUDY OUT [SHARDS] [-- sbatch flags...]" >&2; exit 2; }
study=$(realpath "$1"); out=$(realpath -m "$2"); shards=${3:-4}
shift $(( $# >= 3 ? 3 : 2 ))
[ "${1:-}" = "--" ] && shift
case "$shards" in ''|*[!0-9]*|0) echo "$0: SHARDS must be a whole number >= 1, not '$shards'" >&2; exit 2;; esac
[ -f "$study" ] || { echo "$0: no study file $study" >&2; exit 2; }
if [ -z "${COLOAD:-}" ]; then
    if command -v coload >/dev/null; then COLOAD=$(command -v coload)
    elif [ -x "$here/../../target/release/coload" ]; then COLOAD=$(realpath "$here/../../target/release/coload")
    else echo "$0: no coload binary: set COLOAD, put coload on PATH, or build with cargo build --release" >&2; exit 2
    fi
fi
logs=$(realpath -m "${LOGS:-$out.logs}")
mkdir -p "$out" "$logs"
export STUDY="$study" OUT="$out" COLOAD
array=$(sbatch --parsable --array=0-$((shards - 1)) --chdir="$logs" --export=ALL "$@" "$here/sweep.sbatch")
array=${array%%;*}
report=$(sbatch --parsable --dependency=afterany:"$array" --chdir="$logs" --export=ALL "$@" "$here/report.sbatch")
echo "$array ${report%%;*}"
echo "$0: array $array (${shards} tasks) and report ${report%%;*} submitted; Slurm output in $logs" >&2
