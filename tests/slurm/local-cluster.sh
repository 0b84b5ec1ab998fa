#!/bin/bash
# A single-node Slurm cluster in a folder of its own, for testing studies on a real scheduler:
# its own munge key and socket, its own ports, its own state; nothing of the system's Slurm is
# read or changed.
#
#   local-cluster.sh start DIR    starts munged, slurmctld and slurmd; writes DIR/slurm.conf
#                                 (export SLURM_CONF=DIR/slurm.conf to use the cluster)
#   local-cluster.sh stop DIR     stops them
#
# Needs Debian's `slurm-wlm` and `munge` (installed by `.ci/run`, or by the test that uses this)
# and to run as root (slurmd starts the jobs as their users).
set -euo pipefail
cmd=${1:?start or stop}
dir=$(mkdir -p "${2:?the cluster\'s folder}" && cd "$2" && pwd)

stop() {
    for pid in "$dir"/slurmd.pid "$dir"/slurmctld.pid "$dir"/munge/munged.pid; do
        [ -f "$pid" ] && kill "$(cat "$pid")" 2>/dev/null || true
    done
}

# Two free ports, from two sockets bound at once: asked one at a time, the system may give
# the same port twice (it did: slurmctld then "talking with itself", slurmd unable to bind).
free_ports() {
    python3 -c 'import socket
s = [socket.socket() for _ in range(2)]
for x in s:
    x.bind(("127.0.0.1", 0))
print(*(x.getsockname()[1] for x in s))'
}

case $cmd in
stop)
    stop
    exit 0
    ;;
start) ;;
*)
    echo "usage: $0 start|stop DIR" >&2
    exit 2
    ;;
esac

mkdir -p "$dir"/munge "$dir"/state "$dir"/spool "$dir"/log
chmod 700 "$dir"/munge
head -c 1024 /dev/urandom >"$dir"/munge/munge.key
chmod 400 "$dir"/munge/munge.key
# The daemons' own output goes to a log, not to whoever started this (a test reading its
# output would wait for them to end).
started=$dir/log/started.log
munged --force --socket="$dir"/munge/socket --key-file="$dir"/munge/munge.key \
    --log-file="$dir"/log/munged.log --pid-file="$dir"/munge/munged.pid \
    --seed-file="$dir"/munge/seed </dev/null >>"$started" 2>&1

read -r ctld_port slurmd_port < <(free_ports)
host=$(hostname -s)
cpus=$(nproc)
cat >"$dir"/slurm.conf <<CONF
ClusterName=multipole-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$dir/munge/socket
CredType=cred/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=$ctld_port
SlurmdPort=$slurmd_port
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$cpus RealMemory=1000 State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$dir/slurm.conf
trap 'stop' ERR
slurmctld -i </dev/null >>"$started" 2>&1
slurmd </dev/null >>"$started" 2>&1
# Ready once the node is idle.
for _ in $(seq 1 100); do
    if [ "$(sinfo -h -o %T 2>/dev/null)" = idle ]; then
        echo "$SLURM_CONF"
        exit 0
    fi
    sleep 0.2
done
echo "the local Slurm cluster did not come up; its logs are in $dir/log" >&2
stop
exit 1
