#!/bin/bash
# A real test of sweep.sbatch on a single-node Slurm started here (Debian's slurm-wlm and munge;
# needs root): starts munged, slurmctld and slurmd with a minimal slurm.conf (unless Slurm is
# already answering), submits a tiny experiment as a 3-task job array plus the dependent merge,
# waits for the merge, and checks that the merged results equal an unsharded sweep cell for
# cell — using `grdf merge` as the comparison: merging the two must find every record a
# duplicate with identical numbers (it fails on any difference).
#
#     apt-get update && apt-get install -y slurm-wlm munge     # once
#     cargo build --release
#     bash experiments/slurm/local-slurm-test.sh
set -euo pipefail
repo=$(cd "$(dirname "$0")/../.." && pwd)
GRDF=${GRDF:-$repo/target/release/grdf}
command -v sbatch >/dev/null || { echo "sbatch not found: apt-get install -y slurm-wlm munge" >&2; exit 1; }

if ! sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)'; then
    host=$(hostname -s)
    mem=$(( $(awk '/MemTotal/ {print $2}' /proc/meminfo) / 1024 / 2 ))
    mkdir -p /etc/munge /var/run/munge /var/log/munge /var/lib/munge /etc/slurm \
        /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
    [[ -s /etc/munge/munge.key ]] || dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 2>/dev/null
    chown -R munge:munge /etc/munge /var/run/munge /var/log/munge /var/lib/munge
    chmod 0700 /etc/munge
    chmod 0400 /etc/munge/munge.key
    pgrep -x munged >/dev/null || runuser -u munge -- /usr/sbin/munged
    cat > /etc/slurm/slurm.conf <<CONF
ClusterName=grdftest
SlurmctldHost=$host(127.0.0.1)
AuthType=auth/munge
CredType=cred/munge
SlurmUser=root
SlurmdUser=root
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
MpiDefault=none
NodeName=$host NodeAddr=127.0.0.1 CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    pgrep -x slurmctld >/dev/null || /usr/sbin/slurmctld
    pgrep -x slurmd >/dev/null || /usr/sbin/slurmd
    for _ in $(seq 1 60); do
        sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed|allocated)' && break
        sleep 1
    done
fi
sinfo

work=$(mktemp -d /tmp/grdf-slurm-XXXXXX)
cd "$work"
# Tiny copies of two shipped scenes, their references, a 54-cell experiment.
for s in furnace:8 cornell-box:12; do
    name=${s%%:*}
    size=${s##*:}
    sed -E "s/\"width\": *[0-9]+/\"width\": $size/; s/\"height\": *[0-9]+/\"height\": $size/" \
        "$repo/scenes/$name.json" > "$name-tiny.json"
    "$GRDF" reference "$name-tiny.json" --spp 16 --threads 1
done
cat > tiny.json <<'JSON'
{"scenes": ["furnace-tiny.json", "cornell-box-tiny.json"],
 "schemes": ["path-tracing", "specularity", "balance"],
 "budgets": {"spp": [1, 2], "rays": [800]}, "seeds": 3}
JSON
out=$(GRDF=$GRDF SBATCH_EXTRA="--cpus-per-task=1 --mem=100M" \
    bash "$repo/experiments/slurm/sweep.sbatch" submit tiny.json 3)
echo "$out"
merge_job=$(echo "$out" | sed -n 's/.*merge: job \([0-9]*\).*/\1/p')
for _ in $(seq 1 300); do
    squeue -h -j "$merge_job" 2>/dev/null | grep -q . || break
    sleep 1
done
test -s results/tiny/results.jsonl || { echo "FAIL: no merged results; logs:" >&2; tail -n 20 grdf-*.out >&2; exit 1; }
"$GRDF" sweep tiny.json --out unsharded --threads 1
"$GRDF" merge results/tiny/results.jsonl unsharded/results.jsonl --out compare.jsonl 2>&1 | tee compare.log
grep -q "^54 duplicate record(s) with identical numbers kept once" compare.log
echo "PASS: Slurm job array + merge = unsharded sweep, 54 cells ($work)"
