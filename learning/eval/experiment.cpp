#include "eval/experiment.h"

#include <nlohmann/json.hpp>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/read_file.h"
#include "dataset/dataset.h"
#include "eval/evaluate.h"
#include "relay/csfub_output.h"
#include "relay/episode.h"
#include "relay/mobility.h"
#include "rl/learned_policy.h"
#include "rl/train.h"

namespace skyrelay::eval {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    const auto a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
    if (a != std::string::npos) out.push_back(item.substr(a, b - a + 1));
  }
  return out;
}

std::vector<int> latent_list(const ExperimentProfile& p) {
  std::vector<int> out;
  for (const std::string& s : split_list(p.latent_dims)) {
    int v = 0;
    const auto r = std::from_chars(s.data(), s.data() + s.size(), v);
    if (r.ec != std::errc() || r.ptr != s.data() + s.size() || v < 1)
      throw InputError("profile latent_dims: '" + s + "' is not a positive integer");
    if (std::find(out.begin(), out.end(), v) != out.end())
      throw InputError("profile latent_dims: " + s + " is given twice (each size is one job per seed)");
    out.push_back(v);
  }
  return out;
}

std::string num(double v) {
  if (!std::isfinite(v)) return "nan";
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string read_text(const fs::path& p) { return read_input_file(p, "a file"); }

fs::path dataset_path(const fs::path& out) { return out / "data" / "dataset.h5"; }
fs::path job_dir(const fs::path& out, const ExperimentJob& j) { return out / "runs" / j.id(); }

ExperimentProfile read_folder_profile(const fs::path& out) {
  const fs::path p = out / "profile.toml";
  if (!fs::exists(p)) throw InputError(out.string() + ": not an experiment folder (no profile.toml)");
  ExperimentProfile prof;
  config::parse_toml(prof, read_text(p), p.string());
  validate_profile(prof);
  return prof;
}

}  // namespace

ExperimentProfile profile_named(const std::string& name) {
  ExperimentProfile p;
  if (name == "quick") {
    // Sized to finish well within an hour on a 2-core machine, about 30 min (docs/evaluation.md).
    p.name = "quick";
    p.transitions = 30'000;
    p.seeds = 5;
    p.cql_steps = 4'000;
    p.encoder_epochs = 4;
    p.fit_rows = 10'000;
    p.eval_episodes = 4;
    p.eval_steps = 600;
  } else if (name == "paper") {
    p.name = "paper";
    p.transitions = 320'000;
    p.seeds = 3;
    p.cql_steps = 1'000'000;
    p.encoder_epochs = 10;
    p.fit_rows = 0;
    p.eval_episodes = 10;
    p.eval_steps = 600;
  } else {
    if (!fs::exists(name)) throw InputError("--profile '" + name + "': expected quick, paper or a profile TOML file");
    config::parse_toml(p, read_text_input_file(name, "a profile TOML file"), name);
  }
  validate_profile(p);
  return p;
}

