#!/usr/bin/env bash
# A single-node Slurm cluster on localhost, all of its state in DIR, for tests/sweeps_run_on_slurm.rs:
#   cluster.sh start DIR   munged, slurmctld and slurmd; waits until the node is idle
#   cluster.sh stop DIR    stops the daemons started in DIR (by their pid files)
# Needs root and Debian's slurm-wlm and munge (.ci/run installs them). Clients find the cluster
# with SLURM_CONF=DIR/slurm.conf.
set -euo pipefail
cmd=$1
d=$(realpath "$2")

logs() {
  for f in "$d"/log/*.log; do echo "--- $f"; tail -n 30 "$f" 2>/dev/null || true; done
}

case "$cmd" in
start)
  mkdir -p "$d/munge" "$d/state" "$d/spool" "$d/log"
  chmod 755 "$d"  # munged runs as munge and must reach its files
  chown munge:munge "$d/munge" "$d/log"
  chmod 700 "$d/munge"
  chmod 1777 "$d/log"
  mungekey --create --keyfile="$d/munge/munge.key" --force
  chown munge:munge "$d/munge/munge.key"
  chmod 400 "$d/munge/munge.key"
  runuser -u munge -- munged --force --key-file="$d/munge/munge.key" --socket="$d/munge/munge.socket" \
    --pid-file="$d/munge/munged.pid" --log-file="$d/log/munged.log" --seed-file="$d/munge/munge.seed" \
    || { echo "munged did not start"; logs; exit 1; }
  host=$(hostname)
  cat > "$d/slurm.conf" <<CONF
ClusterName=floatsim-test
SlurmctldHost=$host
SlurmctldPort=16817
SlurmdPort=16818
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$d/munge/munge.socket
CredType=cred/munge
ProctrackType=proctrack/pgid
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
StateSaveLocation=$d/state
SlurmdSpoolDir=$d/spool
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.log
ReturnToService=2
MpiDefault=none
NodeName=$host CPUs=2 State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$d/slurm.conf"
  slurmctld || { echo "slurmctld did not start"; logs; exit 1; }
  slurmd || { echo "slurmd did not start"; logs; exit 1; }
  for _ in $(seq 1 100); do
    if sinfo -h -o %t 2>/dev/null | grep -q '^idle'; then exit 0; fi
    sleep 0.2
  done
  echo "the node did not become idle within 20 s: $(sinfo 2>&1 || true)"
  logs
  exit 1
  ;;
stop)
  for p in "$d/slurmd.pid" "$d/slurmctld.pid" "$d/munge/munged.pid"; do
    if [ -f "$p" ]; then kill "$(cat "$p")" 2>/dev/null || true; fi
  done
  ;;
*)
  echo "usage: cluster.sh start|stop DIR" >&2
  exit 2
  ;;
esac
