#include "rl/lanes.h"

#include <ATen/Parallel.h>
#include <c10/core/GradMode.h>

#include <chrono>

namespace skyrelay::rl {
namespace {

/// Waits until `counter` differs from `seen`: spins for up to kSpin (the gap between two
/// hand-offs of a step is a few microseconds; waking a sleeping thread costs more), then
/// sleeps in the kernel (between steps, and when a process holds Lanes but trains no more).
void wait_for_change(const std::atomic<unsigned>& counter, unsigned seen) {
  constexpr auto kSpin = std::chrono::microseconds(100);
  const auto until = std::chrono::steady_clock::now() + kSpin;
  for (int i = 0;; ++i) {
    if (counter.load(std::memory_order_acquire) != seen) return;
    if ((i & 63) == 63 && std::chrono::steady_clock::now() > until) break;
#if defined(__x86_64__) || defined(__i386__)
    __builtin_ia32_pause();
#endif
  }
  while (counter.load(std::memory_order_acquire) == seen) counter.wait(seen, std::memory_order_acquire);
}

}  // namespace

Lanes::Lanes(bool parallel) {
  if (parallel) worker_ = std::thread([this] { work(); });
}

Lanes::~Lanes() {
  if (!worker_.joinable()) return;
  stop_.store(true, std::memory_order_release);
  posted_.fetch_add(1, std::memory_order_acq_rel);
  posted_.notify_one();
  worker_.join();
}

void Lanes::work() {
  at::set_num_threads(1);
  const c10::AutoGradMode no_grad(false);
  unsigned seen = 0;
  for (;;) {
    wait_for_change(posted_, seen);
    seen = posted_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    try {
      (*job_)();
    } catch (...) {
      error_ = std::current_exception();
    }
    finished_.store(seen, std::memory_order_release);
    finished_.notify_one();
  }
}

void Lanes::run(const std::function<void()>& a, const std::function<void()>& b) {
  if (!parallel()) {
    a();
    b();
    return;
  }
  job_ = &b;
  error_ = nullptr;
  const unsigned ticket = posted_.fetch_add(1, std::memory_order_acq_rel) + 1;
  posted_.notify_one();
  std::exception_ptr first;
  try {
    a();
  } catch (...) {
    first = std::current_exception();
  }
  unsigned done = finished_.load(std::memory_order_acquire);
  while (done != ticket) {
    wait_for_change(finished_, done);
    done = finished_.load(std::memory_order_acquire);
  }
  if (first) std::rethrow_exception(first);
  if (error_) std::rethrow_exception(error_);
}

void run_on(Lanes* lanes, const std::function<void()>& a, const std::function<void()>& b) {
  if (lanes) return lanes->run(a, b);
  a();
  b();
}

}  // namespace skyrelay::rl
