// `skyrelay dataset` end to end: the same arrays at --threads 1 and 2, SIGKILL then
// --resume gives the uninterrupted arrays, and every bad input fails cleanly (ERRORS.md).
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>

#include <chrono>
#include <cstdio>
#include <random>
#include <regex>
#include <sstream>
#include <thread>

#include "cli/process.h"
#include "dataset/hdf5_file.h"
#include "dataset_fixtures.h"
#include "support/test_support.h"

namespace skyrelay::test {
namespace {
namespace fs = std::filesystem;

class DatasetCli : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    base_ = new TempDir;
    ASSERT_EQ(run_to_completion({"terrain", "synth", "--seed", "5", "--cols", "40", "--rows", "40", "--out",
                                 (*base_ / "synth.tif").string()}),
              0);
    std::ofstream(*base_ / "synth.toml") << "name = \"synth\"\n[region]\ncentre_e_m = 508000.0\ncentre_n_m = 792000.0\n"
                                            "width_m = 12000.0\nheight_m = 12000.0\n[bs]\ne_m = 504000.0\nn_m = 788000.0\n"
                                            "[candidates]\nspacing_m = 800.0\n[terrain]\nstack = \"synth.tif\"\n";
  }
  static void TearDownTestSuite() { delete base_; }
  /// `dataset` arguments writing into `dir` (600 transitions, 50-step episodes, window 16).
  static std::vector<std::string> args(const fs::path& dir, const char* threads, long long n = 600) {
    return {"--threads", threads, "--no-progress", "dataset", "--scenario", (*base_ / "synth.toml").string(),
            "--transitions", std::to_string(n), "--episode-steps", "50", "--window-cells", "16", "--seed", "11",
            "--batch-episodes", "1", "--obs-cache", (dir / "synth.obscache").string(), "--out",
            (dir / "d.h5").string(), "--resume"};
  }
  static std::string scenario() { return (*base_ / "synth.toml").string(); }
  static TempDir* base_;
};
TempDir* DatasetCli::base_ = nullptr;

TEST_F(DatasetCli, SameArraysAtOneAndTwoThreads) {
  TempDir a, b;
  ASSERT_EQ(run_to_completion(args(a.path(), "1", 200)), 0);
  ASSERT_EQ(run_to_completion(args(b.path(), "2", 200)), 0);
  const auto x = read_all_arrays(a / "d.h5"), y = read_all_arrays(b / "d.h5");
  ASSERT_EQ(x.size(), 13u);
  for (const auto& [name, bytes] : x) EXPECT_TRUE(y.at(name) == bytes) << name << " differs between 1 and 2 threads";
}

TEST_F(DatasetCli, KilledAndResumedGivesTheUninterruptedArrays) {
  TempDir ref;
  const auto t0 = std::chrono::steady_clock::now();
  ASSERT_EQ(run_to_completion(args(ref.path(), "2")), 0);
  const double full_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const auto want = read_all_arrays(ref / "d.h5");
  ASSERT_EQ(want.size(), 13u);
  std::mt19937 rng(20261214u);
  std::uniform_real_distribution<double> when(0.1, 0.9);
  for (int k = 0; k < 3; ++k) {
    TempDir dir;
    const double kill_s = when(rng) * full_s;
    const pid_t pid = spawn_skyrelay(args(dir.path(), "2"));
    std::this_thread::sleep_for(std::chrono::duration<double>(kill_s));
    ::kill(pid, SIGKILL);
    wait_exit(pid);
    if (fs::exists(dir / "d.h5")) {  // finished before the kill: it must be whole
      const auto got = read_all_arrays(dir / "d.h5");
      for (const auto& [name, bytes] : want) EXPECT_TRUE(got.at(name) == bytes) << name;
    }
    ASSERT_EQ(run_to_completion(args(dir.path(), "2")), 0) << "resume after a kill at " << kill_s << " s";
    const auto got = read_all_arrays(dir / "d.h5");
    for (const auto& [name, bytes] : want)
      EXPECT_TRUE(got.at(name) == bytes) << name << " differs after a kill at " << kill_s << " s";
    auto names = list_dir(dir.path());
    std::sort(names.begin(), names.end());
    EXPECT_EQ(names, (std::vector<std::string>{"d.h5", "synth.obscache"})) << "stray files after the resume";
  }
}

