#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>

#include "core/error.h"
#include "propagation/free_space.h"
#include "propagation/range.h"
#include "propagation/rma_av.h"
#include "relay/csfub.h"
#include "relay/csfub_output.h"
#include "relay/episode.h"
#include "relay/mobility.h"
#include "relay/random.h"
#include "relay/reach.h"
#include "relay_fixtures.h"
#include "terrain/synthetic.h"

namespace skyrelay {
namespace {

using ::testing::HasSubstr;

/// Trajectories of users that stand (almost) still at given points.
UserTrajectories standing_users(const RelayWorld& w, const std::vector<Point2>& at, int steps) {
  UserTrajectories t;
  t.users = static_cast<int>(at.size());
  t.steps = steps;
  for (int k = 0; k <= steps; ++k)
    for (const Point2& p : at) t.positions.push_back(w.above_surface(p.e_m, p.n_m, w.scenario().users.height_m));
  return t;
}

std::span<const Point3> users_at(const UserTrajectories& t, int k) { return t.step(k); }

TEST(CsfubKnown, ThreeUsersCloseTogetherUnderOpenSkyAreAllServed) {
  TerrainStack t = test::flat_terrain(20, 20);
  Scenario s = test::scenario_on(t, 1);
  RelayWorld w(s, std::move(t));
  const Point2 c = w.region().centre();
  const auto users = standing_users(w, {{c.e_m + 500, c.n_m}, {c.e_m + 700, c.n_m + 300}, {c.e_m + 450, c.n_m - 350}}, 3);
  const CsfubCache cache = CsfubCache::compute(w);
  const CachedCsfub cached(w, cache);
  const ExactCsfub exact(w);
  for (int k = 0; k <= 3; ++k) {
    const CsfubResult a = cached.evaluate(users_at(users, k));
    const CsfubResult b = exact.evaluate(users_at(users, k));
    EXPECT_EQ(a.n_star, 3);
    EXPECT_EQ(b.n_star, 3);
    EXPECT_EQ(a.feasibility, Feasibility::kFull);
    EXPECT_EQ(a.served_mask, 0b111u);
    EXPECT_EQ(b.served_mask, 0b111u);
  }
}

TEST(CsfubKnown, UsersFartherApartThanTwiceTheAccessRangeGiveOne) {
  TerrainStack t = test::flat_terrain(40, 40);
  Scenario s = test::scenario_on(t, 1);
  RelayWorld w(s, std::move(t));
  const GridSpec& g = w.region();
  const double range = access_range_bound_m(s, 0.0);
  const std::vector<Point2> at{g.itm_from_cell(0, 0), g.itm_from_cell(37, 0), g.itm_from_cell(0, 37)};
  for (std::size_t i = 0; i < at.size(); ++i)
    for (std::size_t j = i + 1; j < at.size(); ++j)
      ASSERT_GT(std::hypot(at[i].e_m - at[j].e_m, at[i].n_m - at[j].n_m), 2 * range);
  const auto users = standing_users(w, at, 0);
  const CsfubCache cache = CsfubCache::compute(w);
  const CsfubResult a = CachedCsfub(w, cache).evaluate(users_at(users, 0));
  const CsfubResult b = ExactCsfub(w).evaluate(users_at(users, 0));
  EXPECT_EQ(a.n_star, 1);
  EXPECT_EQ(b.n_star, 1);
  EXPECT_EQ(a.feasibility, Feasibility::kPartial);
  EXPECT_EQ(std::popcount(a.served_mask), 1);
}

TEST(CsfubKnown, RidgeBlocksTheBaseStationFromTheFarValley) {
  TerrainStack t = test::flat_terrain(40, 16, 50.0);
  for (int r = 0; r < t.grid.rows; ++r) t.elevation_m[t.grid.index(12, r)] = 2500.0f;  // a north-south wall
  Scenario s = test::scenario_on(t, 1);
  s.bs.e_m = t.grid.itm_from_cell(5, 8).e_m;
  s.bs.n_m = t.grid.itm_from_cell(5, 8).n_m;
  RelayWorld w(s, std::move(t));
  const CsfubCache cache = CsfubCache::compute(w);
  const ExactCsfub exact(w);
  const CandidateGrid& g = cache.grid();
  std::size_t west_ok = 0, west = 0, east_ok = 0, east = 0;
  for (std::size_t i = 0; i < g.size(); ++i) {
    const int col = static_cast<int>(g.site_of(i) % g.sites_grid.cols) + 1;  // terrain column (margin 1)
    EXPECT_EQ(cache.backhaul_ok(i), exact.grid_backhaul_ok(i));
    if (col <= 9) {
      ++west;
      west_ok += cache.backhaul_ok(i);
    } else if (col >= 15) {
      ++east;
      east_ok += cache.backhaul_ok(i);
    }
  }
  EXPECT_EQ(west_ok, west);
  EXPECT_EQ(east_ok, 0u) << "of " << east << " candidates behind the ridge";
  // A user in the shadowed valley cannot be served, one on the BS side can.
  const auto users = standing_users(w, {w.terrain().grid.itm_from_cell(34, 8), w.terrain().grid.itm_from_cell(6, 4)}, 0);
  const CsfubResult r = CachedCsfub(w, cache).evaluate(users_at(users, 0));
  EXPECT_EQ(r.n_star, 1);
  EXPECT_EQ(r.served_mask, 0b10u);
}

TEST(CsfubBound, RangeBoundIsConservativeAndTightPerModel) {
  // Just beyond the bound no geometry reaches tau_a; just inside, the best one does. The
  // rma-av case checks the bound's maths for that path-loss family (a scenario never
  // takes rma-av for the access link; validate_scenario refuses it).
  for (const ObstructionModel model : {ObstructionModel::kKnifeEdge, ObstructionModel::kRmaAv}) {
    Scenario s;
    s.link.access_model = model;
    for (double lc_db : {0.0, 12.0}) {
      const double budget_db = s.link.access_tx_power_dbm - s.link.tau_access_dbm - lc_db;
      const double r = access_range_bound_m(s, lc_db);
      auto best_loss_db = [&](double d3) {
        double best = free_space_loss_db(d3, s.link.freq_ghz);
        if (model == ObstructionModel::kRmaAv)
          for (double h = 10.5; h <= 300.0; h += 0.5)
            if (h < d3) best = std::min(best, rma_av_los_path_loss_db({std::sqrt(d3 * d3 - h * h), d3, h}, s.link.freq_ghz));
        return best;
      };
      EXPECT_GT(best_loss_db(r), budget_db) << obstruction_model_name(model);
      EXPECT_LE(best_loss_db(r - 0.01), budget_db) << obstruction_model_name(model);
    }
  }
  // rma-av reaches 0.07 % farther than free space.
  Scenario rma;
  rma.link.access_model = ObstructionModel::kRmaAv;
  const double fs = access_range_bound_m(Scenario{}, 0.0);
  EXPECT_NEAR(access_range_bound_m(rma, 0.0) / fs - 1.0, 0.00069, 0.00002);
}

/// Synthetic hills, a lake, forest and a town; the region is 20 x 20 cells.
struct HillWorld {
  std::unique_ptr<RelayWorld> world;
  explicit HillWorld(std::uint64_t seed = 3, double bs_shift_m = 0.0, int cells = 24) {
    TerrainStack t = test::hill_terrain(cells, seed);
    Scenario s = test::hill_scenario(t);
    s.bs.e_m += bs_shift_m;
    world = std::make_unique<RelayWorld>(s, std::move(t));
  }
};

TEST(CsfubBound, NoCandidateServesMoreThanNStarInExactMode) {
  HillWorld h(3, 0.0, 40);  // a 36 x 36-cell region: wider than the 2 x 5.3 km access reach
  const RelayWorld& w = *h.world;
  const ExactCsfub exact(w);
  // The first seed whose users start spread wider than one candidate's reach.
  UserTrajectories traj;
  for (std::uint64_t seed = 1; seed < 100; ++seed) {
    traj = generate_user_trajectories(w.scenario(), w.terrain(), seed, 12);
    double spread = 0;
    for (int u = 0; u < 3; ++u) spread = std::max(spread, horizontal_distance_m(traj.at(0, u), traj.at(0, (u + 1) % 3)));
    if (spread > 2.2 * access_range_bound_m(w.scenario(), 0.0)) break;
  }
  int partial_or_none = 0;
  for (int k = 0; k <= traj.steps; k += 3) {
    const auto users = users_at(traj, k);
    const CsfubResult r = exact.evaluate(users);
    partial_or_none += r.feasibility != Feasibility::kFull;
    int best = 0;
    // Every candidate of P_t, evaluated by the simulator's own (unpruned, unbatched) path.
    for (const Point3& p : exact.candidates(users)) {
      const int n = evaluate_links(w, p, users).served;
      ASSERT_LE(n, r.n_star) << "t=" << k << " candidate (" << p.e_m << ", " << p.n_m << ", " << p.z_m << ")";
      best = std::max(best, n);
    }
    EXPECT_EQ(best, r.n_star) << "t=" << k;
    if (r.candidate >= 0) {
      EXPECT_EQ(evaluate_links(w, r.p_star, users).served_mask, r.served_mask);
    }
  }
  RecordProperty("non_full_steps", partial_or_none);
  EXPECT_GT(partial_or_none, 0) << "the scenario should make the bound bind at some step";
}

TEST(CsfubBound, CachedAgreesWithExactOnSyntheticHills) {
  HillWorld h;
  const RelayWorld& w = *h.world;
  const CsfubCache cache = CsfubCache::compute(w);
  const CachedCsfub cached(w, cache);
  const ExactCsfub exact(w);
  const UserTrajectories traj = generate_user_trajectories(w.scenario(), w.terrain(), 5);
  const CsfubEpisode a = run_csfub_cached(cached, traj);
  const CsfubEpisode b = run_csfub_exact(exact, traj);
  ASSERT_EQ(a.steps.size(), b.steps.size());
  int agree = 0;
  for (std::size_t k = 0; k < a.steps.size(); ++k) agree += a.steps[k].n_star == b.steps[k].n_star;
  // Steep synthetic relief and users snapped to 400 m cell centres: most steps agree.
  RecordProperty("agree_steps", agree);
  EXPECT_GE(agree, static_cast<int>(0.8 * a.steps.size()));
  // Backhaul bits come from the same links in both modes.
  for (std::size_t i = 0; i < cache.grid().size(); ++i) ASSERT_EQ(cache.backhaul_ok(i), exact.grid_backhaul_ok(i));
}

void write_bytes(const std::filesystem::path& p, const std::string& b) {
  std::ofstream f(p, std::ios::binary);
  f.write(b.data(), static_cast<std::streamsize>(b.size()));
}
std::string load_error(const std::filesystem::path& p, const RelayWorld& w) {
  try {
    (void)CsfubCache::load(p, w);
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(CsfubCacheFile, RoundTripResumeAndRejection) {
  HillWorld h;
  const RelayWorld& w = *h.world;
  test::TempDir dir;
  const auto file = dir / "c.csfub";
  const CsfubCache mem = CsfubCache::compute(w);

  // Interrupted after 3 blocks: no cache, a partial sidecar.
  CsfubPrecomputeOptions o;
  o.out = file;
  o.max_new_blocks = 3;
  EXPECT_THROW((void)CsfubCache::compute(w, o), RunError);
  EXPECT_FALSE(std::filesystem::exists(file));
  EXPECT_TRUE(std::filesystem::exists(dir / "c.csfub.partial"));
  // Resumed: finishes, removes the sidecar, and matches an uninterrupted run bit for bit.
  o.max_new_blocks = 0;
  o.resume = true;
  EXPECT_EQ(CsfubCache::compute(w, o).resumed_blocks(), 3u);
  EXPECT_FALSE(std::filesystem::exists(dir / "c.csfub.partial"));
  CsfubPrecomputeOptions fresh;
  fresh.out = dir / "fresh.csfub";
  (void)CsfubCache::compute(w, fresh);
  EXPECT_EQ(test::read_file_bytes(file), test::read_file_bytes(fresh.out));

  const CsfubCache loaded = CsfubCache::load(file, w);
  ASSERT_EQ(loaded.words(), mem.words());
  for (std::size_t k = 0; k < mem.words() * (1 + mem.receivers()); ++k)
    ASSERT_EQ(loaded.backhaul_bits()[k], mem.backhaul_bits()[k]);
  EXPECT_EQ(loaded.key(), mem.key());

  // Truncated, corrupt, not a cache, another scenario.
  std::string bytes = test::read_file_bytes(file);
  std::string cut(bytes.begin(), bytes.end() - 100);
  write_bytes(dir / "cut.csfub", cut);
  EXPECT_THAT(load_error(dir / "cut.csfub", w), HasSubstr("truncated"));
  write_bytes(dir / "head.csfub", std::string(bytes.begin(), bytes.begin() + 40));
  EXPECT_THAT(load_error(dir / "head.csfub", w), HasSubstr("truncated"));
  std::string bad = bytes;
  bad[bad.size() / 2] ^= 0x10;
  write_bytes(dir / "bad.csfub", bad);
  EXPECT_THAT(load_error(dir / "bad.csfub", w), HasSubstr("corrupt"));
  write_bytes(dir / "text.csfub", std::string(300, 'x'));
  EXPECT_THAT(load_error(dir / "text.csfub", w), HasSubstr("not a skyrelay CS-FUB cache"));
  HillWorld other(3, 800.0);
  EXPECT_THAT(load_error(file, *other.world), HasSubstr("another scenario"));
  EXPECT_THAT(load_error(dir / "missing.csfub", w), HasSubstr("cannot open"));
}

TEST(CsfubCacheFile, ResumeSurvivesADamagedOrForeignSidecar) {
  HillWorld h;
  const RelayWorld& w = *h.world;
  test::TempDir dir;
  CsfubPrecomputeOptions fresh;
  fresh.out = dir / "fresh.csfub";
  (void)CsfubCache::compute(w, fresh);
  const std::string expect = test::read_file_bytes(fresh.out);

  const auto file = dir / "c.csfub";
  const auto side = dir / "c.csfub.partial";
  CsfubPrecomputeOptions o;
  o.out = file;
  o.max_new_blocks = 4;
  EXPECT_THROW((void)CsfubCache::compute(w, o), RunError);
  const std::string good = test::read_file_bytes(side);
  ASSERT_GT(good.size(), 1000u);
  // A sidecar of the same scenario from a run that was interrupted elsewhere.
  HillWorld other(3, 800.0);
  const auto other_file = dir / "o.csfub";
  CsfubPrecomputeOptions oo;
  oo.out = other_file;
  oo.max_new_blocks = 2;
  EXPECT_THROW((void)CsfubCache::compute(*other.world, oo), RunError);
  const std::string foreign = test::read_file_bytes(dir / "o.csfub.partial");

  std::string flipped = good;
  flipped[good.size() / 2] ^= 0x01;                                  // a bit flip inside a record
  const std::vector<std::pair<std::string, std::string>> damaged{
      {"half-written record", std::string(good.begin(), good.end() - 37)},
      {"bit flip", flipped},
      {"header only, cut", std::string(good.begin(), good.begin() + 50)},
      {"not a sidecar", std::string(good.size(), 'x')},
      {"another scenario's sidecar", foreign},
      {"empty", {}},
  };
  o.max_new_blocks = 0;
  o.resume = true;
  for (const auto& [what, bytes] : damaged) {
    write_bytes(side, bytes);
    const std::size_t kept = CsfubCache::compute(w, o).resumed_blocks();
    if (what != "half-written record" && what != "bit flip") {
      EXPECT_EQ(kept, 0u) << what;
    }
    EXPECT_EQ(test::read_file_bytes(file), expect) << what;
    EXPECT_FALSE(std::filesystem::exists(side)) << what;
    std::filesystem::remove(file);
  }
  // A complete sidecar left by a run killed after the rename: the rerun rewrites the
  // same bytes.
  o.resume = false;
  (void)CsfubCache::compute(w, o);
  write_bytes(side, good);
  o.resume = true;
  (void)CsfubCache::compute(w, o);
  EXPECT_EQ(test::read_file_bytes(file), expect);
}

TEST(CsfubOutputs, CsvGeoJsonAndFigure) {
  HillWorld h;
  const RelayWorld& w = *h.world;
  const CsfubCache cache = CsfubCache::compute(w);
  const UserTrajectories traj = generate_user_trajectories(w.scenario(), w.terrain(), 2);
  const CsfubEpisode ep = run_csfub_cached(CachedCsfub(w, cache), traj);
  test::TempDir dir;
  write_csfub_csv(ep, traj, dir / "c.csv");
  write_csfub_geojson(ep, w, traj, dir / "c.geojson");
  std::vector<std::uint8_t> bh(cache.grid().size());
  for (std::size_t i = 0; i < bh.size(); ++i) bh[i] = cache.backhaul_ok(i);
  write_csfub_png(ep, w, traj, bh, {}, dir / "c.png");
  EXPECT_EQ(test::list_dir(dir.path()).size(), 3u);
  std::ifstream csv(dir / "c.csv");
  std::string header, first;
  std::getline(csv, header);
  std::getline(csv, first);
  EXPECT_THAT(header, HasSubstr("t,time_s,n_star,feasibility,candidate,p_e_m,p_n_m,p_agl_m,p_z_m,u0_e_m"));
  EXPECT_THAT(first, ::testing::StartsWith("0,0.000," + std::to_string(ep.steps[0].n_star) + ","));
  EXPECT_GT(std::filesystem::file_size(dir / "c.png"), 10'000u);
}

// ---- the default scenario on the real terrain ------------------------------------------

TEST(CsfubRealData, CachedAgreesWithExactOnTheDefaultScenario) {
  test::RealData* d = test::real_data();
  ASSERT_TRUE(d->world);
  const RelayWorld& w = *d->world;
  const UserTrajectories traj = generate_user_trajectories(w.scenario(), w.terrain(), 1);
  const CsfubEpisode a = run_csfub_cached(CachedCsfub(w, *d->cache), traj);
  const CsfubEpisode b = run_csfub_exact(ExactCsfub(w), traj);
  std::size_t agree = 0;
  std::string report;
  for (std::size_t k = 0; k < a.steps.size(); ++k) {
    if (a.steps[k].n_star == b.steps[k].n_star)
      ++agree;
    else if (report.size() < 400)
      report += " t=" + std::to_string(k) + ":" + std::to_string(a.steps[k].n_star) + "/" +
                std::to_string(b.steps[k].n_star);
  }
  RecordProperty("agree_steps", static_cast<int>(agree));
  std::printf("cached vs exact: %zu of %zu steps agree;%s\n", agree, a.steps.size(), report.c_str());
  EXPECT_GE(agree, static_cast<std::size_t>(std::ceil(0.99 * a.steps.size()))) << report;
}

TEST(CsfubRealData, DefaultScenarioFeasibilityBindsAndEpisodesMix) {
  // The default scenario's design target (docs/csfub.md, "Episodes that mix"): over seeds
  // 1-20, each of full, partial and none holds >= 10 % of the steps, and at least half of
  // the episodes hold two classes or more (a class is held with >= 5 % of its steps).
  test::RealData* d = test::real_data();
  ASSERT_TRUE(d->world);
  const RelayWorld& w = *d->world;
  const CachedCsfub cached(w, *d->cache);
  const CsfubBreakdown b = csfub_breakdown(w, cached, 1, 20);
  int mixed = 0;
  for (const FeasibilityCounts& e : b.episodes) {
    const std::size_t n = e[0] + e[1] + e[2];
    int held = 0;
    for (std::size_t c : e) held += 20 * c >= n;
    mixed += held >= 2;
  }
  const double n = static_cast<double>(b.total[0] + b.total[1] + b.total[2]);
  std::printf("breakdown over 20 episodes: %s; %d episodes mix two classes or more\n", breakdown_text(b.total).c_str(),
              mixed);
  for (int i = 0; i < 3; ++i) EXPECT_GE(b.total[i] / n, 0.10) << feasibility_name(static_cast<Feasibility>(i));
  EXPECT_GE(mixed, 10);
}

TEST(CsfubRealData, ServedNeverExceedsTheBoundUnderRandomActions) {
  // Exact mode over P_t and the UAV's own position, the bound that rewards use: N_srv <= N*
  // at every step of 20 episodes of uniformly random actions on the default scenario.
  test::RealData* d = test::real_data();
  ASSERT_TRUE(d->world);
  const RelayWorld& w = *d->world;
  const ExactCsfub exact(w);
  SplitMix64 rng(20261214);
  int steps = 0, uav_is_p_star = 0, uav_beats_grid = 0;
  for (std::uint64_t episode = 1; episode <= 20; ++episode) {
    const UserTrajectories users = generate_user_trajectories(w.scenario(), w.terrain(), 100 + episode);
    Simulator sim(w, users);
    LinkSnapshot links = sim.observe();
    for (int t = 0; t < 150; ++t, ++steps) {
      const CsfubResult over_pt = exact.evaluate(sim.users_now());
      const CsfubResult r = exact.evaluate(sim.users_now(), links);
      ASSERT_LE(links.served, r.n_star) << "episode " << episode << " t " << t;
      ASSERT_GE(r.n_star, over_pt.n_star);
      uav_beats_grid += links.served > over_pt.n_star;
      uav_is_p_star += r.candidate == kUavCandidate;
      links = sim.step(static_cast<int>(rng.index(kActionCount)));
    }
  }
  EXPECT_EQ(uav_is_p_star, uav_beats_grid) << "p* is the UAV exactly when it serves more than every candidate";
  std::printf("random actions: %d steps, the UAV served more than P_t at %d\n", steps, uav_beats_grid);
}

}  // namespace
}  // namespace skyrelay
