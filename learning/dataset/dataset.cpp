#include "dataset/dataset.h"

#include <fcntl.h>
#include <unistd.h>

#include <nlohmann/json.hpp>
#include <toml++/toml.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <chrono>
#include <cmath>
#include <numeric>
#include <optional>
#include <sstream>

#include "core/error.h"
#include "core/provenance.h"
#include "core/parallel.h"
#include "core/version.h"
#include "relay/csfub.h"
#include "dataset/hdf5_file.h"
#include "relay/mobility.h"
#include "relay/random.h"

namespace skyrelay::dataset {
namespace {
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::string num(double v) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  std::string s(buf, r.ptr);
  if (s.find_first_of(".eEn") == std::string::npos) s += ".0";  // a TOML float
  return s;
}

/// Episode k's generator.
SplitMix64 episode_rng(std::uint64_t seed, long long k) { return keyed_rng(seed, static_cast<std::uint64_t>(k)); }

/// Rows of one episode, as written.
struct EpisodeRows {
  long long index = 0;
  int steps = 0;
  std::uint8_t policy = 0;
  std::vector<std::uint16_t> observations;
  std::vector<std::uint8_t> actions;
  std::vector<std::int8_t> actions_vec, terminals, timeouts;
  std::vector<float> rewards;
  std::vector<std::int32_t> served, csfub, episode, t;
  std::vector<std::uint8_t> policy_col;
  std::vector<double> uav_pos, user_pos;
  DatasetTimings timings;
};

struct EpisodeInputs {
  const RelayWorld& world;
  const ExactCsfub& exact;
  const ObservationBuilder& builder;
  const DatasetConfig& config;
  Progress* progress;
};

BehaviourKind draw_policy(const PolicyMix& mix, double u) {
  double acc = 0;
  int last = 0;
  for (int k = 0; k < kBehaviourCount; ++k) {
    if (mix.weights[k] <= 0) continue;
    last = k;
    acc += mix.weights[k];
    if (u < acc) return static_cast<BehaviourKind>(k);
  }
  return static_cast<BehaviourKind>(last);  // u within rounding of 1
}

EpisodeRows run_episode(const EpisodeInputs& in, long long k, int steps) {
  const Scenario& s = in.world.scenario();
  const std::size_t dim = in.builder.layout().dim;
  const int U = s.users.count;
  EpisodeRows ep;
  ep.index = k;
  ep.steps = steps;
  SplitMix64 rng = episode_rng(in.config.seed, k);
  const std::uint64_t users_seed = rng.next();  // dataset_users_seed(seed, k)
  const BehaviourKind kind = draw_policy(in.config.policies, rng.uniform());
  const std::uint64_t policy_seed = rng.next();
  ep.policy = static_cast<std::uint8_t>(kind);

  auto t0 = Clock::now();
  const UserTrajectories users = generate_user_trajectories(s, in.world.terrain(), users_seed, steps);
  ep.timings.users_s += since(t0);
  auto policy = make_behaviour_policy(kind, in.config.behaviour);
  policy->reset(policy_seed);
  Simulator sim(in.world, users);

  const std::size_t n = static_cast<std::size_t>(steps);
  ep.observations.resize(n * dim);
  ep.actions.resize(n);
  ep.actions_vec.resize(n * 3);
  ep.terminals.assign(n, 0);
  ep.timeouts.assign(n, 0);
  ep.timeouts[n - 1] = 1;
  ep.rewards.resize(n);
  ep.served.resize(n);
  ep.csfub.resize(n);
  ep.episode.assign(n, static_cast<std::int32_t>(k));
  ep.t.resize(n);
  ep.policy_col.assign(n, ep.policy);
  ep.uav_pos.resize(n * 3);
  ep.user_pos.resize(n * static_cast<std::size_t>(U) * 3);

  t0 = Clock::now();
  LinkSnapshot links = sim.observe();
  ep.timings.step_s += since(t0);
  t0 = Clock::now();
  CsfubResult bound = in.exact.evaluate(sim.users_now(), links);
  ep.timings.bound_s += since(t0);
  int last_action = kHoverAction;
  std::vector<float> obs(dim);
  for (int t = 0; t < steps; ++t) {
    const std::size_t i = static_cast<std::size_t>(t);
    t0 = Clock::now();
    in.builder.build_stored(sim.uav(), sim.users_now(), links, last_action, obs, ep.observations.data() + i * dim);
    ep.timings.observation_s += since(t0);

    ep.uav_pos[3 * i] = links.uav.e_m;
    ep.uav_pos[3 * i + 1] = links.uav.n_m;
    ep.uav_pos[3 * i + 2] = links.uav.z_m;
    const auto now = sim.users_now();
    for (int u = 0; u < U; ++u) {
      double* p = ep.user_pos.data() + (i * U + u) * 3;
      p[0] = now[u].e_m;
      p[1] = now[u].n_m;
      p[2] = now[u].z_m;
    }

    t0 = Clock::now();
    const int a = policy->act(obs, PolicyState{in.world, sim, links, bound, last_action});
    ep.timings.policy_s += since(t0);
    SKYRELAY_CHECK(a >= 0 && a < kActionCount, std::string(policy->name()) + " returned action " + std::to_string(a));

    t0 = Clock::now();
    links = sim.step(a);
    ep.timings.step_s += since(t0);
    t0 = Clock::now();
    bound = in.exact.evaluate(sim.users_now(), links);
    ep.timings.bound_s += since(t0);

    SKYRELAY_CHECK(links.served <= bound.n_star, "N_srv(t+1) <= N*(t+1)");
    const float r = static_cast<float>(links.served) / static_cast<float>(std::max(bound.n_star, 1));
    SKYRELAY_CHECK(r >= 0.0f && r <= 1.0f, "reward in [0, 1], got " + std::to_string(r));
    const auto v = action_vector(a);
    ep.actions[i] = static_cast<std::uint8_t>(a);
    for (int d = 0; d < 3; ++d) ep.actions_vec[3 * i + d] = static_cast<std::int8_t>(v[d]);
    ep.rewards[i] = r;
    ep.served[i] = links.served;
    ep.csfub[i] = bound.n_star;
    ep.t[i] = t;
    last_action = a;
    if ((t + 1) % 100 == 0 || t + 1 == steps) progress_advance(in.progress, static_cast<std::size_t>(t % 100 + 1));
  }
  return ep;
}

/// Rows per observation chunk: the largest divisor of the episode length whose chunk
/// stays within 1 MiB, so that complete episodes never share a chunk with later rows
/// (a resumed run never rewrites a chunk of a complete episode). If that divisor is
/// tiny (a prime episode length), chunks of ~1 MiB regardless.
hsize_t observation_chunk_rows(int steps, std::size_t dim) {
  const std::size_t row_bytes = dim * 2, max_rows = std::max<std::size_t>(1, (1u << 20) / row_bytes);
  std::size_t best = 1;
  for (std::size_t d = 1; d <= std::min<std::size_t>(max_rows, static_cast<std::size_t>(steps)); ++d)
    if (steps % d == 0) best = d;
  if (best < 8 && max_rows >= 8) best = std::min<std::size_t>(max_rows, static_cast<std::size_t>(steps));
  return best;
}

/// The dataset's columns in file order.
struct Columns {
  h5::Id f16 = h5::float16_type(), boolean = h5::bool_type();
  std::vector<h5::ColumnSpec> specs;
  std::vector<h5::Column> cols;