// ---- bad input (ERRORS.md, "Datasets") ------------------------------------------------

struct Case {
  std::string name, args;
  int exit_code;
  std::string pattern;
};

/// Runs `args` (with {dir} and {scenario}) and checks the exit code, one [error] line
/// matching `pattern`, and that the folder holds nothing new.
void expect_clean_failure(const Case& c, const fs::path& dir, const std::string& scn) {
  std::string a = c.args;
  for (auto [key, val] : {std::pair<std::string, std::string>{"{dir}", dir.string()}, {"{scenario}", scn}})
    for (auto p = a.find(key); p != std::string::npos; p = a.find(key)) a.replace(p, key.size(), val);
  const auto before = list_dir(dir);
  const CommandResult r = run_skyrelay("--no-progress " + a);
  EXPECT_EQ(r.exit_code, c.exit_code) << c.name << ": " << r.output;
  std::istringstream lines(r.output);
  std::string line, error;
  int n = 0;
  while (std::getline(lines, line))
    if (line.find("[error]") != std::string::npos) {
      ++n;
      error = line;
    }
  EXPECT_EQ(n, 1) << c.name << ": " << r.output;
  EXPECT_TRUE(std::regex_search(error, std::regex(c.pattern, std::regex::icase))) << c.name << ": " << error;
  EXPECT_EQ(list_dir(dir).size(), before.size()) << c.name << ": new files appeared";
  EXPECT_FALSE(fs::exists(dir / "d.h5.partial")) << c.name;
}

TEST_F(DatasetCli, BadInputFailsCleanly) {
  TempDir dir;
  // A valid dataset and cache to corrupt; an existing output.
  ASSERT_EQ(run_to_completion(args(dir.path(), "2", 100)), 0);
  fs::rename(dir / "d.h5", dir / "good.h5");
  write_truncated_copy_bytes(dir / "good.h5", dir / "truncated.h5", fs::file_size(dir / "good.h5") / 2);
  {
    auto f = dataset::h5::File::create(dir / "v99.h5");
    f.set_string_attr("format", "skyrelay-dataset");
    f.set_int_attr("format_version", 99);
    f.close();
  }
  std::ofstream(dir / "exists.h5") << "x";
  std::ofstream(dir / "stopped.h5.partial") << "an interrupted run's episodes";
  fs::create_directory(dir / "cachedir");
  const std::string common = "dataset --scenario {scenario} --episode-steps 50 --window-cells 16 --obs-cache {dir}/synth.obscache ";
  const Case cases[] = {
      {"DatasetTransitionsNotPositive", common + "--transitions 0 --out {dir}/d.h5", 2, "--transitions 0: expected a positive"},
      {"DatasetWeightsNotOne", common + "--policies random=0.5,oracle=0.4 --out {dir}/d.h5", 2, "weights sum to 0\\.9.*expected 1"},
      {"DatasetCentroidAltitudeOutsideUavRange", common + "--centroid-agl 1000 --out {dir}/d.h5", 2, "centroid altitude 1000\\.0 m: expected within the UAV's range 30\\.0\\.\\.300\\.0 m"},
      {"DatasetUnknownPolicy", common + "--policies random=0.5,greedy=0.5 --out {dir}/d.h5", 2, "unknown policy 'greedy'"},
      {"DatasetOutputExists", common + "--transitions 10 --out {dir}/exists.h5", 2, "exists\\.h5: exists; pass --force"},
      {"DatasetObsCacheFolderMissing", "dataset --scenario {scenario} --episode-steps 50 --window-cells 8 --obs-cache {dir}/nodir/x.obscache --transitions 10 --out {dir}/d.h5", 2, "nodir/x\\.obscache: output directory .*nodir. does not exist"},
      {"DatasetPartialExists", common + "--transitions 10 --out {dir}/stopped.h5", 2, "stopped\\.h5\\.partial: an interrupted run's episodes are there; pass --resume to finish it, or --force to start over"},
      {"DatasetObsCacheForeign", "dataset --scenario {scenario} --episode-steps 50 --window-cells 8 --obs-cache {dir}/synth.obscache --transitions 10 --out {dir}/d.h5", 2, "synth\\.obscache: observation cache was built for another"},
      {"DatasetObsCacheIsADirectory", "dataset --scenario {scenario} --episode-steps 50 --window-cells 16 --obs-cache {dir}/cachedir --transitions 10 --out {dir}/d.h5", 2, "cachedir: is a directory, expected an observation cache file"},
      {"DatasetEpisodeStepsNegative", "dataset --scenario {scenario} --episode-steps -5 --window-cells 16 --obs-cache {dir}/synth.obscache --transitions 10 --out {dir}/d.h5", 2, "episode steps -5: expected 1\\.\\.1000000 \\(or -1 for the scenario's uav\\.steps\\)"},
      {"DatasetBackhaulStepTooFine", common + "--backhaul-step 1e-6 --transitions 10 --out {dir}/d.h5", 2, "backhaul level step .* m: gives [0-9]+ cached backhaul levels between uav\\.min_agl_m and uav\\.max_agl_m, more than 1000; expected a step >= 0\\.27"},
      {"DatasetOutputIsADirectory", common + "--transitions 10 --force --out {dir}/cachedir", 2, "cachedir: output path is a directory"},
      {"DatasetInfoMissing", "dataset info {dir}/nope.h5", 2, "nope\\.h5: file not found"},
      {"DatasetInfoForeign", "dataset info {dir}/synth.obscache", 2, "synth\\.obscache: not a skyrelay dataset"},
      {"DatasetInfoTruncated", "dataset info {dir}/truncated.h5", 2, "truncated\\.h5: truncated or corrupt"},
      {"DatasetInfoWrongVersion", "dataset info {dir}/v99.h5", 2, "v99\\.h5: dataset format version 99, this skyrelay reads 1"},
  };
  for (const Case& c : cases) expect_clean_failure(c, dir.path(), scenario());
  const CommandResult ok = run_skyrelay("dataset info " + (dir / "good.h5").string());
  EXPECT_EQ(ok.exit_code, 0) << ok.output;
  EXPECT_NE(ok.output.find("CS-FUB breakdown"), std::string::npos);
  EXPECT_NE(ok.output.find("\"dim\": 1296"), std::string::npos);
}

