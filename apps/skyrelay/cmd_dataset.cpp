// `skyrelay dataset ...`: generate the offline-RL dataset of a scenario (HDF5, D4RL-style
// flat arrays) and summarise an existing one (`dataset info`). See docs/dataset.md.
#include <spdlog/spdlog.h>

#include <chrono>
#include <cstdio>
#include <memory>

#include "cli.h"
#include "dataset/dataset.h"
#include "relay/scenario.h"
#include "relay/world.h"

namespace skyrelay::cli {
namespace {
namespace fs = std::filesystem;

/// Options of `dataset` (generation). The arrays depend on `config` and the scenario only.
struct DatasetCommandOptions {
  std::string scenario = kDefaultScenarioName;  ///< scenario file or built-in name
  std::string out;                              ///< HDF5 output
  std::string policies = dataset::policy_mix_text(dataset::PolicyMix{});  ///< behaviour mix per episode
  dataset::DatasetConfig config;                ///< everything else that shapes the arrays
  dataset::DatasetRunOptions run;               ///< resume, force, cache path, batching
  std::string obs_cache;                        ///< observation cache file
};

/// Options of `dataset info`.
struct InfoCommandOptions {
  std::string file;  ///< dataset to summarise
};

void add_dataset_info(CLI::App& parent) {
  auto o = std::make_shared<InfoCommandOptions>();
  CLI::App* cmd = parent.add_subcommand(
      "info", "Summarise a dataset: sizes, policy mix, reward and served statistics, the CS-FUB breakdown, and the "
              "observation layout");
  cmd->add_option("file", o->file, "Dataset (HDF5) written by 'skyrelay dataset'")->required();
  cmd->callback([o] { std::fputs(dataset::format_dataset_info(dataset::read_dataset_info(o->file)).c_str(), stdout); });
}

void add_dataset(CLI::App& root) {
  auto o = std::make_shared<DatasetCommandOptions>();
  CLI::App* cmd = add_family(root, "dataset");
  cmd->footer("Episodes under a seeded mix of behaviour policies, rewards N_srv / N* (exact CS-FUB), observations "
              "from cached rasters, D4RL-style HDF5 (docs/dataset.md); 'dataset info FILE' summarises one.");
  cmd->require_subcommand(0, 1);
  cmd->add_option("--scenario", o->scenario, "Scenario TOML file, or a built-in name");
  cmd->add_option("--transitions", o->config.transitions, "Transitions N (rows)");
  cmd->add_option("--seed", o->config.seed, "Seed; episode k draws everything from (seed, k)")->check(non_negative_integer());
  cmd->add_option("--episode-steps", o->config.episode_steps, "Steps per episode (-1: the scenario's uav.steps)");
  cmd->add_option("--policies", o->policies, "Behaviour mix per episode, 'name=weight,...' summing to 1 "
                                             "(random, centroid, coverage, oracle)");
  cmd->add_option("--centroid-agl", o->config.behaviour.centroid_agl_m, "Centroid tracking: preferred altitude, m AGL");
  cmd->add_option("--oracle-epsilon", o->config.behaviour.oracle_epsilon,
                  "Oracle-assisted: probability of a random action per step");
  cmd->add_option("--window-cells", o->config.observation.window_cells, "Observation window side, region cells");
  cmd->add_option("--channels", o->config.observation.channels,
                  "Map channels in order (terrain, landcover, access, backhaul, users)")
      ->delimiter(',');
  cmd->add_option("--backhaul-step", o->config.observation.backhaul_level_step_m,
                  "Altitude spacing of the cached backhaul rasters, m");
  cmd->add_option("--deflate", o->config.deflate_level, "Deflate level of every array (1-9)");
  cmd->add_option("--out", o->out, "HDF5 output, required (written as <out>.partial, renamed on success)");
  cmd->add_option("--obs-cache", o->obs_cache, "Observation cache file (default: <scenario name>.obscache beside --out)");
  cmd->add_option("--batch-episodes", o->run.batch_episodes, "Episodes generated in parallel per batch");
  cmd->add_flag("--resume", o->run.resume, "Continue <out>.partial of an interrupted run from its last complete episode");
  cmd->add_flag("--force", o->run.force, "Overwrite an existing --out");
  add_dataset_info(*cmd);
  cmd->callback([o, cmd] {
    if (!cmd->get_subcommands().empty()) return;  // `dataset info`
    if (o->out.empty()) throw CLI::RequiredError("--out");
    const Scenario s = load_scenario(find_scenario_file(o->scenario));
    o->config.policies = dataset::parse_policy_mix(o->policies);
    dataset::validate_dataset_config(o->config, s);
    o->run.out = o->out;
    o->run.obs_cache = o->obs_cache;
    require_distinct_outputs({{"--out", o->out}, {"--obs-cache", o->obs_cache}}, scenario_input_files(s));
    probe_outputs({{"--out", o->out}});
    // --obs-cache only where it is to be built: an existing cache is read, and its own errors say more.
    if (std::error_code ec; !o->obs_cache.empty() && !std::filesystem::exists(o->obs_cache, ec))
      probe_outputs({{"--obs-cache", o->obs_cache}});
    if (fs::exists(o->run.out) && !o->run.force && !o->run.resume)
      throw InputError(o->out + ": exists; pass --force to overwrite it (or --resume to finish an interrupted run)");
    TerrainStack t = resolve_scenario_terrain(s, progress());
    const RelayWorld world(s, std::move(t));
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = dataset::generate_dataset(world, o->config, o->run, progress());
    if (r.already_complete) {
      spdlog::info("dataset: {} is already complete ({} transitions)", o->out, r.transitions);
      return;
    }
    const double wall = seconds_since(t0);
    const auto& tm = r.timings;
    const double per = 1e6 / static_cast<double>(std::max(r.new_transitions, 1LL));
    spdlog::info("dataset: {} transitions in {} episodes{} -> {} ({:.1f} MB, {} dims), {:.1f} s, {:.0f} transitions/s",
                 r.transitions, r.episodes,
                 r.resumed_episodes ? fmt::format(" ({} resumed)", r.resumed_episodes) : std::string(), o->out,
                 r.file_bytes / 1e6, r.observation_dim, wall, r.new_transitions / std::max(wall, 1e-9));
    spdlog::info("dataset: observation cache {} {} ({:.2f} s); per transition (worker time): bound {:.0f} us, "
                 "observation {:.0f} us, policy {:.0f} us, step {:.0f} us, users {:.0f} us; write {:.0f} us (wall)",
                 r.cache_reused ? "loaded from" : "built into", r.obs_cache.string(), tm.cache_s, tm.bound_s * per,
                 tm.observation_s * per, tm.policy_s * per, tm.step_s * per, tm.users_s * per, tm.write_s * per);
    if (!r.cache_rebuilt_because.empty())
      spdlog::warn("dataset: rebuilt the observation cache {}: {}", r.obs_cache.string(), r.cache_rebuilt_because);
    if (r.restarted) spdlog::warn("dataset: the partial file of the interrupted run was unreadable; started over");
  });
}

}  // namespace

void add_dataset_commands(CLI::App& root) { add_dataset(root); }
}  // namespace skyrelay::cli
