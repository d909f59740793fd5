#pragma once
// `skyrelay experiment` (docs/evaluation.md): one dataset, then every representation x
// latent size x seed trained and evaluated, the baselines evaluated on the same held-out
// episodes, and the results collected into CSVs, figures and REPORT.md.
//
// Layout of an experiment folder:
//   profile.toml             the resolved profile (a folder holds one experiment)
//   data/dataset.h5          the dataset (and its observation cache)
//   runs/<job>/              one job: the training run (learned methods) and eval.json,
//                            written last and atomically; a job with eval.json is done
//   results.csv, episodes.csv, summary.csv, timings.csv, fig*.png, REPORT.md  (collect)
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/progress.h"

namespace skyrelay::eval {

/// Most training seeds of one experiment (each multiplies every job).
inline constexpr int kMaxExperimentSeeds = 1000;

/// What an experiment runs. Built-in profiles: "quick" and "paper" (profile_named).
struct ExperimentProfile {
  /// Profile name (recorded in REPORT.md).
  std::string name = "custom";
  /// Scenario TOML file or built-in name.
  std::string scenario = "lough-derg";
  /// Dataset transitions N.
  int transitions = 320'000;
  /// Dataset seed.
  int dataset_seed = 1;
  /// Steps per dataset episode (-1: the scenario's uav.steps).
  int dataset_episode_steps = -1;
  /// Representations, comma-separated (raw, pca, ae, vae).
  std::string representations = "raw,pca,ae,vae";
  /// Latent sizes d_z of pca, ae and vae, comma-separated.
  std::string latent_dims = "32,64,128";
  /// Training seeds 1..seeds; seed s also draws the held-out evaluation episodes.
  int seeds = 3;
  /// CQL gradient steps per run.
  int cql_steps = 1'000'000;
  /// AE / VAE training epochs.
  int encoder_epochs = 10;
  /// Rows the encoders are fitted on (0: every row).
  int fit_rows = 0;
  /// Evaluation episodes E per run (held-out user trajectories).
  int eval_episodes = 10;
  /// Steps per evaluation episode.
  int eval_steps = 600;
  /// Evaluate the baselines (behaviour policies and oracles) too.
  bool baselines = true;
};

template <class C, class V>
void for_each_field(C& c, V& v) {
  v.field("name", c.name, config::kPlain);
  v.field("scenario", c.scenario, config::kPlain);
  v.field("transitions", c.transitions, config::kPlain);
  v.field("dataset_seed", c.dataset_seed, config::kPlain);
  v.field("dataset_episode_steps", c.dataset_episode_steps, config::kPlain);
  v.field("representations", c.representations, config::kPlain);
  v.field("latent_dims", c.latent_dims, config::kPlain);
  v.field("seeds", c.seeds, config::kPlain);
  v.field("cql_steps", c.cql_steps, config::kPlain);
  v.field("encoder_epochs", c.encoder_epochs, config::kPlain);
  v.field("fit_rows", c.fit_rows, config::kPlain);
  v.field("eval_episodes", c.eval_episodes, config::kPlain);
  v.field("eval_steps", c.eval_steps, config::kPlain);
  v.field("baselines", c.baselines, config::kPlain);
  v.end();
}

/// The built-in profile "quick" (about 30 minutes on 2 cores, 5 seeds, small sizes) or
/// "paper" (the paper's sizes: 320k transitions, 10^6 CQL steps, 3 seeds); or the profile
/// TOML file at that path (fields as ExperimentProfile, over the "custom" defaults).
/// InputError for another name, a bad file or an invalid profile.
ExperimentProfile profile_named(const std::string& name_or_path);
/// Throws InputError unless every field is usable.
void validate_profile(const ExperimentProfile& p);
/// The resolved profile as TOML (profile.toml).
std::string profile_toml(const ExperimentProfile& p);

/// One job of the grid: a learned method (representation, latent size) or a baseline,
/// at one seed.
struct ExperimentJob {
  std::string method;   ///< "raw", "pca-64", ..., or a baseline name ("random", "oracle-standing")
  std::string repr;     ///< raw, pca, ae, vae, or "baseline"
  int latent = 0;       ///< d_z (0 for raw and baselines)
  int seed = 1;
  [[nodiscard]] std::string id() const { return method + "-s" + std::to_string(seed); }
  [[nodiscard]] bool learned() const { return repr != "baseline"; }
};
/// Every job of the profile, in a fixed order (seed-major, then methods).
std::vector<ExperimentJob> experiment_jobs(const ExperimentProfile& p);

/// How one invocation runs (none of it changes the results).
struct ExperimentOptions {
  std::filesystem::path out;
  /// Run jobs with index % shard_count == shard_index - 1 (1-based K of K/N).
  int shard_index = 1, shard_count = 1;
  /// Only generate the dataset (shards sharing one folder run this first).
  bool prepare_only = false;
  /// Collect after the jobs (an unsharded run does; shards leave it to --collect).
  bool collect = true;
  /// Python interpreter with matplotlib that draws the figures and writes REPORT.md
  /// (skyrelay-learn defaults to the one the build found, /usr/bin/python3 on Debian).
  std::string python = "python3";
  /// The figure and report script (experiment_report.py).
  std::filesystem::path report_script;
};

using Notify = std::function<void(const std::string&)>;

/// What a run did.
struct ExperimentSummary {
  int jobs_total = 0;      ///< jobs of the grid
  int jobs_in_shard = 0;   ///< of them, this shard's
  int jobs_done_before = 0;///< of the shard's, finished by an earlier invocation (skipped)
  int jobs_run = 0;        ///< run by this invocation
  double seconds = 0;
};

/// Runs (or resumes) the shard's jobs in `o.out`, after the dataset (generated when
/// missing). The folder's profile.toml must match `p` (InputError otherwise). Then, if
/// o.collect, collect_experiment.
ExperimentSummary run_experiment(const ExperimentProfile& p, const ExperimentOptions& o, Progress* progress = nullptr,
                                 const Notify& notify = {});

/// Merges the finished jobs of the experiment folder into results.csv, episodes.csv,
/// summary.csv and timings.csv, draws figure 1 (the CS-FUB map) and runs the report
/// script for the other figures and REPORT.md. InputError when a job of the grid has no
/// eval.json (naming the first missing ones).
void collect_experiment(const std::filesystem::path& out, const ExperimentOptions& o, const Notify& notify = {});

/// summary.csv's text from results.csv's rows (method, repr, latent, seed, metric, value):
/// per method and metric the seed count, mean and bootstrap 95 % CI (fixed seed).
std::string summary_csv(const std::string& results_csv);

}  // namespace skyrelay::eval
