#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <fstream>
#include <sstream>

#include "core/error.h"
#include "relay/mobility.h"
#include "relay_fixtures.h"
#include "terrain/crs.h"
#include "terrain/synthetic.h"

namespace skyrelay {
namespace {

/// Synthetic terrain with a lake, region 28 x 28 cells.
struct LakeWorld {
  TerrainStack terrain;
  Scenario scenario;
  LakeWorld() {
    SyntheticTerrainOptions o;
    o.cols = 32;
    o.rows = 32;
    o.seed = 7;
    terrain = make_synthetic_terrain(o);
    scenario = test::scenario_on(terrain, 2);
    scenario.uav.steps = 900;
    scenario.users.speed_mps = 25.0;  // walk far, to cross the region several times
  }
};

TEST(Mobility, CellsOnSegmentExact) {
  GridSpec g;
  g.west_m = 0;
  g.north_m = 400;
  g.cell_m = 100;
  g.cols = 4;
  g.rows = 4;
  // Horizontal, inside row 0.
  auto a = cells_on_segment(g, {10, 350}, {390, 350});
  ASSERT_EQ(a.size(), 4u);
  EXPECT_EQ(a[3], (CellIndex{3, 0}));
  // Through the corner (100, 300): both side cells are reported.
  auto b = cells_on_segment(g, {50, 350}, {150, 250});
  EXPECT_EQ(b.size(), 4u);
  // A shallow diagonal: (0,0) (1,0) (1,1)?  From (50,390) to (250,320): rows 0 only until n < 300.
  auto c = cells_on_segment(g, {50, 390}, {250, 320});
  EXPECT_EQ(c.size(), 3u);
  // Single cell.
  EXPECT_EQ(cells_on_segment(g, {10, 10}, {20, 20}).size(), 1u);
}

TEST(Mobility, DeterministicPerSeed) {
  LakeWorld w;
  const auto a = generate_user_trajectories(w.scenario, w.terrain, 3);
  const auto b = generate_user_trajectories(w.scenario, w.terrain, 3);
  const auto c = generate_user_trajectories(w.scenario, w.terrain, 4);
  ASSERT_EQ(a.positions.size(), static_cast<std::size_t>(901 * 3));
  for (std::size_t i = 0; i < a.positions.size(); ++i) {
    ASSERT_EQ(a.positions[i].e_m, b.positions[i].e_m);
    ASSERT_EQ(a.positions[i].n_m, b.positions[i].n_m);
  }
  EXPECT_NE(a.at(0, 0).e_m, c.at(0, 0).e_m);
}

TEST(Mobility, NeverOnWaterAlwaysInRegionAtSpeed) {
  LakeWorld w;
  const GridSpec g = region_grid(w.scenario, w.terrain);
  const auto land = region_land_mask(w.terrain, g);
  std::size_t water_cells = 0;
  for (auto v : land) water_cells += v == 0;
  ASSERT_GT(water_cells, 10u) << "the synthetic lake should lie in the region";
  for (std::uint64_t seed = 1; seed <= 5; ++seed) {
    const auto t = generate_user_trajectories(w.scenario, w.terrain, seed);
    double moved = 0;
    for (int k = 0; k <= t.steps; ++k)
      for (int u = 0; u < t.users; ++u) {
        const Point3& p = t.at(k, u);
        const auto c = g.cell_from_itm(p.e_m, p.n_m);
        ASSERT_TRUE(c.has_value()) << "user left the region at t=" << k;
        ASSERT_EQ(land[g.index(c->col, c->row)], 1) << "user " << u << " on water at t=" << k;
        EXPECT_NEAR(p.z_m, w.terrain.surface_elevation_m(p.e_m, p.n_m) + 1.5, 1e-9);
        if (k > 0) {
          const double d = horizontal_distance_m(p, t.at(k - 1, u));
          ASSERT_LE(d, w.scenario.users.speed_mps * t.dt_s + 1e-6);
          moved += d;
        }
      }
    // Without pauses, users walk at full speed except when turning corners.
    EXPECT_GT(moved, 0.9 * w.scenario.users.speed_mps * t.steps * t.users);
  }
}

TEST(Mobility, TeamStartWithinTheStartRadius) {
  LakeWorld w;
  w.scenario.users.start_radius_m = 1000.0;
  const GridSpec g = region_grid(w.scenario, w.terrain);
  const auto land = region_land_mask(w.terrain, g);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const auto t = generate_user_trajectories(w.scenario, w.terrain, seed, 1);
    for (int u = 0; u < t.users; ++u) {
      const auto c = g.cell_from_itm(t.at(0, u).e_m, t.at(0, u).n_m);
      ASSERT_TRUE(c && land[g.index(c->col, c->row)]);
      for (int v = u + 1; v < t.users; ++v) EXPECT_LE(horizontal_distance_m(t.at(0, u), t.at(0, v)), 2000.0);
    }
  }
  // Uniform starts spread much further apart on average.
  w.scenario.users.start_radius_m = 0.0;
  double mean = 0;
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const auto t = generate_user_trajectories(w.scenario, w.terrain, seed, 1);
    mean += horizontal_distance_m(t.at(0, 0), t.at(0, 1)) / 20;
  }
  EXPECT_GT(mean, 2000.0);
}

