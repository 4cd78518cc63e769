#!/bin/bash
# A mergemu batch spread over a Slurm job array: array task i runs shard i of N into its own
# directory; a job that depends on the whole array then merges the shards with `mergemu report`.
#
# Submit from the repository (the directory holding config/ and the built scenarios):
#   sbatch --array=1-8 docs/scripts/batch.slurm
# Settings (environment, all optional): SHARDS (must equal the array's size, default 8), SEEDS
# (1-50), POLICIES (fixed:0.5,learned,optimal), CONFIG (config/bronx_river_parkway.json),
# DURATION (empty: the config's), OUT (batch-$SLURM_ARRAY_JOB_ID), MERGEMU (mergemu on PATH).
# Resubmitting the same array with the same OUT resumes: each shard skips its complete runs.
#SBATCH --job-name=mergemu-batch
#SBATCH --cpus-per-task=2
#SBATCH --mem=4G
#SBATCH --time=04:00:00
#SBATCH --output=mergemu-batch-%A_%a.out
# Two minutes before the time limit SIGTERM goes to the batch step's main process only (B:):
# `mergemu batch` passes it to its runs once (they stop in order, complete: false) and writes
# its outputs for what finished, marked partial. (At the limit itself Slurm signals every
# process; a run that gets the signal twice exits at once without its outputs.)
#SBATCH --signal=B:TERM@120
set -euo pipefail

SHARDS=${SHARDS:-8}
SEEDS=${SEEDS:-1-50}
POLICIES=${POLICIES:-fixed:0.5,learned,optimal}
CONFIG=${CONFIG:-config/bronx_river_parkway.json}
MERGEMU=${MERGEMU:-mergemu}
OUT=${OUT:-batch-${SLURM_ARRAY_JOB_ID}}
duration_flag=()
if [ -n "${DURATION:-}" ]; then duration_flag=(--duration "$DURATION"); fi

if [ "${SLURM_ARRAY_TASK_COUNT:-$SHARDS}" != "$SHARDS" ]; then
  echo "batch.slurm: the array has ${SLURM_ARRAY_TASK_COUNT} tasks but SHARDS=${SHARDS}" >&2
  exit 2
fi

# The first task submits the merge, to start once every task of this array has ended (afterany:
# a failed shard still leaves its complete runs, and the report lists what is missing).
if [ "${SLURM_ARRAY_TASK_ID}" = "${SLURM_ARRAY_TASK_MIN:-1}" ]; then
  shard_dirs=()
  for ((i = 1; i <= SHARDS; i++)); do shard_dirs+=("$OUT/shard-$i"); done
  sbatch --dependency="afterany:${SLURM_ARRAY_JOB_ID}" --job-name=mergemu-report \
    --cpus-per-task=1 --time=00:30:00 --output="mergemu-report-%j.out" \
    --wrap="$MERGEMU report ${shard_dirs[*]} --out $OUT/merged"
fi

# exec: the batch is the step's main process, so a scancel or the time limit signals it directly.
exec "$MERGEMU" batch --config "$CONFIG" --seeds "$SEEDS" --policies "$POLICIES" \
  --jobs "${SLURM_CPUS_PER_TASK:-2}" "${duration_flag[@]}" \
  --shard "${SLURM_ARRAY_TASK_ID}/${SHARDS}" --out "$OUT/shard-${SLURM_ARRAY_TASK_ID}"
