#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <set>
#include <sstream>

#include "core/error.h"
#include "relay/scenario.h"
#include "relay_fixtures.h"

namespace skyrelay {
namespace {

using ::testing::HasSubstr;

/// The InputError message that `f` throws, or "" when it throws none.
template <class F>
std::string input_error_of(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

std::string error_of(const std::string& toml) {
  return input_error_of([&] { (void)parse_scenario(toml, "x.toml"); });
}

std::string error_on_terrain(const Scenario& s, const TerrainStack& t) {
  return input_error_of([&] { validate_scenario_on_terrain(s, t); });
}

TEST(Scenario, EmptyFileGivesTheDocumentedDefaults) {
  const Scenario s = parse_scenario("", "empty.toml");
  const Scenario d;
  EXPECT_EQ(scenario_to_toml(s), scenario_to_toml(d));
  EXPECT_EQ(s.users.count, 3);
  EXPECT_DOUBLE_EQ(s.bs.mast_m, 20.0);
  EXPECT_DOUBLE_EQ(s.bs.tx_power_dbm, 43.0);
  EXPECT_EQ(s.candidates.altitudes_agl_m, (std::vector<double>{60, 120, 240}));
  EXPECT_EQ(s.uav.steps, 600);
}

TEST(Scenario, FileOverridesDefaults) {
  const Scenario s = parse_scenario(
      "name = \"t\"\n[users]\ncount = 5\nstart_itm = [[1,2],[3,4],[5,6],[7,8],[9,10]]\n[link]\nk_factor = inf\n"
      "[uav]\nstart_itm = [10.5, 20]\n",
      "t.toml");
  EXPECT_EQ(s.users.count, 5);
  ASSERT_EQ(s.users.start_itm.size(), 5u);
  EXPECT_DOUBLE_EQ(s.users.start_itm[4].n_m, 10.0);
  EXPECT_TRUE(std::isinf(s.link.k_factor));
  ASSERT_TRUE(s.uav.start_itm.has_value());
  EXPECT_DOUBLE_EQ(s.uav.start_itm->e_m, 10.5);
}

TEST(Scenario, ToTomlRoundTrips) {
  Scenario a = parse_scenario("[users]\nstart_itm = [[1.25,2],[3,4],[5,6]]\n[uav]\nstart_itm=[1,2]\n", "a.toml");
  const std::string text = scenario_to_toml(a);
  const Scenario b = parse_scenario(text, "b.toml");
  EXPECT_EQ(scenario_to_toml(b), text);
}

TEST(Scenario, ToTomlRoundTripsStringsWithQuotesAndControlCharacters) {
  Scenario a;
  a.terrain.stack = "a \"b\" \\ c\nd\te\x01 dir with spaces/\u00e9t\u00e9.tif";
  const std::string text = scenario_to_toml(a);
  const Scenario b = parse_scenario(text, "b.toml");
  EXPECT_EQ(b.terrain.stack, a.terrain.stack);
  EXPECT_EQ(scenario_to_toml(b), text);
}

// Each field either shapes what a CS-FUB cache holds (and so is in its key) or does not.
// The lists below name every field of the resolved TOML, so a new field fails this test
// until it is put in one of them.
TEST(Scenario, CacheKeyHoldsExactlyTheFieldsThatShapeTheCache) {
  struct Change {
    const char* table;
    const char* key;
    const char* value;
  };
  const std::vector<Change> keyed = {
      {"region", "centre_e_m", "583600.0"}, {"region", "centre_n_m", "689200.0"},
      {"region", "width_m", "20000.0"},     {"region", "height_m", "20000.0"},
      {"bs", "e_m", "572600.0"},            {"bs", "n_m", "678200.0"},
      {"bs", "mast_m", "30.0"},             {"bs", "tx_power_dbm", "40.0"},
      {"bs", "gain_dbi", "3.0"},            {"users", "height_m", "2.0"},
      {"link", "access_model", "\"deygout\""}, {"link", "backhaul_model", "\"rma-av\""},
      {"link", "diffraction_on_los", "false"}, {"link", "k_factor", "inf"},
      {"link", "freq_ghz", "3.5"},          {"link", "access_tx_power_dbm", "20.0"},
      {"link", "uav_gain_dbi", "2.0"},      {"link", "user_gain_dbi", "1.0"},
      {"link", "tau_access_dbm", "-95.0"},  {"link", "tau_backhaul_dbm", "-85.0"},
      {"link", "constant_nlos_db", "10.0"},
      {"candidates", "spacing_m", "800.0"}, {"candidates", "altitudes_agl_m", "[60.0, 120.0]"},
  };
  const std::vector<Change> not_keyed = {
      {"", "name", "\"other\""},           {"users", "count", "2"},
      {"users", "speed_mps", "5.0"},       {"users", "pause_s", "2.0"},
      {"users", "start_radius_m", "0.0"},  {"users", "start_itm", "[[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]]"},
      {"uav", "step_e_m", "50.0"},         {"uav", "step_n_m", "50.0"},
      {"uav", "step_z_m", "10.0"},         {"uav", "min_agl_m", "40.0"},
      {"uav", "max_agl_m", "280.0"},       {"uav", "steps", "100"},
      {"uav", "dt_s", "2.0"},              {"uav", "start_itm", "[580000.0, 690000.0]"},
      {"uav", "start_agl_m", "100.0"},     {"candidates", "dynamic", "false"},
      {"terrain", "stack", "\"other.tif\""}, {"terrain", "margin_m", "8000.0"},
  };
  auto with = [](const Change& c) {
    const std::string line = std::string(c.key) + " = " + c.value + "\n";
    return parse_scenario(*c.table ? "[" + std::string(c.table) + "]\n" + line : line, "c.toml");
  };
  const std::string base = csfub_cache_key_text(Scenario{});
  std::set<std::string> listed;
  for (const Change& c : keyed) {
    EXPECT_NE(csfub_cache_key_text(with(c)), base) << c.table << "." << c.key;
    listed.insert(std::string(c.table) + "." + c.key);
  }
  for (const Change& c : not_keyed) {
    EXPECT_EQ(csfub_cache_key_text(with(c)), base) << c.table << "." << c.key;
    listed.insert(std::string(c.table) + "." + c.key);
  }
  // Every field the resolved TOML prints (optional ones set) is listed above.
  const Scenario full = parse_scenario("[users]\nstart_itm = [[1,2],[3,4],[5,6]]\n[uav]\nstart_itm = [1,2]\n", "f.toml");
  std::istringstream toml(scenario_to_toml(full));
  std::string line, table;
  std::set<std::string> printed;
  while (std::getline(toml, line)) {
    if (line.empty() || line[0] == '#') continue;
    if (line[0] == '[') {
      table = line.substr(1, line.size() - 2);
      continue;
    }
    printed.insert(table + "." + line.substr(0, line.find(' ')));
  }
  EXPECT_EQ(printed, listed);
}

TEST(Scenario, UnknownKeyNamesKeyAndFile) {
  EXPECT_THAT(error_of("[users]\nspeeed_mps = 3\n"), HasSubstr("x.toml: unknown key 'users.speeed_mps'"));
  EXPECT_THAT(error_of("colour = 1\n"), HasSubstr("unknown key 'colour'"));
  EXPECT_THAT(error_of("[radio]\nx = 1\n"), HasSubstr("unknown key 'radio'"));
}

TEST(Scenario, RejectsNonFiniteAndWrongTypes) {
  EXPECT_THAT(error_of("[bs]\ne_m = nan\n"), HasSubstr("'bs.e_m': expected a finite number"));
  EXPECT_THAT(error_of("[uav]\nmax_agl_m = inf\n"), HasSubstr("'uav.max_agl_m'"));
  EXPECT_THAT(error_of("[users]\ncount = \"three\"\n"), HasSubstr("'users.count': expected an integer"));
  EXPECT_THAT(error_of("[candidates]\naltitudes_agl_m = [60, nan]\n"), HasSubstr("finite"));
  EXPECT_THAT(error_of("[region\n"), HasSubstr("x.toml:1"));
}

TEST(Scenario, RejectsInvertedAltitudeLimitsAndBadValues) {
  EXPECT_THAT(error_of("[uav]\nmin_agl_m = 200\nmax_agl_m = 100\n"), HasSubstr("altitude limits inverted"));
  EXPECT_THAT(error_of("[candidates]\naltitudes_agl_m = [20]\n"), HasSubstr("outside the UAV altitude limits"));
  EXPECT_THAT(error_of("[users]\ncount = 0\n"), HasSubstr("users.count"));
  EXPECT_THAT(error_of("[users]\nstart_itm = [[1,2]]\n"), HasSubstr("one [E, N] per user"));
  EXPECT_THAT(error_of("[link]\naccess_model = \"magic\"\n"),
              HasSubstr("key 'link.access_model': expected one of knife-edge, deygout, constant, rma-av, got 'magic'"));
  EXPECT_THAT(error_of("[link]\nbackhaul_model = 3\n"), HasSubstr("key 'link.backhaul_model': expected one of"));
  EXPECT_THAT(error_of("[link]\naccess_model = \"rma-av\"\n"),
              HasSubstr("key 'link.access_model': rma-av (3GPP TR 36.777) models a base station and an aerial UE"));
  EXPECT_THAT(error_of("[link]\nmodel = \"knife-edge\"\n"), HasSubstr("unknown key 'link.model'"));
}

TEST(Scenario, ValuesBeyondTheirRangeNameTheKey) {
  // Finite but absurd values: a 1e19 m mast stopped Embree, a 1e6 m/s user walked for
  // minutes a step, a start disc far wider than the region put every user on one point.
  const struct {
    const char* toml;
    const char* message;
  } cases[] = {
      {"[bs]\nmast_m = 1e19\n", "key 'bs.mast_m': expected 0..10000 m, got 1e+19"},
      {"[users]\nheight_m = 1e20\n", "key 'users.height_m': expected 0..10000 m"},
      {"[uav]\nmax_agl_m = 20000\n", "key 'uav.max_agl_m': expected 0..10000 m"},
      {"[users]\nspeed_mps = 1e6\n", "key 'users.speed_mps': expected 0..100 m/s"},
      {"[uav]\ndt_s = 1e6\n", "key 'uav.dt_s': expected 0..3600 s"},
      {"[users]\nstart_radius_m = 1e9\n", "key 'users.start_radius_m': expected 0..33941.1"},
      {"[link]\nfreq_ghz = 1e-12\n", "key 'link.freq_ghz': expected 0.001..1000 GHz"},
      {"[link]\naccess_tx_power_dbm = 1e6\n", "key 'link.access_tx_power_dbm': expected -50..90 dBm"},
      {"[bs]\ntx_power_dbm = 1e300\n", "key 'bs.tx_power_dbm': expected -50..90 dBm"},
      {"[bs]\ngain_dbi = -100\n", "key 'bs.gain_dbi': expected -30..60 dBi"},
      {"[candidates]\naltitudes_agl_m = [60.0, 120.0, 60.0]\n",
       "key 'candidates.altitudes_agl_m': level 60.0 m is given twice"},
      {"[link]\nuav_gain_dbi = 1e6\n", "key 'link.uav_gain_dbi': expected -30..60 dBi"},
      {"[link]\nuser_gain_dbi = 100\n", "key 'link.user_gain_dbi': expected -30..60 dBi"},
      {"[link]\ntau_access_dbm = 1e9\n", "key 'link.tau_access_dbm': expected -200..50 dBm"},
      {"[link]\ntau_backhaul_dbm = -1e12\n", "key 'link.tau_backhaul_dbm': expected -200..50 dBm"},
      {"[region]\nheight_m = 0\n", "key 'region.height_m': expected > 0"},
      {"[uav]\nstep_z_m = 0\n", "key 'uav.step_z_m': expected > 0"},
      {"[users]\npause_s = 1e300\n", "key 'users.pause_s': expected 0..3.6e+09 s"},
      {"[uav]\nstep_e_m = 1e12\n", "key 'uav.step_e_m': expected 0..24000 m (up to region.width_m)"},
      {"[uav]\nstep_n_m = 1e12\n", "key 'uav.step_n_m': expected 0..24000 m (up to region.height_m)"},
      {"[uav]\nstep_z_m = 1e9\n", "key 'uav.step_z_m': expected 0..10000 m"},
      {"name = \"../esc\"\n", "key 'name': expected a file-name-safe name"},
      {"name = \"sub/x\"\n", "key 'name': expected a file-name-safe name"},
  };
  for (const auto& c : cases) EXPECT_THAT(error_of(c.toml), HasSubstr(std::string("x.toml: ") + c.message)) << c.toml;
  // The limits themselves are accepted.
  EXPECT_EQ(error_of("[bs]\nmast_m = 10000\n[users]\nspeed_mps = 100\nstart_radius_m = 33941\n"), "");
  EXPECT_EQ(error_of("[users]\npause_s = 3.6e9\n[uav]\nstep_e_m = 24000\nstep_n_m = 24000\nstep_z_m = 10000\n"), "");
}

TEST(Scenario, EpisodeLengthIsCapped) {
  EXPECT_THAT(error_of("[uav]\nsteps = 2147483647\n"), HasSubstr("'uav.steps': expected 1..1000000"));
  EXPECT_THAT(error_of("[uav]\nsteps = 1000001\n"), HasSubstr("uav.steps"));
  EXPECT_THAT(error_of("[uav]\nsteps = 0\n"), HasSubstr("uav.steps"));
  EXPECT_EQ(error_of("[uav]\nsteps = 1000000\n"), "");
}

TEST(Scenario, DefaultsComeFromTheLinkStructs) {
  const Scenario s;
  EXPECT_EQ(s.name, kDefaultScenarioName);
  EXPECT_DOUBLE_EQ(s.link.freq_ghz, LinkBudget{}.freq_ghz);
  EXPECT_DOUBLE_EQ(s.link.access_tx_power_dbm, LinkBudget{}.tx_power_dbm);
  EXPECT_DOUBLE_EQ(s.link.constant_nlos_db, LinkModel{}.constant_nlos_db);
}

TEST(Scenario, ShippedScenariosParse) {
  for (const char* name : {"lough-derg", "wicklow"}) {
    const auto path = test::source_dir() / "assets" / "scenarios" / (std::string(name) + ".toml");
    const Scenario s = load_scenario(path);
    EXPECT_EQ(s.name, name);
    EXPECT_EQ(find_scenario_file(path.string()), path);
  }
  const Scenario ld = load_scenario(test::source_dir() / "assets" / "scenarios" / "lough-derg.toml");
  EXPECT_DOUBLE_EQ(ld.region.centre_e_m, 583200.0);
  EXPECT_DOUBLE_EQ(ld.region.width_m, 24000.0);
}

TEST(Scenario, RegionGridAndTerrainChecks) {
  const TerrainStack t = test::flat_terrain(20, 20);
  Scenario s = test::scenario_on(t, 2);
  const GridSpec g = region_grid(s, t);
  EXPECT_EQ(g.cols, 16);
  EXPECT_EQ(g.rows, 16);
  EXPECT_DOUBLE_EQ(g.west_m, t.grid.west_m + 800);
  EXPECT_NO_THROW(validate_scenario_on_terrain(s, t));

  Scenario outside = s;
  outside.region.centre_e_m += 2000;  // 5 cells east: leaves the terrain
  EXPECT_THROW(validate_scenario_on_terrain(outside, t), InputError);
  Scenario misaligned = s;
  misaligned.region.centre_e_m += 100;
  EXPECT_THROW(validate_scenario_on_terrain(misaligned, t), InputError);
  Scenario bs_out = s;
  bs_out.bs.e_m = t.grid.west_m + 10;
  EXPECT_THROW(validate_scenario_on_terrain(bs_out, t), InputError);
  Scenario spacing = s;
  spacing.candidates.spacing_m = 500;
  EXPECT_THROW(validate_scenario_on_terrain(spacing, t), InputError);

  // Huge extents give InputError (compared in double, before any int cast).
  for (double size : {1e12, 1e300, 400.0 * 3e9}) {
    Scenario huge = s;
    huge.region.width_m = size;
    huge.region.height_m = size;
    EXPECT_THAT(error_on_terrain(huge, t), HasSubstr("lies outside the terrain")) << size;
  }
  // A region under one cell across is named as such, not blamed on the candidate spacing.
  for (double size : {1e-300, 100.0}) {
    Scenario tiny = s;
    tiny.region.height_m = size;
    EXPECT_THAT(error_on_terrain(tiny, t), HasSubstr("is smaller than one 400.0 m terrain cell across")) << size;
  }
  Scenario far = s;
  far.region.centre_e_m = 1e15;
  EXPECT_THAT(error_on_terrain(far, t), HasSubstr("lies outside the terrain"));

  // The candidate blocks must tile the region: 16 cells is not a multiple of 3 (1200 m),
  // and 17 cells (6800 m) leave no whole block.
  Scenario partial_block = s;
  partial_block.candidates.spacing_m = 1200;
  EXPECT_THAT(error_on_terrain(partial_block, t), HasSubstr("key 'candidates.spacing_m'"));
  Scenario no_site = s;
  no_site.candidates.spacing_m = 6800;  // 17 cells > 16
  EXPECT_THAT(error_on_terrain(no_site, t), HasSubstr("key 'candidates.spacing_m'"));
  Scenario coarse = s;
  coarse.candidates.spacing_m = 1600;  // 4 cells: 4 x 4 blocks
  EXPECT_NO_THROW(validate_scenario_on_terrain(coarse, t));

  // A scenario built in code (no file) is named in the error.
  Scenario built = s;
  built.name = "built-in";
  built.users.count = 0;
  EXPECT_THAT(input_error_of([&] { validate_scenario(built); }), HasSubstr("scenario 'built-in': key 'users.count'"));

  const TerrainStack water = test::flat_terrain(20, 20, 0.0, LandClass::kWater);
  EXPECT_THROW(validate_scenario_on_terrain(s, water), InputError);

  TerrainStack lake = t;
  lake.landcover[lake.grid.index(5, 5)] = static_cast<std::uint8_t>(LandClass::kWater);
  Scenario on_water = s;
  on_water.users.start_itm.assign(3, lake.grid.itm_from_cell(5, 5));
  EXPECT_THROW(validate_scenario_on_terrain(on_water, lake), InputError);
}

}  // namespace
}  // namespace skyrelay