  Columns(std::size_t dim, int users, int steps, int deflate) {
    const hsize_t T = static_cast<hsize_t>(steps);
    auto add = [&](std::string name, hid_t type, std::vector<hsize_t> inner, hsize_t chunk) {
      specs.push_back({std::move(name), type, std::move(inner), chunk, deflate});
    };
    add("observations", f16.get(), {dim}, observation_chunk_rows(steps, dim));
    add("actions", H5T_STD_U8LE, {}, T);
    add("actions_vec", H5T_STD_I8LE, {3}, T);
    add("rewards", H5T_IEEE_F32LE, {}, T);
    add("terminals", boolean.get(), {}, T);
    add("timeouts", boolean.get(), {}, T);
    add("infos/served", H5T_STD_I32LE, {}, T);
    add("infos/csfub", H5T_STD_I32LE, {}, T);
    add("infos/uav_pos", H5T_IEEE_F64LE, {3}, T);
    add("infos/user_pos", H5T_IEEE_F64LE, {static_cast<hsize_t>(users), 3}, T);
    add("infos/policy", H5T_STD_U8LE, {}, T);
    add("infos/episode", H5T_STD_I32LE, {}, T);
    add("infos/t", H5T_STD_I32LE, {}, T);
  }
  void create(h5::File& f) {
    for (const auto& s : specs) cols.push_back(h5::Column::create(f, s));
  }
  void open(h5::File& f) {
    for (const auto& s : specs) cols.push_back(h5::Column::open(f, s));
  }
  void append(const EpisodeRows& e, hsize_t first) {
    const hsize_t n = static_cast<hsize_t>(e.steps);
    const void* data[] = {e.observations.data(), e.actions.data(), e.actions_vec.data(), e.rewards.data(),
                          e.terminals.data(),    e.timeouts.data(), e.served.data(),     e.csfub.data(),
                          e.uav_pos.data(),      e.user_pos.data(), e.policy_col.data(), e.episode.data(),
                          e.t.data()};
    for (std::size_t k = 0; k < cols.size(); ++k) {
      cols[k].resize(first + n);
      cols[k].write_rows(first, n, data[k]);
    }
  }
};

std::string provenance_json(const RelayWorld& world, const ObservationCache& cache) {
  // The provenance stamp of the dataset (core/provenance.h), then what a reader wants to
  // see beside it: the scenario's name and the terrain's metadata with its attributions.
  Provenance stamp(std::string(kDatasetFormatName) + " " + std::to_string(kDatasetFormatVersion));
  stamp.add_hash("terrain", world.terrain().content_hash())
      .add_text("scenario", csfub_cache_key_text(world.scenario()))
      .add_hash("observation_cache", cache.key());
  nlohmann::ordered_json j;
  j["stamp"] = nlohmann::ordered_json::parse(stamp.json());
  j["scenario"] = world.scenario().name;
  nlohmann::ordered_json meta = nlohmann::ordered_json::object();
  for (const auto& [k, v] : world.terrain().metadata) meta[k] = v;
  j["terrain_metadata"] = meta;
  return j.dump(1);
}

void fsync_path(const fs::path& p, bool directory) {
  const int fd = ::open(p.c_str(), directory ? O_RDONLY | O_DIRECTORY : O_RDONLY);
  if (fd < 0) throw RunError(p.string() + ": cannot open for fsync");
  const int rc = ::fsync(fd);
  ::close(fd);
  if (rc != 0 && !directory) throw RunError(p.string() + ": fsync failed");
}

void check_output_dir(const fs::path& out) {
  const fs::path dir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  std::error_code ec;
  if (!fs::exists(dir, ec)) throw InputError(out.string() + ": output directory '" + dir.string() + "' does not exist");
  if (!fs::is_directory(dir, ec))
    throw InputError(out.string() + ": output directory '" + dir.string() + "' is not a directory");
}

/// Attributes a partial or final file must carry to match this run.
struct Identity {
  std::string config_toml, provenance, layout;
  std::int64_t target = 0;
};

bool matches(const h5::File& f, const Identity& id) {
  return f.has_attr("format") && f.string_attr("format") == kDatasetFormatName && f.has_attr("format_version") &&
         f.int_attr("format_version") == kDatasetFormatVersion && f.string_attr("config_toml") == id.config_toml &&
         f.string_attr("provenance") == id.provenance && f.int_attr("transitions_target") == id.target;
}

}  // namespace

