#!/bin/bash
# Submits a sharded pfmc campaign or sweep to Slurm: a job array of SHARDS
# tasks, then a merge job that starts when every task has succeeded.
#   scripts/cluster/submit.sh campaign configs/campaign_paper.json /scratch/$USER/paper 16
# Environment: PFMC (default: pfmc on PATH), EXTRA (options for every shard).
set -euo pipefail
if [ $# -ne 4 ]; then
  echo "usage: $0 campaign|sweep FILE OUT SHARDS" >&2
  exit 2
fi
case $4 in '' | *[!0-9]* | 0) echo "$0: SHARDS: expected a whole number above 0, got '$4'" >&2; exit 2 ;; esac
here=$(cd "$(dirname "$0")" && pwd)
export VERB=$1 FILE OUT SHARDS=$4 PFMC=${PFMC:-pfmc} EXTRA=${EXTRA:-}
# A binary given by path must still be found once the jobs start in OUT.
case $PFMC in */*) PFMC=$(realpath "$PFMC") ;; esac
FILE=$(realpath "$2")
OUT=$(realpath -m "$3")
mkdir -p "$OUT"
cd "$OUT"  # the jobs' .out files land beside the shards
array=$(sbatch --parsable --export=ALL --array=0-$((SHARDS - 1)) "$here/pfmc-array.sbatch")
merge=$(sbatch --parsable --export=ALL --dependency=afterok:"${array%%;*}" "$here/pfmc-merge.sbatch")
echo "array job ${array%%;*} ($SHARDS shards), merge job ${merge%%;*} -> $OUT/merged"