void validate_profile(const ExperimentProfile& p) {
  if (p.transitions < 1) throw InputError("profile transitions: expected >= 1");
  if (p.seeds < 1 || p.seeds > kMaxExperimentSeeds)
    throw InputError("profile seeds " + std::to_string(p.seeds) + ": expected 1.." + std::to_string(kMaxExperimentSeeds));
  if (p.dataset_seed < 0) throw InputError("profile dataset_seed " + std::to_string(p.dataset_seed) + ": expected >= 0");
  if (p.dataset_episode_steps < -1 || p.dataset_episode_steps == 0 || p.dataset_episode_steps > kMaxEpisodeSteps)
    throw InputError("profile dataset_episode_steps " + std::to_string(p.dataset_episode_steps) +
                     ": expected 1..1e6, or -1 for the scenario's uav.steps");
  if (p.cql_steps < 1) throw InputError("profile cql_steps: expected >= 1");
  if (p.encoder_epochs < 1) throw InputError("profile encoder_epochs: expected >= 1");
  if (p.fit_rows < 0) throw InputError("profile fit_rows: expected >= 0");
  if (p.eval_episodes < 1) throw InputError("profile eval_episodes: expected >= 1");
  if (p.eval_steps < 1 || p.eval_steps > kMaxEpisodeSteps) throw InputError("profile eval_steps: expected 1..1e6");
  const auto reprs = split_list(p.representations);
  if (reprs.empty()) throw InputError("profile representations: none given");
  std::set<std::string> seen;
  for (const std::string& r : reprs) {
    if (r != "raw" && r != "pca" && r != "ae" && r != "vae")
      throw InputError("profile representations: '" + r + "' (expected raw, pca, ae, vae)");
    if (!seen.insert(r).second)
      throw InputError("profile representations: '" + r + "' is given twice (each is one job per seed)");
  }
  const bool encoded = std::any_of(reprs.begin(), reprs.end(), [](const std::string& r) { return r != "raw"; });
  const std::vector<int> dims = latent_list(p);  // checked even where only raw uses none
  if (encoded && dims.empty()) throw InputError("profile latent_dims: none given for pca, ae or vae");
}

std::string profile_toml(const ExperimentProfile& p) { return config::to_toml(p, "skyrelay experiment profile (resolved)"); }

std::vector<ExperimentJob> experiment_jobs(const ExperimentProfile& p) {
  std::vector<ExperimentJob> jobs;
  const auto reprs = split_list(p.representations);
  const auto dims = latent_list(p);
  for (int s = 1; s <= p.seeds; ++s) {
    for (const std::string& r : reprs) {
      if (r == "raw") {
        jobs.push_back({"raw", "raw", 0, s});
      } else {
        for (int d : dims) jobs.push_back({r + "-" + std::to_string(d), r, d, s});
      }
    }
    if (p.baselines)
      for (const char* b : kBaselineNames) jobs.push_back({b, "baseline", 0, s});
  }
  return jobs;
}

