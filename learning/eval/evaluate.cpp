#include "eval/evaluate.h"

#include <nlohmann/json.hpp>

#include <cmath>
#include <unordered_set>

#include "core/error.h"
#include "relay/mobility.h"
#include "relay/random.h"
#include "relay/simulator.h"

namespace skyrelay::eval {
namespace fs = std::filesystem;

fs::path eval_obs_cache_path(const fs::path& dataset_path, const dataset::DatasetSetup& setup, const fs::path& obs_cache) {
  return obs_cache.empty() ? dataset::default_obs_cache_path(dataset_path, setup.scenario.name) : obs_cache;
}

std::unique_ptr<EvalWorld> open_eval_world(const fs::path& dataset_path, const fs::path& obs_cache, Progress* progress) {
  auto w = std::make_unique<EvalWorld>();
  w->setup = dataset::read_dataset_setup(dataset_path);
  w->world = open_relay_world(w->setup.scenario, progress);
  w->exact = std::make_unique<ExactCsfub>(*w->world);
  const fs::path cache_path = eval_obs_cache_path(dataset_path, w->setup, obs_cache);
  w->cache = std::make_unique<dataset::ObservationCache>(
      dataset::ObservationCache::load_or_compute(cache_path, *w->world, w->setup.config.observation, progress, nullptr,
                                                 obs_cache.empty() ? &w->cache_rebuilt_because : nullptr));
  w->builder = std::make_unique<dataset::ObservationBuilder>(*w->world, w->setup.config.observation, *w->cache);
  return w;
}

std::vector<std::uint64_t> held_out_user_seeds(const dataset::DatasetSetup& setup, int episodes, std::uint64_t eval_seed) {
  if (episodes < 1) throw InputError("evaluation: episodes must be >= 1");
  std::unordered_set<std::uint64_t> used;
  for (long long k = 0; k < setup.episodes; ++k) used.insert(dataset::dataset_users_seed(setup.config.seed, k));
  // A stream of its own: the evaluation seed mixed with a constant no dataset seed uses.
  SplitMix64 rng(SplitMix64(eval_seed ^ 0x6576616C75617465ull).next());
  std::vector<std::uint64_t> seeds;
  while (static_cast<int>(seeds.size()) < episodes) {
    const std::uint64_t s = rng.next();
    if (!used.count(s)) {
      seeds.push_back(s);
      used.insert(s);
    }
  }
  return seeds;
}

namespace {

int resolve_steps(const EvalWorld& w, int steps) {
  const int T = steps < 0 ? w.world->scenario().uav.steps : steps;
  if (T < 1 || T > kMaxEpisodeSteps)
    throw InputError("evaluation: episode steps " + std::to_string(T) + ": expected 1.." +
                     std::to_string(kMaxEpisodeSteps));
  return T;
}

EvalEpisode finish(std::uint64_t seed, EpisodeTrace&& trace) {
  EvalEpisode e;
  e.users_seed = seed;
  e.metrics = episode_metrics(trace);
  e.trace = std::move(trace);
  return e;
}

}  // namespace

std::vector<EvalEpisode> evaluate_policy(const EvalWorld& w, dataset::Policy& policy,
                                         std::span<const std::uint64_t> user_seeds, std::uint64_t policy_seed, int steps,
                                         Progress* progress) {
  const RelayWorld& world = *w.world;
  const int T = resolve_steps(w, steps);
  const std::size_t dim = w.builder->layout().dim;
  std::vector<float> obs(dim);
  std::vector<EvalEpisode> out;
  for (std::size_t k = 0; k < user_seeds.size(); ++k) {
    const UserTrajectories users = generate_user_trajectories(world.scenario(), world.terrain(), user_seeds[k], T);
    // Episode k's own stream (seed s's episode k + 1 is not seed s + 1's episode k), salted
    // apart from the dataset's episode generators of the same seed.
    policy.reset(keyed_rng(policy_seed ^ 0x706F6C6963792D65ull, k).next());
    Simulator sim(world, users);
    LinkSnapshot links = sim.observe();
    CsfubResult bound = w.exact->evaluate(sim.users_now(), links);
    EpisodeTrace tr;
    tr.users = world.scenario().users.count;
    tr.served.reserve(static_cast<std::size_t>(T));
    tr.n_star.reserve(static_cast<std::size_t>(T));
    int last_action = kHoverAction;
    for (int t = 0; t < T; ++t) {
      w.builder->build_stored(sim.uav(), sim.users_now(), links, last_action, obs);
      const int a = policy.act(obs, dataset::PolicyState{world, sim, links, bound, last_action});
      if (a < 0 || a >= kActionCount)
        throw RunError(std::string(policy.name()) + " returned action " + std::to_string(a) + " (expected 0..26)");
      links = sim.step(a);
      bound = w.exact->evaluate(sim.users_now(), links);
      tr.served.push_back(links.served);
      tr.n_star.push_back(bound.n_star);
      last_action = a;
      if ((t + 1) % 100 == 0 || t + 1 == T) progress_advance(progress, static_cast<std::size_t>(t % 100 + 1));
    }
    out.push_back(finish(user_seeds[k], std::move(tr)));
  }
  return out;
}

std::vector<EvalEpisode> evaluate_standing_oracle(const EvalWorld& w, std::span<const std::uint64_t> user_seeds,
                                                  int steps, Progress* progress) {
  const RelayWorld& world = *w.world;
  const int T = resolve_steps(w, steps);
  std::vector<EvalEpisode> out;
  for (std::uint64_t seed : user_seeds) {
    const UserTrajectories users = generate_user_trajectories(world.scenario(), world.terrain(), seed, T);
    Point3 x = world.uav_position(world.uav_start());
    EpisodeTrace tr;
    tr.users = world.scenario().users.count;
    for (int t = 1; t <= T; ++t) {
      const auto now = users.step(t);
      LinkSnapshot links = evaluate_links(world, x, now);
      const CsfubResult bound = w.exact->evaluate(now, links);
      if (bound.candidate >= 0) {
        x = bound.p_star;
        links = evaluate_links(world, x, now);
      }
      if (links.served != bound.n_star)
        throw RunError("standing oracle, step " + std::to_string(t) + ": serves " + std::to_string(links.served) +
                       " users from p*, the bound says " + std::to_string(bound.n_star));
      tr.served.push_back(links.served);
      tr.n_star.push_back(bound.n_star);
      if (t % 100 == 0 || t == T) progress_advance(progress, static_cast<std::size_t>((t - 1) % 100 + 1));
    }
    out.push_back(finish(seed, std::move(tr)));
  }
  return out;
}

std::vector<EvalEpisode> evaluate_baseline(const EvalWorld& w, const std::string& name,
                                           std::span<const std::uint64_t> user_seeds, std::uint64_t policy_seed,
                                           int steps, Progress* progress) {
  if (name == "oracle-standing") return evaluate_standing_oracle(w, user_seeds, steps, progress);
  std::unique_ptr<dataset::Policy> p;
  if (name == "oracle-steer") {
    p = std::make_unique<dataset::OraclePolicy>(0.0);
  } else {
    for (int k = 0; k < dataset::kBehaviourCount; ++k)
      if (name == dataset::kBehaviourNames[k])
        p = dataset::make_behaviour_policy(static_cast<dataset::BehaviourKind>(k), w.setup.config.behaviour);
  }
  if (!p) {
    std::string names;
    for (const char* n : kBaselineNames) names += (names.empty() ? "" : ", ") + std::string(n);
    throw InputError("baseline '" + name + "': expected one of " + names);
  }
  return evaluate_policy(w, *p, user_seeds, policy_seed, steps, progress);
}

std::vector<std::pair<std::string, double>> run_metrics(std::span<const EvalEpisode> episodes) {
  if (episodes.empty()) throw InputError("evaluation: no episodes");
  const double nan = std::numeric_limits<double>::quiet_NaN();
  double n = 0, avg = 0, peak = 0, star = 0, gap = 0;
  double ret = 0, ret_n = 0, ratio = 0;
  std::array<double, 3> csfub{}, realised{};
  double steps = 0;
  double ttf1 = 0, ttf1_n = 0, ttf1_ach = 0, ttfa = 0, ttfa_n = 0, ttfa_ach = 0;
  for (const EvalEpisode& e : episodes) {
    const EpisodeMetrics& m = e.metrics;
    n += 1;
    avg += m.avg_served;
    peak += m.peak_served;
    star += m.avg_n_star;
    gap += m.avg_gap;
    if (std::isfinite(m.normalised_return)) {
      ret += m.normalised_return;
      ratio += m.normalised_ratio;
      ret_n += 1;
    }
    for (int c = 0; c < 3; ++c) {
      csfub[c] += m.csfub_breakdown[c];
      realised[c] += m.realised_breakdown[c];
    }
    steps += m.steps;
    if (m.ttf_one.achievable) ++ttf1_ach;
    if (m.ttf_one.reached()) ttf1 += m.ttf_one.steps, ++ttf1_n;
    if (m.ttf_all.achievable) ++ttfa_ach;
    if (m.ttf_all.reached()) ttfa += m.ttf_all.steps, ++ttfa_n;
  }
  const auto div = [&](double a, double b) { return b > 0 ? a / b : nan; };
  return {{"avg_served", avg / n},
          {"peak_served", peak / n},
          {"avg_csfub", star / n},
          {"normalised_return", div(ret, ret_n)},
          {"normalised_ratio", div(ratio, ret_n)},
          {"avg_gap", gap / n},
          {"csfub_none", csfub[0] / steps},
          {"csfub_partial", csfub[1] / steps},
          {"csfub_full", csfub[2] / steps},
          {"served_none", realised[0] / steps},
          {"served_some", realised[1] / steps},
          {"served_all", realised[2] / steps},
          {"ttf_one_steps", div(ttf1, ttf1_n)},
          {"ttf_one_reached", div(ttf1_n, ttf1_ach)},
          {"ttf_all_steps", div(ttfa, ttfa_n)},
          {"ttf_all_reached", div(ttfa_n, ttfa_ach)}};
}

std::string evaluation_json(const std::string& policy_name, std::span<const EvalEpisode> episodes,
                            const std::string& extra_json_fields) {
  using nlohmann::json;
  const auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  json j;
  j["format"] = "skyrelay-evaluation";
  j["format_version"] = 1;
  j["policy"] = policy_name;
  if (!extra_json_fields.empty()) j["run"] = json::parse(extra_json_fields);
  json metrics = json::object();
  for (const auto& [k, v] : run_metrics(episodes)) metrics[k] = num(v);
  j["metrics"] = metrics;
  json eps = json::array();
  for (const EvalEpisode& e : episodes) {
    const EpisodeMetrics& m = e.metrics;
    eps.push_back({{"users_seed", std::to_string(e.users_seed)},
                   {"steps", m.steps},
                   {"avg_served", m.avg_served},
                   {"peak_served", m.peak_served},
                   {"avg_csfub", m.avg_n_star},
                   {"normalised_return", num(m.normalised_return)},
                   {"normalised_ratio", num(m.normalised_ratio)},
                   {"gap_histogram", m.gap_histogram},
                   {"csfub_breakdown", m.csfub_breakdown},
                   {"realised_breakdown", m.realised_breakdown},
                   {"ttf_one", {{"achievable", m.ttf_one.achievable}, {"steps", m.ttf_one.steps}}},
                   {"ttf_all", {{"achievable", m.ttf_all.achievable}, {"steps", m.ttf_all.steps}}}});
  }
  j["episodes"] = eps;
  return j.dump(1);
}

}  // namespace skyrelay::eval
