#!/usr/bin/env bash
# The main job: set-up, build, then the paper campaign (configs/campaign_paper.json:
# 2000 dispersed runs in mild and strong gusts) into reports/paper/, with its
# report and figures, plus the paper's single-run figures (Fig. 7-10, 13-14)
# for seed 1 in mild and strong gusts; then the robustness campaign
# (configs/campaign_robustness.json: 1000 runs over the terrain family in a
# correlated gust field with sensed wind) into reports/robustness/. Run again, the campaign resumes:
# finished runs are kept and only the report is rebuilt.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/build.sh
# Records made by another version of the simulation code are not resumed but
# set aside (renamed, nothing deleted) and the campaign runs afresh.
model=$(./build/pfmc --version | sed -n 's/.*model \([0-9a-f]*\)[,)].*/\1/p')
[ -n "$model" ] || { echo "main-job: no model hash in the output of pfmc --version" >&2; exit 1; }
run_campaign() {  # CONFIG DIR [campaign options]
  local config=$1 dir=$2 header=""
  shift 2
  [ -f "$dir/runs.jsonl" ] && header=$(head -n 1 "$dir/runs.jsonl")
  if [ -f "$dir/runs.jsonl" ] && [[ "$header" != *"\"model_hash\":\"$model\""* ]]; then
    stale="$dir/runs.jsonl.stale-$(date +%Y%m%d%H%M%S)"
    echo "$dir/runs.jsonl is from another model version; moved to $stale" >&2
    mv "$dir/runs.jsonl" "$stale"
  fi
  ./build/pfmc campaign "$config" --out "$dir" --resume "$@"
}
run_campaign configs/campaign_paper.json reports/paper
# The robustness study with the realistic defaults (a correlated Dryden field
# with vertical gusts, the sensed wind estimate) over the terrain family.
run_campaign configs/campaign_robustness.json reports/robustness
for level in mild strong; do
  ./build/pfmc simulate configs/paper.json --gusts "$level" --seed 1 --out "reports/paper/run_$level"
  ./build/pfmc report "reports/paper/run_$level"
done
if /usr/bin/python3 -c 'import matplotlib' 2>/dev/null; then
  /usr/bin/python3 analysis/plots.py winds reports/paper/run_mild reports/paper/run_strong --out reports/paper/figures
fi
# report.md last, so that it links every figure made above.
./build/pfmc report reports/paper --no-figures