namespace {

/// Runs `program` with `args` (PATH searched), its standard output shared, and returns its
/// exit status (127 if it could not be started, -1 if a signal ended it) and, in
/// `last_error_line`, the last non-empty line it wrote to standard error, which is echoed
/// to ours only when it succeeds (a traceback would bury the one error line otherwise).
int run_captured(const std::string& program, const std::vector<std::string>& args, std::string& last_error_line) {
  // argv is built before fork: the child of a threaded process may only make
  // async-signal-safe calls (no allocation) until it execs.
  std::vector<char*> argv{const_cast<char*>(program.c_str())};
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  int fds[2];
  if (pipe(fds) != 0) throw RunError("experiment: cannot start " + program + " (pipe failed)");
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    throw RunError("experiment: cannot start " + program + " (fork failed)");
  }
  if (pid == 0) {
    close(fds[0]);
    dup2(fds[1], STDERR_FILENO);
    close(fds[1]);
    execvp(program.c_str(), argv.data());
    _exit(127);
  }
  close(fds[1]);
  std::string text;
  char buf[4096];
  for (ssize_t n; (n = read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    text.append(buf, static_cast<std::size_t>(n));
  }
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const int code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::istringstream lines(text);
  last_error_line.clear();
  for (std::string line; std::getline(lines, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) last_error_line = line;
  if (code == 0 && !text.empty()) std::fwrite(text.data(), 1, text.size(), stderr);
  return code;
}

/// The report script, and an interpreter that can run it (Python 3.11 or later, for tomllib,
/// with matplotlib), must be there before hours of jobs, not only when they are done.
void require_report_script(const ExperimentOptions& o) {
  if (o.report_script.empty()) return;
  if (!fs::is_regular_file(o.report_script))
    throw InputError(o.report_script.string() + ": report script not found (--report-script)");
  std::string why;
  const int code = run_captured(o.python, {"-c", "import tomllib, matplotlib"}, why);
  if (code == 0) return;
  if (why.empty()) why = code == 127 ? "not found" : "exit " + std::to_string(code);
  throw InputError("--python " + o.python + ": cannot run the report script, which needs Python 3.11 or later with "
                   "matplotlib (" + why + ")");
}

void prepare_dataset(const ExperimentProfile& p, const fs::path& out, Progress* progress, const Notify& notify) {
  const fs::path data = dataset_path(out);
  if (fs::exists(data) && fs::exists(out / "data" / "dataset.json")) return;
  const Scenario s = load_scenario(find_scenario_file(p.scenario));
  dataset::DatasetConfig c;
  c.transitions = p.transitions;
  c.seed = static_cast<std::uint64_t>(p.dataset_seed);
  c.episode_steps = p.dataset_episode_steps;
  dataset::validate_dataset_config(c, s);
  fs::create_directories(data.parent_path());
  const auto world = open_relay_world(s, progress);
  dataset::DatasetRunOptions ro;
  ro.out = data;
  ro.resume = true;
  if (notify) notify("experiment: dataset of " + std::to_string(p.transitions) + " transitions -> " + data.string());
  const auto t0 = Clock::now();
  const dataset::DatasetSummary r = dataset::generate_dataset(*world, c, ro, progress);
  const nlohmann::json j = {{"transitions", r.transitions}, {"episodes", r.episodes},
                            {"file_bytes", r.file_bytes},   {"observation_dim", r.observation_dim},
                            {"seconds", since(t0)},         {"resumed_episodes", r.resumed_episodes}};
  write_file_atomic(out / "data" / "dataset.json", j.dump(1) + "\n");
}

/// True when `dir` holds no file but its profile.toml (empty folders aside). A symbolic
/// link, anything but a plain file or folder, or a folder that cannot be read counts as
/// work, so that a folder it cannot see into is never taken over.
bool holds_no_work(const fs::path& dir) {
  std::error_code ec;
  fs::recursive_directory_iterator it(dir, ec), end;
  for (; !ec && it != end; it.increment(ec)) {
    const fs::file_status st = it->symlink_status(ec);
    if (ec || fs::is_symlink(st)) return false;
    if (fs::is_directory(st)) continue;
    if (!fs::is_regular_file(st) || it->path() != dir / "profile.toml") return false;
  }
  return !ec;
}

}  // namespace

ExperimentSummary run_experiment(const ExperimentProfile& p, const ExperimentOptions& o, Progress* progress,
                                 const Notify& notify) {
  validate_profile(p);
  require_report_script(o);
  (void)load_scenario(find_scenario_file(p.scenario));  // a missing or bad scenario, before the folder is made
  if (o.shard_count < 1 || o.shard_index < 1 || o.shard_index > o.shard_count)
    throw InputError("--shard " + std::to_string(o.shard_index) + "/" + std::to_string(o.shard_count) +
                     ": expected K/N with 1 <= K <= N");
  const auto t_all = Clock::now();
  std::error_code ec;
  fs::create_directories(o.out, ec);
  if (ec) throw InputError(o.out.string() + ": cannot create the experiment folder (" + ec.message() + ")");
  const std::string text = profile_toml(p);
  const fs::path prof = o.out / "profile.toml";
  if (!fs::exists(prof)) {
    write_file_atomic(prof, text);
  } else if (const std::string found = read_text(prof); found != text) {
    // A run that stopped before its first output (a bad scenario, say) leaves only its
    // profile: the next run may start over with another one. A folder with results keeps
    // its profile, unless the file differs only in layout or comments.
    if (!holds_no_work(o.out)) {
      ExperimentProfile theirs;
      try {
        config::parse_toml(theirs, found, prof.string());
      } catch (const InputError& e) {
        throw InputError(std::string(e.what()) + "; the folder holds an experiment's results under this profile: "
                         "restore it, or choose another --out");
      }
      if (const auto d = config::first_difference(p, theirs))
        throw InputError(prof.string() + ": the folder holds the results of another profile (" + d->key + " = " +
                         d->b + " there, " + d->a + " here); choose another --out");
    }
    write_file_atomic(prof, text);
  }
  prepare_dataset(p, o.out, progress, notify);
  ExperimentSummary sum;
  const auto jobs = experiment_jobs(p);
  sum.jobs_total = static_cast<int>(jobs.size());
  if (o.prepare_only) return sum;

  std::vector<ExperimentJob> mine;
  for (std::size_t i = 0; i < jobs.size(); ++i)
    if (static_cast<int>(i % static_cast<std::size_t>(o.shard_count)) == o.shard_index - 1) mine.push_back(jobs[i]);
  sum.jobs_in_shard = static_cast<int>(mine.size());
  std::vector<ExperimentJob> todo;
  for (const auto& j : mine) {
    if (fs::exists(job_dir(o.out, j) / "eval.json"))
      ++sum.jobs_done_before;
    else
      todo.push_back(j);
  }
  if (notify)
    notify("experiment: " + std::to_string(sum.jobs_in_shard) + " of " + std::to_string(sum.jobs_total) +
           " jobs in this shard, " + std::to_string(sum.jobs_done_before) + " done before, " +
           std::to_string(todo.size()) + " to run");
  if (!todo.empty()) {
    const fs::path data = fs::absolute(dataset_path(o.out));
    const auto ew = open_eval_world(data, {}, nullptr);
    if (notify && !ew->cache_rebuilt_because.empty())
      notify("experiment: rebuilt the observation cache: " + ew->cache_rebuilt_because);
    for (std::size_t n = 0; n < todo.size(); ++n) {
      const ExperimentJob& j = todo[n];
      const fs::path dir = job_dir(o.out, j);
      fs::create_directories(dir);
      nlohmann::json run = {{"job", j.id()}, {"method", j.method}, {"repr", j.repr}, {"latent", j.latent}, {"seed", j.seed}};
      if (notify) notify("experiment: job " + std::to_string(n + 1) + "/" + std::to_string(todo.size()) + ": " + j.id());
      const auto seeds = held_out_user_seeds(ew->setup, p.eval_episodes, static_cast<std::uint64_t>(j.seed));
      std::vector<EvalEpisode> episodes;
      double train_s = 0;
      if (j.learned()) {
        rl::TrainConfig c;
        c.data = data.string();
        c.seed = j.seed;
        c.steps = p.cql_steps;
        c.log_interval_steps = std::max(1, std::min(1000, p.cql_steps / 10));
        c.checkpoint_interval_steps = std::max(1, p.cql_steps / 4);
        c.encoder.repr = j.repr;
        if (j.latent > 0) c.encoder.latent_dim = j.latent;
        c.encoder.epochs = p.encoder_epochs;
        c.encoder.fit_rows = p.fit_rows;
        rl::TrainRunOptions ro;
        ro.run_dir = dir / "train";
        ro.resume = fs::exists(ro.run_dir / "config.toml");
        const auto t0 = Clock::now();
        const rl::TrainSummary ts = rl::train(c, ro, progress, notify);
        train_s = since(t0);
        run["cql_steps_per_s"] = ts.steps_per_s;
        run["encoder_fit_s"] = ts.encoder_fitted ? ts.fit.seconds : 0.0;
        run["cql_s"] = ts.cql_s;
        run["resumed"] = ro.resume;  // a stopped training continued: its times cover the rest only
        run["resumed_from_step"] = ts.start_step;
        rl::LearnedPolicy policy(ro.run_dir);
        const auto t1 = Clock::now();
        episodes = evaluate_policy(*ew, policy, seeds, static_cast<std::uint64_t>(j.seed), p.eval_steps, progress);
        run["eval_s"] = since(t1);
      } else {
        const auto t1 = Clock::now();
        episodes = evaluate_baseline(*ew, j.method, seeds, static_cast<std::uint64_t>(j.seed), p.eval_steps, progress);
        run["eval_s"] = since(t1);
      }
      run["train_s"] = train_s;
      write_file_atomic(dir / "eval.json", evaluation_json(j.method, episodes, run.dump()) + "\n");
      ++sum.jobs_run;
    }
  }
  sum.seconds = since(t_all);
  if (o.collect && o.shard_count == 1) collect_experiment(o.out, o, notify);
  return sum;
}

std::string summary_csv(const std::string& results_csv) {
  // Rows in first-seen order of (method, metric), values in seed order of the file.
  struct Key {
    std::string method, repr, latent, metric;
  };
  std::vector<Key> order;
  std::map<std::pair<std::string, std::string>, std::vector<double>> values;
  std::istringstream in(results_csv);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    std::vector<std::string> f;
    std::stringstream ss(line);
    std::string x;
    while (std::getline(ss, x, ',')) f.push_back(x);
    if (f.size() != 6) throw InputError("results.csv: malformed row '" + line + "'");
    const auto key = std::make_pair(f[0], f[4]);
    if (!values.count(key)) order.push_back({f[0], f[1], f[2], f[4]});
    values[key].push_back(f[5] == "nan" ? std::nan("") : std::stod(f[5]));
  }
  std::ostringstream o;
  o << "method,repr,latent,metric,n,mean,ci95_lo,ci95_hi\n";
  for (const Key& k : order) {
    const MeanCi ci = bootstrap_mean_ci(values[{k.method, k.metric}]);
    o << k.method << ',' << k.repr << ',' << k.latent << ',' << k.metric << ',' << ci.n << ',' << num(ci.mean) << ','
      << num(ci.lo) << ',' << num(ci.hi) << '\n';
  }
  return o.str();
}