TEST(Mobility, FixedStartsHonouredAndWaterStartRejected) {
  LakeWorld w;
  const GridSpec g = region_grid(w.scenario, w.terrain);
  const auto land = region_land_mask(w.terrain, g);
  std::vector<Point2> land_pts, water_pts;
  for (int r = 0; r < g.rows; ++r)
    for (int c = 0; c < g.cols; ++c) (land[g.index(c, r)] ? land_pts : water_pts).push_back(g.itm_from_cell(c, r));
  ASSERT_FALSE(water_pts.empty());
  Scenario s = w.scenario;
  s.users.start_itm = {land_pts[0], land_pts[5], land_pts[9]};
  const auto t = generate_user_trajectories(s, w.terrain, 1, 10);
  EXPECT_DOUBLE_EQ(t.at(0, 1).e_m, land_pts[5].e_m);
  EXPECT_DOUBLE_EQ(t.at(0, 1).n_m, land_pts[5].n_m);
  s.users.start_itm[2] = water_pts[0];
  EXPECT_THROW((void)generate_user_trajectories(s, w.terrain, 1, 10), InputError);
}

TEST(Mobility, WritesCsvAndGeoJson) {
  LakeWorld w;
  const auto t = generate_user_trajectories(w.scenario, w.terrain, 2, 20);
  test::TempDir dir;
  write_users_csv(t, w.terrain, dir / "u.csv");
  write_users_geojson(t, w.terrain, dir / "u.geojson");
  std::ifstream csv(dir / "u.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header, "t,time_s,user,e_m,n_m,z_m,lon_deg,lat_deg");
  std::size_t rows = 0;
  for (std::string line; std::getline(csv, line);) ++rows;
  EXPECT_EQ(rows, 21u * 3u);
  std::ifstream gj(dir / "u.geojson");
  const auto doc = nlohmann::json::parse(gj);
  ASSERT_EQ(doc["features"].size(), 3u);
  const auto& c0 = doc["features"][0]["geometry"]["coordinates"][0];
  // The first vertex maps back onto the first ITM position (lon/lat rounded to 1e-7 deg).
  const Point2 back = itm_from_wgs84(c0[0].get<double>(), c0[1].get<double>());
  EXPECT_NEAR(back.e_m, t.at(0, 0).e_m, 0.05);
  EXPECT_NEAR(back.n_m, t.at(0, 0).n_m, 0.05);
  EXPECT_EQ(test::list_dir(dir.path()).size(), 2u);  // no temporary files left
}

}  // namespace
}  // namespace skyrelay
