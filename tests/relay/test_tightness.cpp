// The tightness study: the dense set against a brute force over every dense candidate,
// the dense set at P_t's own lattice against exact mode, the lattice's backhaul against
// the world's links, and the refinement: between the two bounds, and equal to the dense
// set without a budget limit.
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

/// A dense lattice coarser than the default (sites every spacing_m, altitudes every
/// agl_step_m from min_agl_m to max_agl_m), for small synthetic worlds.
TightnessConfig lattice_config(double spacing_m, double agl_step_m, double min_agl_m = 30.0, double max_agl_m = 300.0) {
  TightnessConfig c;
  c.dense_spacing_m = spacing_m;
  c.dense_agl_step_m = agl_step_m;
  c.dense_min_agl_m = min_agl_m;
  c.dense_max_agl_m = max_agl_m;
  return c;
}

TEST(Tightness, DenseSetEqualsABruteForceOverEveryDenseCandidate) {
  const auto w = hill_world(16, 4);  // a 12 x 12-cell region, 4.8 km
  const TightnessConfig c = lattice_config(400.0, 45.0);
  const DenseLattice lattice(*w, c);
  DenseCsfub dense(lattice);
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
  const DenseLattice lattice(*w, lattice_config(s.candidates.spacing_m, 60.0, 60.0, 180.0));
  DenseCsfub dense(lattice);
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
  const TightnessRun run = run_tightness(*w, lattice_config(200.0, 30.0), 1, 2, 10, 40);
  const auto& steps = run.steps;
  ASSERT_EQ(steps.size(), 10u);  // t = 0, 10, ..., 40 in each of 2 episodes
  for (const auto& st : steps) {
    EXPECT_LE(st.n_star, st.n_refined);
    EXPECT_LE(st.n_refined, st.n_dense);
  }
  const std::string table = tightness_table(run);
  EXPECT_NE(table.find("| steps evaluated | 10 |"), std::string::npos) << table;
  const std::string csv = tightness_csv(steps);
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 11) << csv;
  // Rows name the episode's seed and the users' sample t, not a running index.
  EXPECT_EQ(csv.substr(0, csv.find('\n')), "seed,t,n_star,n_dense,n_refined,exact_us,dense_us,refine_us,refine_links");
  EXPECT_EQ(steps[5].seed, 2u);
  EXPECT_EQ(steps[5].t, 0);
  EXPECT_EQ(steps[9].t, 40);
  EXPECT_EQ(csv.find("\n2,40,"), csv.rfind('\n', csv.size() - 2)) << csv;
}

TEST(Tightness, RefinementWithoutABudgetLimitEqualsTheDenseSet) {
  // Every dense candidate that serves more than N* users has backhaul and lies within range
  // of that many users, so an unlimited search finds N** exactly; a zero budget keeps N*.
  const auto w = hill_world(24, 3);
  const TightnessConfig c = lattice_config(200.0, 30.0);
  const DenseLattice lattice(*w, c);
  DenseCsfub dense(lattice);
  const ExactCsfub exact(*w);
  TightnessConfig unlimited = c, none = c, one = c;
  unlimited.refine_max_candidates = 1 << 30;
  none.refine_max_candidates = 0;
  one.refine_max_candidates = 1;
  int raised = 0, steps = 0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const UserTrajectories users = generate_user_trajectories(w->scenario(), w->terrain(), seed, 60);
    for (int t = 0; t <= 60; t += 6, ++steps) {
      const auto now = users.step(t);
      const int n_star = exact.evaluate(now).n_star;
      const int dense_only = dense.evaluate(now);
      const int n_dense = std::max(n_star, dense_only);
      const RefineResult r = refine_csfub(lattice, unlimited, now, n_star);
      EXPECT_EQ(r.n, n_dense) << "seed " << seed << " t " << t;
      EXPECT_EQ(refine_csfub(lattice, none, now, n_star).n, n_star);
      const RefineResult r1 = refine_csfub(lattice, one, now, n_star);
      EXPECT_LE(r1.candidates, 1u);
      EXPECT_LE(r1.links, now.size());
      EXPECT_GE(r1.n, n_star);
      EXPECT_LE(r1.n, n_dense);
      // Starting from nobody served, it finds N** too (it does not lean on P_t).
      EXPECT_EQ(refine_csfub(lattice, unlimited, now, 0).n, dense_only);
      raised += n_dense > n_star;
    }
  }
  EXPECT_GT(raised, 0) << "the test needs steps where the dense set beats P_t";
  RecordProperty("steps", steps);
}

TEST(Tightness, LatticeBackhaulMatchesTheWorldsOwnLinks) {
  const auto w = hill_world(16, 4);
  const DenseLattice lattice(*w, lattice_config(400.0, 45.0));
  ASSERT_EQ(lattice.levels(), 7u);  // 30, 75, ..., 300
  std::size_t ok = 0;
  for (std::size_t s = 0; s < lattice.sites(); ++s)
    for (std::size_t l = 0; l < lattice.levels(); ++l) {
      const Point2 q = lattice.site(s);
      const Point3 p = w->above_surface(q.e_m, q.n_m, lattice.level_agl_m(l));
      EXPECT_DOUBLE_EQ(lattice.position(s, l).z_m, p.z_m);
      const bool bh = w->backhaul_ok(w->backhaul_rssi_dbm(p));
      EXPECT_EQ((lattice.backhaul_levels(s) >> l & 1) != 0, bh) << s << " " << l;
      ok += bh;
    }
  EXPECT_EQ(lattice.backhaul_candidates(), ok);
  EXPECT_GT(ok, 0u);
  EXPECT_LT(ok, lattice.size());
}

TEST(Tightness, RejectsBadSettings) {
  Scenario s;
  const auto w = hill_world(16, 4, &s);
  TightnessConfig c;
  c.dense_spacing_m = 0;
  EXPECT_THROW(DenseLattice(*w, c), InputError);
  c = {};
  c.dense_max_agl_m = s.uav.max_agl_m + 10;
  EXPECT_THROW(DenseLattice(*w, c), InputError);
  c = {};
  c.dense_agl_step_m = std::nan("");
  EXPECT_THROW(DenseLattice(*w, c), InputError);
  c = {};
  c.dense_agl_step_m = 5.0;  // 55 altitudes: more than a site's 32-bit backhaul mask
  EXPECT_THROW(DenseLattice(*w, c), InputError);
  c = {};
  c.refine_max_candidates = -1;
  EXPECT_THROW(DenseLattice(*w, c), InputError);
  for (double step : {0.0, -15.0, 1e-6}) {  // rejected before any altitude is listed
    c = {};
    c.dense_agl_step_m = step;
    EXPECT_THROW(DenseLattice(*w, c), InputError) << step;
  }
  c = {};
  c.dense_spacing_m = 0.5;  // 9,600 x 9,600 sites x 19 levels
  EXPECT_THROW(DenseLattice(*w, c), InputError);
  EXPECT_THROW(run_tightness(*w, {}, 1, 0, 1), InputError);
}

}  // namespace
}  // namespace skyrelay::test
