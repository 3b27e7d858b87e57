#!/usr/bin/env bash
# Writes tests/data/paper_golden.jsonl, the golden records that
# tests/test_reproduce.cpp re-simulates bit for bit: from the paper campaign's
# runs.jsonl (reports/paper/, written by scripts/main-job.sh), the records of
# runs 0–49 of both cases and of every run that did not land. Run it, and
# commit the result with reports/paper/, only when a change to the model is
# meant to change results.
set -euo pipefail
cd "$(dirname "$0")/.."
src=reports/paper/runs.jsonl
[ -f "$src" ] || { echo "update-golden: $src is missing; run scripts/main-job.sh first" >&2; exit 1; }
python3 - "$src" tests/data/paper_golden.jsonl <<'PY'
import json, sys
src, dst = sys.argv[1], sys.argv[2]
with open(src) as f:
    lines = f.read().splitlines()[1:]  # no header: it holds the commit and model hash
keep = [l for l in lines if (lambda r: r["run"] < 50 or r["status"] != "landed")(json.loads(l))]
with open(dst + ".tmp", "w") as f:
    f.write("\n".join(keep) + "\n")
import os
os.replace(dst + ".tmp", dst)
print(f"update-golden: {len(keep)} records -> {dst}")
PY
