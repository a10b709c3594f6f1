#!/usr/bin/env bash
# One shard of the trajectory dataset per array task. Submit with submit-dataset.sh (it adds the
# merge job), or by hand:
#   OUT=/scratch/$USER/gracht-data sbatch --array=0-15 scripts/slurm/dataset.sbatch
# The number of shards is the array's size (SLURM_ARRAY_TASK_COUNT): --shard slurm reads it.
#
# Resources, from measurements on 2-vCPU Xeon VMs (BENCHMARKS.md, RESULTS.md): 2.4 CPU-s per
# `small`/`paper` experiment (K = 1000) and under 100 MB of memory per process; the paper preset
# (4 696 experiments) is ≈ 3.1 CPU-hours in all, so 16 tasks × 4 cores take ≈ 3 min each. The time
# limit leaves a wide margin; a preempted task is requeued and resumes (finished experiments are
# kept in its shard folder).
#SBATCH --job-name=gracht-dataset
#SBATCH --cpus-per-task=4
#SBATCH --mem=1G
#SBATCH --time=00:30:00
#SBATCH --requeue
#SBATCH --output=gracht-dataset-%A_%a.out
set -euo pipefail
: "${OUT:?set OUT to the folder that gets one shard-<i> folder per task}"
GRACHT="${GRACHT:-gracht}"
PRESET="${PRESET:-paper}"
SEED="${SEED:-2024}"
exec "$GRACHT" dataset generate --preset "$PRESET" --seed "$SEED" --shard slurm \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet \
  --out "$OUT/shard-$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))" ${GRACHT_ARGS:-}
