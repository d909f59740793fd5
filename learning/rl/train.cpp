// The training pipeline: representation -> encoded dataset -> discrete CQL, with
// checkpoints and an exact resume. No libtorch types here (cql.h, encoder.h).
#include "rl/train.h"

#include <algorithm>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <string_view>

#include "core/atomic_file.h"
#include "core/error.h"
#include "core/read_file.h"
#include "core/hash.h"
#include "core/parse_text.h"
#include "dataset/float16.h"
#include "encoders/offline_data.h"
#include "encoders/random.h"
#include "rl/compute.h"

namespace skyrelay::rl {
namespace fs = std::filesystem;
using encoders::Checkpoint;

void validate_train_config(const TrainConfig& c) {
  encoders::validate_encoder_config(c.encoder);
  validate_cql_config(c.cql);
  if (c.data.empty()) throw InputError("--data: a dataset file is required");
  if (c.seed < 0) throw InputError("--seed " + std::to_string(c.seed) + ": expected >= 0");
  if (c.steps <= 0) throw InputError("--steps " + std::to_string(c.steps) + ": expected a positive number of steps");
  if (c.log_interval_steps <= 0)
    throw InputError("--log-interval (log_interval_steps) " + std::to_string(c.log_interval_steps) +
                     ": expected a positive number of steps");
  if (c.checkpoint_interval_steps <= 0)
    throw InputError("--checkpoint-interval (checkpoint_interval_steps) " +
                     std::to_string(c.checkpoint_interval_steps) + ": expected a positive number of steps");
}

std::string train_config_toml(const TrainConfig& c) { return config::to_toml(c, "skyrelay train: resolved config"); }

namespace {

/// A file's whole content ("" when it does not exist).
std::string file_text(const fs::path& p) {
  std::error_code ec;
  return fs::exists(p, ec) || fs::is_symlink(p, ec) ? read_input_file(p, "a file") : std::string();
}

}  // namespace

TrainConfig load_run_config(const fs::path& run_dir) {
  const fs::path p = run_dir / "config.toml";
  if (!fs::exists(p)) throw InputError(run_dir.string() + ": not a training run (no config.toml)");
  const std::string text = file_text(p);
  TrainConfig c;
  config::parse_toml(c, text, p.string());
  try {
    validate_train_config(c);
  } catch (const InputError& e) {
    throw InputError(p.string() + ": " + e.what());
  }
  return c;
}

namespace {

/// The states CQL reads: float16 (raw: standardised in place) or float32 latents.
struct StateTable {
  std::size_t dim = 0;
  encoders::HalfMatrix half;
  std::vector<float> full;
  void gather(const std::size_t* idx, std::size_t n, float* out) const {
    if (!half.bits.empty()) return half.gather(idx, n, out);
    for (std::size_t k = 0; k < n; ++k) std::copy_n(full.data() + idx[k] * dim, dim, out + k * dim);
  }
};

/// One sampleable transition: row i, the row its next state is read from, bootstrap 0/1.
struct Transition {
  std::size_t row, next;
  float bootstrap;
};

/// Rows with a next observation in the same episode bootstrap from it; terminal rows
/// (terminals = 1) do not bootstrap; the last row of an episode cut by the time limit
/// (timeouts = 1, not terminal) has no stored next observation and is left out: a
/// timeout is not a terminal, so treating it as one would bias Q toward 0.
std::vector<Transition> transitions_of(const encoders::OfflineData& d) {
  std::vector<Transition> t;
  const std::size_t n = d.actions.size();
  t.reserve(n);
  for (std::size_t i = 0; i < n; ++i) {
    if (d.terminals[i]) t.push_back({i, i, 0.f});
    else if (!d.timeouts[i] && i + 1 < n && d.episode[i + 1] == d.episode[i]) t.push_back({i, i + 1, 1.f});
  }
  return t;
}

std::string csv_header() { return "step,loss,td_loss,cql_gap,mean_q,td_error\n"; }

std::string csv_row(long long step, const UpdateStats& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%lld,%.9g,%.9g,%.9g,%.9g,%.9g\n", step, s.loss, s.td_loss, s.cql_gap, s.mean_q, s.td_error);
  return buf;
}

/// The step of a well-formed log row (a step, then five numbers, as csv_row writes them),
/// or nullopt: a row cut short by a kill, or an edited one.
std::optional<long long> row_step(std::string_view line) {
  const std::vector<std::string_view> fields = split_fields(line, ',');
  if (fields.size() != 6) return std::nullopt;
  long long step = 0;
  const auto [end, ec] = std::from_chars(fields[0].data(), fields[0].data() + fields[0].size(), step);
  if (ec != std::errc{} || end != fields[0].data() + fields[0].size() || step < 0) return std::nullopt;
  for (std::size_t i = 1; i < fields.size(); ++i)
    if (!parse_decimal(fields[i])) return std::nullopt;
  return step;
}

/// Keeps the header and the well-formed rows of steps <= `step`, in increasing step order
/// (a resume drops rows logged after the checkpoint it restarts from); returns how many
/// malformed or out-of-order rows it dropped.
int truncate_csv(const fs::path& p, long long step) {
  std::string kept = csv_header();
  int dropped = 0;
  if (std::ifstream in(p); in) {
    std::string line;
    std::getline(in, line);
    long long last = -1;
    while (std::getline(in, line)) {
      if (line.empty()) continue;
      const std::optional<long long> s = row_step(line);
      if (!s || *s <= last) {
        ++dropped;
        continue;
      }
      if (*s > step) continue;
      last = *s;
      kept += line + "\n";
    }
  }
  write_file_atomic(p, kept.data(), kept.size());
  return dropped;
}

/// The log interval's running sums, exactly (hex floats).
std::string accumulator_text(const UpdateStats& a, int n) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%d %a %a %a %a %a", n, a.loss, a.td_loss, a.cql_gap, a.mean_q, a.td_error);
  return buf;
}
void parse_accumulator(const std::string& text, UpdateStats& a, int& n, const std::string& origin) {
  if (std::sscanf(text.c_str(), "%d %la %la %la %la %la", &n, &a.loss, &a.td_loss, &a.cql_gap, &a.mean_q, &a.td_error) != 6)
    throw InputError(origin + ": checkpoint entry log_accumulator is malformed");
}

}  // namespace

