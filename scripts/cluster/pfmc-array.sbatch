#!/bin/bash
#SBATCH --job-name=pfmc-shard
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=pfmc-shard-%A_%a.out
# One shard of a pfmc campaign or sweep per task of a job array whose task
# indices are 0 to N-1 (submit.sh passes --array=0-$((N-1))).
# Environment: VERB (campaign or sweep), FILE, OUT, SHARDS (N), and optionally
# PFMC (the binary) and EXTRA (options every shard gets, e.g. "--runs 100000").
set -euo pipefail
: "${PFMC:=pfmc}" "${VERB:=campaign}" "${FILE:?the campaign or sweep file}" "${OUT:?the study folder}"
# N from SHARDS, not from the array: a resubmission of some tasks (--array=5,9) keeps the split.
: "${SHARDS:?the number of shards}"
I=${SLURM_ARRAY_TASK_ID}
N=${SHARDS}
# --resume: a task that is requeued, preempted or resubmitted continues its shard.
# shellcheck disable=SC2086  # EXTRA is a list of options
exec "$PFMC" "$VERB" "$FILE" --shard "$I/$N" --threads "${SLURM_CPUS_PER_TASK:-0}" --out "$OUT/shard-$I" --resume ${EXTRA:-}
