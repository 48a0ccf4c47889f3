#!/usr/bin/env bash
# Opt-in check of `sionne sweep --emit-slurm` against a real Slurm (not part of ci.sh or
# `cargo test`): submits a small sweep's job array with sbatch, waits for it, collects,
# and compares the results with a local run of the same sweep (status and state hash of
# every case).
#
#   tests/slurm-local.sh            use the Slurm this machine reaches (sinfo must answer)
#   tests/slurm-local.sh --install  as root on a Debian machine without Slurm: install
#                                   slurm-wlm, write a one-node /etc/slurm/slurm.conf
#                                   (only if there is none), start munged, slurmctld and
#                                   slurmd, and stop the daemons it started at the end
#
# Measured on the 2-core dev machine (Debian 12, slurm-wlm 22.05): the install takes about
# a minute, the daemons start in seconds, and the 2-task array of bed-small finishes in
# under a second of queue-to-done time.
set -euo pipefail
cd "$(dirname "$0")/.."

started=()
cleanup() {
    for pid in "${started[@]}"; do
        kill "$pid" 2>/dev/null || true
    done
}
trap cleanup EXIT

if [[ "${1:-}" == "--install" ]] && ! sinfo >/dev/null 2>&1; then
    if ! command -v slurmctld >/dev/null; then
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm
    fi
    node=$(hostname -s)
    cpus=$(nproc)
    if [[ ! -e /etc/slurm/slurm.conf ]]; then
        mkdir -p /etc/slurm
        cat >/etc/slurm/slurm.conf <<EOF
ClusterName=local
SlurmctldHost=$node(127.0.0.1)
MpiDefault=none
ProctrackType=proctrack/linuxproc
ReturnToService=2
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
SlurmUser=root
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
AuthType=auth/munge
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
NodeName=$node NodeAddr=127.0.0.1 CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
    fi
    mkdir -p /var/spool/slurmd /var/spool/slurmctld /var/log/slurm /run/munge
    chown munge:munge /run/munge
    if ! munge -n >/dev/null 2>&1; then
        su -s /bin/sh munge -c /usr/sbin/munged
        started+=("$(pgrep -n -u munge munged)")
    fi
    /usr/sbin/slurmctld
    sleep 1
    started+=("$(cat /run/slurmctld.pid)")
    /usr/sbin/slurmd
    sleep 1
    started+=("$(cat /run/slurmd.pid)")
    for _ in $(seq 60); do
        sinfo -h -o %t 2>/dev/null | grep -q idle && break
        sleep 1
    done
fi
sinfo >/dev/null || { echo "no Slurm answers (sinfo); try --install as root" >&2; exit 1; }

cargo build --release -p sionne-host
bin=$PWD/target/release/sionne
work=$(mktemp -d)
cat >"$work/two.toml" <<'EOF'
name = "slurm-check"
scene = "bed-small"
[set]
"run.steps" = 300
[grid]
"particles.generate.seed" = [1, 2]
EOF
"$bin" sweep "$work/two.toml" --out "$work/local" --quiet
"$bin" sweep "$work/two.toml" --out "$work/slurm" --emit-slurm
job=$(sbatch --parsable "$work/slurm/sweep.slurm")
echo "submitted job array $job"
while squeue -h -j "$job" 2>/dev/null | grep -q .; do
    sleep 1
done
cat "$work"/slurm/slurm-*.out
"$bin" sweep "$work/two.toml" --out "$work/slurm" --collect

# case, status and state hash of every row (the columns found by name).
pick() {
    awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) col[$i] = i; next }
             { print $col["case"], $col["status"], $col["state_hash"] }' "$1"
}
if diff <(pick "$work/local/results.csv") <(pick "$work/slurm/results.csv"); then
    echo "slurm-local: the job array gives the local results ($(pick "$work/slurm/results.csv" | wc -l) cases)"
    rm -rf "$work"
else
    echo "slurm-local: results differ (kept in $work)" >&2
    exit 1
fi
