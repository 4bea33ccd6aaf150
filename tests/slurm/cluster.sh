#!/usr/bin/env bash
# A three-node Slurm cluster on localhost (Debian's slurmd runs several nodes on one host:
# NodeName=n[1-3] with a port each, `slurmd -N n1`), one CPU per node, all of its state in DIR,
# for tests/sweeps_run_on_slurm.rs:
#   cluster.sh start DIR [MAX_ARRAY_SIZE]   munged, slurmctld and the slurmd of n1, n2, n3;
#                                          waits until the three nodes are idle
#   cluster.sh kill-node DIR NODE           loses NODE as a crash would: its slurmd, and every
#                                          job step and task process on it, killed outright
#   cluster.sh stop DIR                     stops the daemons started in DIR (by their pid files)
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
  mkdir -p "$d/munge" "$d/state" "$d/spool/n1" "$d/spool/n2" "$d/spool/n3" "$d/log"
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
SlurmdSpoolDir=$d/spool/%n
SlurmctldPidFile=$d/slurmctld.pid
SlurmdPidFile=$d/slurmd.%n.pid
SlurmctldLogFile=$d/log/slurmctld.log
SlurmdLogFile=$d/log/slurmd.%n.log
ReturnToService=2
MpiDefault=none
MaxArraySize=${3:-1001}
# A lost node is noticed within seconds, not Slurm's default five minutes.
SlurmdTimeout=5
# A lost node's tasks are not requeued by Slurm: floatsim sweep resubmit runs what is missing.
JobRequeue=0
NodeName=n[1-3] NodeHostName=$host Port=[16818-16820] CPUs=1 State=UNKNOWN
PartitionName=debug Nodes=n[1-3] Default=YES MaxTime=INFINITE State=UP
CONF
  export SLURM_CONF="$d/slurm.conf"
  slurmctld || { echo "slurmctld did not start"; logs; exit 1; }
  for n in n1 n2 n3; do
    slurmd -N "$n" || { echo "slurmd -N $n did not start"; logs; exit 1; }
  done
  for _ in $(seq 1 100); do
    if [ "$(sinfo -h -N -t idle -o %N 2>/dev/null | sort -u | wc -l)" = 3 ]; then exit 0; fi
    sleep 0.2
  done
  echo "the three nodes did not become idle within 20 s: $(sinfo -N 2>&1 || true)"
  logs
  exit 1
  ;;
kill-node)
  node=$3
  export SLURM_CONF="$d/slurm.conf"
  # The job steps ("slurmstepd: [ID.batch]") and their tasks outlive their slurmd; a lost node
  # takes them with it: tasks first, so that none finishes its run in between.
  steps=""
  for j in $(squeue -h -w "$node" -o %A); do
    steps="$steps $(ps -eo pid=,args= | awk -v s="slurmstepd: [$j." 'index($0, s) {print $1}')"
  done
  tasks=$(for s in $steps; do ps -o pid= --ppid "$s" || true; done)
  # shellcheck disable=SC2086
  kill -KILL $tasks $steps "$(cat "$d/slurmd.$node.pid")" 2>/dev/null || true
  echo "killed on $node: slurmd, job steps" $steps", tasks" $tasks
  ;;
stop)
  for p in "$d"/slurmd.n*.pid "$d/slurmctld.pid" "$d/munge/munged.pid"; do
    if [ -f "$p" ]; then kill "$(cat "$p")" 2>/dev/null || true; fi
  done
  # Gone before the next cluster binds the same ports.
  for p in "$d"/slurmd.n*.pid "$d/slurmctld.pid"; do
    for _ in $(seq 1 50); do
      if [ -f "$p" ] && kill -0 "$(cat "$p")" 2>/dev/null; then sleep 0.2; else break; fi
    done
  done
  ;;
*)
  echo "usage: cluster.sh start DIR [MAX_ARRAY_SIZE] | kill-node DIR NODE | stop DIR" >&2
  exit 2
  ;;
esac
