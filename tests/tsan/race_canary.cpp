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
#include <thread>

#include <oneapi/tbb/global_control.h>

#include "core/parallel.h"

namespace {
long racy_total = 0;  // written by both tasks with no synchronisation: the race

/// Spins until `flag` reaches `value` (relaxed loads: they order nothing), at most 60 s;
/// false if it timed out (a machine so loaded that the second thread never came).
bool wait_for(const std::atomic<int>& flag, int value) {
  const auto t0 = std::chrono::steady_clock::now();
  while (flag.load(std::memory_order_relaxed) < value)
    if (std::chrono::steady_clock::now() - t0 > std::chrono::seconds(60)) return false;
  return true;
}
}  // namespace

int main(int argc, char** argv) {
  const bool nested = argc > 1 && std::strcmp(argv[1], "nested") == 0;
  oneapi::tbb::global_control two(oneapi::tbb::global_control::max_allowed_parallelism, 2);
  const std::thread::id caller = std::this_thread::get_id();
  // Both tasks wait for each other to start, so they run on two threads. Then the writes
  // take turns, ordered by relaxed flags (which order nothing for TSan): the task on the
  // calling thread writes, the other task writes, the calling thread's task writes again.
  // TSan misses a race whose first access is a TBB worker's and whose second is the
  // calling thread's in about one run of five, even on plain tbb::parallel_for without
  // suppressions; with turns, every round holds the order it reports and the other.
  // In nested mode the other task runs a one-task loop of its own (on its own thread)
  // before its write: only that inner loop's edges lie between the writes, and they
  // must not order them.
  // TSan stops the process at the first report (halt_on_error), so a later round runs
  // only while none has been reported: up to five rounds. A round whose tasks did not
  // overlap (a wait timed out, or both ran on one thread) holds no race to find.
  for (int round = 1; round <= 5; ++round) {
    std::atomic<int> started{0}, turn{0};
    std::atomic<bool> overlapped{true};
    std::thread::id ids[2];
    skyrelay::parallel::for_each_index(0, 2, [&](int i) {
      ids[i] = std::this_thread::get_id();
      started.fetch_add(1, std::memory_order_relaxed);
      if (!wait_for(started, 2)) overlapped = false;
      if (ids[i] == caller) {
        racy_total += 1;
        turn.store(1, std::memory_order_relaxed);
        if (!wait_for(turn, 2)) overlapped = false;
        racy_total += 1;
        return;
      }
      if (!wait_for(turn, 1)) overlapped = false;
      long inner = 1;
      if (nested) skyrelay::parallel::for_each_index(0, 1, [&](int k) { inner = k + 1; });
      racy_total += inner;
      turn.store(2, std::memory_order_relaxed);
    });
    const bool two_threads = overlapped && ids[0] != ids[1];
    std::printf("%s, round %d: total %ld, tasks %s\n", nested ? "nested" : "flat", round, racy_total,
                two_threads ? "overlapped on two threads" : "did not overlap (machine too loaded?)");
    std::fflush(stdout);
  }
  return 0;
}
