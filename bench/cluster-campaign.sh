#!/bin/bash
# A large Monte Carlo campaign on a cluster: one shard per job-array task, then one merge.
# docs/benchmarks.md (§ Campaigns on a cluster) has the figures behind the defaults.
#
# Slurm, 10^6 runs of scenarios/paper-mc.toml in 1000 tasks of 1000 runs:
#
#   jid=$(sbatch --parsable --array=1-1000 --cpus-per-task=2 --time=00:20:00 \
#         bench/cluster-campaign.sh run)
#   sbatch --dependency=afterok:$jid --time=00:30:00 bench/cluster-campaign.sh merge
#
# Kubernetes, the same campaign as an Indexed Job (each pod's JOB_COMPLETION_INDEX, 0 … 999,
# is shard index + 1) and a merge Job, on a shared volume: bench/cluster-campaign-k8s.yaml.
#
# Other schedulers: set TASK (1 … SHARDS) the way they number array tasks.
# On one machine (a check of the commands, a few shards in turn):
#
#   RUNS=40 SHARDS=4 OUT=/tmp/campaign bench/cluster-campaign.sh local
#
# Environment: RVDOCK (the binary, default `rvdock` on PATH), SCENARIO, RUNS, SEED, SHARDS,
# OUT (the campaign directory: shard-K/ per task, merged/ at the end), JOBS (threads per task,
# default: the task's CPUs).
set -euo pipefail

RVDOCK=${RVDOCK:-rvdock}
SCENARIO=${SCENARIO:-scenarios/paper-mc.toml}
RUNS=${RUNS:-1000000}
SEED=${SEED:-1}
SHARDS=${SHARDS:-${SLURM_ARRAY_TASK_COUNT:-1000}}
OUT=${OUT:-out/campaigns/paper-mc-cluster}
JOBS=${JOBS:-${SLURM_CPUS_PER_TASK:-0}}

run_shard() {
    local k=$1
    # Run k's seed depends on (SEED, k) only, so the shards together are the campaign that
    # one machine would run; --force lets a re-queued task replace its own partial output.
    "$RVDOCK" mc "$SCENARIO" --runs "$RUNS" --seed "$SEED" --shard "$k/$SHARDS" \
        --jobs "$JOBS" --no-figures --quiet --force --out "$OUT/shard-$k"
}

merge() {
    # The merged runs.csv is byte-identical to the unsharded campaign's; a missing shard is
    # an error (add --allow-partial to summarize what is there).
    "$RVDOCK" mc merge "$OUT"/shard-* --out "$OUT/merged" --force
}

case "${1:-}" in
    run)
        if [[ -n "${TASK:-}" ]]; then
            k=$TASK
        elif [[ -n "${SLURM_ARRAY_TASK_ID:-}" ]]; then
            k=$SLURM_ARRAY_TASK_ID
        elif [[ -n "${JOB_COMPLETION_INDEX:-}" ]]; then
            k=$((JOB_COMPLETION_INDEX + 1))
        else
            echo "$0 run: set TASK, or run as a Slurm array task or a Kubernetes indexed pod" >&2
            exit 2
        fi
        run_shard "$k"
        ;;
    merge)
        merge
        ;;
    local)
        for k in $(seq 1 "$SHARDS"); do
            run_shard "$k"
        done
        merge
        ;;
    *)
        echo "usage: $0 run|merge|local (see the comments at the top)" >&2
        exit 2
        ;;
esac
