// ThreadSanitizer canary: a deliberate data race between the two tasks of one
// skyrelay::parallel loop. CI's TSan stage runs it in both modes and requires TSan to
// report the race at this file each time, which shows that the annotations in
// core/parallel.h and the suppressions in .ci/tsan.supp still let a race inside a loop
// body through:
//   flat:   the two tasks just write;
//   nested: one task runs a parallel loop of its own between the writes (regions must
//           stay apart: the inner loop's edges must not order the outer tasks).
// Built only in a -DSKYRELAY_SANITIZE=thread configuration; never part of the test suite.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>

#include <oneapi/tbb/global_control.h>

#include "core/parallel.h"

namespace {
long racy_total = 0;  // written by both tasks with no synchronisation: the race

/// Spins until `flag` reaches `value` (relaxed loads: they order nothing), at most 5 s.
void wait_for(const std::atomic<int>& flag, int value) {
  const auto t0 = std::chrono::steady_clock::now();
  while (flag.load(std::memory_order_relaxed) < value &&
         std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
  }
}
}  // namespace

int main(int argc, char** argv) {
  const bool nested = argc > 1 && std::strcmp(argv[1], "nested") == 0;
  oneapi::tbb::global_control two(oneapi::tbb::global_control::max_allowed_parallelism, 2);
  // Both tasks wait for each other to start, so they run on two threads. In nested mode
  // task 1 writes first; task 0 waits for that (relaxed: no order), runs a one-task loop
  // of its own (on its own thread), then writes. Only that inner loop's edges lie between
  // the two writes, and they must not order them.
  std::atomic<int> started{0}, done{0};
  skyrelay::parallel::for_each_index(0, 2, [&](int i) {
    started.fetch_add(1, std::memory_order_relaxed);
    wait_for(started, 2);
    if (nested && i == 0) {
      wait_for(done, 1);
      long inner = 0;
      skyrelay::parallel::for_each_index(0, 1, [&](int k) { inner = k + 1; });
      racy_total += inner;
      return;
    }
    racy_total += i + 1;
    done.store(1, std::memory_order_relaxed);
  });
  std::printf("%s: total %ld (tasks started: %d)\n", nested ? "nested" : "flat", racy_total, started.load());
  return 0;
}
