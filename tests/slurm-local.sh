#!/usr/bin/env bash
# Check of `sionne sweep --emit-slurm` against a real Slurm: submits a small sweep's job
# array with sbatch, waits for it, collects, and compares the results with a local run of
# the same sweep (status and state hash of every case). ci.sh runs it with --install.
#
#   tests/slurm-local.sh            use the Slurm this machine reaches (sinfo must answer)
#   tests/slurm-local.sh --install  as root on a Debian machine without Slurm: install
#                                   slurm-wlm, write a one-node /etc/slurm/slurm.conf
#                                   (only if there is none), start munged, slurmctld and
#                                   slurmd, and stop the daemons it started at the end
#
# Exit status: 0 the array gives the local results; 1 it does not (or it did not finish
# within JOB_TIMEOUT s); 77 no Slurm could be had here (not root, no apt, the daemons did
# not come up) -- the check did not run, which the caller must say.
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

JOB_TIMEOUT=${JOB_TIMEOUT:-300}
# PROFILE: the cargo profile of the sionne binary it builds and runs (default release).
unavailable() {
    echo "slurm-local: no Slurm here: $*" >&2
    exit 77
}

# Install slurm-wlm and start a one-node cluster on localhost; any failure is "no Slurm".
bring_up() {
    [[ $(id -u) == 0 ]] || unavailable "--install needs root"
    if ! command -v slurmctld >/dev/null; then
        command -v apt-get >/dev/null || unavailable "no apt-get to install slurm-wlm"
        apt-get update -qq || unavailable "apt-get update failed"
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm >/dev/null \
            || unavailable "apt-get install slurm-wlm failed"
    fi
    local node cpus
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
    chown munge:munge /run/munge || unavailable "no munge user"
    if ! munge -n >/dev/null 2>&1; then
        su -s /bin/sh munge -c /usr/sbin/munged || unavailable "munged did not start"
        started+=("$(pgrep -n -u munge munged)")
    fi
    /usr/sbin/slurmctld || unavailable "slurmctld did not start"
    sleep 1
    [[ -s /run/slurmctld.pid ]] || unavailable "slurmctld exited (/var/log/slurm/slurmctld.log)"
    started+=("$(cat /run/slurmctld.pid)")
    /usr/sbin/slurmd || unavailable "slurmd did not start"
    sleep 1
    [[ -s /run/slurmd.pid ]] || unavailable "slurmd exited (/var/log/slurm/slurmd.log)"
    started+=("$(cat /run/slurmd.pid)")
    for _ in $(seq 60); do
        sinfo -h -o %t 2>/dev/null | grep -q idle && return 0
        sleep 1
    done
    unavailable "the node did not become idle within 60 s ($(sinfo -h -o %t 2>&1 | head -1))"
}

if [[ "${1:-}" == "--install" ]] && ! sinfo >/dev/null 2>&1; then
    bring_up
fi
sinfo >/dev/null 2>&1 || unavailable "sinfo does not answer; try --install as root"

profile=${PROFILE:-release}
cargo build --profile "$profile" -p sionne-host
bin=$PWD/target/$profile/sionne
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
waited=0
while squeue -h -j "$job" 2>/dev/null | grep -q .; do
    if ((waited >= JOB_TIMEOUT)); then
        squeue -j "$job" >&2 || true
        echo "slurm-local: job array $job not done after $JOB_TIMEOUT s (kept in $work)" >&2
        exit 1
    fi
    sleep 1
    waited=$((waited + 1))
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
