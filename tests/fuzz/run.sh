#!/usr/bin/env bash
# Builds the libFuzzer targets with clang (ASan+UBSan) and runs each for a bounded time
# from its committed seed corpus, with a fixed libFuzzer seed so CI runs repeat. A crash fails the run; the crashing input is saved
# under build-fuzz/crashes/ and should be committed to tests/fuzz/regressions/<target>/
# after the fix. Usage: tests/fuzz/run.sh [seconds-per-target]
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
secs="${1:-60}"
CC=clang CXX=clang++ cmake -S . -B build-fuzz -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DSKYRELAY_FUZZ=ON -DSKYRELAY_BUILD_TESTS=OFF -DSKYRELAY_BUILD_BENCHMARKS=OFF -DSKYRELAY_BUILD_LEARNING=OFF >/dev/null
targets=$(ls tests/fuzz/*.cpp | xargs -n1 basename | sed 's/\.cpp$//')
cmake --build build-fuzz --parallel "$(nproc)" --target $targets
mkdir -p build-fuzz/crashes
export ASAN_OPTIONS="detect_leaks=0:abort_on_error=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
for t in $targets; do
  corpus="build-fuzz/corpus/$t"
  mkdir -p "$corpus"
  seeds="tests/fuzz/corpus/$t"
  regress="tests/fuzz/regressions/$t"
  echo "--- fuzz: $t for ${secs}s"
  # Regression inputs first: each must run clean.
  if [[ -d "$regress" ]] && compgen -G "$regress/*" >/dev/null; then
    "build-fuzz/tests/fuzz/$t" "$regress"/*
  fi
  # The cache reader's target writes a valid cache of its world into the working corpus
  # at start-up, so a valid seed exists even after the cache format or key changes.
  if [[ "$t" == fuzz_csfub_cache ]]; then export SKYRELAY_FUZZ_WRITE_SEED="$corpus"; fi
  "build-fuzz/tests/fuzz/$t" -seed=1 -max_total_time="$secs" -rss_limit_mb=2048 -timeout=10 \
    -artifact_prefix="build-fuzz/crashes/$t-" "$corpus" "$seeds"
done
