// Observation layout, cache (compute, save, load, bad files) and builder.
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <fstream>
#include <string>
#include <nlohmann/json.hpp>

#include "dataset/observation.h"
#include "dataset_fixtures.h"
#include "support/test_support.h"

namespace skyrelay::dataset {
namespace {

TEST(ObservationLayout, DefaultIs5136AndOffsetsTileTheVector) {
  const auto world = test::small_world();
  const ObservationLayout L = make_observation_layout(ObservationConfig{}, world->scenario(), world->region());
  EXPECT_EQ(L.dim, 5136u);
  EXPECT_EQ(L.channels.size(), 5u);
  EXPECT_EQ(L.features.size(), 16u);
  std::size_t at = 0;
  for (const auto& e : L.channels) {
    EXPECT_EQ(e.index, at) << e.name;
    at += e.size;
  }
  for (const auto& e : L.features) {
    EXPECT_EQ(e.index, at) << e.name;
    at += e.size;
  }
  EXPECT_EQ(at, L.dim);
  const auto j = nlohmann::json::parse(L.to_json());
  EXPECT_EQ(j["dim"], 5136);
  EXPECT_EQ(j["channels"][2]["name"], "access");
  EXPECT_EQ(j["features"][15]["name"], "backhaul_rssi");
}

TEST(ObservationLayout, RejectsUnknownOrRepeatedChannels) {
  ObservationConfig c;
  c.channels = {"terrain", "bogus"};
  EXPECT_THROW(validate_observation_config(c), InputError);
  c.channels = {"users", "users"};
  EXPECT_THROW(validate_observation_config(c), InputError);
  c.channels = {"users"};
  c.window_cells = 0;
  EXPECT_THROW(validate_observation_config(c), InputError);
}

struct CacheFixture : ::testing::Test {
  std::unique_ptr<RelayWorld> world = test::small_world();
  ObservationConfig config = [] {
    ObservationConfig c;
    c.window_cells = 8;
    return c;
  }();
};

TEST_F(CacheFixture, AccessAndBackhaulMatchFreshLinks) {
  const ObservationCache cache = ObservationCache::compute(*world, config);
  const CandidateGrid& grid = cache.grid();
  const GridSpec& g = world->region();
  for (std::size_t i : {std::size_t{0}, grid.size() / 2, grid.size() - 1}) {
    const Point2 site = grid.position(i);
    const Point3 tx = world->above_surface(site.e_m, site.n_m, grid.agl_m(i));
    const auto [c0, r0] = cache.patch_origin(grid.site_of(i));
    for (int pr = 0; pr < cache.patch_cells(); pr += 3)
      for (int pc = 0; pc < cache.patch_cells(); pc += 3) {
        const float v = cache.access_dbm(i, pc, pr);
        if (!g.contains(c0 + pc, r0 + pr)) {
          EXPECT_TRUE(std::isnan(v));
          continue;
        }
        const Point2 p = g.itm_from_cell(c0 + pc, r0 + pr);
        const double want = world->access_rssi_dbm(tx, world->above_surface(p.e_m, p.n_m, world->scenario().users.height_m));
        EXPECT_NEAR(v, want, 0.006) << "candidate " << i;
      }
  }
  // Backhaul at a level equals a fresh link; between levels it is the linear mix.
  const auto& levels = cache.backhaul_levels_agl_m();
  ASSERT_GE(levels.size(), 2u);
  const Point2 p = g.itm_from_cell(3, 4);
  const double lo = world->backhaul_rssi_dbm(world->above_surface(p.e_m, p.n_m, levels[0]));
  const double hi = world->backhaul_rssi_dbm(world->above_surface(p.e_m, p.n_m, levels[1]));
  EXPECT_NEAR(cache.backhaul_dbm(g.index(3, 4), levels[0]), lo, 0.006);
  EXPECT_NEAR(cache.backhaul_dbm(g.index(3, 4), 0.5 * (levels[0] + levels[1])), 0.5 * (lo + hi), 0.01);
  EXPECT_NEAR(cache.backhaul_dbm(g.index(3, 4), levels[0] - 50), lo, 0.006);  // clamped below
}

TEST_F(CacheFixture, SavesLoadsAndRejectsBadFiles) {
  test::TempDir dir;
  const auto path = dir / "w.obscache";
  bool reused = true;
  const ObservationCache a = ObservationCache::load_or_compute(path, *world, config, nullptr, &reused);
  EXPECT_FALSE(reused);
  const ObservationCache b = ObservationCache::load_or_compute(path, *world, config, nullptr, &reused);
  EXPECT_TRUE(reused);
  EXPECT_EQ(a.key(), b.key());
  EXPECT_EQ(std::bit_cast<std::uint32_t>(a.access_dbm(5, 2, 3)), std::bit_cast<std::uint32_t>(b.access_dbm(5, 2, 3)));
  EXPECT_EQ(a.access_dbm(5, 6, 6), b.access_dbm(5, 6, 6));
  EXPECT_EQ(a.backhaul_dbm(7, 95.0), b.backhaul_dbm(7, 95.0));

  // Another observation config: another key.
  ObservationConfig other = config;
  other.window_cells = 10;
  try {
    (void)ObservationCache::load(path, *world, other);
    FAIL() << "foreign cache accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("another scenario"), std::string::npos) << e.what();
  }
  // A key that parts from the needed one after 20 digits: the message shows both keys to
  // the first 4-digit group where they differ (24 digits), not a 12-digit prefix they share.
  {
    std::string bytes = test::read_file_bytes(path);
    const std::size_t at = bytes.find(a.key());
    ASSERT_NE(at, std::string::npos);
    std::string near_key = a.key();
    near_key[20] = near_key[20] == '0' ? '1' : '0';
    bytes.replace(at, near_key.size(), near_key);
    std::ofstream(dir / "near.obscache", std::ios::binary) << bytes;
    try {
      (void)ObservationCache::load(dir / "near.obscache", *world, config);
      FAIL() << "a cache of another key accepted";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("(key " + near_key.substr(0, 24) + ", "), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("needs " + a.key().substr(0, 24) + ")"), std::string::npos) << e.what();
    }
  }
  // Truncated.
  test::write_truncated_copy_bytes(path, dir / "cut.obscache", 1000);
  EXPECT_THROW((void)ObservationCache::load(dir / "cut.obscache", *world, config), InputError);
  // Not a cache.
  std::ofstream(dir / "junk.obscache") << "hello, this is not a cache";
  try {
    (void)ObservationCache::load(dir / "junk.obscache", *world, config);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("bad magic"), std::string::npos);
  }
}