TEST_F(DatasetCli, ADefaultObservationCacheThatCannotBeUsedIsRebuilt) {
  // No --obs-cache: the cache beside the dataset is skyrelay's to manage, so one it cannot
  // use (of an earlier build, or damaged) is built again with a warning; a named one is
  // refused (DatasetObsCacheForeign).
  TempDir dir;
  std::ofstream(dir / "synth.obscache") << "an observation cache of some earlier build";
  const std::string cmd = "--no-progress dataset --scenario " + scenario() +
                          " --transitions 20 --episode-steps 10 --window-cells 8 --out " + (dir / "d.h5").string();
  const CommandResult r = run_skyrelay(cmd);
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("[warning] dataset: rebuilt the observation cache " + (dir / "synth.obscache").string() +
                          ": "),
            std::string::npos)
      << r.output;
  const CommandResult again = run_skyrelay(cmd + " --force");
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(again.output.find("rebuilt the observation cache"), std::string::npos) << again.output;
  EXPECT_NE(again.output.find("observation cache loaded from"), std::string::npos) << again.output;
}

TEST_F(DatasetCli, DiskFullFailsCleanly) {
  TempDir dir;
  ASSERT_EQ(run_to_completion(args(dir.path(), "2", 50)), 0);  // the cache, built without a limit
  fs::remove(dir / "d.h5");
  auto a = args(dir.path(), "2", 600);
  std::string cmd = "sh -c 'trap \"\" XFSZ; ulimit -f 200; exec \"" + std::string(SKYRELAY_BINARY_PATH) + "\"";
  for (const auto& s : a) cmd += " " + s;
  cmd += "' 2>&1";
  FILE* pipe = ::popen(cmd.c_str(), "r");
  ASSERT_NE(pipe, nullptr);
  std::string out;
  char buf[4096];
  for (std::size_t n; (n = std::fread(buf, 1, sizeof buf, pipe)) > 0;) out.append(buf, n);
  const int status = ::pclose(pipe);
  ASSERT_TRUE(WIFEXITED(status)) << out;
  EXPECT_EQ(WEXITSTATUS(status), 3) << out;
  EXPECT_TRUE(std::regex_search(out, std::regex("d\\.h5\\.partial: write failed.*File too large"))) << out;
  EXPECT_EQ(list_dir(dir.path()), std::vector<std::string>{"synth.obscache"}) << out;
}

}  // namespace
}  // namespace skyrelay::test
