#!/usr/bin/env bash
# The sanitizer builds of the test suite (CMakePresets.json): the unit,
# campaign and command-line tests under AddressSanitizer with
# UndefinedBehaviorSanitizer in build-asan/ (the twenty-kill test aside: it
# only re-runs what the others cover, twenty times slower), then the parallel campaign tests
# under ThreadSanitizer in build-tsan/. The first report fails the run.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh

cmake --preset asan >/dev/null
cmake --build build-asan -j2
ASAN_OPTIONS=detect_leaks=1:halt_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
  ctest --test-dir build-asan -L 'unit|campaign|cli' -E '^Interrupt\.Sigkill' --output-on-failure -j2

# ThreadSanitizer: the tests that run campaigns on several threads, through the
# library and through the binary (the twenty-kill test and the 100 A/A
# comparisons aside: ten and five minutes here, for code the others cover).
# oneTBB comes from Debian uninstrumented; tests/tsan.supp says which of its
# internals are passed over and why.
cmake --preset tsan >/dev/null
cmake --build build-tsan -j2 --target pfmc test_campaign test_interrupt test_compare
TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1 suppressions=$PWD/tests/tsan.supp" \
  ctest --test-dir build-tsan -R '^(ThreadSafety|Seeding|CommonRandomNumbers|EarlyStopping|Interrupt|Compare)\.' -E '^(Interrupt\.Sigkill|Compare\.AAComparisons)' --output-on-failure -j2
