#!/usr/bin/env bash
# Joins the shard folders of suite.sbatch into $OUT/suite (runs.csv, table.md, box plots, rows,
# trajectories: what an unsharded run writes). Submitted by submit-suite.sh with
# --dependency=afterok:<array job>. One core, seconds.
#SBATCH --job-name=gracht-suite-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:20:00
#SBATCH --output=gracht-suite-merge-%j.out
set -euo pipefail
: "${OUT:?set OUT as for suite.sbatch}"
: "${SHARDS:?set SHARDS to the number of shards}"
GRACHT="${GRACHT:-gracht}"
args=()
for ((i = 0; i < SHARDS; i++)); do args+=("$OUT/shard-$i"); done
exec "$GRACHT" suite merge --out "$OUT/suite" "${args[@]}"
