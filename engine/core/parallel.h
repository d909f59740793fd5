#pragma once
// Parallel loops for skyrelay: thin wrappers over oneTBB that make every parallel region
// visible to ThreadSanitizer.
//
// Debian's libtbb is not built with ThreadSanitizer, so TSan cannot see the
// synchronisation inside TBB's task hand-off: it would report every loop body as racing
// with the thread that prepared the body's input, and the caller as racing with the
// bodies' output. Each wrapper here states the two edges that TBB guarantees:
//   fork: everything the calling thread did before the loop happens before every body;
//   join: every body happens before the loop returns (or rethrows a body's exception).
// Nothing is said about one body versus another, so a real race between two bodies is
// still reported. Outside a TSan build the annotations compile to nothing and the
// wrappers are exactly the TBB calls.
//
// All engine code runs its parallel work through these functions (and never calls
// tbb::parallel_* directly), so the TSan stage of CI checks the engine's own bodies.

#include <algorithm>
#include <cstddef>
#include <iterator>
#include <type_traits>
#include <utility>

#include <oneapi/tbb/blocked_range.h>
#include <oneapi/tbb/parallel_for.h>
#include <oneapi/tbb/partitioner.h>
#include <oneapi/tbb/task_arena.h>

#if defined(__SANITIZE_THREAD__)
#define SKYRELAY_TSAN 1
#elif defined(__has_feature)
#if __has_feature(thread_sanitizer)
#define SKYRELAY_TSAN 1
#endif
#endif

#if defined(SKYRELAY_TSAN)
#include <sanitizer/tsan_interface.h>
#endif

namespace skyrelay::parallel {

namespace detail {
// The synchronisation addresses of the annotations. They are globals, not members of a
// per-region object, because a task cannot reach a per-region object without first
// reading memory the calling thread wrote (the closure), which is the very access the
// fork edge must order. The price: the edges of concurrent or nested regions merge, so a
// race between a task and a *different* region's caller can be hidden. Races between two
// tasks of one region, the common bug, are never hidden (tasks only acquire the fork
// address and only release the join address).
inline char fork_address = 0;
inline char join_address = 0;

}  // namespace detail

/// The fork and join edges of one parallel region (see the file comment). Construct it on
/// the calling thread just before the region starts, after everything the tasks will read
/// (their closure included) is written; call `enter()` first thing in each
/// task and keep the `Leave` it returns alive until the task ends; the destructor, on the
/// calling thread once the region has ended (or is unwinding), takes the join edge.
class RegionSync {
 public:
  class Leave {
   public:
    Leave() = default;
    Leave(const Leave&) = delete;
    Leave& operator=(const Leave&) = delete;
    ~Leave() {
#if defined(SKYRELAY_TSAN)
      asm volatile("" ::: "memory");  // no store of the task's may move below the edge
      __tsan_release(&detail::join_address);
#endif
    }
  };

  RegionSync() {
#if defined(SKYRELAY_TSAN)
    __tsan_release(&detail::fork_address);
#endif
  }
  RegionSync(const RegionSync&) = delete;
  RegionSync& operator=(const RegionSync&) = delete;
  ~RegionSync() {
#if defined(SKYRELAY_TSAN)
    __tsan_acquire(&detail::join_address);
#endif
  }

  /// Takes the fork edge on the task's thread; the returned guard gives the join edge.
  /// Static, so that a task reads nothing of the caller's before the edge is taken.
  /// Entering also releases the join address: TBB's last task of a region updates the
  /// region's wait node (on the caller's stack) after its join edge, and the caller's
  /// later calls reuse those bytes. The thread's next task, in any later region, carries
  /// that update to the join of its region, so the reuse is ordered, as it truly is.
  [[nodiscard]] static Leave enter() {
#if defined(SKYRELAY_TSAN)
    __tsan_acquire(&detail::fork_address);
    __tsan_release(&detail::join_address);
    asm volatile("" ::: "memory");  // no load of the task's may move above the edge
#endif
    return {};
  }
};

/// tbb::parallel_for over a range (a tbb::blocked_range or any TBB Range), with the given
/// partitioner (auto_partitioner by default).
template <class Range, class Body, class Partitioner = const oneapi::tbb::auto_partitioner>
void for_range(const Range& range, const Body& body, Partitioner&& partitioner = {}) {
  const auto task = [&](const Range& sub) {
    const auto leave = RegionSync::enter();
    body(sub);
  };
  RegionSync sync;  // after the closure is built: the tasks read it
  oneapi::tbb::parallel_for(range, task, std::forward<Partitioner>(partitioner));
}

/// tbb::parallel_for over the indices [first, last): `body(i)` for each.
template <class Index, class Body>
void for_each_index(Index first, Index last, const Body& body) {
  static_assert(std::is_integral_v<Index>);
  const auto task = [&](Index i) {
    const auto leave = RegionSync::enter();
    body(i);
  };
  RegionSync sync;  // after the closure is built: the tasks read it
  oneapi::tbb::parallel_for(first, last, task);
}

/// Sorts [first, last) by operator<, in parallel: equal parts sorted by tasks, then
/// merged pairwise, a level of merges per loop. Not stable, so use it only where equal
/// elements are indistinguishable (then the result does not depend on the thread count).
/// Built on for_each_index rather than tbb::parallel_sort, so every task is annotated.
template <class RandomIt>
void sort(RandomIt first, RandomIt last) {
  const auto n = static_cast<std::size_t>(last - first);
  const int threads = oneapi::tbb::this_task_arena::max_concurrency();
  std::size_t parts = 1;
  while (parts < static_cast<std::size_t>(threads) && parts < 64) parts *= 2;
  constexpr std::size_t kSerialBelow = 8192;  // smaller inputs: one std::sort is faster
  if (parts == 1 || n < kSerialBelow) {
    std::sort(first, last);
    return;
  }
  const auto bound = [&](std::size_t i) { return first + static_cast<std::ptrdiff_t>(n * i / parts); };
  for_each_index(std::size_t{0}, parts, [&](std::size_t i) { std::sort(bound(i), bound(i + 1)); });
  for (std::size_t width = 1; width < parts; width *= 2)
    for_each_index(std::size_t{0}, parts / (2 * width), [&](std::size_t j) {
      const std::size_t lo = 2 * j * width;
      std::inplace_merge(bound(lo), bound(lo + width), bound(lo + 2 * width));
    });
}

/// Runs `f` inside `arena` (which may hand it to one of the arena's threads), with the
/// same fork and join edges as a loop.
template <class F>
void in_arena(oneapi::tbb::task_arena& arena, const F& f) {
  const auto task = [&] {
    const auto leave = RegionSync::enter();
    f();
  };
  RegionSync sync;  // after the closure is built: the task reads it
  arena.execute(task);
}

}  // namespace skyrelay::parallel