TrainSummary train(const TrainConfig& c, const TrainRunOptions& o, Progress* progress, const Notify& notify) {
  auto note = [&](const std::string& m) {
    if (notify) notify(m);
  };
  validate_train_config(c);
  const fs::path dir = o.run_dir;
  if (dir.empty()) throw InputError("--out: a run folder is required");
  const fs::path config_path = dir / "config.toml", encoder_path = dir / "encoder.ckpt",
                 encoded_path = dir / "encoded.ckpt", cql_path = dir / "cql.ckpt", csv_path = dir / "train.csv";
  if (!o.resume && fs::exists(config_path))
    throw InputError(dir.string() + ": holds a run already; pass --resume to continue it, or choose another --out");
  if (!o.encoder.empty() && !fs::exists(o.encoder)) throw InputError(o.encoder.string() + ": file not found");

  // Open and check everything before the run folder is written.
  encoders::OfflineData data = encoders::read_offline_data(c.data, progress);
  const Provenance stamp = encoders::dataset_stamp(data.info);
  std::unique_ptr<encoders::Encoder> encoder;
  std::string encoder_name;
  if (o.resume && fs::exists(encoder_path)) encoder_name = encoder_path.string();
  else if (!o.encoder.empty()) encoder_name = o.encoder.string();
  if (!encoder_name.empty()) {
    encoder = encoders::load_encoder(encoder_name);
    encoders::check_encoder_layout(*encoder, encoder_name, data.info);
    if (encoders::encoder_kind_name(encoder->kind()) != c.encoder.repr)
      throw InputError(encoder_name + ": a " + std::string(encoders::encoder_kind_name(encoder->kind())) +
                       " encoder, the run uses --repr " + c.encoder.repr);
    // config.toml records the run's latent size: it must be the reused encoder's.
    if (c.encoder.repr != "raw" && encoder->latent_dim() != static_cast<std::size_t>(c.encoder.latent_dim))
      throw InputError(encoder_name + ": encoder has latent dimension " + std::to_string(encoder->latent_dim()) +
                       ", the run's --latent is " + std::to_string(c.encoder.latent_dim) + "; give --latent " +
                       std::to_string(encoder->latent_dim()));
  }
  // The run's own encoder file, hashed once (empty until one is saved below).
  std::string encoder_key = fs::exists(encoder_path) ? sha256_file_hex(encoder_path) : std::string();
  std::unique_ptr<Checkpoint> resume_ckpt;
  if (o.resume && fs::exists(cql_path)) {
    resume_ckpt = std::make_unique<Checkpoint>(Checkpoint::read(cql_path, "cql", kCqlFormatVersion));
    if (resume_ckpt->meta("dataset_stamp_key") != stamp.key())
      throw InputError(cql_path.string() + ": written for another dataset than " + c.data + " (dataset stamp " +
                       resume_ckpt->meta("dataset_stamp_key").substr(0, 12) + ", the file has " + stamp.key().substr(0, 12) + ")");
    if (!encoder_key.empty() && resume_ckpt->meta("encoder_key") != encoder_key)
      throw InputError(cql_path.string() + ": written with another encoder than " + encoder_path.string());
    const long long done = std::stoll(resume_ckpt->meta("steps"));
    // A resume continues the run's own config: the one its checkpoint was trained with, but
    // for the dataset file (its stamp is checked above) and the number of steps.
    TrainConfig trained;
    config::parse_toml(trained, resume_ckpt->meta("config_toml"), cql_path.string() + " (config_toml)");
    trained.data = c.data;
    trained.steps = c.steps;
    if (const auto d = config::first_difference(c, trained))
      throw InputError(config_path.string() + ": " + d->key + " = " + d->a + ", but the run was trained to step " +
                       std::to_string(done) + " with " + d->key + " = " + d->b +
                       "; a resume continues the run's own config (only --data and --steps may change): restore "
                       "it, or start a new run with --out");
    if (c.steps < done)
      throw InputError("--steps " + std::to_string(c.steps) + ": the run in " + dir.string() + " has done " +
                       std::to_string(done) + " steps already");
  }
  const std::vector<Transition> trans = transitions_of(data);
  if (trans.empty()) throw InputError(c.data + ": no transition has a next observation (episodes of one step?)");

  std::error_code ec;
  // What a fresh run makes before its first CQL step is removed again if an error stops it
  // there, so that a bad input leaves nothing behind (ERRORS.md, "Training"): the folder if
  // the run created it, else the run's files that were not there before.
  struct FolderGuard {
    bool armed = false;
    fs::path dir;                 ///< the folder the run created, or empty
    std::vector<fs::path> files;  ///< in a folder that was there: the files the run may create
    ~FolderGuard() {
      if (!armed) return;
      std::error_code ignored;
      if (!dir.empty()) fs::remove_all(dir, ignored);
      for (const fs::path& f : files) fs::remove(f, ignored);
    }
  } guard;
  if (!o.resume) {
    guard.armed = true;
    if (!fs::exists(dir))
      guard.dir = dir;
    else
      for (const fs::path& f : {config_path, encoder_path, encoded_path, cql_path, csv_path})
        if (!fs::exists(f)) guard.files.push_back(f);
  }
  fs::create_directories(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot create the run folder (" + ec.message() + ")");
  {
    // The resolved config beside the checkpoints; a resume given another --steps or --data
    // updates it, so that a later --resume continues to the same end.
    const std::string toml = train_config_toml(c);
    if (file_text(config_path) != toml) write_file_atomic(config_path, toml.data(), toml.size());
  }

  TrainSummary sum;
  if (!encoder) {
    encoder = encoders::make_encoder(c.encoder, data.info.observation_dim, c.seed);
    note("fitting the " + c.encoder.repr + " representation on " + std::to_string(data.observations.rows) + " observations");
    sum.fit = encoder->fit(data.observations, progress);
    sum.encoder_fitted = true;
    encoder->set_origin({data.info.layout_json, stamp.key(), stamp.json()});
  }
  if (encoder_key.empty()) {
    encoder->save(encoder_path);
    encoder_key = sha256_file_hex(encoder_path);
  }

  // The states CQL trains on.
  StateTable states;
  states.dim = encoder->latent_dim();
  const auto t_enc = std::chrono::steady_clock::now();
  if (encoder->kind() == encoders::EncoderKind::kRaw) {
    // Standardised in place, kept float16 (3.3 GB for 320k x 5136 instead of 6.6 GB).
    states.half = std::move(data.observations);
    std::vector<float> row(states.dim), z(states.dim);
    progress_begin(progress, "standardising observations", states.half.rows);
    for (std::size_t r = 0; r < states.half.rows; ++r) {
      states.half.rows_to_float(r, 1, row.data());
      encoder->encode(row.data(), 1, z.data());
      std::uint16_t* out = states.half.bits.data() + r * states.dim;
      encoders::floats_to_halves(z.data(), states.dim, out);
      for (std::size_t f = 0; f < states.dim; ++f)
        if (!dataset::half_is_finite(out[f]))
          throw InputError(c.data + ": row " + std::to_string(r) + ", feature " + std::to_string(f) +
                           " standardises to " + std::to_string(z[f]) +
                           ", beyond float16's range; fit the raw encoder on every row");
      if (r % 1024 == 0) progress_advance(progress, std::min<std::size_t>(1024, states.half.rows - r));
    }
    progress_end(progress);
  } else {
    const auto n = static_cast<std::int64_t>(data.observations.rows), d = static_cast<std::int64_t>(states.dim);
    bool cached = false;
    if (fs::exists(encoded_path)) {
      Checkpoint e = Checkpoint::read(encoded_path, "encoded-dataset", kCqlFormatVersion);
      if (e.meta("encoder_key") == encoder_key && e.meta("dataset_stamp_key") == stamp.key()) {
        states.full = e.floats("latents", {n, d});
        cached = true;
        note("reusing the encoded dataset " + encoded_path.string());
      }
    }
    if (!cached) {
      states.full = encoders::encode_all(*encoder, data.observations, progress);
      Checkpoint e("encoded-dataset", kCqlFormatVersion);
      e.set_meta("encoder_key", encoder_key);
      e.set_meta("dataset_stamp_key", stamp.key());
      e.put_floats("latents", {n, d}, states.full.data());
      e.write(encoded_path);
      sum.encode_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_enc).count();
    }
    data.observations = {};  // 3.3 GB freed before CQL starts
  }
  sum.state_dim = states.dim;

  // CQL.
  DiscreteCql cql(c.cql, states.dim, static_cast<std::uint64_t>(c.seed), cql_lanes());
  encoders::Rng rng(static_cast<std::uint64_t>(c.seed) * 0xd1342543de82ef95ULL + 11);
  long long step = 0;
  UpdateStats acc;  // sums over the current log interval (checkpointed, so a resume logs the same rows)
  int acc_n = 0;
  if (resume_ckpt) {
    if (resume_ckpt->meta("encoder_key") != encoder_key)
      throw InputError(cql_path.string() + ": written with another encoder than " + encoder_path.string());
    cql.load_state(*resume_ckpt);
    rng.set_state(std::stoull(resume_ckpt->meta("rng_state")));
    step = cql.steps();
    parse_accumulator(resume_ckpt->meta("log_accumulator"), acc, acc_n, cql_path.string());
    note("resuming at step " + std::to_string(step));
  }
  if (o.resume && !resume_ckpt)
    note(dir.string() + " holds no checkpoint yet (the run stopped before its first): training starts at step 0");
  if (const int dropped = truncate_csv(csv_path, step); dropped > 0)
    note(csv_path.string() + ": dropped " + std::to_string(dropped) + " malformed or out-of-order row" +
         (dropped > 1 ? "s" : "") + " of the log");
  std::ofstream csv(csv_path, std::ios::app);
  sum.start_step = step;
  guard.armed = false;  // from here on the folder is a run: stopped, it resumes

  auto checkpoint = [&] {
    Checkpoint k("cql", kCqlFormatVersion);
    k.set_meta("config_toml", train_config_toml(c));
    k.set_meta("dataset_stamp_key", stamp.key());
    k.set_meta("dataset_stamp_json", stamp.json());
    k.set_meta("encoder_key", encoder_key);
    k.set_meta("state_dim", std::to_string(states.dim));
    k.set_meta("rng_state", std::to_string(rng.state()));
    k.set_meta("log_accumulator", accumulator_text(acc, acc_n));
    cql.save_state(k);
    k.write(cql_path);
  };

  const std::size_t B = static_cast<std::size_t>(c.cql.batch_size), dim = states.dim;
  std::vector<std::size_t> rows(B), next(B);
  std::vector<float> s(B * dim), s2(B * dim), r(B), m(B);
  std::vector<std::int64_t> a(B);
  const long long last = o.stop_after_steps > 0 ? std::min<long long>(c.steps, o.stop_after_steps) : c.steps;
  const BlasThreadsScope blas_threads(1);  // each lane's products run on its own thread
  const auto t0 = std::chrono::steady_clock::now();
  progress_begin(progress, "cql (" + c.encoder.repr + ")", static_cast<std::size_t>(std::max(0LL, last - step)));
  while (step < last) {
    for (std::size_t k = 0; k < B; ++k) {
      const Transition& t = trans[rng.below(trans.size())];
      rows[k] = t.row;
      next[k] = t.next;
      a[k] = data.actions[t.row];
      r[k] = data.rewards[t.row];
      m[k] = t.bootstrap;
    }
    states.gather(rows.data(), B, s.data());
    states.gather(next.data(), B, s2.data());
    const UpdateStats st = cql.update({s.data(), a.data(), r.data(), s2.data(), m.data(), B});
    ++step;
    acc.loss += st.loss;
    acc.td_loss += st.td_loss;
    acc.cql_gap += st.cql_gap;
    acc.mean_q += st.mean_q;
    acc.td_error += st.td_error;
    ++acc_n;
    if (!std::isfinite(st.loss)) throw RunError("CQL loss is not finite at step " + std::to_string(step));
    if (step % c.log_interval_steps == 0 || step == c.steps) {
      const double k = acc_n;
      sum.last = {acc.loss / k, acc.td_loss / k, acc.cql_gap / k, acc.mean_q / k, acc.td_error / k};
      csv << csv_row(step, sum.last) << std::flush;
      acc = {};
      acc_n = 0;
    }
    if (step % c.checkpoint_interval_steps == 0 || step == last) checkpoint();
    progress_advance(progress, 1);
  }
  progress_end(progress);
  if (!csv) throw RunError(csv_path.string() + ": write failed");
  sum.cql_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  sum.end_step = step;
  sum.steps_per_s = sum.cql_s > 0 ? static_cast<double>(step - sum.start_step) / sum.cql_s : 0;
  return sum;
}

}  // namespace skyrelay::rl
