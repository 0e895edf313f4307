#!/usr/bin/env bash
# A real single-node SLURM (munged, slurmctld, slurmd) on this machine, for the cluster test.
#   tests/slurm/cluster.sh start DIR    install slurm-wlm and munge when missing (as root),
#                                       write DIR/slurm.conf, start the daemons, wait for the node
#   tests/slurm/cluster.sh stop DIR     stop the daemons this script started
# The configuration goes to /etc/slurm/slurm.conf (Snakemake's SLURM plugins drop SLURM_* variables,
# SLURM_CONF included, inside jobs, so srun there only finds the default path); a slurm.conf that
# this script did not write is never touched. The partition is called `silo`.
MARK="# written by silo-jamming tests/slurm/cluster.sh"
CONF=/etc/slurm/slurm.conf
set -euo pipefail
cmd=${1:?usage: cluster.sh start|stop DIR}
dir=$(mkdir -p "${2:?usage: cluster.sh start|stop DIR}" && cd "$2" && pwd)

stop() {
    if [ -f "$CONF" ] && head -n 1 "$CONF" | grep -qF "$MARK"; then
        rm -f "$CONF"
    fi
    for pidfile in "$dir"/slurmd.pid "$dir"/slurmctld.pid "$dir"/munged.pid; do
        if [ -f "$pidfile" ]; then
            kill "$(cat "$pidfile")" 2>/dev/null || true
            rm -f "$pidfile"
        fi
    done
    # daemons of an earlier start whose pid files were overwritten
    pkill -f "^slurm(ctld|d) -f $CONF\$" 2>/dev/null || true
    for _ in $(seq 1 20); do
        pgrep -f "^slurm(ctld|d) -f $CONF\$" >/dev/null || return 0
        sleep 0.2
    done
    pkill -9 -f "^slurm(ctld|d) -f $CONF\$" 2>/dev/null || true
}

case "$cmd" in
stop)
    stop
    exit 0 ;;
start) ;;
*)
    echo "usage: cluster.sh start|stop DIR" >&2
    exit 2 ;;
esac

[ "$(id -u)" -eq 0 ] || { echo "cluster.sh: the test cluster needs root (daemons, apt-get)" >&2; exit 1; }
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi

host=$(hostname -s)
mkdir -p "$dir"/state "$dir"/spool "$dir"/log /etc/slurm
if [ -f "$CONF" ] && ! head -n 1 "$CONF" | grep -qF "$MARK"; then
    echo "cluster.sh: $CONF exists and was not written by this script; not starting a test cluster" >&2
    exit 1
fi
cat > "$CONF" <<CONF
$MARK
ClusterName=silotest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldTimeout=30
SlurmdTimeout=30
NodeName=$host CPUs=2 RealMemory=8000 State=UNKNOWN
PartitionName=silo Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$CONF"

if ! pgrep -x munged >/dev/null; then
    mkdir -p /run/munge
    chown munge:munge /run/munge
    [ -f /etc/munge/munge.key ] || { /usr/sbin/mungekey -c -f 2>/dev/null || /usr/sbin/create-munge-key -f; }
    su -s /bin/sh munge -c /usr/sbin/munged
    for _ in $(seq 1 50); do [ -S /run/munge/munge.socket.2 ] && break; sleep 0.2; done
    cp /run/munge/munged.pid "$dir/munged.pid"
fi
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"

for _ in $(seq 1 60); do
    if sinfo -h -N -o "%T" 2>/dev/null | grep -qE "^idle"; then
        exit 0
    fi
    sleep 1
done
echo "cluster.sh: the node did not become idle; logs in $dir/log" >&2
sinfo >&2 || true
stop
exit 1
