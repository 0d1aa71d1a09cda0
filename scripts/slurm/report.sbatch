#!/usr/bin/env bash
# The report of a sharded sweep, after every array task has ended (submit.sh makes it depend on
# the array with `afterany`, so it also runs when a shard failed: the report then lists the
# points that are missing instead of reporting a partial study as whole).
# Environment: OUT (the sweep's output folder), COLOAD (default `coload` on PATH).
#SBATCH --job-name=coload-report
#SBATCH --cpus-per-task=1
# Output in the working folder (submit.sh: LOGS, never OUT itself).
#SBATCH --output=slurm-coload-report-%j.out
set -euo pipefail
: "${OUT:?set OUT to the output folder}"
COLOAD=${COLOAD:-coload}
exec "$COLOAD" report "$OUT"
