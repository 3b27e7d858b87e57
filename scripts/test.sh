#!/usr/bin/env bash
# The whole test suite: set-up, the release build and every CTest test (unit,
# behaviour, cli, campaign, statistics), then the sanitizer builds
# (scripts/sanitize.sh: ASan+UBSan, TSan) and 60 s of fuzzing
# (scripts/fuzz.sh). CI runs exactly this (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."
start=$(date +%s)
bash scripts/build.sh
ctest --test-dir build --output-on-failure -j2
echo "test: release suite done after $(( $(date +%s) - start )) s"
bash scripts/sanitize.sh
echo "test: sanitizer suites done after $(( $(date +%s) - start )) s"
bash scripts/fuzz.sh 60
echo "test: fuzzing done after $(( $(date +%s) - start )) s"