TEST_F(CacheFixture, BuilderCentresTheWindowAndFillsOutsideTheRegion) {
  const ObservationCache cache = ObservationCache::compute(*world, config);
  const ObservationBuilder builder(*world, config, cache);
  const ObservationLayout& L = builder.layout();
  const GridSpec& g = world->region();
  // The UAV over the north-west region cell: the window's top-left quarter is outside.
  UavState uav{g.west_m + 200.0, g.north_m - 200.0, 120.0};
  const UserTrajectories users = generate_user_trajectories(world->scenario(), world->terrain(), 2, 1);
  const LinkSnapshot links = evaluate_links(*world, world->uav_position(uav), users.step(0));
  std::vector<float> obs(L.dim);
  builder.build(uav, users.step(0), links, kHoverAction, obs);
  const int W = 8;
  for (const auto& ch : L.channels) {
    EXPECT_EQ(obs[ch.index + 0], static_cast<float>(ch.fill)) << ch.name;  // cell (-4, -4)
  }
  // The UAV's own cell sits at (W/2, W/2): terrain channel = surface - UAV altitude.
  const auto& terrain = L.channels[0];
  const Point2 c = g.itm_from_cell(0, 0);
  const double raw = world->terrain().surface_elevation_m(c.e_m, c.n_m) - links.uav.z_m;
  EXPECT_NEAR(obs[terrain.index + (W / 2) * W + W / 2], (raw - terrain.offset) / terrain.scale, 1e-5);
  // Users channel counts every user once.
  const auto& users_ch = L.channels[4];
  double total = 0;
  for (std::size_t k = 0; k < users_ch.size; ++k) total += obs[users_ch.index + k];
  int inside = 0;
  for (const Point3& u : users.step(0)) {
    const int col = static_cast<int>(std::floor(g.col_f(u.e_m))), row = static_cast<int>(std::floor(g.row_f(u.n_m)));
    inside += (col >= -W / 2 && col < W / 2 && row >= -W / 2 && row < W / 2);
  }
  EXPECT_EQ(total, inside);
  // Features: hover = (0, 0, 0), backhaul feature encodes the exact link.
  EXPECT_EQ(obs[L.features[3].index], 0.0f);
  EXPECT_NEAR(obs[L.features.back().index], L.features.back().encode(links.backhaul_rssi_dbm), 1e-6);
  for (float v : obs) EXPECT_TRUE(std::isfinite(v));
}

}  // namespace
}  // namespace skyrelay::dataset
