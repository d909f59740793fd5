#pragma once
// The evaluator (DESIGN.md section 8, docs/evaluation.md): a policy runs in the relay
// simulator of a dataset's scenario, in exact mode (fresh rays for N*(t) at every step),
// on held-out user trajectories (seeds never used by the dataset), and every episode's
// trace goes through eval/metrics.h. Learned and behaviour policies take the same path;
// the standing oracle (the UAV placed at p*(t) at every step) calibrates it.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "core/progress.h"
#include "dataset/dataset.h"
#include "dataset/observation.h"
#include "dataset/policy.h"
#include "eval/metrics.h"
#include "relay/csfub.h"
#include "relay/world.h"

namespace skyrelay::eval {

/// The simulator of a dataset: its scenario's world, the exact bound and the observation
/// builder with the dataset's layout (so learned policies see what they were trained on).
struct EvalWorld {
  dataset::DatasetSetup setup;
  std::unique_ptr<RelayWorld> world;
  std::unique_ptr<ExactCsfub> exact;
  std::unique_ptr<dataset::ObservationCache> cache;
  std::unique_ptr<dataset::ObservationBuilder> builder;
  std::string cache_rebuilt_because;  ///< why the default-path observation cache was built again, or empty
};

/// The observation cache open_eval_world uses: `obs_cache`, or by default the dataset's,
/// "<scenario name>.obscache" beside it.
std::filesystem::path eval_obs_cache_path(const std::filesystem::path& dataset_path, const dataset::DatasetSetup& setup,
                                          const std::filesystem::path& obs_cache = {});

/// Opens the world of the dataset at `dataset_path` (read_dataset_setup, then the
/// scenario's terrain). The observation cache is loaded from `obs_cache` (default: the
/// dataset's, "<scenario name>.obscache" beside it), or computed and written there; a
/// default one that cannot be used (one of another build, say) is computed again, and
/// cache_rebuilt_because says why. InputError for a bad dataset or terrain, or a bad cache
/// at a named `obs_cache`.
std::unique_ptr<EvalWorld> open_eval_world(const std::filesystem::path& dataset_path,
                                           const std::filesystem::path& obs_cache = {}, Progress* progress = nullptr);

/// `episodes` user-trajectory seeds drawn from `eval_seed`, none of them a seed of the
/// dataset's own episodes (dataset::dataset_users_seed for its episode count).
std::vector<std::uint64_t> held_out_user_seeds(const dataset::DatasetSetup& setup, int episodes, std::uint64_t eval_seed);

/// One evaluated episode.
struct EvalEpisode {
  std::uint64_t users_seed = 0;
  EpisodeTrace trace;
  EpisodeMetrics metrics;
};

/// Runs `policy` greedily (as it acts) for one episode per seed of `user_seeds`, each of
/// `steps` steps (-1: the scenario's uav.steps), the UAV starting at the scenario's start.
/// Episode k resets the policy with a seed of its own, drawn from (policy_seed, k) by
/// keyed_rng. Observations are float16-rounded as the dataset stores them. RunError if the policy returns an action outside 0..26.
std::vector<EvalEpisode> evaluate_policy(const EvalWorld& w, dataset::Policy& policy,
                                         std::span<const std::uint64_t> user_seeds, std::uint64_t policy_seed,
                                         int steps = -1, Progress* progress = nullptr);

/// The standing oracle: at every step the UAV stands at p*(t) of the bound over P_t and
/// its previous position (it stays where N*(t) = 0 or p* is its own position). Its N_srv(t)
/// is N*(t) by construction, checked at every step (RunError otherwise).
std::vector<EvalEpisode> evaluate_standing_oracle(const EvalWorld& w, std::span<const std::uint64_t> user_seeds,
                                                  int steps = -1, Progress* progress = nullptr);

/// The baselines the evaluator runs beside learned policies, by name: the four behaviour
/// policies (random, centroid, coverage, oracle: oracle-assisted with the dataset's
/// epsilon), "oracle-steer" (the moving oracle-assisted policy without random actions)
/// and "oracle-standing" (evaluate_standing_oracle).
inline constexpr const char* kBaselineNames[] = {"random", "centroid", "coverage", "oracle", "oracle-steer",
                                                 "oracle-standing"};

/// Evaluates the baseline `name` (one of kBaselineNames; InputError otherwise).
std::vector<EvalEpisode> evaluate_baseline(const EvalWorld& w, const std::string& name,
                                           std::span<const std::uint64_t> user_seeds, std::uint64_t policy_seed,
                                           int steps = -1, Progress* progress = nullptr);

/// Metric names of a run, in the order results.csv lists them, and their values: the
/// mean over the run's episodes (normalised return and ratio over episodes where N* > 0
/// at some step; time-to-feasible over episodes where it was reached, with the reached
/// share of achievable episodes beside it).
std::vector<std::pair<std::string, double>> run_metrics(std::span<const EvalEpisode> episodes);

/// JSON of an evaluation (what `skyrelay evaluate --out` writes): the run, its episodes'
/// seeds and metrics, and run_metrics.
std::string evaluation_json(const std::string& policy_name, std::span<const EvalEpisode> episodes,
                            const std::string& extra_json_fields = {});

}  // namespace skyrelay::eval
