#!/usr/bin/env bash
# A throwaway single-node Slurm cluster on 127.0.0.1, for the test of
# `arcmas sweep --emit-slurm` against a real scheduler (as root):
#   slurm_single_node.sh start DIR   # writes DIR/slurm.conf, starts munged, slurmctld, slurmd
#   slurm_single_node.sh stop DIR    # stops the three daemons started from DIR
# Everything lives under DIR (a generated munge key and its socket, the
# configuration, state, spool, logs and pid files) and the ports are not
# Slurm's defaults, so it leaves any system Slurm or munge alone. Clients
# find it with SLURM_CONF=DIR/slurm.conf.
set -euo pipefail
cmd=${1:?usage: slurm_single_node.sh start|stop DIR}
dir=$(realpath -m "${2:?usage: slurm_single_node.sh start|stop DIR}")
export SLURM_CONF="$dir/slurm.conf"

stop_pidfile() {
  local f=$1
  [ -f "$f" ] || return 0
  local pid
  pid=$(cat "$f" 2>/dev/null || true)
  if [ -n "$pid" ] && kill -0 "$pid" 2>/dev/null; then
    kill -TERM "$pid" 2>/dev/null || true
    for _ in $(seq 1 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$pid" 2>/dev/null || true
  fi
  rm -f "$f"
}

case "$cmd" in
  start)
    for p in munged slurmctld slurmd; do
      command -v "$p" >/dev/null || { echo "slurm_single_node: $p not found (Debian: slurm-wlm, munge)" >&2; exit 3; }
    done
    mkdir -p "$dir"/{state,spool,munge}
    chmod 700 "$dir/munge"
    dd if=/dev/urandom of="$dir/munge/munge.key" bs=1024 count=1 status=none
    chmod 400 "$dir/munge/munge.key"
    munged --force --key-file="$dir/munge/munge.key" --socket="$dir/munge/munge.socket" \
      --pid-file="$dir/munge/munged.pid" --log-file="$dir/munge/munged.log" --seed-file="$dir/munge/seed" </dev/null >/dev/null 2>&1
    cpus=$(nproc)
    host=$(hostname -s)  # slurmctld runs only where its host name is the controller's
    cat > "$SLURM_CONF" <<CONF
ClusterName=arcmastest
SlurmctldHost=$host(127.0.0.1)
SlurmUser=root
SlurmdUser=root
SlurmctldPort=16817
SlurmdPort=16818
AuthType=auth/munge
MailProg=/bin/true
CredType=cred/munge
AuthInfo=socket=$dir/munge/munge.socket
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
MaxArraySize=10001
NodeName=arcmasnode NodeAddr=127.0.0.1 NodeHostname=arcmasnode CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=arcmasnode Default=YES MaxTime=INFINITE State=UP
CONF
    slurmctld -i </dev/null >/dev/null 2>&1
    slurmd -N arcmasnode </dev/null >/dev/null 2>&1
    # Ready when the node accepts work.
    for _ in $(seq 1 150); do
      state=$(sinfo -h -n arcmasnode -o %t 2>/dev/null || true)
      case "$state" in idle*|mix*|alloc*) echo "slurm_single_node: up ($SLURM_CONF)"; exit 0 ;; esac
      sleep 0.2
    done
    echo "slurm_single_node: the node did not come up; see $dir/slurmctld.log and $dir/slurmd.log" >&2
    tail -n 5 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
    exit 1
    ;;
  stop)
    stop_pidfile "$dir/slurmd.pid"
    stop_pidfile "$dir/slurmctld.pid"
    stop_pidfile "$dir/munge/munged.pid"
    ;;
  *)
    echo "usage: slurm_single_node.sh start|stop DIR" >&2
    exit 2
    ;;
esac
