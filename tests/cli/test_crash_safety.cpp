// Crash safety: a long command killed with SIGKILL at a random point leaves no partial
// file at its output path, and a re-run produces bytes identical to an uninterrupted run.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "process.h"
#include "support/test_support.h"

namespace skyrelay::test {
namespace {
namespace fs = std::filesystem;

struct CrashCase {
  std::string name;
  std::vector<std::string> args;     ///< with "{out}" standing for the output directory
  std::vector<std::string> outputs;  ///< files the command writes, relative to {out}
};

std::vector<std::string> expand(const std::vector<std::string>& args, const fs::path& out) {
  std::vector<std::string> r;
  for (auto a : args) {
    const auto pos = a.find("{out}");
    if (pos != std::string::npos) a.replace(pos, 5, out.string());
    r.push_back(a);
  }
  return r;
}

/// Runs the case once uninterrupted, then kills it `kills` times at seeded random
/// points and re-runs it each time, comparing every output byte for byte.
void check_crash_safety(const CrashCase& c, int kills, unsigned seed) {
  TempDir ref_dir;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run_to_completion(expand(c.args, ref_dir.path())), 0) << c.name << " failed uninterrupted";
  const double full_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<std::string> reference;
  for (const auto& o : c.outputs) {
    ASSERT_TRUE(fs::exists(ref_dir / o)) << o;
    reference.push_back(read_file_bytes((ref_dir / o).string()));
  }

  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> when(0.05, 0.95);
  for (int k = 0; k < kills; ++k) {
    TempDir dir;
    const double kill_after_s = when(rng) * full_s;
    const pid_t pid = spawn_skyrelay(expand(c.args, dir.path()));
    std::this_thread::sleep_for(std::chrono::duration<double>(kill_after_s));
    ::kill(pid, SIGKILL);
    const int rc = wait_exit(pid);
    // Whatever landed at an output path must be complete: identical to the reference.
    for (std::size_t i = 0; i < c.outputs.size(); ++i) {
      const fs::path p = dir / c.outputs[i];
      if (fs::exists(p)) {
        EXPECT_EQ(read_file_bytes(p.string()), reference[i])
            << c.name << ": partial " << c.outputs[i] << " after SIGKILL at " << kill_after_s << " s (rc " << rc << ")";
      }
    }
    ASSERT_EQ(run_to_completion(expand(c.args, dir.path())), 0) << c.name << " re-run failed";
    for (std::size_t i = 0; i < c.outputs.size(); ++i)
      EXPECT_EQ(read_file_bytes((dir / c.outputs[i]).string()), reference[i])
          << c.name << ": re-run after kill at " << kill_after_s << " s differs in " << c.outputs[i];
    // Nothing but the outputs survives the re-run: no temporary or partial files.
    auto names = list_dir(dir.path());
    std::sort(names.begin(), names.end());
    auto expected = c.outputs;
    std::sort(expected.begin(), expected.end());
    EXPECT_EQ(names, expected) << c.name << ": stray files after the re-run";
  }
}

TEST(CrashSafety, TerrainPrepareKilledAndRerunIsByteIdentical) {
  const auto data = ireland_data_dir();
  check_crash_safety({"terrain prepare",
                      {"terrain", "prepare", "--data", data.string(), "--extent", "540000,650000,620000,730000",
                       "--out", "{out}/terrain.tif"},
                      {"terrain.tif", "terrain.png", "terrain.json"}},
                     3, 20261212u);
}

TEST(CrashSafety, CsfubPrecomputeKilledAndResumedIsByteIdentical) {
  check_crash_safety({"csfub precompute",
                      {"csfub", "precompute", "--scenario", "lough-derg", "--out", "{out}/lough-derg.csfub", "--resume"},
                      {"lough-derg.csfub"}},
                     3, 1212u);
}

}  // namespace
}  // namespace skyrelay::test