PolicyMix parse_policy_mix(const std::string& text) {
  PolicyMix m;
  m.weights.fill(0.0);
  std::array<bool, kBehaviourCount> seen{};
  std::stringstream ss(text);
  std::string part;
  while (std::getline(ss, part, ',')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos)
      throw InputError("--policies: expected 'name=weight', got '" + part + "'");
    const std::string name = part.substr(0, eq), value = part.substr(eq + 1);
    int k = -1;
    for (int i = 0; i < kBehaviourCount; ++i)
      if (name == kBehaviourNames[i]) k = i;
    if (k < 0)
      throw InputError("--policies: unknown policy '" + name + "' (expected random, centroid, coverage, oracle)");
    if (seen[k]) throw InputError("--policies: policy '" + name + "' given twice");
    seen[k] = true;
    double w = 0;
    const auto r = std::from_chars(value.data(), value.data() + value.size(), w);
    if (r.ec != std::errc() || r.ptr != value.data() + value.size() || !std::isfinite(w) || w < 0)
      throw InputError("--policies: weight of '" + name + "' must be a finite number >= 0, got '" + value + "'");
    m.weights[k] = w;
  }
  const double sum = std::accumulate(m.weights.begin(), m.weights.end(), 0.0);
  if (std::abs(sum - 1.0) > 1e-6)
    throw InputError("--policies: weights sum to " + num(sum) + ", expected 1");
  return m;
}

