#!/usr/bin/env bash
# Submits a suite as a job array of SHARDS tasks and its merge job (afterok); prints the job ids.
# Environment: OUT, SUITE (required), SHARDS (default 30), METHODS, EXPERIMENTS, MAPS, SEED,
# CONFIG, GRACHT, GRACHT_ARGS, SBATCH_ARGS.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
: "${OUT:?set OUT}"
: "${SUITE:?set SUITE}"
SHARDS="${SHARDS:-30}"
export OUT SUITE SHARDS
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array=0-$((SHARDS - 1)) "$here/suite.sbatch")
array="${array%%;*}"
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency=afterok:"$array" "$here/suite-merge.sbatch")
echo "$array $merge"
