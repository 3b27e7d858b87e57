#!/usr/bin/env bash
# The main job: set-up, build, then the paper campaign (configs/campaign_paper.json:
# 2000 dispersed runs in mild and strong gusts) into reports/paper/, with its
# report and figures, plus the paper's single-run figures (Fig. 7-10, 13-14)
# for seed 1 in mild and strong gusts. Run again, the campaign resumes:
# finished runs are kept and only the report is rebuilt.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
# Records made by another version of the simulation code are not resumed but
# set aside (renamed, nothing deleted) and the campaign runs afresh.
model=$(./build/pfmc --version | sed -n 's/.*model \([0-9a-f]*\)).*/\1/p')
header=""
[ -f reports/paper/runs.jsonl ] && header=$(head -n 1 reports/paper/runs.jsonl)
if [ -f reports/paper/runs.jsonl ] && [[ "$header" != *"\"model_hash\":\"$model\""* ]]; then
  stale="reports/paper/runs.jsonl.stale-$(date +%Y%m%d%H%M%S)"
  echo "reports/paper/runs.jsonl is from another model version; moved to $stale" >&2
  mv reports/paper/runs.jsonl "$stale"
fi
./build/pfmc campaign configs/campaign_paper.json --out reports/paper --resume
for level in mild strong; do
  ./build/pfmc simulate configs/paper.json --gusts "$level" --seed 1 --out "reports/paper/run_$level"
  ./build/pfmc report "reports/paper/run_$level"
done
if /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  /usr/bin/python3 analysis/plots.py winds reports/paper/run_mild reports/paper/run_strong --out reports/paper/figures
fi
# report.md last, so that it links every figure made above.
./build/pfmc report reports/paper --no-figures
