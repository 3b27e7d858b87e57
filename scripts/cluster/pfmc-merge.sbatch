#!/bin/bash
#SBATCH --job-name=pfmc-merge
#SBATCH --cpus-per-task=1
#SBATCH --time=00:30:00
#SBATCH --output=pfmc-merge-%j.out
# Joins the shards OUT/shard-0 … OUT/shard-(SHARDS-1) into OUT/merged: the
# folder, report and (for a sweep) ranking one process would have written.
set -euo pipefail
: "${PFMC:=pfmc}" "${OUT:?the study folder}" "${SHARDS:?the number of array tasks}"
dirs=()
for ((i = 0; i < SHARDS; i++)); do dirs+=("$OUT/shard-$i"); done
exec "$PFMC" merge "${dirs[@]}" --out "$OUT/merged"
