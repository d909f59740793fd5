#include "rl/compute.h"

#include <ATen/Parallel.h>
#include <dlfcn.h>
#include <malloc.h>

#include <algorithm>
#include <cstdlib>
#include <thread>

namespace skyrelay::rl {

void tune_malloc() {
  mallopt(M_MMAP_THRESHOLD, 1 << 30);
  mallopt(M_TRIM_THRESHOLD, 1 << 30);
  mallopt(M_TOP_PAD, 64 << 20);
}

namespace {

/// A symbol of the process's BLAS (nullptr when it has none of that name).
template <class F>
F openblas_symbol(const char* name) {
  return reinterpret_cast<F>(dlsym(RTLD_DEFAULT, name));
}
using GetThreads = int (*)();
using SetThreads = void (*)(int);
using GetString = char* (*)();

/// The best of OpenBLAS's x86-64 kernel families that this CPU and OS can run: "SkylakeX"
/// (AVX-512 F, CD, BW, DQ, VL), "Haswell" (AVX2 and FMA), or "" (neither).
std::string best_kernel_family() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512cd") && __builtin_cpu_supports("avx512bw") &&
      __builtin_cpu_supports("avx512dq") && __builtin_cpu_supports("avx512vl"))
    return "SkylakeX";
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return "Haswell";
  return "";
}

/// Whether OpenBLAS's kernel set `core` already uses the instructions of `family`.
bool covers(const std::string& core, const std::string& family) {
  const bool avx512 = core == "SkylakeX" || core == "Cooperlake" || core == "SapphireRapids";
  if (family == "SkylakeX") return avx512;
  return avx512 || core == "Haswell" || core == "Zen";
}

}  // namespace

std::string openblas_kernel_note() {
  const auto corename = openblas_symbol<GetString>("openblas_get_corename");
  if (!corename) return "";
  const std::string core = corename();
  const std::string best = best_kernel_family();
  if (best.empty() || covers(core, best)) return "";
  const char* pinned = std::getenv("OPENBLAS_CORETYPE");
  return (pinned ? "OPENBLAS_CORETYPE=" + std::string(pinned) + " keeps OpenBLAS on " : "OpenBLAS chose ") + core +
         " kernels; this CPU runs " + best + " kernels, faster (" +
         (pinned ? "unset OPENBLAS_CORETYPE or set it to " : "set OPENBLAS_CORETYPE=") + best + ")";
}

ComputeSetup configure_compute(int threads) {
  ComputeSetup s;
  const int cores = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  s.torch_threads = 1;
  at::set_num_threads(1);
  const int blas = threads == 1 ? 1 : std::min(std::max(threads, 2), cores);
  if (auto set = openblas_symbol<SetThreads>("openblas_set_num_threads")) {
    set(blas);
    s.blas_threads = blas;
    s.openblas = true;
  }
  if (auto get = openblas_symbol<GetString>("openblas_get_config")) s.blas_config = get();
  s.blas_core_note = openblas_kernel_note();
  if (void* sgemm = dlsym(RTLD_DEFAULT, "sgemm_")) {
    Dl_info info{};
    if (dladdr(sgemm, &info) && info.dli_fname) s.blas_library = info.dli_fname;
  }
  if (s.blas_library.empty())
    s.warnings.push_back("no BLAS sgemm_ symbol found in the process; matrix products use libtorch's fallback");
  else if (!s.openblas)
    s.warnings.push_back("BLAS is " + s.blas_library +
                         ", not OpenBLAS: likely the reference BLAS (about 7 GFLOP/s, 30-50x slower); install "
                         "libopenblas0-pthread");
  return s;
}

int cql_lanes() {
  const auto get = openblas_symbol<GetThreads>("openblas_get_num_threads");
  return get && get() >= 2 ? 2 : 1;
}

BlasThreadsScope::BlasThreadsScope(int threads) {
  const auto get = openblas_symbol<GetThreads>("openblas_get_num_threads");
  set_ = get ? openblas_symbol<SetThreads>("openblas_set_num_threads") : nullptr;
  if (!set_) return;
  previous_ = get();
  set_(threads);
}

BlasThreadsScope::~BlasThreadsScope() {
  if (set_) set_(previous_);
}

std::string describe(const ComputeSetup& s) {
  std::string t = "torch threads " + std::to_string(s.torch_threads) + ", BLAS ";
  t += s.blas_library.empty() ? "none found" : s.blas_library;
  if (s.openblas) {
    t += " (" + s.blas_config + ")";
    if (!s.blas_core_note.empty()) t += " (" + s.blas_core_note + ")";
    t += " threads " + std::to_string(s.blas_threads);
  }
  return t;
}

}  // namespace skyrelay::rl
