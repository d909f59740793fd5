#pragma once
// Two lanes for the parallel parts of a CQL step (docs/learning.md, "Threads"): the
// calling thread and one worker thread owned by the Lanes object. A step hands each lane
// its share of the matrix products, every product a one-thread BLAS call, so the numbers
// are the same whether the lanes run in parallel or one after the other.
#include <atomic>
#include <exception>
#include <functional>
#include <thread>

namespace skyrelay::rl {

class Lanes {
 public:
  /// Parallel: starts the worker, which runs with 1 torch thread and autograd off.
  /// Sequential: no thread; run() calls both jobs on the caller, a first.
  explicit Lanes(bool parallel);
  ~Lanes();
  Lanes(const Lanes&) = delete;
  Lanes& operator=(const Lanes&) = delete;

  /// Runs a() on the calling thread and b() on the worker and returns when both are done;
  /// rethrows a()'s exception, else b()'s. Not reentrant: one run at a time.
  void run(const std::function<void()>& a, const std::function<void()>& b);
  [[nodiscard]] bool parallel() const { return worker_.joinable(); }

 private:
  void work();

  const std::function<void()>* job_ = nullptr;
  std::exception_ptr error_;
  std::atomic<unsigned> posted_{0};    ///< jobs handed to the worker
  std::atomic<unsigned> finished_{0};  ///< jobs it has finished
  std::atomic<bool> stop_{false};
  std::thread worker_;
};

/// lanes->run(a, b), or a() then b() on the caller when `lanes` is null.
void run_on(Lanes* lanes, const std::function<void()>& a, const std::function<void()>& b);

}  // namespace skyrelay::rl
