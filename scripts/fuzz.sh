#!/usr/bin/env bash
# A bounded libFuzzer run (default 60 s) on configuration loading and
# validation and on the runs-file reader (tests/fuzz/fuzz_config.cpp), built
# with clang, ASan and UBSan in build-fuzz/. The seed corpus is configs/ and
# the files of the bad-input suite (tests/test_bad_input.cpp, when the release
# build has it). A crash, a sanitizer report or a hang fails the run and
# leaves the input in build-fuzz/findings/.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds="${1:-60}"
bash scripts/setup.sh
cmake --preset fuzz >/dev/null
cmake --build build-fuzz -j2 --target fuzz_config
corpus=build-fuzz/corpus
rm -rf build-fuzz/findings  # findings of an earlier run are not this one's
mkdir -p "$corpus" build-fuzz/findings
cp configs/*.json tests/data/*.json "$corpus"/
if [ -x build/tests/test_bad_input ]; then
  PFMC_FUZZ_CORPUS="$PWD/$corpus" build/tests/test_bad_input --gtest_brief=1 >/dev/null
fi
echo "fuzz: $(ls "$corpus" | wc -l) seed inputs, $seconds s"
set +e
build-fuzz/tests/fuzz/fuzz_config -max_total_time="$seconds" -max_len=65536 -timeout=10 -rss_limit_mb=4096 \
  -print_final_stats=1 -artifact_prefix=build-fuzz/findings/ "$corpus" </dev/null >build-fuzz/fuzz.log 2>&1
status=$?
set -e
grep -E "^(stat::number_of_executed_units|stat::peak_rss_mb|Done )|ERROR|SUMMARY" build-fuzz/fuzz.log || true
if [ "$status" -ne 0 ] || [ -n "$(ls -A build-fuzz/findings)" ]; then
  echo "fuzz: failed (exit $status); the log is build-fuzz/fuzz.log, the inputs in build-fuzz/findings/:"
  ls build-fuzz/findings
  exit 1
fi
