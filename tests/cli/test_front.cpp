// The `skyrelay` front end (apps/skyrelay/front.cpp): it answers --version itself,
// dispatches every command family to the program that runs it, and passes arguments,
// global flags and exit codes through unchanged; `terrain info --json` output; and the main
// job, `demo`, end to end.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <filesystem>
#include <string>

#include "process.h"
#include "support/test_support.h"

namespace skyrelay::test {
namespace {

namespace fs = std::filesystem;

TEST(Front, VersionIsAnsweredWithoutTheEngine) {
  // A front end alone in a folder, with no engine program beside it, still knows its
  // version: --version loads nothing of the engine.
  TempDir dir;
  fs::copy_file(SKYRELAY_BINARY_PATH, dir / "skyrelay");
  const std::string front = "'" + (dir / "skyrelay").native() + "'";
  const CommandResult r = run_command(front + " --version");
  EXPECT_EQ(r.exit_code, 0) << r.output;
  EXPECT_EQ(r.output.rfind("skyrelay ", 0), 0u) << r.output;
  EXPECT_EQ(run_skyrelay("--version").output, r.output);
}

TEST(Front, MissingProgramIsOneClearLine) {
  TempDir dir;
  fs::copy_file(SKYRELAY_BINARY_PATH, dir / "skyrelay");
  const std::string front = "'" + (dir / "skyrelay").native() + "'";
  const CommandResult r = run_command(front + " scenario show lough-derg");
  EXPECT_EQ(r.exit_code, 3) << r.output;
  EXPECT_NE(r.output.find("[error] " + (dir / "skyrelay-engine").string() + ": cannot run it"), std::string::npos)
      << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
}

TEST(Front, DispatchesFamiliesAndPassesExitCodes) {
  const CommandResult show = run_skyrelay("scenario show lough-derg");
  EXPECT_EQ(show.exit_code, 0) << show.output;
  EXPECT_NE(show.output.find("name = \"lough-derg\""), std::string::npos) << show.output;
  const CommandResult help = run_skyrelay("--help");
  EXPECT_EQ(help.exit_code, 0);
  for (const char* family : {"terrain", "coverage", "scenario", "csfub", "demo"})
    EXPECT_NE(help.output.find(family), std::string::npos) << family;
  EXPECT_EQ(run_skyrelay("scenario show no-such-scenario").exit_code, 2);
  EXPECT_EQ(run_skyrelay("csfub run --no-such-flag").exit_code, 1);
  EXPECT_EQ(run_skyrelay("no-such-command").exit_code, 1);
}

TEST(Front, GlobalFlagsWorkAfterTheSubcommand) {
  // -q after the subcommand silences info lines exactly as before it.
  TempDir dir;
  const std::string out = (dir / "u.csv").string();
  const CommandResult loud = run_skyrelay("--no-progress scenario users --scenario lough-derg --seed 2 --out " + out);
  ASSERT_EQ(loud.exit_code, 0) << loud.output;
  EXPECT_NE(loud.output.find("[info]"), std::string::npos) << loud.output;
  const CommandResult after = run_skyrelay("scenario users --scenario lough-derg --seed 2 --out " + out + " -q");
  EXPECT_EQ(after.exit_code, 0) << after.output;
  EXPECT_EQ(after.output.find("[info]"), std::string::npos) << after.output;
  const CommandResult threads = run_skyrelay("scenario users --scenario lough-derg --seed 2 --out " + out +
                                             " --threads 1 --no-progress");
  EXPECT_EQ(threads.exit_code, 0) << threads.output;
}

// The main job, on the synthetic terrain (the README's command runs it on Ireland; both
// share every step but the terrain's source): its outputs land, and a second run reuses
// the CS-FUB cache and writes the same episode.
TEST(TerrainInfo, JsonOnStdoutIsOneDocument) {
  TempDir dir;
  ASSERT_EQ(run_skyrelay("terrain synth --cols 12 --rows 10 --out '" + (dir / "s.tif").native() + "'").exit_code, 0);
  const CommandResult r = run_command(std::string("'") + SKYRELAY_BINARY_PATH + "' -q terrain info --json '" +
                                      (dir / "s.tif").native() + "' 2>/dev/null");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  const nlohmann::json j = nlohmann::json::parse(r.output);  // throws on any text around it
  EXPECT_TRUE(j.is_object());
  EXPECT_NE(run_skyrelay("terrain info '" + (dir / "s.tif").native() + "'").output.find("file      "),
            std::string::npos);
}

TEST(Demo, SyntheticRunWritesItsOutputsAndReusesTheCsfubCache) {
  TempDir dir;
  const std::string args = "--no-progress demo --synthetic --episodes 2 --out-dir " + (dir / "d").string();
  const CommandResult first = run_skyrelay(args);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_NE(first.output.find("SYNTHETIC terrain"), std::string::npos) << first.output;
  EXPECT_EQ(first.output.find("CS-FUB cache reused"), std::string::npos) << first.output;
  for (const char* f : {"terrain_synthetic.tif", "coverage_uav120m.tif", "coverage_uav120m.png", "synthetic.csfub",
                        "csfub.csv", "csfub.png", "csfub.geojson", "users.csv"})
    EXPECT_GT(fs::exists(dir / "d" / f) ? fs::file_size(dir / "d" / f) : 0u, 0u) << f;
  const std::string episode = read_file_bytes((dir / "d" / "csfub.csv").string());
  const CommandResult second = run_skyrelay(args);
  ASSERT_EQ(second.exit_code, 0) << second.output;
  EXPECT_NE(second.output.find("CS-FUB cache reused"), std::string::npos) << second.output;
  EXPECT_EQ(read_file_bytes((dir / "d" / "csfub.csv").string()), episode);
}

}  // namespace
}  // namespace skyrelay::test
