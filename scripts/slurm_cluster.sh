#!/usr/bin/env bash
# A single-node SLURM cluster on this machine (Debian's slurm-wlm and munge), for running the sweeps'
# hydra/launcher=slurm exactly as on a real cluster:  make slurm-up / make slurm-down / make slurm-status.
#   scripts/slurm_cluster.sh up      install (apt, when missing and root), configure and start munged,
#                                    slurmctld and slurmd; waits until the node takes jobs
#   scripts/slurm_cluster.sh down    stop the daemons and remove what `up` wrote
#   scripts/slurm_cluster.sh status  sinfo
# Everything lives in $SGNAV_SLURM_DIR (default /tmp/sgnav-slurm). /etc/slurm/slurm.conf is written only
# when absent (and removed by `down` only when it is ours), so a machine with a real cluster's
# configuration is refused, not overwritten. Needs root (the daemons run as root on a dev box).
set -euo pipefail

DIR=${SGNAV_SLURM_DIR:-/tmp/sgnav-slurm}
CONF=/etc/slurm/slurm.conf
MARK="# written by sgnav scripts/slurm_cluster.sh"
HOST=$(hostname -s)

die() { echo "slurm_cluster: $*" >&2; exit 1; }

install_packages() {
    command -v slurmctld >/dev/null && command -v munged >/dev/null && return
    [ "$(id -u)" = 0 ] || die "slurm-wlm and munge are not installed, and installing them needs root"
    command -v apt-get >/dev/null || die "slurm-wlm and munge are not installed, and there is no apt-get"
    apt-get update -q >/dev/null
    DEBIAN_FRONTEND=noninteractive apt-get install -y -q slurm-wlm munge >/dev/null
}

write_conf() {
    if [ -e "$CONF" ] && ! grep -qF "$MARK" "$CONF"; then
        die "$CONF exists and is not ours (a real cluster's?); not touching it"
    fi
    local cpus mem
    cpus=$(nproc)
    mem=$(awk '/MemTotal/ {print int($2 / 1024 * 0.9)}' /proc/meminfo)
    mkdir -p "$DIR"/{state,spool,log} /etc/slurm
    cat >"$CONF" <<EOF
$MARK
ClusterName=sgnav
SlurmctldHost=$HOST
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$DIR/state
SlurmdSpoolDir=$DIR/spool
SlurmctldPidFile=$DIR/slurmctld.pid
SlurmdPidFile=$DIR/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
# No cgroups in a container: track processes by parent id, no task containment.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
JobCompType=jobcomp/none
SlurmctldTimeout=30
SlurmdTimeout=30
InactiveLimit=0
MinJobAge=300
KillWait=10
NodeName=$HOST CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$HOST Default=YES MaxTime=INFINITE State=UP
EOF
}

start_munge() {
    if munge -n </dev/null >/dev/null 2>&1 && unmunge </<(munge -n) >/dev/null 2>&1; then
        return
    fi
    [ -s /etc/munge/munge.key ] || mungekey --create --keyfile=/etc/munge/munge.key
    chown munge:munge /etc/munge/munge.key 2>/dev/null || true
    chmod 400 /etc/munge/munge.key
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge 2>/dev/null || true
    if id munge >/dev/null 2>&1; then
        su -s /bin/sh munge -c "munged" || munged --force
    else
        munged --force
    fi
    for _ in $(seq 50); do
        if munge -n </dev/null >/dev/null 2>&1; then touch "$DIR/munged.ours"; return; fi
        sleep 0.1
    done
    die "munged did not start"
}

up() {
    [ "$(id -u)" = 0 ] || die "needs root"
    install_packages
    write_conf
    start_munge
    pgrep -x slurmctld >/dev/null || slurmctld -i
    pgrep -x slurmd >/dev/null || slurmd
    for _ in $(seq 100); do
        state=$(sinfo -h -N -o %t 2>/dev/null | head -1 || true)
        case "$state" in
            idle|mix|alloc) echo "slurm_cluster: node $HOST $state, partition debug"; return ;;
            down*|drain*) scontrol update nodename="$HOST" state=resume >/dev/null 2>&1 || true ;;
        esac
        sleep 0.2
    done
    die "the node did not come up (logs in $DIR/log)"
}

down() {
    scancel --user="$(id -un)" >/dev/null 2>&1 || true
    for daemon in slurmd slurmctld; do
        pkill -x "$daemon" 2>/dev/null || true
    done
    for _ in $(seq 50); do pgrep -x slurmd >/dev/null || pgrep -x slurmctld >/dev/null || break; sleep 0.1; done
    if [ -e "$DIR/munged.ours" ]; then pkill -x munged 2>/dev/null || true; fi
    if [ -e "$CONF" ] && grep -qF "$MARK" "$CONF"; then rm -f "$CONF"; fi
    rm -rf "$DIR"
    echo "slurm_cluster: stopped"
}

case "${1:-}" in
    up) up ;;
    down) down ;;
    status) sinfo ;;
    *) die "usage: $0 up|down|status" ;;
esac
