// The relay commands through the CLI: good runs, and bad input that must end in one
// error line, exit code 2 and no output file.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <fstream>

#include "relay_fixtures.h"
#include "terrain/synthetic.h"

namespace skyrelay {
namespace {

using ::testing::HasSubstr;

/// A temp folder with a synthetic terrain stack (28 x 28 cells) and a scenario on it.
struct CliFixture {
  test::TempDir dir;
  TerrainStack terrain;
  CliFixture() {
    SyntheticTerrainOptions o;
    o.cols = 28;
    o.rows = 28;
    o.seed = 5;
    terrain = make_synthetic_terrain(o);
    write_terrain_stack(terrain, dir / "terrain.tif");
    write("s.toml", "");
  }
  /// Writes a scenario: region = terrain less 2 cells, plus `extra` TOML lines.
  std::string write(const std::string& name, const std::string& extra) const {
    const Scenario s = test::scenario_on(terrain, 2);
    std::ofstream f(dir / name);
    f << "name = \"synthetic\"\n"
      << extra << "\n[region]\ncentre_e_m = " << s.region.centre_e_m << "\ncentre_n_m = " << s.region.centre_n_m
      << "\nwidth_m = " << s.region.width_m << "\nheight_m = " << s.region.height_m << "\n[bs]\ne_m = " << s.bs.e_m
      << "\nn_m = " << s.bs.n_m << "\n[uav]\nsteps = 30\n[terrain]\nstack = \"terrain.tif\"\n";
    return (dir / name).string();
  }
  /// Files in the folder other than the inputs.
  [[nodiscard]] std::vector<std::string> outputs() const {
    std::vector<std::string> out;
    for (const auto& n : test::list_dir(dir.path()))
      if (!n.ends_with(".toml") && n != "terrain.tif" && n != "good.csfub") out.push_back(n);
    return out;
  }
};

/// Asserts: exit code 2, exactly one line of output, which contains `needle`.
void expect_bad_input(const test::CommandResult& r, const std::string& needle) {
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_EQ(std::count(r.output.begin(), r.output.end(), '\n'), 1) << r.output;
  EXPECT_THAT(r.output, HasSubstr(needle));
}

TEST(RelayCli, ShowPrintsTheResolvedScenario) {
  const auto r = test::run_skyrelay("scenario show " + (test::source_dir() / "assets/scenarios/lough-derg.toml").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("name = \"lough-derg\""));
  EXPECT_THAT(r.output, HasSubstr("altitudes_agl_m = [60.0, 120.0, 240.0]"));
  EXPECT_THAT(r.output, HasSubstr("tau_access_dbm = -90.0"));
  const Scenario again = parse_scenario(r.output, "show-output");
  EXPECT_EQ(again.name, "lough-derg");
}

TEST(RelayCli, ShowPrintsTheStackAsReadAndNamesTheUnsetStarts) {
  CliFixture f;
  const auto r = test::run_skyrelay("scenario show " + (f.dir / "s.toml").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // terrain.tif, relative to the scenario file, is printed as the path the commands read.
  const Scenario shown = parse_scenario(r.output, "show-output");
  EXPECT_EQ(std::filesystem::path(shown.terrain.stack), std::filesystem::weakly_canonical(f.dir / "terrain.tif")) << r.output;
  EXPECT_THAT(r.output, HasSubstr("# users.start_itm (unset"));
  EXPECT_THAT(r.output, HasSubstr("# uav.start_itm (unset"));
}

TEST(RelayCli, UsersPrecomputeAndRunEndToEnd) {
  CliFixture f;
  const std::string s = (f.dir / "s.toml").string(), d = f.dir.path().string();
  auto r = test::run_skyrelay("-q scenario users --scenario " + s + " --seed 3 --out " + d + "/u.csv --geojson " + d +
                              "/u.geojson");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_skyrelay("-q csfub precompute --scenario " + s + " --out " + d + "/c.csfub");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_skyrelay("-q csfub run --scenario " + s + " --seed 3 --cache " + d + "/c.csfub --out " + d +
                         "/run.csv --png " + d + "/run.png --geojson " + d + "/run.geojson");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  r = test::run_skyrelay("-q csfub run --scenario " + s + " --seed 3 --exact --steps 5 --out " + d + "/exact.csv");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  std::ifstream csv(f.dir / "run.csv");
  std::size_t rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 31u);  // header + T = 30 steps
  // The breakdown over episodes, with its figure; the tightness study, with its CSV.
  r = test::run_skyrelay("-q csfub breakdown --scenario " + s + " --episodes 3 --png " + d + "/breakdown.png");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("total (3 episodes"));
  r = test::run_skyrelay("-q csfub tightness --scenario " + s + " --episodes 1 --every 10 --spacing 400 --out " + d +
                         "/tight.csv");
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_THAT(r.output, HasSubstr("| steps evaluated | 4 |"));  // t = 0, 10, 20, 30
  auto outs = f.outputs();
  std::sort(outs.begin(), outs.end());
  EXPECT_EQ(outs, (std::vector<std::string>{"breakdown.png", "c.csfub", "exact.csv", "run.csv", "run.geojson", "run.png",
                                             "tight.csv", "u.csv", "u.geojson"}));
}

TEST(RelayCli, RegionOutsideTheTerrain) {
  CliFixture f;
  const std::string s = f.write("far.toml", "");
  std::string text = test::read_file_bytes(s);
  const auto pos = text.find("centre_e_m = ");
  text.replace(pos, text.find('\n', pos) - pos, "centre_e_m = 700000");
  std::ofstream(s) << text;
  const auto r = test::run_skyrelay("-q csfub run --scenario " + s + " --out " + (f.dir / "o.csv").string());
  expect_bad_input(r, "outside the terrain");
  EXPECT_TRUE(f.outputs().empty());
}

TEST(RelayCli, UsersOnWater) {
  CliFixture f;
  // Find a water cell of the synthetic lake inside the region.
  const GridSpec g = region_grid(test::scenario_on(f.terrain, 2), f.terrain);
  Point2 wet{};
  bool found = false;
  for (int r = 0; r < g.rows && !found; ++r)
    for (int c = 0; c < g.cols && !found; ++c) {
      const Point2 p = g.itm_from_cell(c, r);
      const auto tc = f.terrain.grid.cell_from_itm(p.e_m, p.n_m);
      if (f.terrain.landclass_at(tc->col, tc->row) == LandClass::kWater) wet = p, found = true;
    }
  ASSERT_TRUE(found);
  char line[256];
  std::snprintf(line, sizeof line, "[users]\nstart_itm = [[%.1f, %.1f], [%.1f, %.1f], [%.1f, %.1f]]", wet.e_m, wet.n_m,
                wet.e_m, wet.n_m, wet.e_m, wet.n_m);
  const std::string s = f.write("wet.toml", line);
  const auto r = test::run_skyrelay("-q scenario users --scenario " + s + " --out " + (f.dir / "u.csv").string());
  expect_bad_input(r, "on water");
  EXPECT_TRUE(f.outputs().empty());

  // A region that is all water.
  test::TempDir dir2;
  write_terrain_stack(test::flat_terrain(20, 20, 0.0, LandClass::kWater), dir2 / "terrain.tif");
  const Scenario ws = test::scenario_on(test::flat_terrain(20, 20), 2);
  std::ofstream(dir2 / "s.toml") << "[region]\ncentre_e_m = " << ws.region.centre_e_m
                                 << "\ncentre_n_m = " << ws.region.centre_n_m << "\nwidth_m = " << ws.region.width_m
                                 << "\nheight_m = " << ws.region.height_m << "\n[bs]\ne_m = " << ws.bs.e_m
                                 << "\nn_m = " << ws.bs.n_m << "\n[terrain]\nstack = \"terrain.tif\"\n";
  const auto r2 = test::run_skyrelay("-q csfub run --scenario " + (dir2 / "s.toml").string() + " --out " +
                                     (dir2 / "o.csv").string());
  expect_bad_input(r2, "no land");
  EXPECT_FALSE(std::filesystem::exists(dir2 / "o.csv"));
}

TEST(RelayCli, InvertedAltitudeLimits) {
  CliFixture f;
  std::ofstream(f.dir / "alt2.toml") << "[uav]\nmin_agl_m = 200.0\nmax_agl_m = 100.0\n";
  const auto r = test::run_skyrelay("-q csfub precompute --scenario " + (f.dir / "alt2.toml").string() + " --out " +
                                    (f.dir / "c.csfub").string());
  expect_bad_input(r, "altitude limits inverted");
  EXPECT_THAT(r.output, HasSubstr("alt2.toml"));
  EXPECT_TRUE(f.outputs().empty());
}

TEST(RelayCli, StepsBeyondTheCapAreBadInput) {
  CliFixture f;
  const std::string s = f.write("ok.toml", "");
  const auto r = test::run_skyrelay("-q scenario users --scenario " + s + " --steps 2147483647 --out " +
                                    (f.dir / "u.csv").string());
  expect_bad_input(r, "--steps: expected 1..1000000");
  const auto r2 = test::run_skyrelay("-q csfub run --scenario " + s + " --steps 1000001 --out " +
                                     (f.dir / "o.csv").string());
  expect_bad_input(r2, "--steps: expected 1..1000000");
  std::ofstream(f.dir / "long.toml") << "[uav]\nsteps = 2147483647\n";
  const auto r3 = test::run_skyrelay("-q scenario users --scenario " + (f.dir / "long.toml").string() + " --out " +
                                     (f.dir / "u.csv").string());
  expect_bad_input(r3, "'uav.steps'");
  EXPECT_TRUE(f.outputs().empty());
}

TEST(RelayCli, UnknownKeyNamesKeyAndFile) {
  CliFixture f;
  const std::string s = f.write("typo.toml", "[users]\nspeed_kmh = 36");
  const auto r = test::run_skyrelay("-q csfub run --scenario " + s + " --out " + (f.dir / "o.csv").string());
  expect_bad_input(r, "typo.toml: unknown key 'users.speed_kmh'");
  EXPECT_TRUE(f.outputs().empty());
  const auto r2 = test::run_skyrelay("scenario show " + s);
  expect_bad_input(r2, "unknown key 'users.speed_kmh'");
}

TEST(RelayCli, TruncatedCacheAndCacheOfAnotherScenario) {
  CliFixture f;
  const std::string s = (f.dir / "s.toml").string();
  auto r = test::run_skyrelay("-q csfub precompute --scenario " + s + " --out " + (f.dir / "good.csfub").string());
  ASSERT_EQ(r.exit_code, 0) << r.output;
  // Truncated copy.
  {
    const std::string bytes = test::read_file_bytes(f.dir / "good.csfub");
    std::ofstream(f.dir / "cut.toml.csfub", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  }
  r = test::run_skyrelay("-q csfub run --scenario " + s + " --cache " + (f.dir / "cut.toml.csfub").string() +
                         " --out " + (f.dir / "o.csv").string());
  expect_bad_input(r, "truncated");
  std::filesystem::remove(f.dir / "cut.toml.csfub");
  // Another scenario: the base station moved by one cell.
  const Scenario base = test::scenario_on(f.terrain, 2);
  const std::string other = f.write("other.toml", "");
  std::string text = test::read_file_bytes(other);
  const std::string from = "e_m = " + std::to_string(static_cast<long long>(base.bs.e_m));
  const auto pos = text.find("[bs]\ne_m = ");
  ASSERT_NE(pos, std::string::npos);
  const auto eol = text.find('\n', pos + 5);
  text.replace(pos + 5, eol - pos - 5, "e_m = " + std::to_string(base.bs.e_m + 400.0));
  std::ofstream(other) << text;
  r = test::run_skyrelay("-q csfub run --scenario " + other + " --cache " + (f.dir / "good.csfub").string() +
                         " --out " + (f.dir / "o.csv").string());
  expect_bad_input(r, "another scenario");
  EXPECT_TRUE(f.outputs().empty());
}

}  // namespace
}  // namespace skyrelay
