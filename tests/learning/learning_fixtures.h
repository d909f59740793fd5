#pragma once
// A small real dataset for the learning tests, generated with the skyrelay binary:
// synthetic hills, 1200 transitions in 100-step episodes, the default 32 x 32 window
// (observations of 5 x 32 x 32 + 16 = 5136 values).
//
// Under ctest, every test of the suite shares one copy: the fixture test
// LearningData.fresh empties $SKYRELAY_LEARNING_DATA before the suite runs, and the first
// test process to need the dataset generates it there (under a file lock; the others
// wait, then reuse it). Run directly, without that variable, a binary generates its own
// copy in a temporary folder.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "support/test_support.h"

namespace skyrelay::test {

inline const std::filesystem::path& learning_dir() {
  static const std::filesystem::path dir = [] {
    if (const char* shared = std::getenv("SKYRELAY_LEARNING_DATA"); shared && *shared) {
      std::filesystem::create_directories(shared);
      return std::filesystem::path(shared);
    }
    static const TempDir own;  // removed at exit
    return own.path();
  }();
  return dir;
}

/// The dataset file (generated on first use).
inline std::filesystem::path small_dataset() {
  static const std::filesystem::path path = [] {
    const auto& d = learning_dir();
    const int lock = ::open((d / ".lock").c_str(), O_CREAT | O_RDWR, 0644);
    if (lock < 0 || ::flock(lock, LOCK_EX) != 0) throw std::runtime_error("cannot lock " + (d / ".lock").string());
    struct Unlock {
      int fd;
      ~Unlock() { ::close(fd); }  // closing releases the lock
    } unlock{lock};
    if (std::filesystem::exists(d / "small.h5")) return d / "small.h5";
    const CommandResult t = run_skyrelay("--no-progress -q terrain synth --seed 5 --cols 40 --rows 40 --out " +
                                         (d / "synth.tif").string());
    if (t.exit_code != 0) throw std::runtime_error("terrain synth failed: " + t.output);
    std::ofstream(d / "synth.toml") << "name = \"synth\"\n[region]\ncentre_e_m = 508000.0\ncentre_n_m = 792000.0\n"
                                       "width_m = 12000.0\nheight_m = 12000.0\n[bs]\ne_m = 504000.0\nn_m = 788000.0\n"
                                       "[candidates]\nspacing_m = 800.0\n[terrain]\nstack = \"synth.tif\"\n";
    const CommandResult r = run_skyrelay("--no-progress -q dataset --scenario " + (d / "synth.toml").string() +
                                         " --transitions 1200 --episode-steps 100 --seed 3 --out " + (d / "small.h5").string());
    if (r.exit_code != 0) throw std::runtime_error("dataset failed: " + r.output);
    return d / "small.h5";
  }();
  return path;
}

}  // namespace skyrelay::test
