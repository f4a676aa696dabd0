#!/usr/bin/env bash
# A single-node Slurm cluster on 127.0.0.1, for testing `navlab slurm` for real.
#
#   local_cluster.sh install      Debian's slurmctld, slurmd, slurm-client and munge
#                                 where missing (root; apt-get).
#   local_cluster.sh start DIR    munged (if not running), slurmctld and slurmd with
#                                 their config, state, logs and pid files in DIR, on
#                                 free ports; waits for the node to be idle and prints
#                                 `SLURM_CONF=DIR/slurm.conf` (export it for sbatch).
#   local_cluster.sh stop DIR     stops what `start` started (by the pid files in DIR).
#
# Why each setting is what it is (no systemd, mixed cgroups, loopback only):
# ../../../shared/slurm.md in the project's notes, summarised in the comments below.
set -euo pipefail

die() { echo "local_cluster.sh: $*" >&2; exit 1; }

install() {
    local missing=()
    for b in slurmctld slurmd sbatch munged; do
        command -v "$b" >/dev/null 2>&1 || [ -x "/usr/sbin/$b" ] || missing+=("$b")
    done
    [ ${#missing[@]} -eq 0 ] && return 0
    [ "$(id -u)" -eq 0 ] || die "missing ${missing[*]}; installing them needs root (apt-get)"
    echo "installing slurmctld slurmd slurm-client munge (missing: ${missing[*]})" >&2
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends \
        slurmctld slurmd slurm-client munge >/dev/null
}

# munged refuses to run as root ("Logfile is insecure") and without systemd
# nobody creates its runtime folder; the key must be munge's and 0400.
start_munge() {
    if munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
        return 0
    fi
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge
    chmod 0755 /run/munge
    if [ ! -s /etc/munge/munge.key ]; then
        mkdir -p /etc/munge
        mungekey --create --keyfile=/etc/munge/munge.key 2>/dev/null \
            || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
    fi
    chown munge:munge /etc/munge/munge.key
    chmod 0400 /etc/munge/munge.key
    runuser -u munge -- /usr/sbin/munged
    touch "$DIR/started_munged"
    for _ in $(seq 50); do
        munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && return 0
        sleep 0.1
    done
    die "munged did not come up (see /var/log/munge/munged.log)"
}

port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }

# Two consecutive free ports from a per-run start, so that a cluster left by an
# earlier run (or another test) does not collide.
free_ports() {
    local p=$(( 20000 + (RANDOM % 20000) ))
    for _ in $(seq 200); do
        if port_free "$p" && port_free $((p + 1)); then
            echo "$p"
            return 0
        fi
        p=$((p + 2))
    done
    die "no two free ports found"
}

start() {
    install
    mkdir -p "$DIR"/{state,spool,log}
    start_munge
    local host cpus mem port
    host=$(hostname -s)
    # slurmd -C prints what the node has; RealMemory must not exceed it.
    cpus=$(slurmd -C | sed -n 's/.*CPUs=\([0-9]*\).*/\1/p' | head -1)
    mem=$(slurmd -C | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p' | head -1)
    mem=$(( mem * 9 / 10 ))
    port=$(free_ports)
    cat >"$DIR/slurm.conf" <<EOF
# Written by scripts/slurm/local_cluster.sh: one node on 127.0.0.1.
ClusterName=navlab-local
SlurmctldHost=$host(127.0.0.1)
SlurmctldPort=$port
SlurmdPort=$((port + 1))
# Loopback only; the daemons know each other by the short host name.
CommunicationParameters=NoCtldInAddrAny,NoInAddrAny
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
# cgroup plugins fail on this machine kind (mixed cgroup v1/v2).
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
# A merge job whose array failed is cancelled, not left pending forever.
DependencyParameters=kill_invalid_depend
# Without accounting, finished jobs vanish from scontrol after MinJobAge.
MinJobAge=3600
ReturnToService=2
NodeName=$host NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
    export SLURM_CONF="$DIR/slurm.conf"
    slurmctld -f "$SLURM_CONF"
    slurmd -f "$SLURM_CONF"
    for _ in $(seq 100); do
        local state
        state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
        case "$state" in
            idle*|mixed*|allocated*) echo "SLURM_CONF=$SLURM_CONF"; return 0 ;;
            down*|drain*) scontrol update NodeName="$host" State=RESUME >/dev/null 2>&1 || true ;;
        esac
        sleep 0.2
    done
    echo "--- slurmctld.log"; tail -20 "$DIR/log/slurmctld.log" 2>/dev/null || true
    echo "--- slurmd.log"; tail -20 "$DIR/log/slurmd.log" 2>/dev/null || true
    die "the node did not become idle within 20 s (logs above, in $DIR/log)"
}

stop() {
    for d in slurmd slurmctld; do
        if [ -s "$DIR/$d.pid" ]; then
            kill "$(cat "$DIR/$d.pid")" 2>/dev/null || true
        fi
    done
    for d in slurmd slurmctld; do
        if [ -s "$DIR/$d.pid" ]; then
            local pid
            pid=$(cat "$DIR/$d.pid")
            for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            ! kill -0 "$pid" 2>/dev/null || kill -9 "$pid" 2>/dev/null || true
            rm -f "$DIR/$d.pid"
        fi
    done
    if [ -e "$DIR/started_munged" ]; then
        [ -s /run/munge/munged.pid ] && kill "$(cat /run/munge/munged.pid)" 2>/dev/null || true
        rm -f "$DIR/started_munged"
    fi
}

cmd=${1:-}
case "$cmd" in
    install) install ;;
    start|stop)
        [ $# -eq 2 ] || die "usage: $0 $cmd DIR"
        mkdir -p "$2"
        DIR=$(cd "$2" && pwd)
        "$cmd"
        ;;
    *) die "usage: $0 install | start DIR | stop DIR" ;;
esac
