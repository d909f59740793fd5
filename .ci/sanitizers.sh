#!/usr/bin/env bash
# Sanitizer and fuzzing stages of CI (see .ci/run). Needs the packages setup.sh installs.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
t0=$(date +%s)
stage() { echo; echo "=== ci: $* ($(( $(date +%s) - t0 )) s into sanitizer stages)"; }
jobs=$(nproc)

# Tests that cannot run under a sanitizer, with the reason. Empty means none are excluded.
ASAN_EXCLUDE=""
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1:strict_string_checks=1"
export UBSAN_OPTIONS="print_stacktrace=1:halt_on_error=1"

stage "ASan+UBSan build"
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSKYRELAY_SANITIZE=address,undefined -DSKYRELAY_BUILD_BENCHMARKS=OFF -DSKYRELAY_BUILD_LEARNING=OFF >/dev/null
cmake --build build-asan --parallel "$jobs"
stage "ASan+UBSan tests"
ctest --test-dir build-asan --output-on-failure ${ASAN_EXCLUDE:+-E "$ASAN_EXCLUDE"}

# ThreadSanitizer is opt-in (SKYRELAY_CI_TSAN=1), and not part of the default CI run:
# Debian's libtbb is not built with TSan, so TSan cannot see the happens-before edges of
# TBB's task hand-off and reports every parallel_for body as racing with the thread that
# set up its data (hundreds of reports per suite, all inside TBB's scheduling or at the
# first access of a body). An instrumented oneTBB, or TSan annotations at each parallel
# region, is needed before these reports can separate real races from that noise.
if [[ "${SKYRELAY_CI_TSAN:-0}" == "1" ]]; then
  stage "TSan build (LOS and threading tests)"
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1"
  cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSKYRELAY_SANITIZE=thread -DSKYRELAY_BUILD_BENCHMARKS=OFF -DSKYRELAY_BUILD_LEARNING=OFF >/dev/null
  cmake --build build-tsan --parallel "$jobs" --target skyrelay_raycast_tests skyrelay_coverage_tests
  stage "TSan tests"
  for t in raycast coverage; do
    echo "--- tsan: skyrelay_${t}_tests"
    "build-tsan/tests/$t/skyrelay_${t}_tests" --gtest_brief=1
  done
fi

stage "fuzzing"
bash tests/fuzz/run.sh "${SKYRELAY_FUZZ_SECONDS:-60}"
echo "ci: sanitizer and fuzz stages took $(( $(date +%s) - t0 )) s"
