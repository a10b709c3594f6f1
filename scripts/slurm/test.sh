#!/usr/bin/env bash
# The real Slurm test (issue 16): on a one-node Slurm started here, the tiny dataset and a tiny
# suite run as job arrays of 3 and 4 tasks through the sbatch templates of this folder, each with
# its merge job (afterok); the merged results must be byte-identical to unsharded runs. The
# daemons it started are stopped and its files removed whatever happens (KEEP=1 keeps the files).
#
#   GRACHT=target/release/gracht scripts/slurm/test.sh
#
# Exit status: 0 passed, 1 failed, 3 Slurm could not be installed or started (the message says
# why). `cargo test` runs it (crates/cli/tests/slurm.rs) when Slurm is installed; .ci/run
# installs it.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
GRACHT="$(cd "$(dirname "${GRACHT:?set GRACHT to the gracht binary}")" && pwd)/$(basename "$GRACHT")"
export GRACHT
work="$(mktemp -d /tmp/gracht-slurm.XXXXXX)"
# shellcheck source=local-cluster.sh
source "$here/local-cluster.sh"
cleanup() {
  slurm_local_stop "$work/cluster" || true
  if [ -z "${KEEP:-}" ]; then rm -rf "$work"; else echo "kept $work"; fi
}
trap cleanup EXIT
trap 'exit 130' INT TERM HUP

if ! slurm_local_start "$work/cluster"; then
  echo "error: Slurm could not start on this machine (see the messages above); the Slurm test did not run" >&2
  exit 3
fi
mkdir -p "$work/logs"
# The templates ask for cluster-sized resources; a two-core test node gets one core per task.
export SBATCH_ARGS="--cpus-per-task=1 --mem=400M --time=00:10:00 --output=$work/logs/%x-%A_%a.out"

wait_for() { # job ids…: waits until they have left the queue (at most 10 min), then checks them
  local t
  for t in $(seq 600); do
    if [ -z "$(squeue -h -j "$(
      IFS=,
      echo "$*"
    )" 2>/dev/null)" ]; then break; fi
    sleep 1
  done
  local j state
  for j in "$@"; do
    state="$(scontrol show job "$j" 2>/dev/null | grep -o 'JobState=[A-Z_]*' | sort -u | tr '\n' ' ')"
    case "$state" in
    "JobState=COMPLETED ") ;;
    *)
      echo "FAILED: job $j ended as: ${state:-unknown}" >&2
      tail -n 20 "$work"/logs/* >&2 || true
      return 1
      ;;
    esac
  done
}

same() { # a b: byte-identical files
  if ! cmp -s "$1" "$2"; then
    echo "FAILED: $1 differs from $2" >&2
    return 1
  fi
  echo "  identical: $(basename "$1")"
}

echo "== dataset (preset tiny) as an array of 3 tasks + merge"
read -r array merge < <(OUT="$work/data" SHARDS=3 PRESET=tiny "$here/submit-dataset.sh")
echo "  array job $array, merge job $merge"
wait_for "$array" "$merge"
"$GRACHT" dataset generate --preset tiny --threads 2 --quiet --out "$work/data-whole" >/dev/null
for f in trajectories.parquet metadata.json splits.json config.json; do
  same "$work/data/dataset/$f" "$work/data-whole/$f"
done

echo "== suite (decoupled, OC, 2 experiments × 2 methods, tiny planner) as an array of 4 tasks + merge"
cat >"$work/tiny.toml" <<'EOF'
n_vessels = 2
[planner]
n_samples = 64
n_steps = 20
EOF
suite_env=(OUT="$work/suite" SUITE=decoupled MAPS=OC EXPERIMENTS=2 METHODS=ia-mppi-comm,mppi-cvm
  CONFIG="$work/tiny.toml" SHARDS=4)
read -r array merge < <(env "${suite_env[@]}" "$here/submit-suite.sh")
echo "  array job $array, merge job $merge"
wait_for "$array" "$merge"
"$GRACHT" suite decoupled --maps OC --experiments 2 --methods ia-mppi-comm,mppi-cvm \
  --config "$work/tiny.toml" --threads 2 --quiet --out "$work/suite-whole" >/dev/null
for f in runs.csv table.md config.toml; do
  same "$work/suite/suite/$f" "$work/suite-whole/$f"
done
echo "slurm test passed"
