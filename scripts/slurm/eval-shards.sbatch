#!/usr/bin/env bash
# Score gains on a large scenario set as a Slurm array job: array task I of N runs
# `tuner eval --shard I/N`, which scores scenarios I, I+N, I+2N, ... of the expanded, sorted
# list and writes them, with their indices, to $SHARDS/I.json. `tuner merge` then joins the
# shards, checks that they cover every scenario exactly once, and recomputes the summary.
#
# From the repository root, on a file system the compute nodes share:
#
#   cargo build --release -p tuner                            # once
#   sbatch --wait --array=0-15 scripts/slurm/eval-shards.sbatch
#   target/release/tuner merge --json target/shards/all.json target/shards/[0-9]*.json
#
# Settings, from the environment (sbatch passes the submitting shell's environment on):
#   GAINS      the gains file to score              (default target/tuned/gains.json)
#   SCENARIOS  scenario files, folders or .list files, separated by spaces
#                                                   (default tuner/sets/eval.list)
#   SHARDS     the folder of the shard files        (default target/shards)
#   TUNER      the tuner executable                 (default target/release/tuner)
# Each task uses the CPUs Slurm gives it (--cpus-per-task); the scores do not depend on the
# thread count, so the merged result equals an unsharded `tuner eval`, bit for bit.
#
#SBATCH --job-name=kobuki-eval
#SBATCH --array=0-15
#SBATCH --cpus-per-task=2
#SBATCH --time=01:00:00
#SBATCH --output=target/slurm-%A_%a.out
set -euo pipefail
cd "${SLURM_SUBMIT_DIR:-.}"

if [ -z "${SLURM_ARRAY_TASK_ID:-}" ]; then
  echo "error: run this as an array job: sbatch --array=0-15 $0" >&2
  exit 2
fi
if [ "${SLURM_ARRAY_TASK_STEP:-1}" != 1 ]; then
  echo "error: --array needs consecutive task ids (step 1), got step $SLURM_ARRAY_TASK_STEP" >&2
  exit 2
fi
# Shard I of N, with I counted from the array's first id, so --array=1-16 works too.
shard=$((SLURM_ARRAY_TASK_ID - ${SLURM_ARRAY_TASK_MIN:-0}))
count=${SLURM_ARRAY_TASK_COUNT:?}

GAINS=${GAINS:-target/tuned/gains.json}
SHARDS=${SHARDS:-target/shards}
TUNER=${TUNER:-target/release/tuner}
read -r -a scenarios <<< "${SCENARIOS:-tuner/sets/eval.list}"

mkdir -p "$SHARDS"
exec "$TUNER" eval --gains "$GAINS" --shard "$shard/$count" \
  --threads "${SLURM_CPUS_PER_TASK:-1}" --json "$SHARDS/$shard.json" "${scenarios[@]}"
