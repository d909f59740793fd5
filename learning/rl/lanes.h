#pragma once
// Two lanes for the parallel parts of a CQL step (docs/learning.md, "Threads of a CQL
// step"): the calling thread and one worker thread owned by the Lanes object. A step hands
// each lane its share of the matrix products, every product a one-thread BLAS call, so the
// numbers are the same whether the lanes run in parallel or one after the other. The
// worker runs each job under the caller's libtorch thread-local state (autograd and
// inference modes, dispatch keys) and, on x86-64, the caller's floating-point mode
// (flush-to-zero, denormals-are-zero, rounding), both taken afresh at every run(); it
// runs libtorch at the process's torch thread count (configure_compute sets 1).
#include <atomic>
#include <exception>
#include <functional>
#include <thread>

namespace at {
class ThreadLocalState;
}

namespace skyrelay::rl {

class Lanes {
 public:
  /// Parallel: starts the worker. Sequential: no thread; run() calls both jobs on the
  /// caller, a first.
  explicit Lanes(bool parallel);
  ~Lanes();
  Lanes(const Lanes&) = delete;
  Lanes& operator=(const Lanes&) = delete;

  /// Runs a() on the calling thread and b() on the worker and returns when both are done;
  /// rethrows a()'s exception, else b()'s. A run() made while another is in progress
  /// (from a job, or from another thread) runs its a() then b() on its own thread.
  void run(const std::function<void()>& a, const std::function<void()>& b);
  [[nodiscard]] bool parallel() const { return worker_.joinable(); }

 private:
  void work();

  // The job handed to the worker, written before posted_ is raised.
  const std::function<void()>* job_ = nullptr;
  const at::ThreadLocalState* state_ = nullptr;  ///< the caller's libtorch state
  unsigned fp_mode_ = 0;                         ///< the caller's MXCSR (x86-64)
  std::exception_ptr error_;

  std::atomic<unsigned> posted_{0};    ///< jobs handed to the worker
  std::atomic<unsigned> finished_{0};  ///< jobs it has finished
  std::atomic<bool> busy_{false};      ///< a run() is in progress
  std::atomic<bool> stop_{false};
  std::thread worker_;
};

/// lanes->run(a, b), or a() then b() on the caller when `lanes` is null.
void run_on(Lanes* lanes, const std::function<void()>& a, const std::function<void()>& b);

}  // namespace skyrelay::rl
