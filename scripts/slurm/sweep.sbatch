#!/usr/bin/env bash
# One shard of a coload sweep, as one task of a Slurm job array (submit.sh submits it).
# Each task runs the points whose index is SLURM_ARRAY_TASK_ID mod SLURM_ARRAY_TASK_COUNT
# (`coload sweep --shard auto`) into the shared output folder OUT.
# Environment: STUDY (study file), OUT (output folder on a file system every node sees),
# COLOAD (the coload binary; default `coload` on PATH), EXTRA (further `coload sweep` flags).
#SBATCH --job-name=coload-sweep
#SBATCH --cpus-per-task=2
# Output in the working folder (submit.sh: LOGS, never OUT itself).
#SBATCH --output=slurm-coload-sweep-%A_%a.out
set -euo pipefail
: "${STUDY:?set STUDY to the study file}" "${OUT:?set OUT to the output folder}"
COLOAD=${COLOAD:-coload}
# shellcheck disable=SC2086 # EXTRA is a list of flags
exec "$COLOAD" sweep "$STUDY" --out "$OUT" --shard auto --jobs "${SLURM_CPUS_PER_TASK:-1}" --no-report --quiet ${EXTRA:-}
