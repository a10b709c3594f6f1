#!/usr/bin/env bash
# Submits the dataset as a job array of SHARDS tasks and its merge job (afterok); prints the job
# ids. Environment: OUT (required), SHARDS (default 16), PRESET, SEED, GRACHT, GRACHT_ARGS, and
# SBATCH_ARGS for extra sbatch options (partition, account…).
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
: "${OUT:?set OUT}"
SHARDS="${SHARDS:-16}"
export OUT SHARDS
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array=0-$((SHARDS - 1)) "$here/dataset.sbatch")
array="${array%%;*}"
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency=afterok:"$array" "$here/dataset-merge.sbatch")
echo "$array $merge"
