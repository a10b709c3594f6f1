#!/usr/bin/env bash
# One shard of an experiment suite per array task (episodes k with k mod N = task). Submit with
# submit-suite.sh (it adds the merge job), or by hand:
#   OUT=/scratch/$USER/high SUITE=high METHODS=ia-mppi-cvm,ia-mppi-lbm,ia-mppi-comm \
#     sbatch --array=0-29 scripts/slurm/suite.sbatch
#
# Resources, from measurements (RESULTS.md, 2-vCPU Xeon VM): one episode plans on one core — four
# IA-MPPI planners at K = 4500, T = 100 — and takes 1–3 CPU-minutes (high suite: 65 s on average
# with this code); memory under 100 MB. Two episodes per task in parallel (2 cores). Paper sizes:
# high (3 maps × 20 × 3 methods = 180 episodes) ≈ 3.3 CPU-hours, low (5 × 40 × 3 = 600) ≈ 11,
# decoupled (100 × 3 = 300) ≈ 5.5, mixed (5 × 12 × 4 = 240, two planners each) ≈ 0.9. With 30 tasks a suite's shard has 6–20 episodes: ≈ 5–20 min
# on 2 cores. A preempted task is requeued and resumes (finished episodes are kept).
#SBATCH --job-name=gracht-suite
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=01:00:00
#SBATCH --requeue
#SBATCH --output=gracht-suite-%A_%a.out
set -euo pipefail
: "${OUT:?set OUT to the folder that gets one shard-<i> folder per task}"
: "${SUITE:?set SUITE to high, low, decoupled or mixed}"
GRACHT="${GRACHT:-gracht}"
args=(suite "$SUITE" --seed "${SEED:-1}" --shard slurm --threads "${SLURM_CPUS_PER_TASK:-1}" --quiet)
[ -n "${METHODS:-}" ] && args+=(--methods "$METHODS")
[ -n "${EXPERIMENTS:-}" ] && args+=(--experiments "$EXPERIMENTS")
[ -n "${MAPS:-}" ] && args+=(--maps "$MAPS")
[ -n "${CONFIG:-}" ] && args+=(--config "$CONFIG")
exec "$GRACHT" "${args[@]}" ${GRACHT_ARGS:-} \
  --out "$OUT/shard-$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))"
