#!/usr/bin/env bash
# Trains the learned predictor on one node. Preemptible: with --requeue a preempted (or failed
# node) job starts again with the same command, and `gracht predictor train` resumes from the last
# checkpoint in $MODEL (a run of another configuration in it is refused, not overwritten).
#   DATA=/scratch/$USER/gracht-data/dataset MODEL=/scratch/$USER/lbm sbatch scripts/slurm/train.sbatch
#
# Resources, from measurements (models/lbm-small/README.md): the model shipped then (13 000 steps on the
# `small` preset) trained in 17.5 min on one core of a 2-vCPU VM; burn's CPU backend is fastest on
# one thread for networks this small, so more cores help little (THREADS to try). Memory: the
# map-patch cache and windows, ≈ 1–2 GB for the `paper` preset.
#SBATCH --job-name=gracht-train
#SBATCH --nodes=1
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --requeue
#SBATCH --open-mode=append
#SBATCH --output=gracht-train-%j.out
set -euo pipefail
: "${DATA:?set DATA to a dataset folder}"
: "${MODEL:?set MODEL to the model folder (resumed when it holds a checkpoint)}"
GRACHT="${GRACHT:-gracht}"
args=(predictor train --data "$DATA" --out "$MODEL" --threads "${THREADS:-1}" --quiet)
[ -n "${CONFIG:-}" ] && args+=(--config "$CONFIG")
exec "$GRACHT" "${args[@]}" ${GRACHT_ARGS:-}
