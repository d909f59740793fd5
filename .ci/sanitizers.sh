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
# -O1 -g1: ASan's recommended optimisation level, and line tables only (reports keep function,
# file and line). UBSan's checks make -O2 costly to compile: prepare.cpp took 166 s at -O2 and
# 92 s at -O1, cmd_terrain.cpp 135 s and 80 s (one core each, side by side). At -O1 GCC 12
# reports false maybe-uninitialized warnings inside libstdc++'s <regex>; they are silenced here.
cmake -S . -B build-asan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O1 -g1 -DNDEBUG -Wno-maybe-uninitialized" \
  -DSKYRELAY_SANITIZE=address,undefined -DSKYRELAY_BUILD_BENCHMARKS=OFF -DSKYRELAY_BUILD_LEARNING=OFF >/dev/null
cmake --build build-asan --parallel "$jobs"
stage "ASan+UBSan tests"
ctest --test-dir build-asan --output-on-failure -j "$jobs" ${ASAN_EXCLUDE:+-E "$ASAN_EXCLUDE"}

# ThreadSanitizer: the LOS, coverage, CS-FUB and threading tests, once.
# Debian's libtbb and libembree3 are not built with TSan; engine/core/parallel.h gives TSan
# the fork/join edges of every parallel loop and .ci/tsan.supp drops what is left of TBB's
# and GDAL's internals (each entry says why). A canary with a deliberate race between two
# loop tasks must still be reported, so the suppressions cannot silently hide a body's race.
# history_size=7 (the largest) keeps both stacks of a report restorable, so that an entry
# of tsan.supp can match TBB's side of a race on recycled memory.
# Processes run with address-space randomisation off (setarch -R): TSan's fixed memory
# layout fails on kernels with high mmap randomisation.
# Set SKYRELAY_CI_TSAN=0 to skip this stage.
if [[ "${SKYRELAY_CI_TSAN:-1}" == "1" ]]; then
  stage "TSan build"
  export TSAN_OPTIONS="halt_on_error=1:second_deadlock_stack=1:history_size=7:suppressions='$PWD/.ci/tsan.supp'"
  norandom=(setarch "$(uname -m)" -R)
  cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DSKYRELAY_SANITIZE=thread -DSKYRELAY_BUILD_BENCHMARKS=OFF -DSKYRELAY_BUILD_LEARNING=OFF >/dev/null
  cmake --build build-tsan --parallel "$jobs" --target skyrelay_tsan_canary skyrelay_core_tests \
    skyrelay_raycast_tests skyrelay_coverage_tests skyrelay_relay_tests skyrelay_cli_tests
  stage "TSan canary (must report a race, flat and nested)"
  # A process that TSan did not stop in its five rounds is run again, twice at most
  # (tests/tsan/race_canary.cpp says which order of the writes TSan can miss).
  for mode in flat nested; do
    reported=0
    for attempt in 1 2 3; do
      if ! "${norandom[@]}" build-tsan/tests/skyrelay_tsan_canary "$mode" >"build-tsan/canary-$mode.log" 2>&1; then
        reported=1; break
      fi
      cat "build-tsan/canary-$mode.log"; echo "ci: attempt $attempt: TSan did not report the $mode canary's race"
    done
    if [[ $reported == 0 ]]; then echo "ci: TSan missed the $mode canary's race in 3 processes"; exit 1; fi
    if ! grep -q "SUMMARY: ThreadSanitizer: data race .*race_canary.cpp" "build-tsan/canary-$mode.log"; then
      cat "build-tsan/canary-$mode.log"; echo "ci: the $mode canary failed without the expected TSan report"; exit 1
    fi
    echo "canary ($mode): TSan reported the race in race_canary.cpp, as it must"
  done
  stage "TSan tests"
  tsan_suite() {  # <suite> [gtest filter]
    local t1; t1=$(date +%s)
    echo "--- tsan: skyrelay_$1_tests ${2:+(--gtest_filter=$2)}"
    "${norandom[@]}" "build-tsan/tests/$1/skyrelay_$1_tests" --gtest_brief=1 ${2:+--gtest_filter="$2"}
    echo "--- tsan: skyrelay_$1_tests passed in $(( $(date +%s) - t1 )) s"
  }
  tsan_suite core 'Parallel*'
  tsan_suite raycast
  tsan_suite coverage
  tsan_suite relay '-Tightness.DenseSetEqualsABruteForce*:Tightness.RefinementWithoutABudgetLimit*'  # serial reference loops; the parallel lattice and dense set run under TSan in the other Tightness tests
  tsan_suite cli 'Determinism*'  # runs the TSan-built CLI with --threads 1 and 2
fi

stage "fuzzing"
bash tests/fuzz/run.sh "${SKYRELAY_FUZZ_SECONDS:-40}"
echo "ci: sanitizer and fuzz stages took $(( $(date +%s) - t0 )) s"
