#pragma once
// Performance set-up of a training process (DESIGN.md section 10, docs/learning.md):
// malloc thresholds, torch and OpenBLAS thread counts, and a check of which BLAS
// libtorch's sgemm resolves to. Library code: it reports, the caller logs.
#include <cstddef>
#include <string>
#include <vector>

namespace skyrelay::rl {

/// What configure_compute chose and found.
struct ComputeSetup {
  int torch_threads = 0;       ///< at::set_num_threads
  int blas_threads = 0;        ///< openblas_set_num_threads (0: not OpenBLAS, unchanged)
  std::string blas_library;    ///< file that defines sgemm_ (dladdr), "" if none was found
  std::string blas_config;     ///< openblas_get_config(), "" if not OpenBLAS
  bool openblas = false;
  std::string blas_core_note;  ///< openblas_kernel_note(), "" when OpenBLAS runs the CPU's best kernels
  std::vector<std::string> warnings;  ///< one line each (reference BLAS, no BLAS found)
};

/// Raises malloc's mmap and trim thresholds (M_MMAP_THRESHOLD and M_TRIM_THRESHOLD 1 GiB,
/// M_TOP_PAD 64 MiB: large tensors are reused from the heap instead of being mapped and faulted in
/// per step). Call once at start-up, before large allocations.
void tune_malloc();

/// OpenBLAS's kernel set against the CPU: "" when OpenBLAS runs the best x86-64 family
/// this CPU and OS support (SkylakeX's AVX-512 subset F, CD, BW, DQ, VL, else Haswell's
/// AVX2 with FMA), else a one-line note naming the faster family and how to get it. Usually
/// the cause is OPENBLAS_CORETYPE pinning an older set: skyrelay keeps the user's choice.
/// (On a Zen 5 core the AVX-512 sgemm runs 1.5-1.7x Haswell's at the Q-network's shapes.)
std::string openblas_kernel_note();

/// Pins threads: `threads` = 1 gives 1 torch thread and 1 BLAS thread (single-thread mode,
/// bit-reproducible resume); 0 (automatic) or more gives 1 torch thread and
/// min(max(threads, 2), cores) OpenBLAS threads, the fastest set-up measured here for
/// batch-128 MLP steps (2 torch threads were 2.5x slower). Then finds the BLAS and its
/// kernel set.
ComputeSetup configure_compute(int threads);

/// Lanes for CQL steps (rl/lanes.h): 2 when configure_compute set 2 or more OpenBLAS
/// threads, else 1 (and 1 without OpenBLAS). A step on 2 lanes runs the BLAS at 1 thread:
/// two one-thread products side by side beat one product on two BLAS threads at the
/// step's shapes (batch 128 by 64 or 5136 inputs by 256; docs/learning.md, "Threads").
int cql_lanes();

/// Sets OpenBLAS's thread count for the scope's lifetime, then restores the previous one
/// (nothing without OpenBLAS). The count can change the rounding of products (OpenBLAS
/// blocks them differently per thread count), so bit-for-bit comparisons need the same
/// --threads; single-thread mode runs 1 everywhere.
class BlasThreadsScope {
 public:
  explicit BlasThreadsScope(int threads);
  ~BlasThreadsScope();
  BlasThreadsScope(const BlasThreadsScope&) = delete;
  BlasThreadsScope& operator=(const BlasThreadsScope&) = delete;

 private:
  void (*set_)(int) = nullptr;  ///< openblas_set_num_threads, null without OpenBLAS
  int previous_ = 0;
};

/// One line describing the set-up ("torch threads 1, OpenBLAS 0.3.21 (...) threads 2, ...").
std::string describe(const ComputeSetup& s);

}  // namespace skyrelay::rl
