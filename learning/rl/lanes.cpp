#include "rl/lanes.h"

#include <ATen/ThreadLocalState.h>

#include <chrono>

#if defined(__x86_64__) || defined(__i386__)
#include <xmmintrin.h>
#define SKYRELAY_HAS_MXCSR 1
#endif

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
#if defined(SKYRELAY_HAS_MXCSR)
    _mm_pause();
#endif
  }
  while (counter.load(std::memory_order_acquire) == seen) counter.wait(seen, std::memory_order_acquire);
}

unsigned current_fp_mode() {
#if defined(SKYRELAY_HAS_MXCSR)
  return _mm_getcsr();
#else
  return 0;
#endif
}

/// The caller's floating-point mode on this thread for a scope.
class FpModeScope {
 public:
  explicit FpModeScope(unsigned mode) : saved_(current_fp_mode()) {
#if defined(SKYRELAY_HAS_MXCSR)
    _mm_setcsr(mode);
#else
    (void)mode;
#endif
  }
  ~FpModeScope() {
#if defined(SKYRELAY_HAS_MXCSR)
    _mm_setcsr(saved_);
#endif
  }
  FpModeScope(const FpModeScope&) = delete;
  FpModeScope& operator=(const FpModeScope&) = delete;

 private:
  unsigned saved_;
};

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
  unsigned seen = 0;
  for (;;) {
    wait_for_change(posted_, seen);
    seen = posted_.load(std::memory_order_acquire);
    if (stop_.load(std::memory_order_acquire)) return;
    try {
      const at::ThreadLocalStateGuard torch_state(*state_);
      const FpModeScope fp(fp_mode_);
      (*job_)();
    } catch (...) {
      error_ = std::current_exception();
    }
    // Sequentially consistent: the waker's check for sleepers must not pass this store.
    finished_.store(seen, std::memory_order_seq_cst);
    finished_.notify_one();
  }
}

void Lanes::run(const std::function<void()>& a, const std::function<void()>& b) {
  if (!parallel() || std::this_thread::get_id() == worker_.get_id() || busy_.exchange(true, std::memory_order_acq_rel)) {
    a();
    b();
    return;
  }
  const at::ThreadLocalState state;
  job_ = &b;
  state_ = &state;
  fp_mode_ = current_fp_mode();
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
  const std::exception_ptr second = error_;
  busy_.store(false, std::memory_order_release);
  if (first) std::rethrow_exception(first);
  if (second) std::rethrow_exception(second);
}

void run_on(Lanes* lanes, const std::function<void()>& a, const std::function<void()>& b) {
  if (lanes) return lanes->run(a, b);
  a();
  b();
}

}  // namespace skyrelay::rl
