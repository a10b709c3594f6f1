#!/usr/bin/env bash
# A one-node Slurm "cluster" on this machine, for testing gracht's job arrays for real.
#
#   source scripts/slurm/local-cluster.sh
#   slurm_local_start DIR     # installs slurm-wlm + munge when missing, writes DIR/slurm.conf,
#                             # starts munged (unless one runs), slurmctld and slurmd; exports
#                             # SLURM_CONF; returns non-zero with a message when Slurm cannot start
#   slurm_local_stop DIR      # stops the daemons it started (safe to call twice, or after a
#                             # failed start)
#
# Needs root (the daemons run as root: SlurmUser=root), as on the project's CI machines. The
# configuration is the smallest that runs batch jobs without cgroups: proctrack/linuxproc,
# task/none, select/cons_tres over the machine's cores and memory, no accounting. Ports are
# chosen per DIR so that a leftover instance cannot answer for this one.

slurm_local_install() {
  if command -v slurmctld >/dev/null 2>&1 && command -v slurmd >/dev/null 2>&1 &&
    command -v munged >/dev/null 2>&1 && command -v sbatch >/dev/null 2>&1; then
    return 0
  fi
  echo "installing slurm-wlm and munge (Debian packages)…"
  if ! (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge) \
    >/tmp/gracht-slurm-apt.log 2>&1; then
    echo "error: could not install slurm-wlm and munge (see /tmp/gracht-slurm-apt.log)" >&2
    return 1
  fi
}

slurm_local_start() {
  local dir="$1"
  if [ "$(id -u)" != 0 ]; then
    echo "error: the local Slurm test needs root (its daemons run as SlurmUser=root)" >&2
    return 1
  fi
  slurm_local_install || return 1
  mkdir -p "$dir/state" "$dir/spool" "$dir/log"
  dir="$(cd "$dir" && pwd)"
  local host cpus mem port
  host="$(hostname -s)"
  cpus="$(nproc)"
  # Leave 512 MB to the system; Slurm wants RealMemory ≤ what slurmd sees.
  mem=$(($(awk '/MemTotal/ {print int($2 / 1024)}' /proc/meminfo) - 512))
  port=$((20000 + $(printf '%s' "$dir" | cksum | cut -d' ' -f1) % 20000))
  cat >"$dir/slurm.conf" <<EOF
# Written by scripts/slurm/local-cluster.sh: a one-node test cluster.
ClusterName=gracht-test
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
SchedulerType=sched/backfill
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=5
Waittime=0
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=gracht Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$dir/slurm.conf"
  # munged: reuse one that runs; otherwise start one and remember to stop it.
  if ! munge -n >/dev/null 2>&1; then
    mkdir -p /run/munge && chown munge:munge /run/munge 2>/dev/null || true
    if [ -x /usr/sbin/munged ] && runuser -u munge -- /usr/sbin/munged 2>"$dir/log/munged.err"; then
      echo started >"$dir/munged.started"
    elif /usr/sbin/munged --force 2>>"$dir/log/munged.err"; then
      echo started >"$dir/munged.started"
    fi
    sleep 1
    if ! munge -n >/dev/null 2>&1; then
      echo "error: munged did not start (see $dir/log/munged.err)" >&2
      return 1
    fi
  fi
  slurmctld -f "$SLURM_CONF" || {
    echo "error: slurmctld did not start (see $dir/log/slurmctld.log)" >&2
    return 1
  }
  slurmd -f "$SLURM_CONF" || {
    echo "error: slurmd did not start (see $dir/log/slurmd.log)" >&2
    return 1
  }
  # Wait for the node to come up (idle) — at most 60 s.
  local i state
  for i in $(seq 60); do
    state="$(sinfo -h -N -o '%T' 2>/dev/null | head -1)"
    case "$state" in
    idle* | mixed* | allocated*) echo "slurm: node $host is $state (${cpus} CPUs, ${mem} MB)"; return 0 ;;
    esac
    sleep 1
  done
  echo "error: the Slurm node did not come up (state: ${state:-none}); see $dir/log/slurmctld.log and slurmd.log" >&2
  tail -5 "$dir/log/slurmctld.log" "$dir/log/slurmd.log" >&2 2>/dev/null || true
  return 1
}

slurm_local_stop() {
  local dir="$1" f pid
  [ -d "$dir" ] || return 0
  for f in slurmd slurmctld; do
    if [ -f "$dir/$f.pid" ]; then
      pid="$(cat "$dir/$f.pid" 2>/dev/null)"
      if [ -n "$pid" ] && kill "$pid" 2>/dev/null; then
        for _ in $(seq 20); do kill -0 "$pid" 2>/dev/null || break; sleep 0.5; done
        kill -9 "$pid" 2>/dev/null || true
      fi
      rm -f "$dir/$f.pid"
    fi
  done
  if [ -f "$dir/munged.started" ]; then
    pkill -x munged 2>/dev/null || true
    rm -f "$dir/munged.started"
  fi
}
