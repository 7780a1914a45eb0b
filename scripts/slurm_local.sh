#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for trying the workflow's Slurm profile:
#
#   bash scripts/slurm_local.sh start    # munged + slurmctld + slurmd, prints what to export
#   bash scripts/slurm_local.sh status
#   bash scripts/slurm_local.sh stop     # stops them and removes the folder
#
# Everything lives in one folder (SLURM_LOCAL_DIR, default /tmp/tapcell-slurm): its own
# slurm.conf, munge key and socket, spool, state and logs, ports 16817/16818 (so a host's
# own Slurm, if any, is not touched).  Clients find it through SLURM_CONF, and job steps
# (srun inside a batch job gets no SLURM_CONF from slurmd) through a link
# /etc/slurm/slurm.conf that `stop` removes again; a host's own slurm.conf there is left
# alone (then jobs must be given SLURM_CONF).  Needs root
# (apt packages slurm-wlm munge; installed if missing).  Accounting is off: the Snakemake
# executor polls squeue; the scheduler's record of the jobs is slurmctld.log.
set -euo pipefail
dir=${SLURM_LOCAL_DIR:-/tmp/tapcell-slurm}
action=${1:-}
node=$(hostname -s)

pids() { for f in "$dir"/*.pid; do [ -s "$f" ] && cat "$f"; done 2>/dev/null || true; }

stop() {
  for pid in $(pids); do kill "$pid" 2>/dev/null || true; done
  for _ in $(seq 50); do
    alive=0
    for pid in $(pids); do kill -0 "$pid" 2>/dev/null && alive=1; done
    [ "$alive" = 0 ] && break
    sleep 0.2
  done
  for pid in $(pids); do kill -9 "$pid" 2>/dev/null || true; done
  if [ -L /etc/slurm/slurm.conf ] && [ "$(readlink /etc/slurm/slurm.conf)" = "$dir/slurm.conf" ]; then
    rm -f /etc/slurm/slurm.conf
    [ -f "$dir/made_etc_slurm" ] && rmdir /etc/slurm 2>/dev/null || true
  fi
  rm -rf "$dir"
}

case "$action" in
start)
  [ "$(id -u)" -eq 0 ] || { echo "slurm_local: start needs root" >&2; exit 2; }
  if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
      slurm-wlm munge >/dev/null
  fi
  [ -d "$dir" ] && stop
  mkdir -p "$dir/spool" "$dir/state" "$dir/munge"
  chmod 700 "$dir/munge"
  dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
  chmod 400 "$dir/munge/munge.key"
  munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
    --pid-file="$dir/munged.pid" --log-file="$dir/munged.log" --seed-file="$dir/munge/seed"
  cpus=$(nproc)
  memory=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 - 1024 ))
  cat > "$dir/slurm.conf" <<EOF
# Written by tapcell's scripts/slurm_local.sh: a one-node cluster for tests.
ClusterName=tapcell
SlurmctldHost=$node
SlurmUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
AuthInfo=socket=$dir/munge/munge.socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$dir/jobs.txt
MpiDefault=pmix
ReturnToService=2
MinJobAge=3600
SchedulerType=sched/backfill
NodeName=$node CPUs=$cpus RealMemory=$memory State=UNKNOWN
PartitionName=local Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
  export SLURM_CONF="$dir/slurm.conf"
  if [ ! -e /etc/slurm/slurm.conf ]; then
    [ -d /etc/slurm ] || { mkdir /etc/slurm; touch "$dir/made_etc_slurm"; }
    ln -s "$SLURM_CONF" /etc/slurm/slurm.conf
  else
    echo "slurm_local: /etc/slurm/slurm.conf is the host's; jobs need SLURM_CONF=$SLURM_CONF" >&2
  fi
  slurmctld -f "$SLURM_CONF"
  slurmd -f "$SLURM_CONF"
  for _ in $(seq 100); do
    sinfo -h -o %T 2>/dev/null | grep -q idle && break
    sleep 0.2
  done
  if ! sinfo -h -o %T 2>/dev/null | grep -q idle; then
    echo "slurm_local: the node did not come up; logs in $dir" >&2
    tail -5 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
    exit 1
  fi
  echo "slurm_local: cluster 'tapcell' up, partition 'local', node $node ($cpus CPUs)"
  echo "export SLURM_CONF=$SLURM_CONF"
  ;;
status)
  [ -f "$dir/slurm.conf" ] || { echo "slurm_local: not running"; exit 1; }
  SLURM_CONF="$dir/slurm.conf" sinfo
  ;;
stop)
  stop
  echo "slurm_local: stopped, $dir removed"
  ;;
*)
  echo "usage: bash scripts/slurm_local.sh start|status|stop" >&2
  exit 2
  ;;
esac
