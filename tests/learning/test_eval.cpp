// learning/eval: the metrics on hand-made traces with known answers, the bootstrap CI,
// the evaluator's honesty (standing oracle = 1 exactly, a fixed UAV scores what its
// position allows, no policy above 1), held-out episodes, and the experiment's shards
// merging to the unsharded summary.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <regex>
#include <set>
#include <sstream>

#include "core/error.h"
#include "eval/evaluate.h"
#include "eval/experiment.h"
#include "eval/metrics.h"
#include "learning_fixtures.h"
#include "relay/mobility.h"
#include "relay/simulator.h"

namespace skyrelay::test {
namespace {
namespace fs = std::filesystem;
using eval::EpisodeTrace;
using eval::episode_metrics;

EpisodeTrace trace(int users, std::vector<int> served, std::vector<int> n_star) {
  return EpisodeTrace{users, std::move(served), std::move(n_star)};
}

TEST(EvalMetrics, NormalisedReturnDiscountedAndUndiscounted) {
  // gamma 0.5: served 0 + 0.5 + 0.25 * 2 = 1; bound 1 + 0.5 + 0.25 * 2 = 2.
  const auto m = episode_metrics(trace(3, {0, 1, 2}, {1, 1, 2}), 0.5);
  EXPECT_DOUBLE_EQ(m.normalised_return, 0.5);
  EXPECT_DOUBLE_EQ(m.normalised_ratio, 0.75);
  EXPECT_DOUBLE_EQ(m.avg_served, 1.0);
  EXPECT_EQ(m.peak_served, 2);
  EXPECT_DOUBLE_EQ(m.avg_n_star, 4.0 / 3.0);
  // The paper's gamma = 0.99 over a trace served at the bound everywhere: exactly 1.
  const auto full = episode_metrics(trace(3, {1, 2, 3, 0}, {1, 2, 3, 0}));
  EXPECT_EQ(full.normalised_return, 1.0);
  EXPECT_EQ(full.normalised_ratio, 1.0);
  // With gamma 0.99: served 1 at t = 2 only, bound 1 at t = 1 and 2.
  const auto late = episode_metrics(trace(1, {0, 1}, {1, 1}));
  EXPECT_NEAR(late.normalised_return, 0.99 / 1.99, 1e-15);
}

TEST(EvalMetrics, GapHistogramAndBreakdowns) {
  const auto m = episode_metrics(trace(3, {0, 1, 2, 3, 0}, {2, 1, 3, 3, 0}));
  EXPECT_EQ(m.gap_histogram, (std::vector<int>{3, 1, 1, 0}));  // gaps 2, 0, 1, 0, 0
  EXPECT_DOUBLE_EQ(m.avg_gap, 3.0 / 5.0);
  EXPECT_EQ(m.csfub_breakdown, (std::array<int, 3>{1, 2, 2}));     // N* 0 / partial / full
  EXPECT_EQ(m.realised_breakdown, (std::array<int, 3>{2, 2, 1}));  // served none / some / all
}

TEST(EvalMetrics, TimeToFeasibleWithFeasibility) {
  // One user achievable from t = 3, reached at t = 4; all achievable (2) reached at t = 5.
  const auto m = episode_metrics(trace(3, {0, 0, 0, 1, 2}, {0, 0, 1, 2, 2}));
  EXPECT_TRUE(m.ttf_one.achievable);
  EXPECT_EQ(m.ttf_one.steps, 4);
  EXPECT_TRUE(m.ttf_all.achievable);
  EXPECT_EQ(m.ttf_all.steps, 5);
  // Achievable but never reached: censored.
  const auto never = episode_metrics(trace(2, {0, 0, 0}, {1, 2, 1}));
  EXPECT_TRUE(never.ttf_one.achievable);
  EXPECT_FALSE(never.ttf_one.reached());
  EXPECT_FALSE(never.ttf_all.reached());
  // Served one of two achievable: >= 1 reached at t = 1, all achievable only at t = 3.
  const auto part = episode_metrics(trace(2, {1, 1, 2}, {2, 2, 2}));
  EXPECT_EQ(part.ttf_one.steps, 1);
  EXPECT_EQ(part.ttf_all.steps, 3);
}

TEST(EvalMetrics, TimeToFeasibleWithoutFeasibility) {
  const auto m = episode_metrics(trace(3, {0, 0, 0}, {0, 0, 0}));
  EXPECT_FALSE(m.ttf_one.achievable);
  EXPECT_FALSE(m.ttf_all.achievable);
  EXPECT_EQ(m.ttf_one.steps, -1);
  EXPECT_TRUE(std::isnan(m.normalised_return));
  EXPECT_TRUE(std::isnan(m.normalised_ratio));
}

TEST(EvalMetrics, RejectsInconsistentTraces) {
  EXPECT_THROW(episode_metrics(trace(3, {}, {})), InputError);
  EXPECT_THROW(episode_metrics(trace(3, {1}, {1, 1})), InputError);
  EXPECT_THROW(episode_metrics(trace(3, {2}, {1})), InputError);  // N_srv > N*
  EXPECT_THROW(episode_metrics(trace(3, {1}, {4})), InputError);  // N* > U
  EXPECT_THROW(episode_metrics(trace(3, {-1}, {0})), InputError);
}

TEST(EvalMetrics, BootstrapCiOnConstantAndKnownData) {
  const std::vector<double> c(5, 0.1);
  const auto k = eval::bootstrap_mean_ci(c);
  EXPECT_EQ(k.n, 5u);
  EXPECT_EQ(k.mean, 0.1);
  EXPECT_EQ(k.lo, 0.1);
  EXPECT_EQ(k.hi, 0.1);
  // NaN values are left out; a single value has a zero-width interval; none gives NaN.
  const std::vector<double> one{std::nan(""), 2.5};
  const auto o = eval::bootstrap_mean_ci(one);
  EXPECT_EQ(o.n, 1u);
  EXPECT_EQ(o.lo, 2.5);
  EXPECT_EQ(o.hi, 2.5);
  EXPECT_TRUE(std::isnan(eval::bootstrap_mean_ci(std::vector<double>{}).mean));
  // Two values 0 and 1: resample means are 0, 0.5, 1 with probabilities 1/4, 1/2, 1/4,
  // so the 2.5 and 97.5 percentiles are 0 and 1.
  const auto two = eval::bootstrap_mean_ci(std::vector<double>{0.0, 1.0});
  EXPECT_EQ(two.mean, 0.5);
  EXPECT_EQ(two.lo, 0.0);
  EXPECT_EQ(two.hi, 1.0);
  // 0..99: the normal approximation mean +- 1.96 sd / sqrt(n) = 49.5 +- 5.63 (the
  // bootstrap uses the plug-in sd, 28.866).
  std::vector<double> x(100);
  for (int i = 0; i < 100; ++i) x[i] = i;
  const auto b = eval::bootstrap_mean_ci(x, 20000, 7);
  EXPECT_NEAR(b.lo, 49.5 - 1.96 * 28.866 / 10, 0.4);
  EXPECT_NEAR(b.hi, 49.5 + 1.96 * 28.866 / 10, 0.4);
  // Deterministic for a seed.
  EXPECT_EQ(eval::bootstrap_mean_ci(x, 1000, 3).lo, eval::bootstrap_mean_ci(x, 1000, 3).lo);
}

/// The evaluation world of the small synthetic dataset, opened once.
const eval::EvalWorld& small_world() {
  static const auto w = eval::open_eval_world(small_dataset());
  return *w;
}

TEST(Evaluator, HeldOutSeedsAvoidTheDatasetsEpisodes) {
  const auto& w = small_world();
  ASSERT_EQ(w.setup.episodes, 12);
  const auto a = eval::held_out_user_seeds(w.setup, 50, 1);
  EXPECT_EQ(a, eval::held_out_user_seeds(w.setup, 50, 1));
  EXPECT_NE(a, eval::held_out_user_seeds(w.setup, 50, 2));
  std::set<std::uint64_t> used;
  for (long long k = 0; k < w.setup.episodes; ++k) used.insert(dataset::dataset_users_seed(w.setup.config.seed, k));
  for (auto s : a) EXPECT_FALSE(used.count(s)) << s;
  EXPECT_EQ(std::set<std::uint64_t>(a.begin(), a.end()).size(), a.size());
  // The dataset's own first episode really used the seed dataset_users_seed names: its
  // stored user positions are that trajectory's.
  const UserTrajectories u = generate_user_trajectories(w.setup.scenario, w.world->terrain(),
                                                        dataset::dataset_users_seed(w.setup.config.seed, 0), 100);
  EXPECT_EQ(u.users, 3);
}

TEST(Evaluator, StandingOracleScoresExactlyOne) {
  const auto& w = small_world();
  const auto seeds = eval::held_out_user_seeds(w.setup, 3, 1);
  const auto eps = eval::evaluate_standing_oracle(w, seeds, 120);
  ASSERT_EQ(eps.size(), 3u);
  int with_bound = 0;
  for (const auto& e : eps) {
    EXPECT_EQ(e.trace.served, e.trace.n_star);
    if (std::isfinite(e.metrics.normalised_return)) {
      ++with_bound;
      EXPECT_EQ(e.metrics.normalised_return, 1.0);
      EXPECT_EQ(e.metrics.normalised_ratio, 1.0);
      EXPECT_EQ(e.metrics.ttf_one.steps, [&] {
        for (std::size_t t = 0; t < e.trace.n_star.size(); ++t)
          if (e.trace.n_star[t] >= 1) return static_cast<int>(t) + 1;
        return -1;
      }());
    }
  }
  EXPECT_GT(with_bound, 0) << "the test needs episodes where someone can be served";
}

/// A UAV that never moves.
class HoverPolicy final : public dataset::Policy {
 public:
  const char* name() const override { return "hover"; }
  void reset(std::uint64_t) override {}
  int act(std::span<const float>, const dataset::PolicyState&) override { return kHoverAction; }
};

TEST(Evaluator, AFixedUavScoresWhatItsPositionAllows) {
  const auto& w = small_world();
  const auto seeds = eval::held_out_user_seeds(w.setup, 2, 5);
  HoverPolicy hover;
  const auto eps = eval::evaluate_policy(w, hover, seeds, 1, 80);
  const Point3 x = w.world->uav_position(w.world->uav_start());
  int total = 0;
  for (std::size_t k = 0; k < eps.size(); ++k) {
    const UserTrajectories users = generate_user_trajectories(w.setup.scenario, w.world->terrain(), seeds[k], 80);
    for (int t = 1; t <= 80; ++t) {
      // Served directly from the link budgets, without the simulator.
      int served = 0;
      const double bh = w.world->backhaul_rssi_dbm(x);
      for (const Point3& u : users.step(t))
        served += w.world->backhaul_ok(bh) && w.world->access_ok(w.world->access_rssi_dbm(x, u));
      ASSERT_EQ(eps[k].trace.served[static_cast<std::size_t>(t - 1)], served) << "episode " << k << " t " << t;
      total += served;
    }
  }
  EXPECT_GT(total, 0) << "the test needs steps where the fixed UAV serves someone";
}

TEST(Evaluator, NoPolicyScoresAboveTheBound) {
  const auto& w = small_world();
  const auto seeds = eval::held_out_user_seeds(w.setup, 2, 3);
  for (const char* name : eval::kBaselineNames) {
    const auto eps = eval::evaluate_baseline(w, name, seeds, 9, 100);
    for (const auto& e : eps) {
      for (std::size_t t = 0; t < e.trace.served.size(); ++t) ASSERT_LE(e.trace.served[t], e.trace.n_star[t]) << name;
      if (std::isfinite(e.metrics.normalised_return)) {
        EXPECT_LE(e.metrics.normalised_return, 1.0) << name;
        EXPECT_LE(e.metrics.normalised_ratio, 1.0) << name;
      }
    }
  }
  EXPECT_THROW(eval::evaluate_baseline(w, "teleport", seeds, 1, 10), InputError);
}


TEST(ExperimentProfile, ARepeatedLatentSizeOrRepresentationIsRefused) {
  // Each would run every seed twice and count it twice in summary.csv.
  eval::ExperimentProfile p = eval::profile_named("quick");
  EXPECT_NO_THROW(eval::validate_profile(p));
  p.latent_dims = "32, 64,32";
  try {
    eval::validate_profile(p);
    ADD_FAILURE() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "profile latent_dims: 32 is given twice (each size is one job per seed)");
  }
  p = eval::profile_named("quick");
  p.representations = "pca,vae,pca";
  EXPECT_THROW(eval::validate_profile(p), InputError);
}

TEST(ExperimentProfile, ValuesThatCannotRunAreRefusedBeforeAnyJob) {
  auto message = [](auto edit) {
    eval::ExperimentProfile p = eval::profile_named("quick");
    edit(p);
    try {
      eval::validate_profile(p);
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  // A billion seeds ran out of memory listing the jobs; a negative dataset seed built a
  // dataset whose stored config no reader could parse; no latent size ran no learned job.
  EXPECT_EQ(message([](auto& p) { p.seeds = 1'000'000'000; }), "profile seeds 1000000000: expected 1..1000");
  EXPECT_EQ(message([](auto& p) { p.dataset_seed = -1; }), "profile dataset_seed -1: expected >= 0");
  EXPECT_EQ(message([](auto& p) { p.dataset_episode_steps = -9; }),
            "profile dataset_episode_steps -9: expected 1..1e6, or -1 for the scenario's uav.steps");
  EXPECT_EQ(message([](auto& p) { p.latent_dims = ""; }), "profile latent_dims: none given for pca, ae or vae");
  EXPECT_EQ(message([](auto& p) {
              p.latent_dims = "";
              p.representations = "raw";
            }),
            "accepted");
  // A raw-only profile uses no latent size, but one it cannot read is still refused before
  // any job (it used to be found after the dataset, in a folder it then refused to reuse).
  EXPECT_EQ(message([](auto& p) {
              p.latent_dims = "abc";
              p.representations = "raw";
            }),
            "profile latent_dims: 'abc' is not a positive integer");
}

TEST(ExperimentCli, ShardsMergeToTheUnshardedSummaryAndRunsResume) {
  small_dataset();  // writes synth.toml and synth.tif
  TempDir dir;
  const fs::path profile = dir / "tiny.toml";
  std::ofstream(profile) << "name = \"tiny\"\nscenario = \"" << (learning_dir() / "synth.toml").string()
                         << "\"\ntransitions = 600\ndataset_episode_steps = 100\nrepresentations = \"pca\"\n"
                            "latent_dims = \"4\"\nseeds = 2\ncql_steps = 20\nencoder_epochs = 1\nfit_rows = 300\n"
                            "eval_episodes = 2\neval_steps = 40\n";
  const std::string common = "--no-progress --threads 1 experiment --python " SKYRELAY_TEST_PYTHON " --profile " +
                             profile.string() + " ";
  const CommandResult one = run_skyrelay(common + "--out " + (dir / "one").string());
  ASSERT_EQ(one.exit_code, 0) << one.output;
  for (const char* f : {"results.csv", "summary.csv", "episodes.csv", "timings.csv", "REPORT.md", "fig1_csfub_map.png",
                        "fig2_coverage.png", "fig3_breakdown.png", "fig4_time_to_feasible.png", "fig5_latent_ablation.png"})
    EXPECT_TRUE(fs::exists(dir / "one" / f)) << f;
  EXPECT_NE(read_file_bytes(dir / "one" / "REPORT.md").find("| claim | measured evidence | verdict |"), std::string::npos);
  EXPECT_NE(read_file_bytes(dir / "one" / "REPORT.md").find("| method | gap 0 | gap 1 | gap 2 | gap 3 |"),
            std::string::npos);
  {  // every episode's gap histogram counts its 40 steps over gaps 0..3 (U = 3)
    std::istringstream in(read_file_bytes(dir / "one" / "episodes.csv"));
    std::string line;
    std::getline(in, line);
    EXPECT_TRUE(line.ends_with(",gap_histogram")) << line;
    int rows = 0;
    while (std::getline(in, line)) {
      std::istringstream h(line.substr(line.rfind(',') + 1));
      int total = 0, bins = 0;
      for (std::string v; std::getline(h, v, ';'); ++bins) total += std::stoi(v);
      EXPECT_EQ(bins, 4) << line;
      EXPECT_EQ(total, 40) << line;
      ++rows;
    }
    EXPECT_EQ(rows, 14 * 2);  // 14 jobs x 2 episodes
  }
  // 2 seeds x (pca-4, 6 baselines) = 14 jobs.
  const std::string timings = read_file_bytes(dir / "one" / "timings.csv");
  EXPECT_EQ(std::count(timings.begin(), timings.end(), '\n'), 15) << timings;
  EXPECT_EQ(timings.substr(0, timings.find('\n')).substr(timings.find("eval_s")), "eval_s,resumed,resumed_from_step");

  const CommandResult s1 = run_skyrelay(common + "--shard 1/2 --out " + (dir / "two").string());
  ASSERT_EQ(s1.exit_code, 0) << s1.output;
  // Collecting before every shard ran names what is missing.
  const CommandResult early = run_skyrelay("--no-progress experiment --collect " + (dir / "two").string());
  EXPECT_EQ(early.exit_code, 2) << early.output;
  EXPECT_NE(early.output.find("7 of 14 jobs have no eval.json"), std::string::npos) << early.output;
  const CommandResult s2 = run_skyrelay(common + "--shard 2/2 --out " + (dir / "two").string());
  ASSERT_EQ(s2.exit_code, 0) << s2.output;
  const CommandResult col = run_skyrelay("--no-progress experiment --python " SKYRELAY_TEST_PYTHON " --collect " +
                                         (dir / "two").string());
  ASSERT_EQ(col.exit_code, 0) << col.output;
  EXPECT_EQ(read_file_bytes(dir / "two" / "summary.csv"), read_file_bytes(dir / "one" / "summary.csv"));
  EXPECT_EQ(read_file_bytes(dir / "two" / "results.csv"), read_file_bytes(dir / "one" / "results.csv"));

  // A second run finds every job done; a folder of another profile is refused.
  const CommandResult again = run_skyrelay(common + "--out " + (dir / "one").string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_NE(again.output.find("0 jobs run, 14 were done before"), std::string::npos) << again.output;
  const CommandResult other = run_skyrelay("--no-progress experiment --profile quick --out " + (dir / "one").string());
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("profile.toml: the folder holds the results of another profile (name = \"tiny\" there, \"quick\" here)"),
            std::string::npos)
      << other.output;
  // A folder holding only the profile of a run that stopped before any output is taken
  // over by the next profile.
  fs::create_directories(dir / "stale" / "data");
  std::ofstream(dir / "stale" / "profile.toml") << "name = \"stopped early\"\n";
  const CommandResult stale = run_skyrelay(common + "--prepare --out " + (dir / "stale").string());
  ASSERT_EQ(stale.exit_code, 0) << stale.output;
  EXPECT_EQ(read_file_bytes(dir / "stale" / "profile.toml"), read_file_bytes(dir / "one" / "profile.toml"));
  // A data folder behind a symbolic link may hold results: the folder is not taken over.
  fs::create_directories(dir / "linked");
  std::ofstream(dir / "linked" / "profile.toml") << "name = \"elsewhere\"\n";
  fs::create_directory_symlink(dir / "one" / "data", dir / "linked" / "data");
  const CommandResult linked = run_skyrelay(common + "--prepare --out " + (dir / "linked").string());
  EXPECT_EQ(linked.exit_code, 2) << linked.output;
  EXPECT_NE(linked.output.find("the results of another profile (name = \"elsewhere\" there, "), std::string::npos)
      << linked.output;
  // A folder with results whose profile.toml was cut short: it says so, and keeps the file.
  fs::create_directories(dir / "cut");
  {
    const std::string full = read_file_bytes(dir / "one" / "profile.toml");
    std::ofstream(dir / "cut" / "profile.toml") << full.substr(0, full.find("seeds = ") + 6);
  }
  fs::create_directory_symlink(dir / "one" / "data", dir / "cut" / "data");
  const std::string cut_text = read_file_bytes(dir / "cut" / "profile.toml");
  const CommandResult cut = run_skyrelay(common + "--prepare --out " + (dir / "cut").string());
  EXPECT_EQ(cut.exit_code, 2) << cut.output;
  EXPECT_TRUE(std::regex_search(cut.output, std::regex("cut/profile\\.toml:[0-9]+:[0-9]+: .*; the folder holds an "
                                                       "experiment's results under this profile: restore it")))
      << cut.output;
  EXPECT_EQ(read_file_bytes(dir / "cut" / "profile.toml"), cut_text);
  // The same profile in another layout is the same experiment: the run goes on.
  std::ofstream(dir / "one" / "profile.toml", std::ios::app) << "# a note\n";
  const CommandResult noted = run_skyrelay(common + "--out " + (dir / "one").string());
  EXPECT_EQ(noted.exit_code, 0) << noted.output;
  EXPECT_NE(noted.output.find("0 jobs run, 14 were done before"), std::string::npos) << noted.output;

  // An interpreter that cannot run the report script is bad input, found before any job
  // (exit 2); a report script that fails is a run failure (exit 3), reported in one line
  // with the last line of its error output; bad --shard and evaluate arguments are bad input.
  const CommandResult python = run_skyrelay("--no-progress experiment --python /bin/false --collect " + (dir / "one").string());
  EXPECT_EQ(python.exit_code, 2) << python.output;
  EXPECT_NE(python.output.find("--python /bin/false: cannot run the report script, which needs Python 3.11 or later "
                               "with matplotlib (exit 1)"),
            std::string::npos)
      << python.output;
  std::ofstream(dir / "fail.py") << "import sys\nprint('Traceback (most recent call last):', file=sys.stderr)\n"
                                    "sys.exit('figure 3: no data')\n";
  const CommandResult script = run_skyrelay("--no-progress experiment --report-script " + (dir / "fail.py").string() +
                                            " --collect " + (dir / "one").string());
  EXPECT_EQ(script.exit_code, 3) << script.output;
  EXPECT_TRUE(std::regex_search(script.output, std::regex("the report script .*fail\\.py failed \\(exit 1; interpreter "
                                                          ".*\\): figure 3: no data")))
      << script.output;
  EXPECT_EQ(script.output.find("Traceback"), std::string::npos) << script.output;
  const CommandResult shard = run_skyrelay(common + "--shard 3 --out " + (dir / "bad").string());
  EXPECT_EQ(shard.exit_code, 2) << shard.output;
  EXPECT_NE(shard.output.find("--shard '3': expected K/N"), std::string::npos) << shard.output;
  const CommandResult shard0 = run_skyrelay(common + "--shard 3/2 --out " + (dir / "bad").string());
  EXPECT_EQ(shard0.exit_code, 2) << shard0.output;
  // A missing option that a command cannot run without is a usage error (exit 1), as in the engine's commands.
  for (const auto& [args, message] : std::vector<std::pair<std::string, std::string>>{
           {"train --repr pca", "--out (a run folder, or --resume RUN) is required; `skyrelay train --help` lists"},
           {"train --repr pca --out " + (dir / "r").string(), "--data is required; `skyrelay train --help` lists"},
           {"evaluate --baseline random", "--out is required; `skyrelay evaluate --help` lists"},
           {"evaluate --baseline random --out " + (dir / "e.json").string(), "--data (with --baseline, the dataset"},
           {"experiment", "--out (an experiment folder, or --collect DIR) is required; `skyrelay experiment --help`"}}) {
    const CommandResult r = run_skyrelay("--no-progress " + args);
    EXPECT_EQ(r.exit_code, 1) << args << ": " << r.output;
    EXPECT_NE(r.output.find(message), std::string::npos) << args << ": " << r.output;
  }
  EXPECT_FALSE(fs::exists(dir / "r"));
  const CommandResult neither = run_skyrelay("--no-progress evaluate --out " + (dir / "e.json").string());
  EXPECT_EQ(neither.exit_code, 2) << neither.output;
  EXPECT_NE(neither.output.find("give exactly one of --run RUN and --baseline NAME"), std::string::npos) << neither.output;

  // Standing oracle scores 1 and no policy more, in the collected summary too.
  std::istringstream in(read_file_bytes(dir / "one" / "summary.csv"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.find(",normalised_return,") == std::string::npos) continue;
    const auto parts = [&] {
      std::vector<std::string> f;
      std::stringstream ss(line);
      std::string x;
      while (std::getline(ss, x, ',')) f.push_back(x);
      return f;
    }();
    if (parts[5] == "nan") continue;
    if (parts[0] == "oracle-standing") {
      EXPECT_EQ(parts[5], "1") << line;
    }
    EXPECT_LE(std::stod(parts[7]), 1.0) << line;
  }
}

}  // namespace
}  // namespace skyrelay::test