std::string policy_mix_text(const PolicyMix& mix) {
  std::string s;
  for (int k = 0; k < kBehaviourCount; ++k) {
    if (k) s += ',';
    s += kBehaviourNames[k];
    s += '=';
    s += num(mix.weights[k]);
  }
  return s;
}

std::uint64_t dataset_users_seed(std::uint64_t seed, long long k) { return episode_rng(seed, k).next(); }

fs::path default_obs_cache_path(const fs::path& dataset_path, const std::string& scenario_name) {
  return dataset_path.parent_path() / (scenario_name + ".obscache");
}

DatasetSetup read_dataset_setup(const fs::path& path) {
  h5::silence_errors();
  h5::File f = h5::File::open(path, false);
  const std::string name = path.string();
  if (!f.has_attr("format") || f.string_attr("format") != kDatasetFormatName)
    throw InputError(name + ": not a skyrelay dataset (no format attribute '" + kDatasetFormatName + "')");
  if (f.int_attr("format_version") != kDatasetFormatVersion)
    throw InputError(name + ": dataset format version " + std::to_string(f.int_attr("format_version")) +
                     ", this skyrelay reads " + std::to_string(kDatasetFormatVersion));
  if (f.int_attr("complete_transitions") != f.int_attr("transitions_target"))
    throw InputError(name + ": incomplete dataset; finish it with --resume");
  const std::string text = f.string_attr("config_toml");
  const std::size_t split = text.find("\n[dataset]\n");
  if (split == std::string::npos) throw InputError(name + ": config_toml has no [dataset] table");
  DatasetSetup d;
  d.scenario = parse_scenario(text.substr(0, split + 1), name);
  try {
    const toml::table t = toml::parse(text.substr(split + 1));
    const auto& ds = *t["dataset"].as_table();
    DatasetConfig& c = d.config;
    c.transitions = ds["transitions"].value<long long>().value();
    c.seed = static_cast<std::uint64_t>(ds["seed"].value<long long>().value());
    c.episode_steps = static_cast<int>(ds["episode_steps"].value<long long>().value());
    c.deflate_level = static_cast<int>(ds["deflate_level"].value<long long>().value());
    for (int k = 0; k < kBehaviourCount; ++k) c.policies.weights[k] = ds["policies"][kBehaviourNames[k]].value<double>().value();
    c.behaviour.centroid_agl_m = ds["behaviour"]["centroid_agl_m"].value<double>().value();
    c.behaviour.oracle_epsilon = ds["behaviour"]["oracle_epsilon"].value<double>().value();
    c.observation.window_cells = static_cast<int>(ds["observation"]["window_cells"].value<long long>().value());
    c.observation.channels.clear();
    for (const auto& ch : *ds["observation"]["channels"].as_array()) c.observation.channels.push_back(ch.value<std::string>().value());
    c.observation.backhaul_level_step_m = ds["observation"]["backhaul_level_step_m"].value<double>().value();
  } catch (const std::exception& e) {
    throw InputError(name + ": config_toml's [dataset] tables do not parse (" + e.what() + ")");
  }
  validate_dataset_config(d.config, d.scenario);
  d.episodes = f.int_attr("complete_episodes");
  return d;
}

int resolved_episode_steps(const DatasetConfig& c, const Scenario& s) {
  return c.episode_steps < 0 ? s.uav.steps : c.episode_steps;
}

