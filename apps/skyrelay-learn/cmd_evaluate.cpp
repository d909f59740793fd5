// `skyrelay evaluate` and `skyrelay experiment` (docs/evaluation.md).
#include <spdlog/spdlog.h>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include <memory>
#include <optional>

#include "cli.h"
#include "core/atomic_file.h"
#include "core/error.h"
#include "dataset/dataset.h"
#include "eval/evaluate.h"
#include "relay/scenario.h"
#include "eval/experiment.h"
#include "learn_commands.h"
#include "rl/learned_policy.h"
#include "rl/train.h"

namespace skyrelay::cli {
namespace {
namespace fs = std::filesystem;

/// The report script installed beside this program (the build copies it there).
fs::path default_report_script() {
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path("experiment_report.py") : exe.parent_path() / "experiment_report.py";
}

struct EvaluateOptions {
  std::string run, baseline, data, out;
  int episodes = 10;
  int steps = -1;  ///< -1: the dataset scenario's uav.steps
  std::uint64_t seed = 0;  ///< held-out episode seed, where seed_given
  bool seed_given = false;  ///< else the run's training seed (1 for baselines)
};

void run_evaluate(const EvaluateOptions& o) {
  if (o.run.empty() == o.baseline.empty()) throw InputError("evaluate: give exactly one of --run RUN and --baseline NAME");
  if (o.out.empty()) throw CLI::RequiredError("--out");  // a usage error (exit 1)
  validate_steps_option(o.steps);
  std::string data = o.data;
  std::uint64_t seed = o.seed_given ? o.seed : 1;
  if (!o.run.empty()) {
    const rl::TrainConfig c = rl::load_run_config(o.run);
    if (data.empty()) data = c.data;
    if (!o.seed_given) seed = static_cast<std::uint64_t>(c.seed);
  }
  if (data.empty()) throw CLI::RequiredError("--data (with --baseline, the dataset the episodes are held out from)");
  {  // --out may not land on anything the evaluation reads, nor on the run's files
    std::vector<FileFlag> inputs{{"--data", data}};
    const dataset::DatasetSetup setup = dataset::read_dataset_setup(data);
    for (auto& input : scenario_input_files(setup.scenario)) inputs.push_back(std::move(input));
    inputs.emplace_back("the observation cache", eval::eval_obs_cache_path(data, setup).string());
    if (!o.run.empty())
      for (const char* f : {"config.toml", "cql.ckpt", "encoder.ckpt", "encoded.ckpt", "train.csv"})
        inputs.emplace_back("--run's " + std::string(f), (std::filesystem::path(o.run) / f).string());
    require_usable_outputs({{"--out", o.out}}, inputs);
  }
  std::optional<rl::LearnedPolicy> policy;
  if (!o.run.empty()) {
    policy.emplace(o.run);
    policy->check_dataset(dataset::read_dataset_info(data));  // --data may name another dataset than the run's
    if (policy->trained_steps() < policy->planned_steps())
      spdlog::warn("evaluate: {} stopped at CQL step {} of {} ('skyrelay train --resume {}' continues it)", o.run,
                   policy->trained_steps(), policy->planned_steps(), o.run);
  }
  const auto ew = eval::open_eval_world(data, {}, progress());
  if (!ew->cache_rebuilt_because.empty())
    spdlog::warn("evaluate: rebuilt the dataset's observation cache: {}", ew->cache_rebuilt_because);
  const auto seeds = eval::held_out_user_seeds(ew->setup, o.episodes, seed);
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<eval::EvalEpisode> episodes;
  std::string name;
  if (policy) {
    name = policy->name();
    episodes = eval::evaluate_policy(*ew, *policy, seeds, seed, o.steps, progress());
  } else {
    name = o.baseline;
    episodes = eval::evaluate_baseline(*ew, o.baseline, seeds, seed, o.steps, progress());
  }
  const double s = seconds_since(t0);
  nlohmann::json run = {{"run", o.run}, {"baseline", o.baseline}, {"data", data}, {"eval_seed", seed}, {"eval_s", s}};
  if (policy) {
    run["trained_steps"] = policy->trained_steps();
    run["planned_steps"] = policy->planned_steps();
  }
  write_file_atomic(o.out, eval::evaluation_json(name, episodes, run.dump()) + "\n");
  for (const auto& [k, v] : eval::run_metrics(episodes)) spdlog::info("evaluate: {} = {:.4g}", k, v);
  spdlog::info("evaluate: {} episodes of {} steps in {:.1f} s -> {}", episodes.size(),
               o.steps < 0 ? ew->world->scenario().uav.steps : o.steps, s, o.out);
}

void add_evaluate(CLI::App& root) {
  auto o = std::make_shared<EvaluateOptions>();
  CLI::App* cmd = add_family(root, "evaluate");
  cmd->footer("Runs a trained policy (or a baseline) greedily in the simulator of its dataset's scenario, exact CS-FUB "
              "at every step, on held-out user trajectories, and writes the per-episode and mean metrics as JSON "
              "(docs/evaluation.md). Baselines: random, centroid, coverage, oracle, oracle-steer, oracle-standing.");
  cmd->add_option("--run", o->run, "Training run folder (from 'skyrelay train')");
  cmd->add_option("--baseline", o->baseline, "Evaluate this baseline instead of a run");
  cmd->add_option("--data", o->data, "Dataset whose scenario and episodes are used (default: the run's)");
  cmd->add_option("--episodes", o->episodes, "Held-out episodes E")->capture_default_str();
  cmd->add_option("--steps", o->steps, "Steps per episode (-1: the dataset scenario's uav.steps)")->capture_default_str();
  cmd->add_option("--seed", o->seed, "Seed of the held-out episodes [default: the run's training seed; 1 for baselines]")
      ->check(non_negative_integer());
  cmd->add_option("--out", o->out, "Output JSON (written atomically)");
  cmd->callback([o, cmd] {
    o->seed_given = cmd->count("--seed") > 0;
    run_evaluate(*o);
  });
}

struct ExperimentCommandOptions {
  ExperimentCommandOptions() { run.python = SKYRELAY_REPORT_PYTHON; }
  std::string profile = "quick";
  int seeds = 0;
  std::string shard = "1/1";
  std::string out, collect;
  bool prepare = false;
  eval::ExperimentOptions run;
};

void run_experiment_command(ExperimentCommandOptions& o) {
  eval::ExperimentOptions run = o.run;
  if (run.report_script.empty()) run.report_script = default_report_script();
  const auto notify = [](const std::string& m) { spdlog::info("{}", m); };
  if (!o.collect.empty()) {
    eval::collect_experiment(o.collect, run, notify);
    return;
  }
  if (o.out.empty()) throw CLI::RequiredError("--out (an experiment folder, or --collect DIR)");
  if (o.seeds < 0 || o.seeds > eval::kMaxExperimentSeeds)
    throw InputError("--seeds " + std::to_string(o.seeds) + ": expected a number of seeds 1.." +
                     std::to_string(eval::kMaxExperimentSeeds) + " (0: the profile's)");
  eval::ExperimentProfile p = eval::profile_named(o.profile);
  if (o.seeds > 0) p.seeds = o.seeds;
  const auto slash = o.shard.find('/');
  try {
    if (slash == std::string::npos) throw std::invalid_argument("no slash");
    std::size_t a = 0, b = 0;
    run.shard_index = std::stoi(o.shard.substr(0, slash), &a);
    run.shard_count = std::stoi(o.shard.substr(slash + 1), &b);
    if (a != slash || b != o.shard.size() - slash - 1) throw std::invalid_argument("trailing text");
  } catch (const std::exception&) {
    throw InputError("--shard '" + o.shard + "': expected K/N, e.g. 2/4");
  }
  run.out = o.out;
  run.prepare_only = o.prepare;
  const eval::ExperimentSummary s = eval::run_experiment(p, run, progress(), notify);
  spdlog::info("experiment: {} jobs run, {} were done before, in {:.1f} s{}", s.jobs_run, s.jobs_done_before, s.seconds,
               run.shard_count > 1 ? "; 'skyrelay experiment --collect " + o.out + "' merges the shards" : "");
}

void add_experiment(CLI::App& root) {
  auto o = std::make_shared<ExperimentCommandOptions>();
  CLI::App* cmd = add_family(root, "experiment");
  cmd->footer("Generates one dataset, trains CQL on every representation x latent size x seed, evaluates each run and "
              "the baselines on held-out episodes, then writes results.csv, summary.csv (mean, bootstrap 95 % CI), the "
              "figures and REPORT.md with the claims table (docs/evaluation.md). Resumes: finished jobs are kept. "
              "Profiles: quick (about 30 min on 2 cores, 5 seeds), paper (the paper's sizes), or a TOML file.");
  cmd->add_option("--profile", o->profile, "quick, paper, or a profile TOML file")->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Training seeds (0: the profile's)")->capture_default_str();
  cmd->add_option("--shard", o->shard, "Run every N-th job, starting at the K-th: K/N")->capture_default_str();
  cmd->add_option("--out", o->out, "Experiment folder (created; resumed when it holds this profile)");
  cmd->add_option("--collect", o->collect, "Merge the finished jobs of this folder into CSVs, figures and REPORT.md");
  cmd->add_flag("--prepare", o->prepare, "Only generate the dataset (shards sharing one folder run this first)");
  cmd->add_option("--python", o->run.python, "Python with matplotlib for the figures and REPORT.md")->capture_default_str();
  cmd->add_option("--report-script", o->run.report_script, "Figure and report script (default: beside this program)");
  cmd->callback([o] { run_experiment_command(*o); });
}

}  // namespace

void add_evaluate_commands(CLI::App& root) {
  add_evaluate(root);
  add_experiment(root);
}

}  // namespace skyrelay::cli
