#!/bin/bash
# A grdf sweep as a Slurm job array: one shard per array task, then a merge job that runs
# after every shard has succeeded (afterok dependency). No grdf code runs in between: each task
# is `grdf sweep --shard K/N` into its own directory, the merge is `grdf merge`.
#
# Submit from the repository root (after `cargo build --release`):
#
#     bash experiments/slurm/sweep.sbatch submit experiments/weights.json [SHARDS]
#
# which runs
#
#     sbatch --array=0-$((SHARDS-1)) experiments/slurm/sweep.sbatch shard EXPERIMENT OUT
#     sbatch --dependency=afterok:JOBID experiments/slurm/sweep.sbatch merge EXPERIMENT OUT
#
# Results: OUT/shard-K/results.jsonl per task, merged into OUT/results.jsonl with its
# OUT/aggregate.jsonl, plots in OUT/plots/. OUT defaults to results/NAME (NAME: the experiment
# file's stem). A failed or killed task can be re-run alone (it resumes: finished cells are
# skipped); then submit the merge again: `sbatch experiments/slurm/sweep.sbatch merge EXP OUT`.
#
# Environment: GRDF (default target/release/grdf), SHARDS (default 8), OUT, SBATCH_EXTRA
# (extra sbatch options for both submissions, e.g. "--partition=cpu --time=02:00:00").
#
#SBATCH --job-name=grdf-sweep
#SBATCH --cpus-per-task=4
#SBATCH --mem=2G
#SBATCH --time=04:00:00
#SBATCH --output=grdf-%x-%A_%a.out

set -euo pipefail

mode=${1:-}
exp=${2:-}
if [[ -z "$mode" || -z "$exp" ]]; then
    echo "usage: $0 submit|shard|merge EXPERIMENT.json [OUT | SHARDS]" >&2
    exit 2
fi
name=$(basename "$exp" .json)
GRDF=${GRDF:-target/release/grdf}
# Inside Slurm, run where the job was submitted from (the repository root).
if [[ -n "${SLURM_SUBMIT_DIR:-}" ]]; then
    cd "$SLURM_SUBMIT_DIR"
fi

case "$mode" in
submit)
    shards=${3:-${SHARDS:-8}}
    out=${OUT:-results/$name}
    script=$(realpath "$0")
    # Check the experiment (scenes, schemes, references) before queueing anything.
    "$GRDF" sweep "$exp" --check
    # shellcheck disable=SC2086
    jid=$(sbatch --parsable ${SBATCH_EXTRA:-} --array=0-$((shards - 1)) "$script" shard "$exp" "$out")
    jid=${jid%%;*}
    # shellcheck disable=SC2086
    mid=$(sbatch --parsable ${SBATCH_EXTRA:-} --dependency=afterok:"$jid" --cpus-per-task=1 --job-name=grdf-merge "$script" merge "$exp" "$out")
    echo "submitted shards: job array $jid ($shards tasks); merge: job $mid (after all shards succeed)"
    echo "results: $out/results.jsonl"
    ;;
shard)
    out=${3:-${OUT:-results/$name}}
    : "${SLURM_ARRAY_TASK_ID:?shard mode runs as a Slurm array task (SLURM_ARRAY_TASK_ID unset)}"
    : "${SLURM_ARRAY_TASK_COUNT:?SLURM_ARRAY_TASK_COUNT unset}"
    # Shard K of N, K from 1: works for --array=0-(N-1) and for arrays that start elsewhere.
    k=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0} + 1))
    n=$SLURM_ARRAY_TASK_COUNT
    echo "grdf sweep $exp: shard $k/$n on $(hostname) with ${SLURM_CPUS_PER_TASK:-all} threads"
    "$GRDF" sweep "$exp" --out "$out/shard-$k" --shard "$k/$n" --threads "${SLURM_CPUS_PER_TASK:-0}"
    ;;
merge)
    out=${3:-${OUT:-results/$name}}
    shopt -s nullglob
    inputs=("$out"/shard-*/results.jsonl)
    if [[ ${#inputs[@]} -eq 0 ]]; then
        echo "merge: no $out/shard-*/results.jsonl" >&2
        exit 1
    fi
    "$GRDF" merge "${inputs[@]}" --out "$out/results.jsonl"
    "$GRDF" plot "$out/results.jsonl" --out "$out/plots"
    ;;
*)
    echo "unknown mode '$mode' (submit, shard or merge)" >&2
    exit 2
    ;;
esac