void validate_dataset_config(const DatasetConfig& c, const Scenario& s) {
  if (c.transitions <= 0)
    throw InputError("--transitions " + std::to_string(c.transitions) + ": expected a positive number of transitions");
  if (c.transitions > 2'000'000'000LL) throw InputError("--transitions " + std::to_string(c.transitions) + ": at most 2e9");
  if (c.episode_steps < -1 || c.episode_steps == 0)
    throw InputError("episode steps " + std::to_string(c.episode_steps) + ": expected 1.." +
                     std::to_string(kMaxEpisodeSteps) + " (or -1 for the scenario's uav.steps)");
  const int T = resolved_episode_steps(c, s);
  if (T < 1 || T > kMaxEpisodeSteps)
    throw InputError("episode steps " + std::to_string(T) + ": expected 1.." + std::to_string(kMaxEpisodeSteps));
  double sum = 0;
  for (double w : c.policies.weights) {
    if (!std::isfinite(w) || w < 0) throw InputError("policy weights: expected finite numbers >= 0");
    sum += w;
  }
  if (std::abs(sum - 1.0) > 1e-6) throw InputError("policy weights sum to " + num(sum) + ", expected 1");
  if (c.deflate_level < 1 || c.deflate_level > 9)
    throw InputError("deflate level " + std::to_string(c.deflate_level) + ": expected 1..9");
  if (s.users.count < 1 || s.users.count > 64) throw InputError("dataset: 1..64 users");
  validate_behaviour_config(c.behaviour);
  if (c.behaviour.centroid_agl_m < s.uav.min_agl_m || c.behaviour.centroid_agl_m > s.uav.max_agl_m)
    throw InputError("centroid altitude " + num(c.behaviour.centroid_agl_m) + " m: expected within the UAV's range " +
                     num(s.uav.min_agl_m) + ".." + num(s.uav.max_agl_m) + " m (uav.min_agl_m, uav.max_agl_m)");
  validate_observation_config(c.observation);
  const double levels = (s.uav.max_agl_m - s.uav.min_agl_m) / c.observation.backhaul_level_step_m + 1.0;
  if (levels > kMaxBackhaulLevels)
    throw InputError("backhaul level step " + num(c.observation.backhaul_level_step_m) + " m: gives " +
                     (levels < 1e15 ? std::to_string(static_cast<long long>(std::ceil(levels))) : num(levels)) +
                     " cached backhaul levels between uav.min_agl_m and uav.max_agl_m, more than " +
                     std::to_string(kMaxBackhaulLevels) + "; expected a step >= " +
                     num((s.uav.max_agl_m - s.uav.min_agl_m) / (kMaxBackhaulLevels - 1)) + " m");
}

std::string dataset_config_toml(const Scenario& scenario, const DatasetConfig& c) {
  // A terrain stack given relative to the scenario file is stored as an absolute path, so
  // the file's config reopens the same world from anywhere (read_dataset_setup).
  Scenario s = scenario;
  s.terrain.stack = scenario_stack_anywhere(s);
  std::ostringstream o;
  o << scenario_to_toml(s) << "\n[dataset]\ntransitions = " << c.transitions << "\nseed = " << c.seed
    << "\nepisode_steps = " << resolved_episode_steps(c, s) << "\ndeflate_level = " << c.deflate_level
    << "\n\n[dataset.policies]\n";
  for (int k = 0; k < kBehaviourCount; ++k) o << kBehaviourNames[k] << " = " << num(c.policies.weights[k]) << "\n";
  o << "\n[dataset.behaviour]\ncentroid_agl_m = " << num(c.behaviour.centroid_agl_m)
    << "\noracle_epsilon = " << num(c.behaviour.oracle_epsilon) << "\n\n[dataset.observation]\nwindow_cells = "
    << c.observation.window_cells << "\nchannels = [";
  for (std::size_t i = 0; i < c.observation.channels.size(); ++i) o << (i ? ", " : "") << '"' << c.observation.channels[i] << '"';
  o << "]\nbackhaul_level_step_m = " << num(c.observation.backhaul_level_step_m) << "\n";
  return o.str();
}

DatasetSummary generate_dataset(const RelayWorld& world, const DatasetConfig& c, const DatasetRunOptions& options,
                                Progress* progress) {
  const auto run_t0 = Clock::now();
  const Scenario& s = world.scenario();
  validate_dataset_config(c, s);
  if (options.out.empty()) throw InputError("dataset: no output file given");
  if (options.batch_episodes < 1) throw InputError("dataset: batch of episodes must be >= 1");
  check_output_dir(options.out);
  const fs::path out = options.out;
  const fs::path partial = fs::path(out.string() + ".partial");
  DatasetSummary sum;
  sum.obs_cache = options.obs_cache.empty() ? default_obs_cache_path(out, s.name) : options.obs_cache;
  std::error_code ec;
  const bool out_exists = fs::exists(out, ec);
  if (out_exists && !options.force && !options.resume)
    throw InputError(out.string() + ": exists; pass --force to overwrite it (or --resume to finish an interrupted run)");
  if (!out_exists && !options.force && !options.resume && fs::exists(partial, ec))
    throw InputError(partial.string() + ": an interrupted run's episodes are there; pass --resume to finish it, or "
                     "--force to start over");

  auto t0 = Clock::now();
  const ObservationCache cache =
      ObservationCache::load_or_compute(sum.obs_cache, world, c.observation, progress, &sum.cache_reused,
                                        options.obs_cache.empty() ? &sum.cache_rebuilt_because : nullptr);
  sum.timings.cache_s = since(t0);
  const ObservationBuilder builder(world, c.observation, cache);
  const std::size_t dim = builder.layout().dim;
  sum.observation_dim = dim;
  const int T = resolved_episode_steps(c, s);
  const long long N = c.transitions;
  const long long episodes = (N + T - 1) / T;
  const Identity id{dataset_config_toml(s, c), provenance_json(world, cache), builder.layout().to_json(), N};

  if (out_exists && options.resume && !options.force) {
    // A finished run: nothing to do when the file is this run's, complete.
    h5::File f = h5::File::open(out, false);
    if (!matches(f, id) || f.int_attr("complete_transitions") != N)
      throw InputError(out.string() + ": exists and is not this run's complete dataset; pass --force to overwrite it");
    sum.already_complete = true;
    sum.transitions = N;
    sum.episodes = episodes;
    sum.file_bytes = fs::file_size(out);
    return sum;
  }

  h5::silence_errors();
  Columns columns(dim, s.users.count, T, c.deflate_level);
  std::optional<h5::File> file;
  long long done_rows = 0, done_episodes = 0;
  if (options.resume && fs::exists(partial, ec)) {
    try {
      file.emplace(h5::File::open(partial, true));
    } catch (const InputError&) {
      file.reset();  // killed mid-write beyond repair: start over
      sum.restarted = true;
    }
    if (file) {
      if (!matches(*file, id))
        throw InputError(partial.string() + ": was started with another configuration or terrain; delete it or run "
                                            "without --resume");
      columns.open(*file);
      done_rows = file->int_attr("complete_transitions");
      done_episodes = file->int_attr("complete_episodes");
      SKYRELAY_CHECK(done_rows == std::min<long long>(N, done_episodes * T), "partial file's counts agree");
      for (auto& col : columns.cols) col.resize(static_cast<hsize_t>(done_rows));  // drop a torn episode
      sum.resumed_episodes = done_episodes;
    }
  }
  bool keep_partial = false;
  try {
    if (!file) {
      file.emplace(h5::File::create(partial));
      file->set_string_attr("format", kDatasetFormatName);
      file->set_int_attr("format_version", kDatasetFormatVersion);
      file->set_string_attr("skyrelay_version", kVersion);
      file->set_string_attr("config_toml", id.config_toml);
      file->set_string_attr("observation_layout", id.layout);
      file->set_string_attr("provenance", id.provenance);
      nlohmann::json names = nlohmann::json::array();
      for (const char* n : kBehaviourNames) names.push_back(n);
      file->set_string_attr("policy_names", names.dump());
      file->set_int_attr("users", s.users.count);
      file->set_int_attr("episode_steps", T);
      file->set_int_attr("transitions_target", N);
      file->set_int_attr("complete_transitions", 0);
      file->set_int_attr("complete_episodes", 0);
      columns.create(*file);
      columns.cols[10].set_string_attr("names", names.dump());
      file->flush();
    }

    const ExactCsfub exact(world);
    const EpisodeInputs in{world, exact, builder, c, progress};
    sum.new_transitions = N - done_rows;
    progress_begin(progress, "dataset", static_cast<std::size_t>(N));
    progress_advance(progress, static_cast<std::size_t>(done_rows));
    long long written_now = 0;
    while (done_episodes < episodes) {
      const long long batch = std::min<long long>(options.batch_episodes, episodes - done_episodes);
      std::vector<EpisodeRows> rows(static_cast<std::size_t>(batch));
      const long long first = done_episodes;
      parallel::for_each_index(0LL, batch, [&](long long b) {
        const long long k = first + b;
        rows[static_cast<std::size_t>(b)] = run_episode(in, k, static_cast<int>(std::min<long long>(T, N - k * T)));
      });
      for (EpisodeRows& e : rows) {
        t0 = Clock::now();
        columns.append(e, static_cast<hsize_t>(done_rows));
        done_rows += e.steps;
        ++done_episodes;
        file->set_int_attr("complete_transitions", done_rows);
        file->set_int_attr("complete_episodes", done_episodes);
        file->flush();
        sum.timings.write_s += since(t0);
        DatasetTimings& tt = sum.timings;
        tt.users_s += e.timings.users_s;
        tt.bound_s += e.timings.bound_s;
        tt.observation_s += e.timings.observation_s;
        tt.policy_s += e.timings.policy_s;
        tt.step_s += e.timings.step_s;
        e = EpisodeRows{};  // release the episode's memory
        if (options.max_new_episodes > 0 && ++written_now >= options.max_new_episodes && done_episodes < episodes) {
          keep_partial = true;
          throw RunError(out.string() + ": stopped after " + std::to_string(written_now) + " new episodes (test limit)");
        }
      }
    }
    progress_end(progress);
    t0 = Clock::now();
    columns.cols.clear();
    file->close();
    sum.timings.write_s += since(t0);
    fsync_path(partial, false);
    fs::rename(partial, out);
    fsync_path(out.parent_path().empty() ? fs::path(".") : out.parent_path(), true);
  } catch (...) {
    columns.cols.clear();
    if (file) {
      try {
        file->close();
      } catch (const Error&) {
      }
    }
    if (!keep_partial) fs::remove(partial, ec);
    throw;
  }
  sum.transitions = N;
  sum.episodes = episodes;
  sum.file_bytes = fs::file_size(out);
  sum.timings.total_s = since(run_t0);
  return sum;
}

DatasetInfo read_dataset_info(const fs::path& path) {
  h5::File f = h5::File::open(path, false);
  const std::string name = path.string();
  if (!f.has_attr("format") || f.string_attr("format") != kDatasetFormatName)
    throw InputError(name + ": not a skyrelay dataset (no format attribute '" + kDatasetFormatName + "')");
  DatasetInfo d;
  d.path = path;
  d.file_bytes = fs::file_size(path);
  d.format_version = f.int_attr("format_version");
  if (d.format_version != kDatasetFormatVersion)
    throw InputError(name + ": dataset format version " + std::to_string(d.format_version) + ", this skyrelay reads " +
                     std::to_string(kDatasetFormatVersion));
  d.skyrelay_version = f.string_attr("skyrelay_version");
  d.users = static_cast<int>(f.int_attr("users"));
  d.episode_steps = static_cast<int>(f.int_attr("episode_steps"));
  d.transitions = f.int_attr("transitions_target");
  const long long complete = f.int_attr("complete_transitions");
  if (complete != d.transitions)
    throw InputError(name + ": incomplete dataset (" + std::to_string(complete) + " of " + std::to_string(d.transitions) +
                     " transitions); finish it with --resume");
  d.layout_json = f.string_attr("observation_layout");
  d.config_toml = f.string_attr("config_toml");
  d.provenance_json = f.string_attr("provenance");
  const auto layout = nlohmann::json::parse(d.layout_json, nullptr, false);
  if (layout.is_discarded() || !layout.contains("dim")) throw InputError(name + ": observation_layout is not valid JSON");
  d.observation_dim = layout["dim"].get<std::size_t>();
  if (d.users < 1 || d.users > 64 || d.transitions < 1) throw InputError(name + ": implausible users or transitions attribute");

  Columns cols(d.observation_dim, d.users, std::max(d.episode_steps, 1), 1);
  cols.open(f);
  for (const auto& col : cols.cols)
    if (col.rows() != static_cast<hsize_t>(d.transitions))
      throw InputError(name + ": dataset '" + col.name() + "' holds " + std::to_string(col.rows()) + " rows, expected " +
                       std::to_string(d.transitions) + " (truncated)");
  const std::size_t n = static_cast<std::size_t>(d.transitions);
  std::vector<float> rewards(n);
  std::vector<std::int32_t> served(n), csfub(n), episode(n);
  std::vector<std::uint8_t> policy(n);
  cols.cols[3].read_rows(0, n, H5T_NATIVE_FLOAT, rewards.data());
  cols.cols[6].read_rows(0, n, H5T_NATIVE_INT32, served.data());
  cols.cols[7].read_rows(0, n, H5T_NATIVE_INT32, csfub.data());
  cols.cols[10].read_rows(0, n, H5T_NATIVE_UINT8, policy.data());
  cols.cols[11].read_rows(0, n, H5T_NATIVE_INT32, episode.data());
  d.reward_min = 1e300;
  d.reward_max = -1e300;
  std::array<double, kBehaviourCount> reward_sum{};
  for (std::size_t i = 0; i < n; ++i) {
    if (policy[i] >= kBehaviourCount) throw InputError(name + ": infos/policy holds an unknown index");
    d.reward_mean += rewards[i];
    d.reward_min = std::min<double>(d.reward_min, rewards[i]);
    d.reward_max = std::max<double>(d.reward_max, rewards[i]);
    d.served_mean += served[i];
    d.csfub_mean += csfub[i];
    d.gap_mean += csfub[i] - served[i];
    ++d.breakdown[static_cast<std::size_t>(classify_feasibility(csfub[i], d.users))];
    ++d.policy_transitions[policy[i]];
    reward_sum[policy[i]] += rewards[i];
    if (i == 0 || episode[i] != episode[i - 1]) {
      ++d.episodes;
      ++d.policy_episodes[policy[i]];
    }
  }
  const double dn = static_cast<double>(n);
  d.reward_mean /= dn;
  d.served_mean /= dn;
  d.csfub_mean /= dn;
  d.gap_mean /= dn;
  for (int k = 0; k < kBehaviourCount; ++k)
    d.policy_reward_mean[k] = d.policy_transitions[k] ? reward_sum[k] / static_cast<double>(d.policy_transitions[k]) : 0.0;
  return d;
}

std::string format_dataset_info(const DatasetInfo& d) {
  char buf[512];
  std::string s;
  const double n = static_cast<double>(d.transitions);
  std::snprintf(buf, sizeof buf, "%s: skyrelay dataset, format %lld, written by skyrelay %s\n", d.path.c_str(),
                static_cast<long long>(d.format_version), d.skyrelay_version.c_str());
  s += buf;
  std::snprintf(buf, sizeof buf,
                "size: %lld transitions in %lld episodes (%d steps each), %d users, observations (%lld, %zu) float16, "
                "file %.1f MB (%.0f bytes per transition)\n",
                d.transitions, d.episodes, d.episode_steps, d.users, d.transitions, d.observation_dim,
                d.file_bytes / 1e6, d.file_bytes / n);
  s += buf;
  s += "policy mix:";
  for (int k = 0; k < kBehaviourCount; ++k) {
    std::snprintf(buf, sizeof buf, "%s %s %.1f %% (%lld episodes, mean reward %.3f)", k ? "," : "", kBehaviourNames[k],
                  100.0 * d.policy_transitions[k] / n, d.policy_episodes[k], d.policy_reward_mean[k]);
    s += buf;
  }
  s += "\n";
  std::snprintf(buf, sizeof buf,
                "reward: mean %.4f, min %.4f, max %.4f; served N_srv(t+1): mean %.3f; N*(t+1): mean %.3f; gap N* - "
                "N_srv: mean %.3f\n",
                d.reward_mean, d.reward_min, d.reward_max, d.served_mean, d.csfub_mean, d.gap_mean);
  s += buf;
  std::snprintf(buf, sizeof buf, "CS-FUB breakdown of N*(t+1): full %.1f %%, partial %.1f %%, none %.1f %%\n",
                100.0 * d.breakdown[2] / n, 100.0 * d.breakdown[1] / n, 100.0 * d.breakdown[0] / n);
  s += buf;
  s += "observation layout: " + d.layout_json + "\n";
  return s;
}

}  // namespace skyrelay::dataset
