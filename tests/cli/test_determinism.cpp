// Determinism: the same inputs and seed give the same output bytes across runs and
// across 1 and 2 worker threads, for coverage rasters and CS-FUB episodes.
#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "process.h"
#include "support/test_support.h"

namespace skyrelay::test {
namespace {

/// Runs `args` (with {out} replaced by a fresh folder) under each thread count, twice,
/// and returns the bytes of `output` from every run.
std::vector<std::string> outputs_of(const std::vector<std::string>& args, const std::string& output) {
  std::vector<std::string> bytes;
  for (const char* threads : {"1", "2", "1", "2"}) {
    TempDir dir;
    std::vector<std::string> a{"--threads", threads};
    for (auto s : args) {
      if (const auto pos = s.find("{out}"); pos != std::string::npos) s.replace(pos, 5, dir.path().string());
      a.push_back(s);
    }
    EXPECT_EQ(run_to_completion(a), 0);
    bytes.push_back(read_file_bytes((dir / output).string()));
  }
  return bytes;
}

void expect_all_equal(const std::vector<std::string>& bytes) {
  ASSERT_FALSE(bytes.empty());
  ASSERT_FALSE(bytes[0].empty());
  for (std::size_t i = 1; i < bytes.size(); ++i)
    EXPECT_TRUE(bytes[i] == bytes[0]) << "run " << i << " (threads " << (i % 2 ? 2 : 1) << ") differs";
}

class Determinism : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir;
    ASSERT_EQ(run_to_completion({"terrain", "synth", "--seed", "5", "--cols", "120", "--rows", "120", "--out",
                                 (*dir_ / "synth.tif").string()}),
              0);
    std::ofstream(*dir_ / "synth.toml") << "name = \"synth\"\n[region]\ncentre_e_m = 524000.0\n"
                                           "centre_n_m = 776000.0\nwidth_m = 16000.0\nheight_m = 16000.0\n"
                                           "[bs]\ne_m = 520000.0\nn_m = 772000.0\n"
                                           "[terrain]\nstack = \"synth.tif\"\n";
  }
  static void TearDownTestSuite() { delete dir_; }
  static TempDir* dir_;
};
TempDir* Determinism::dir_ = nullptr;

TEST_F(Determinism, CoverageRasterBytes) {
  expect_all_equal(outputs_of({"coverage", "--terrain", (*dir_ / "synth.tif").string(), "--tx", "524000,776000",
                               "--tx-agl", "120", "--model", "deygout", "--out", "{out}/cov.tif"},
                              "cov.tif"));
}

TEST_F(Determinism, CsfubCsvBytes) {
  expect_all_equal(outputs_of({"csfub", "run", "--scenario", (*dir_ / "synth.toml").string(), "--seed", "3",
                               "--steps", "200", "--out", "{out}/csfub.csv"},
                              "csfub.csv"));
}

TEST_F(Determinism, CsfubCacheBytes) {
  expect_all_equal(outputs_of({"csfub", "precompute", "--scenario", (*dir_ / "synth.toml").string(), "--out",
                               "{out}/synth.csfub"},
                              "synth.csfub"));
}

}  // namespace
}  // namespace skyrelay::test
