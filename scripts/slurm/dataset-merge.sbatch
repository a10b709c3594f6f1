#!/usr/bin/env bash
# Joins the shard folders of dataset.sbatch into $OUT/dataset. Submitted by submit-dataset.sh
# with --dependency=afterok:<array job>, so it runs once every shard has finished; it refuses
# (naming them) shards of different configurations and missing experiments.
# Resources: one core; merging the `small` preset (470 experiments, 50 MB of Parquet) took 1 s and
# 75 MB of memory (/usr/bin/time -v), the paper preset is ten times that: 2 GB is a wide margin.
#SBATCH --job-name=gracht-dataset-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=2G
#SBATCH --time=00:20:00
#SBATCH --output=gracht-dataset-merge-%j.out
set -euo pipefail
: "${OUT:?set OUT as for dataset.sbatch}"
: "${SHARDS:?set SHARDS to the number of shards}"
GRACHT="${GRACHT:-gracht}"
args=()
for ((i = 0; i < SHARDS; i++)); do args+=("$OUT/shard-$i"); done
exec "$GRACHT" dataset merge --out "$OUT/dataset" "${args[@]}"
