// `skyrelay train`: representation + discrete CQL on an offline dataset (docs/learning.md).
#include <spdlog/spdlog.h>

#include <filesystem>
#include <memory>

#include "cli.h"
#include "core/error.h"
#include "learn_commands.h"
#include "rl/train.h"

namespace skyrelay::cli {
namespace {

/// Options of `train`: the run's config and how this invocation runs.
struct TrainCommandOptions {
  rl::TrainConfig config;       ///< what the results depend on
  rl::TrainRunOptions run;      ///< run folder, resume, encoder reuse
  std::string out;              ///< run folder of a new run
  std::string resume;           ///< run folder to continue
  std::string encoder;          ///< fitted encoder checkpoint to reuse
};

void run_train(TrainCommandOptions& o, CLI::App& cmd) {
  rl::TrainConfig c = o.config;
  rl::TrainRunOptions run = o.run;
  if (!o.resume.empty()) {
    for (const CLI::Option* opt : cmd.get_options()) {
      const std::string name = opt->get_name();
      if (opt->count() && name != "--resume" && name != "--data" && name != "--steps" && name != "--stop-after-steps")
        throw InputError(name + ": --resume continues the run's own config (only --data and --steps may be given)");
    }
    c = rl::load_run_config(o.resume);
    if (cmd.count("--data")) c.data = std::filesystem::absolute(o.config.data).lexically_normal().string();
    if (cmd.count("--steps")) c.steps = o.config.steps;
    run.run_dir = o.resume;
    run.resume = true;
  } else {
    // Usage errors (exit 1), as a missing option that is always required.
    if (o.out.empty()) throw CLI::RequiredError("--out (a run folder, or --resume RUN)");
    if (c.data.empty()) throw CLI::RequiredError("--data");
    // config.toml keeps the dataset's absolute path, so that --resume and evaluate work
    // from any working directory.
    c.data = std::filesystem::absolute(c.data).lexically_normal().string();
    run.run_dir = o.out;
    run.encoder = o.encoder;
  }
  encoders::parse_encoder_kind(c.encoder.repr);
  rl::validate_train_config(c);
  const rl::TrainSummary s = rl::train(c, run, progress(), [](const std::string& m) { spdlog::info("{}", m); });
  if (s.encoder_fitted) {
    const auto& f = s.fit;
    spdlog::info("{} fitted in {:.1f} s: reconstruction MSE {:.4g} -> {:.4g} (the same rows, from the latent mean){}",
                 c.encoder.repr, f.seconds, f.initial_reconstruction, f.final_reconstruction,
                 f.kl.empty() ? std::string() : fmt::format(", KL {:.4g} in the last epoch", f.kl.back()));
  }
  spdlog::info("cql: steps {} -> {} in {:.1f} s ({:.0f} steps/s, state dim {}); last interval: loss {:.4g}, td {:.4g}, "
               "cql gap {:.4g}, mean Q {:.4g}",
               s.start_step, s.end_step, s.cql_s, s.steps_per_s, s.state_dim, s.last.loss, s.last.td_loss, s.last.cql_gap,
               s.last.mean_q);
  if (s.end_step < c.steps)
    spdlog::info("stopped at step {} of {}; 'skyrelay train --resume {}' continues", s.end_step, c.steps,
                 run.run_dir.string());
}

}  // namespace

void add_train_commands(CLI::App& root) {
  auto o = std::make_shared<TrainCommandOptions>();
  CLI::App* cmd = add_family(root, "train");
  cmd->footer("Fits the representation on the dataset's observations, encodes the dataset, then trains discrete CQL "
              "(CQL(H), Double-DQN target) on it. Writes config.toml, encoder.ckpt, encoded.ckpt, cql.ckpt and "
              "train.csv into the run folder (docs/learning.md).");
  rl::TrainConfig& c = o->config;
  cmd->add_option("--data", c.data, "Offline dataset (HDF5 from 'skyrelay dataset')");
  cmd->add_option("--out", o->out, "Run folder of a new run");
  cmd->add_option("--resume", o->resume, "Continue the run in this folder from its last checkpoint");
  cmd->add_option("--repr", c.encoder.repr, "Representation: raw, pca, ae or vae");
  cmd->add_option("--latent", c.encoder.latent_dim, "Latent dimension d_z (pca, ae, vae)");
  cmd->add_option("--encoder-epochs", c.encoder.epochs, "Training epochs of the ae / vae");
  cmd->add_option("--encoder", o->encoder, "Use this fitted encoder checkpoint instead of fitting one");
  cmd->add_option("--beta-kl", c.encoder.beta_kl, "VAE: weight of the KL term");
  cmd->add_option("--hidden-units", c.encoder.hidden_units, "AE / VAE: hidden widths of the encoder MLP");
  cmd->add_option("--fit-rows", c.encoder.fit_rows, "Rows the encoder is fitted on (seeded sample; 0: all)");
  cmd->add_option("--steps", c.steps, "CQL gradient steps");
  cmd->add_option("--seed", c.seed, "Seed of the run")->check(non_negative_integer());
  cmd->add_option("--alpha", c.cql.alpha, "CQL: weight of the conservative term");
  cmd->add_option("--lr", c.cql.learning_rate, "CQL: Adam learning rate");
  cmd->add_option("--batch", c.cql.batch_size, "CQL: minibatch size");
  cmd->add_option("--td-loss", c.cql.td_loss, "CQL: TD loss, huber or mse");
  cmd->add_option("--log-interval", c.log_interval_steps, "Steps between rows of train.csv");
  cmd->add_option("--checkpoint-interval", c.checkpoint_interval_steps, "Steps between checkpoints");
  cmd->add_option("--stop-after-steps", o->run.stop_after_steps,
                  "Stop after this step with a checkpoint (0: run to the end); --resume continues")
      ->check(non_negative_integer());
  cmd->callback([o, cmd] { run_train(*o, *cmd); });
}

}  // namespace skyrelay::cli
