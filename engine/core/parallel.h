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
#include <cstdint>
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
// TSan's dynamic annotations: reads of this thread between Begin and End are not checked;
// NewMemory forgets every access recorded in a range, as for freshly allocated memory.
extern "C" void AnnotateIgnoreReadsBegin(const char* file, int line);
extern "C" void AnnotateIgnoreReadsEnd(const char* file, int line);
extern "C" void AnnotateNewMemory(const char* file, int line, const volatile void* mem, unsigned long size);
#endif

namespace skyrelay::parallel {

/// Most worker threads a command may ask for (--threads): each is a TBB worker with its own
/// stack and scratch buffers, and a huge count only exhausts memory.
inline constexpr int kMaxThreads = 1024;

#if defined(SKYRELAY_TSAN)
#define SKYRELAY_TSAN_NOINLINE [[gnu::noinline]]
#else
#define SKYRELAY_TSAN_NOINLINE
#endif

/// Calls `f()`. In a TSan build it is never inlined, so that the frames of the TBB call
/// made in `f` (TBB's wait node and context among them) lie below every local of the
/// caller, where RegionSync::forget_dead_stack() reaches them; inlined, the compiler may
/// place them above the caller's RegionSync.
template <class F>
SKYRELAY_TSAN_NOINLINE void call_in_own_frame(const F& f) {
  f();
}

/// The fork and join edges of one parallel region (see the file comment), at the
/// addresses of its two members, so that regions, nested or concurrent, stay apart.
/// Construct it on the calling thread's stack (a local of the wrapper), wrap the body
/// with `task()`, then call `fork()` just before the TBB call. Each task enters first
/// (`enter()`) and keeps the returned `Leave` alive until it ends; the destructor, on the
/// calling thread once the region has ended (or is unwinding), takes the join edge.
class RegionSync {
 public:
  class Leave {
   public:
    explicit Leave(RegionSync* region) : region_(region) {}
    Leave(const Leave&) = delete;
    Leave& operator=(const Leave&) = delete;
    ~Leave() {
#if defined(SKYRELAY_TSAN)
      asm volatile("" ::: "memory");  // no store of the task's may move below the edge
      __tsan_release(&region_->join_);
#endif
    }

   private:
    [[maybe_unused]] RegionSync* region_;
  };

  RegionSync() = default;
  RegionSync(const RegionSync&) = delete;
  RegionSync& operator=(const RegionSync&) = delete;
  ~RegionSync() {
#if defined(SKYRELAY_TSAN)
    __tsan_acquire(&join_);
    forget_dead_stack();
#endif
  }

  /// `body` as a TBB task of this region: it enters the region, then calls `body` with
  /// the task's arguments (an index, a sub-range, or none).
  template <class Body>
  [[nodiscard]] auto task(const Body& body) {
    return [region = this, &body](const auto&... args) {
      const auto leave = enter(region);
      body(args...);
    };
  }

  /// The fork edge: everything this thread did so far happens before every task.
  void fork() {
#if defined(SKYRELAY_TSAN)
    __tsan_release(&fork_);
#endif
  }

  /// Takes the fork edge on the task's thread; the returned guard gives the join edge.
  /// `captured` is the task closure's copy of the region's address. The closure was
  /// written by the calling thread, and the edge that orders that write is the one being
  /// taken, so this one read is made unchecked; every other read of the task comes after
  /// the edge. Entering also releases the join address: TBB's last task of a region
  /// updates the region's wait node (on the caller's stack) after its join edge, and the
  /// caller's later calls reuse those bytes; the thread's next task carries that update
  /// to the join of its own region, which is what TBB's hand-off truly guarantees.
  [[nodiscard]] static Leave enter(RegionSync* const& captured) {
#if defined(SKYRELAY_TSAN)
    AnnotateIgnoreReadsBegin(__FILE__, __LINE__);
    RegionSync* const region = *static_cast<RegionSync* const volatile*>(&captured);
    AnnotateIgnoreReadsEnd(__FILE__, __LINE__);
    __tsan_acquire(&region->fork_);
    __tsan_release(&region->join_);
    asm volatile("" ::: "memory");  // no load of the task's may move above the edge
    return Leave(region);
#else
    return Leave(captured);
#endif
  }

 private:
#if defined(SKYRELAY_TSAN)
  /// Bytes of stack below a region's RegionSync that TBB's frames of the region can span
  /// (its wait node sits a few hundred bytes down).
  static constexpr unsigned long kDeadStackBytes = 16 * 1024;
  /// TBB's last task of the region updates the region's wait node, on this thread's stack
  /// in TBB's frames below this object, after its join edge, and this thread wakes inside
  /// libtbb, where TSan sees no edge. Once the region has ended nothing touches those
  /// bytes again, yet TSan would pair that update with this thread's next use of them (a
  /// later region's body running at that depth). So the dead stack below this object
  /// (this object lives in the wrapper's frame; the wrapper made its TBB call through
  /// call_in_own_frame, so everything below it is TBB's frames of the ended region, or
  /// free) is made new memory: a region that has ended leaves no history
  /// on the stack. Races on the heap, and between the bodies of a live region, are kept.
  void forget_dead_stack() const {
    const auto top = reinterpret_cast<std::uintptr_t>(this);
    AnnotateNewMemory(__FILE__, __LINE__, reinterpret_cast<const volatile void*>(top - kDeadStackBytes),
                      kDeadStackBytes);
  }
#endif

  char fork_ = 0;
  char join_ = 0;
};

/// tbb::parallel_for over a range (a tbb::blocked_range or any TBB Range), with the given
/// partitioner (auto_partitioner by default).
template <class Range, class Body, class Partitioner = const oneapi::tbb::auto_partitioner>
void for_range(const Range& range, const Body& body, Partitioner&& partitioner = {}) {
  RegionSync sync;
  const auto task = sync.task(body);
  sync.fork();  // after the closure is built: the tasks read it
  call_in_own_frame([&] { oneapi::tbb::parallel_for(range, task, std::forward<Partitioner>(partitioner)); });
}

/// tbb::parallel_for over the indices [first, last): `body(i)` for each.
template <class Index, class Body>
void for_each_index(Index first, Index last, const Body& body) {
  static_assert(std::is_integral_v<Index>);
  RegionSync sync;
  const auto task = sync.task(body);
  sync.fork();  // after the closure is built: the tasks read it
  call_in_own_frame([&] { oneapi::tbb::parallel_for(first, last, task); });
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
  // Part i starts at i * (n / parts) + min(i, n % parts): the first n % parts parts are one longer.
  const auto bound = [&](std::size_t i) {
    return first + static_cast<std::ptrdiff_t>(i * (n / parts) + std::min(i, n % parts));
  };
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
  RegionSync sync;
  const auto task = sync.task(f);
  sync.fork();  // after the closure is built: the task reads it
  call_in_own_frame([&] { arena.execute(task); });
}

}  // namespace skyrelay::parallel
