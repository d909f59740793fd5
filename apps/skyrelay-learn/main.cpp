// skyrelay-learn: the learning commands of `skyrelay` (front.cpp dispatches to it). Links
// libtorch; sets up malloc, threads and checks the BLAS before anything else.
// Exit codes: 0 ok, 1 usage, 2 bad input or data, 3 run failure (README.md, ERRORS.md).
#include <spdlog/spdlog.h>

#include "cli.h"
#include "learn_commands.h"
#include "rl/compute.h"

int main(int argc, char** argv) {
  using namespace skyrelay;
  rl::tune_malloc();
  CLI::App app{"skyrelay (learning commands): representations and offline RL on skyrelay datasets.\n"
               "Exit codes: 0 ok, 1 usage, 2 bad input or data, 3 run failure."};
  const cli::GlobalFlags& flags = cli::start_program(
      app, argc, argv,
      "BLAS threads (1: single-thread mode, bit-reproducible resume; 0: 2 or the core count if fewer); "
      "torch itself always runs 1 thread, and CQL with 2 or more runs its steps on two lanes of "
      "one-thread products, the same bits as one");
  const rl::ComputeSetup compute = rl::configure_compute(flags.threads);
  spdlog::debug("compute: {}", rl::describe(compute));
  for (const auto& w : compute.warnings) spdlog::warn("{}", w);
  if (!compute.blas_core_note.empty()) spdlog::info("{}", compute.blas_core_note);

  cli::add_train_commands(app);
  cli::add_evaluate_commands(app);

  return cli::run_program(app, argc, argv);
}
