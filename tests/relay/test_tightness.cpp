// The tightness study: the dense set against a brute force over every dense candidate,
// the dense set at P_t's own lattice against exact mode, and the refinement's bounds.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "relay/mobility.h"
#include "relay/tightness.h"
#include "relay_fixtures.h"

namespace skyrelay::test {
namespace {

std::unique_ptr<RelayWorld> hill_world(int cells, std::uint64_t seed, Scenario* out = nullptr) {
  TerrainStack t = hill_terrain(cells, seed);
  Scenario s = hill_scenario(t);
  s.candidates.dynamic = false;
  s.candidates.altitudes_agl_m = {60.0, 120.0, 180.0};
  if (out) *out = s;
  return std::make_unique<RelayWorld>(s, std::move(t));
}

TEST(Tightness, DenseSetEqualsABruteForceOverEveryDenseCandidate) {
  const auto w = hill_world(16, 4);  // a 12 x 12-cell region, 4.8 km
  TightnessConfig c;
  c.dense_spacing_m = 400.0;
  c.dense_min_agl_m = 30.0;
  c.dense_max_agl_m = 300.0;
  c.dense_agl_step_m = 45.0;
  DenseCsfub dense(*w, c);
  const GridSpec& r = w->region();
  const UserTrajectories users = generate_user_trajectories(w->scenario(), w->terrain(), 2, 40);
  int served_somewhere = 0;
  for (int t = 0; t <= 40; t += 8) {
    const auto now = users.step(t);
    int brute = 0;
    for (int row = 0; row < r.rows; ++row)
      for (int col = 0; col < r.cols; ++col)
        for (double agl = 30.0; agl <= 300.0 + 1e-9; agl += 45.0) {
          const Point2 p = r.itm_from_cell(col, row);
          brute = std::max(brute, evaluate_links(*w, w->above_surface(p.e_m, p.n_m, agl), now).served);
        }
    EXPECT_EQ(dense.evaluate(now), brute) << "t " << t;
    served_somewhere += brute > 0;
  }
  EXPECT_GT(served_somewhere, 0);
}

TEST(Tightness, DenseSetOnPtsOwnLatticeEqualsExactMode) {
  Scenario s;
  const auto w = hill_world(24, 3, &s);
  TightnessConfig c;
  c.dense_spacing_m = s.candidates.spacing_m;
  c.dense_min_agl_m = 60.0;
  c.dense_max_agl_m = 180.0;
  c.dense_agl_step_m = 60.0;
  DenseCsfub dense(*w, c);
  const ExactCsfub exact(*w);
  const UserTrajectories users = generate_user_trajectories(w->scenario(), w->terrain(), 5, 40);
  int total = 0;
  for (int t = 0; t <= 40; t += 4) {
    const int n = exact.evaluate(users.step(t)).n_star;
    EXPECT_EQ(dense.evaluate(users.step(t)), n) << t;
    total += n;
  }
  EXPECT_GT(total, 0) << "the test needs steps where someone can be served";
}

TEST(Tightness, RefinementLiesBetweenTheBoundAndTheDenseSet) {
  const auto w = hill_world(24, 3);
  TightnessConfig c;
  c.dense_spacing_m = 200.0;
  c.dense_agl_step_m = 30.0;
  const auto steps = run_tightness(*w, c, 1, 2, 10, 40);
  ASSERT_EQ(steps.size(), 10u);  // t = 0, 10, ..., 40 in each of 2 episodes
  for (const auto& st : steps) {
    EXPECT_LE(st.n_star, st.n_refined);
    EXPECT_LE(st.n_refined, st.n_dense);
  }
  const std::string table = tightness_table(steps);
  EXPECT_NE(table.find("| steps evaluated | 10 |"), std::string::npos) << table;
  const std::string csv = tightness_csv(steps);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 11) << csv;
}

TEST(Tightness, RejectsBadSettings) {
  Scenario s;
  const auto w = hill_world(16, 4, &s);
  TightnessConfig c;
  c.dense_spacing_m = 0;
  EXPECT_THROW(DenseCsfub(*w, c), InputError);
  c = {};
  c.dense_max_agl_m = s.uav.max_agl_m + 10;
  EXPECT_THROW(DenseCsfub(*w, c), InputError);
  c = {};
  c.dense_agl_step_m = std::nan("");
  EXPECT_THROW(DenseCsfub(*w, c), InputError);
  EXPECT_THROW(run_tightness(*w, {}, 1, 0, 1), InputError);
}

}  // namespace
}  // namespace skyrelay::test
