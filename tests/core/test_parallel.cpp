// core/parallel.h: each wrapper visits every index or sub-range exactly once, returns
// after all tasks have finished, rethrows a task's exception on the caller, and runs
// inside the given arena.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <numeric>
#include <random>
#include <stdexcept>
#include <vector>

#include "core/parallel.h"

namespace skyrelay {
namespace {

TEST(Parallel, ForEachIndexVisitsEveryIndexOnce) {
  std::vector<int> hits(10'007, 0);
  parallel::for_each_index(std::size_t{0}, hits.size(), [&](std::size_t i) { hits[i] += 1; });
  EXPECT_EQ(std::count(hits.begin(), hits.end(), 1), static_cast<long>(hits.size()));
}

TEST(Parallel, ForEachIndexHonoursABeginOtherThanZero) {
  std::vector<int> hits(100, 0);
  parallel::for_each_index(40, 60, [&](int i) { hits[static_cast<std::size_t>(i)] += 1; });
  for (int i = 0; i < 100; ++i) EXPECT_EQ(hits[static_cast<std::size_t>(i)], i >= 40 && i < 60) << i;
}

TEST(Parallel, ForRangeCoversTheRangeWithDisjointSubranges) {
  std::vector<int> hits(5'000, 0);
  parallel::for_range(oneapi::tbb::blocked_range<int>(0, 5'000, 7), [&](const oneapi::tbb::blocked_range<int>& r) {
    for (int i = r.begin(); i != r.end(); ++i) hits[static_cast<std::size_t>(i)] += 1;
  });
  EXPECT_EQ(std::count(hits.begin(), hits.end(), 1), 5'000);
}

TEST(Parallel, ForRangeWithSimplePartitionerSplitsToTheGrain) {
  std::atomic<int> calls{0};
  parallel::for_range(oneapi::tbb::blocked_range<int>(0, 64, 1),
                      [&](const oneapi::tbb::blocked_range<int>& r) {
                        EXPECT_EQ(r.size(), 1u);
                        calls.fetch_add(1, std::memory_order_relaxed);
                      },
                      oneapi::tbb::simple_partitioner());
  EXPECT_EQ(calls.load(), 64);
}

TEST(Parallel, ATaskExceptionReachesTheCaller) {
  EXPECT_THROW(parallel::for_each_index(0, 1000,
                                        [](int i) {
                                          if (i == 517) throw std::runtime_error("task 517");
                                        }),
               std::runtime_error);
  EXPECT_THROW(parallel::for_range(oneapi::tbb::blocked_range<int>(0, 1000),
                                   [](const oneapi::tbb::blocked_range<int>& r) {
                                     if (r.begin() <= 517 && 517 < r.end()) throw std::invalid_argument("517");
                                   }),
               std::invalid_argument);
}

TEST(Parallel, SortOrdersLikeStdSort) {
  std::mt19937_64 rng(7);
  // Sizes below and above the serial cut-off, and not multiples of the part count.
  for (const std::size_t n : {0, 1, 1000, 50'001, 200'003}) {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> v(n);
    for (std::size_t i = 0; i < v.size(); ++i) v[i] = {rng() % 1000, static_cast<std::uint32_t>(i)};
    auto expected = v;
    std::sort(expected.begin(), expected.end());
    parallel::sort(v.begin(), v.end());
    EXPECT_EQ(v, expected) << n;
  }
}

TEST(Parallel, SortGivesTheSameOrderOnOneAndManyThreads) {
  std::mt19937_64 rng(11);
  std::vector<std::pair<std::uint64_t, std::uint32_t>> v(100'000);
  for (std::size_t i = 0; i < v.size(); ++i) v[i] = {rng() % 97, static_cast<std::uint32_t>(i)};
  auto one = v, four = v;
  oneapi::tbb::task_arena(1).execute([&] { parallel::sort(one.begin(), one.end()); });
  oneapi::tbb::task_arena(4).execute([&] { parallel::sort(four.begin(), four.end()); });
  EXPECT_EQ(one, four);
  EXPECT_TRUE(std::is_sorted(one.begin(), one.end()));
}

TEST(Parallel, InArenaRunsInsideTheArenaAndReturnsAfterIt) {
  oneapi::tbb::task_arena arena(1);
  int concurrency = 0;
  std::vector<int> hits(1000, 0);
  parallel::in_arena(arena, [&] {
    concurrency = oneapi::tbb::this_task_arena::max_concurrency();
    parallel::for_each_index(0, 1000, [&](int i) { hits[static_cast<std::size_t>(i)] = 1; });
  });
  EXPECT_EQ(concurrency, 1);
  EXPECT_EQ(std::accumulate(hits.begin(), hits.end(), 0), 1000);
}

}  // namespace
}  // namespace skyrelay
