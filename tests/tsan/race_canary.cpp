// ThreadSanitizer canary: a deliberate data race between two tasks of one
// skyrelay::parallel loop. CI's TSan stage runs it and requires TSan to report the race
// at this file, which shows that the annotations in core/parallel.h and the suppressions
// in .ci/tsan.supp still let a race inside a loop body through. Built only in a
// -DSKYRELAY_SANITIZE=thread configuration; never part of the test suite.
#include <atomic>
#include <chrono>
#include <cstdio>

#include <oneapi/tbb/global_control.h>

#include "core/parallel.h"

namespace {
long racy_total = 0;  // written by both tasks with no synchronisation: the race
}

int main() {
  oneapi::tbb::global_control two(oneapi::tbb::global_control::max_allowed_parallelism, 2);
  // Each task waits (up to 5 s) for the other to start, so the two run on two threads.
  // Relaxed atomics: they order nothing, so TSan sees no happens-before between the tasks.
  std::atomic<int> started{0};
  skyrelay::parallel::for_each_index(0, 2, [&](int i) {
    started.fetch_add(1, std::memory_order_relaxed);
    const auto t0 = std::chrono::steady_clock::now();
    while (started.load(std::memory_order_relaxed) < 2 &&
           std::chrono::steady_clock::now() - t0 < std::chrono::seconds(5)) {
    }
    racy_total += i + 1;
  });
  std::printf("total %ld (tasks started: %d)\n", racy_total, started.load());
  return 0;
}
