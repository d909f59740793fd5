#include <gtest/gtest.h>

#include <set>

#include "core/error.h"
#include "relay/candidates.h"
#include "relay/simulator.h"
#include "relay_fixtures.h"

namespace skyrelay {
namespace {

TEST(Actions, IndexMappingIsABijection) {
  std::set<std::array<int, 3>> seen;
  for (int a = 0; a < kActionCount; ++a) {
    const auto v = action_vector(a);
    EXPECT_EQ(action_index(v[0], v[1], v[2]), a);
    seen.insert(v);
  }
  EXPECT_EQ(seen.size(), 27u);
  EXPECT_EQ(action_vector(kHoverAction), (std::array<int, 3>{0, 0, 0}));
  EXPECT_EQ(action_vector(0), (std::array<int, 3>{-1, -1, -1}));
  EXPECT_EQ(action_vector(26), (std::array<int, 3>{1, 1, 1}));
  EXPECT_EQ(action_index(1, 0, -1), 9 * 2 + 3 * 1 + 0);
  EXPECT_THROW((void)action_vector(27), InputError);
  EXPECT_THROW((void)action_vector(-1), InputError);
  EXPECT_THROW((void)action_index(2, 0, 0), InputError);
}

struct FlatWorld {
  std::unique_ptr<RelayWorld> world;
  FlatWorld(int cells = 20) {
    TerrainStack t = test::flat_terrain(cells, cells, 50.0);
    Scenario s = test::scenario_on(t, 1);
    world = std::make_unique<RelayWorld>(s, std::move(t));
  }
};

TEST(Kinematics, MovesByStepSizesAndClamps) {
  FlatWorld f;
  const RelayWorld& w = *f.world;
  const UavState s0 = w.uav_start();
  EXPECT_DOUBLE_EQ(s0.e_m, w.region().centre().e_m);
  EXPECT_DOUBLE_EQ(s0.agl_m, 120.0);
  const UavState s1 = w.apply_action(s0, action_index(1, -1, 1));
  EXPECT_DOUBLE_EQ(s1.e_m, s0.e_m + 25.0);
  EXPECT_DOUBLE_EQ(s1.n_m, s0.n_m - 25.0);
  EXPECT_DOUBLE_EQ(s1.agl_m, 125.0);
  // Clamp at the east edge and the altitude limits.
  UavState edge{w.region().east_m() - 5.0, s0.n_m, 298.0};
  const UavState s2 = w.apply_action(edge, action_index(1, 0, 1));
  EXPECT_LT(s2.e_m, w.region().east_m());
  EXPECT_GT(s2.e_m, w.region().east_m() - 0.01);
  EXPECT_DOUBLE_EQ(s2.agl_m, 300.0);
  UavState low{s0.e_m, s0.n_m, 31.0};
  EXPECT_DOUBLE_EQ(w.apply_action(low, action_index(0, 0, -1)).agl_m, 30.0);
  EXPECT_DOUBLE_EQ(w.uav_position(s1).z_m, 50.0 + 125.0);
}

TEST(Simulator, StepEvaluatesLinksThroughTheEvaluator) {
  FlatWorld f(30);
  const RelayWorld& w = *f.world;
  UserTrajectories traj;
  traj.users = 3;
  traj.steps = 2;
  const Point2 c = w.region().centre();
  for (int t = 0; t <= 2; ++t)
    for (int u = 0; u < 3; ++u) traj.positions.push_back(w.above_surface(c.e_m + 300.0 * u, c.n_m, 1.5));
  // User 2 far away: 5.9 km south-west, beyond the ~5.3 km free-space access range.
  traj.positions[2] = traj.positions[5] = traj.positions[8] = w.above_surface(c.e_m - 4200, c.n_m - 4200, 1.5);
  Simulator sim(w, traj);
  const LinkSnapshot a = sim.step(kHoverAction);
  EXPECT_EQ(sim.t(), 1);
  const Point3 uav = w.uav_position(sim.uav());
  for (int u = 0; u < 3; ++u) {
    const LinkResult r = w.access_links().evaluate(uav, traj.at(1, u), w.access_budget());
    EXPECT_DOUBLE_EQ(a.access_rssi_dbm[u], r.rssi_dbm);
  }
  EXPECT_DOUBLE_EQ(a.backhaul_rssi_dbm, w.backhaul_links().evaluate(w.bs(), uav, w.backhaul_budget()).rssi_dbm);
  EXPECT_TRUE(a.backhaul_ok);
  EXPECT_EQ(a.served, 2);
  EXPECT_EQ(a.served_mask, 0b011u);
  (void)sim.step(kHoverAction);
  EXPECT_TRUE(sim.done());
  EXPECT_THROW((void)sim.step(kHoverAction), RunError);
}

TEST(Candidates, GridSizeIndexAndSnap) {
  TerrainStack t = test::flat_terrain(62, 62);
  const Scenario s = test::scenario_on(t, 1);
  const GridSpec region = region_grid(s, t);
  const CandidateGrid g = CandidateGrid::from_scenario(s, region);
  EXPECT_EQ(g.size(), 10'800u);  // 60 x 60 sites x 3 levels, as in the default scenario
  EXPECT_EQ(g.level_of(3600), 1u);
  EXPECT_DOUBLE_EQ(g.agl_m(10'799), 240.0);
  const Point2 p = g.position(61);  // row 1, col 1
  EXPECT_DOUBLE_EQ(p.e_m, region.west_m + 600.0);
  EXPECT_DOUBLE_EQ(p.n_m, region.north_m - 600.0);
  EXPECT_EQ(g.nearest_site({p.e_m + 190, p.n_m - 190}), 61u);
  EXPECT_EQ(g.nearest_site({region.west_m - 1e4, region.north_m + 1e4}), 0u);

  Scenario coarse = s;
  coarse.candidates.spacing_m = 800;
  EXPECT_EQ(CandidateGrid::from_scenario(coarse, region).size(), 30u * 30u * 3u);
}

TEST(Candidates, MinimumEnclosingCircleKnownAnswers) {
  const std::vector<Point2> one{{5, 7}};
  EXPECT_DOUBLE_EQ(min_enclosing_circle_centre(one).e_m, 5);
  EXPECT_DOUBLE_EQ(min_enclosing_circle_radius(one), 0);
  // Right triangle: the circle has the hypotenuse as diameter.
  const std::vector<Point2> right{{0, 0}, {6, 0}, {0, 8}};
  EXPECT_NEAR(min_enclosing_circle_centre(right).e_m, 3, 1e-9);
  EXPECT_NEAR(min_enclosing_circle_centre(right).n_m, 4, 1e-9);
  EXPECT_NEAR(min_enclosing_circle_radius(right), 5, 1e-9);
  // Obtuse triangle: the longest side's midpoint, not the circumcentre.
  const std::vector<Point2> obtuse{{600000, 700000}, {600010, 700000}, {600005, 700001}};
  EXPECT_NEAR(min_enclosing_circle_centre(obtuse).e_m, 600005, 1e-6);
  EXPECT_NEAR(min_enclosing_circle_centre(obtuse).n_m, 700000, 1e-6);
  // Equilateral triangle: the circumcentre.
  const double h = std::sqrt(3.0) / 2;
  const std::vector<Point2> eq{{0, 0}, {1, 0}, {0.5, h}};
  EXPECT_NEAR(min_enclosing_circle_centre(eq).n_m, h / 3, 1e-9);
  EXPECT_THROW((void)min_enclosing_circle_centre(std::vector<Point2>{}), InputError);
}

TEST(Candidates, DynamicSitesAreUsersCentroidAndMec) {
  const std::vector<Point3> users{{0, 0, 1}, {6, 0, 1}, {0, 8, 1}};
  const auto sites = dynamic_candidate_sites(users);
  ASSERT_EQ(sites.size(), 5u);
  EXPECT_DOUBLE_EQ(sites[1].e_m, 6);
  EXPECT_DOUBLE_EQ(sites[3].e_m, 2);       // centroid
  EXPECT_NEAR(sites[3].n_m, 8.0 / 3, 1e-12);
  EXPECT_NEAR(sites[4].e_m, 3, 1e-9);      // MEC centre
  EXPECT_NEAR(sites[4].n_m, 4, 1e-9);
}

}  // namespace
}  // namespace skyrelay