void collect_experiment(const fs::path& out, const ExperimentOptions& o, const Notify& notify) {
  require_report_script(o);
  const ExperimentProfile p = read_folder_profile(out);
  const auto jobs = experiment_jobs(p);
  std::vector<std::string> missing;
  for (const auto& j : jobs)
    if (!fs::exists(job_dir(out, j) / "eval.json")) missing.push_back(j.id());
  if (!missing.empty()) {
    std::string names;
    for (std::size_t i = 0; i < missing.size() && i < 5; ++i) names += (i ? ", " : "") + missing[i];
    throw InputError(out.string() + ": " + std::to_string(missing.size()) + " of " + std::to_string(jobs.size()) +
                     " jobs have no eval.json yet (" + names + (missing.size() > 5 ? ", ..." : "") +
                     "); run the missing shards first");
  }
  std::ostringstream results, episodes, timings;
  results << "method,repr,latent,seed,metric,value\n";
  episodes << "method,repr,latent,seed,episode,users_seed,avg_served,peak_served,avg_csfub,normalised_return,"
              "ttf_one_achievable,ttf_one_steps,ttf_all_achievable,ttf_all_steps,gap_histogram\n";
  // A resumed job (1 in `resumed`) is timed from the resume on, CQL from resumed_from_step.
  timings << "job,method,repr,latent,seed,train_s,encoder_fit_s,cql_s,cql_steps_per_s,eval_s,resumed,"
             "resumed_from_step\n";
  // Results in method order (the grid's order at seed 1), then seed.
  std::vector<std::string> methods;
  for (const auto& j : jobs)
    if (std::find(methods.begin(), methods.end(), j.method) == methods.end()) methods.push_back(j.method);
  for (const std::string& m : methods) {
    for (const auto& j : jobs) {
      if (j.method != m) continue;
      const fs::path f = job_dir(out, j) / "eval.json";
      nlohmann::json e;
      try {
        e = nlohmann::json::parse(read_text(f));
      } catch (const nlohmann::json::exception& x) {
        throw InputError(f.string() + ": not an evaluation file (" + x.what() + ")");
      }
      const std::string head = j.method + "," + j.repr + "," + std::to_string(j.latent) + "," + std::to_string(j.seed);
      for (const auto& [k, v] : e.at("metrics").items()) results << head << ',' << k << ',' << (v.is_null() ? "nan" : num(v.get<double>())) << '\n';
      int ep = 0;
      for (const auto& x : e.at("episodes")) {
        const auto val = [](const nlohmann::json& v) { return v.is_null() ? std::string("nan") : num(v.get<double>()); };
        episodes << head << ',' << ep++ << ',' << x.at("users_seed").get<std::string>() << ',' << val(x.at("avg_served"))
                 << ',' << x.at("peak_served").get<int>() << ',' << val(x.at("avg_csfub")) << ','
                 << val(x.at("normalised_return")) << ',' << x.at("ttf_one").at("achievable").get<bool>() << ','
                 << x.at("ttf_one").at("steps").get<int>() << ',' << x.at("ttf_all").at("achievable").get<bool>() << ','
                 << x.at("ttf_all").at("steps").get<int>() << ',';
        // Steps with optimality gap g = N* - N_srv, for g = 0..U, ';'-separated.
        const auto& hist = x.at("gap_histogram");
        for (std::size_t g = 0; g < hist.size(); ++g) episodes << (g ? ";" : "") << hist[g].get<int>();
        episodes << '\n';
      }
      const auto& r = e.at("run");
      const auto get = [&](const char* k) { return r.contains(k) ? num(r.at(k).get<double>()) : std::string("0"); };
      timings << j.id() << ',' << head << ',' << get("train_s") << ',' << get("encoder_fit_s") << ',' << get("cql_s")
              << ',' << get("cql_steps_per_s") << ',' << get("eval_s") << ','
              << (r.contains("resumed") && r.at("resumed").get<bool>() ? 1 : 0) << ','
              << (r.contains("resumed_from_step") ? r.at("resumed_from_step").get<long long>() : 0LL) << '\n';
    }
  }
  write_file_atomic(out / "results.csv", results.str());
  write_file_atomic(out / "episodes.csv", episodes.str());
  write_file_atomic(out / "timings.csv", timings.str());
  write_file_atomic(out / "summary.csv", summary_csv(results.str()));
  if (notify) notify("experiment: results.csv, episodes.csv, summary.csv, timings.csv -> " + out.string());

  // Figure 1: the CS-FUB map of the first held-out episode of seed 1 (exact bound).
  {
    const auto ew = open_eval_world(fs::absolute(dataset_path(out)), {}, nullptr);
    if (notify && !ew->cache_rebuilt_because.empty())
      notify("experiment: rebuilt the observation cache: " + ew->cache_rebuilt_because);
    const auto seeds = held_out_user_seeds(ew->setup, 1, 1);
    const UserTrajectories users =
        generate_user_trajectories(ew->world->scenario(), ew->world->terrain(), seeds[0], p.eval_steps);
    const CsfubEpisode ep = run_csfub_exact(*ew->exact, users, p.eval_steps, nullptr);
    std::vector<std::uint8_t> backhaul(ew->exact->grid().size());
    for (std::size_t i = 0; i < backhaul.size(); ++i) backhaul[i] = ew->exact->grid_backhaul_ok(i);
    write_csfub_png(ep, *ew->world, users, backhaul, {}, out / "fig1_csfub_map.png");
  }
  if (o.report_script.empty()) {
    if (notify) notify("experiment: no report script given; figures 2-5 and REPORT.md not drawn");
    return;
  }
  // Figures 2-5 and REPORT.md.
  std::string why;
  const int code = run_captured(o.python, {o.report_script.string(), "--dir", out.string()}, why);
  if (code != 0)
    throw RunError("experiment: the report script " + o.report_script.string() + " failed (exit " +
                   std::to_string(code) + "; interpreter " + o.python + ")" + (why.empty() ? "" : ": " + why));
  if (notify) notify("experiment: figures and REPORT.md -> " + out.string());
}

}  // namespace skyrelay::eval
