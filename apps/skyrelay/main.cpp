// skyrelay-engine: the engine commands of `skyrelay` (front.cpp dispatches to it). Never
// links libtorch.
// Exit codes: 0 ok, 1 usage, 2 bad input or data, 3 run failure (README.md, ERRORS.md).
#include <tbb/global_control.h>

#include <memory>
#include <string>

#include "cli.h"
#include "commands.h"

int main(int argc, char** argv) {
  using namespace skyrelay;
  CLI::App app{"skyrelay: terrain-aware UAV relaying - coverage rasters over real terrain,\n"
               "the CS-FUB feasibility bound, and offline RL datasets.\n"
               "Exit codes: 0 ok, 1 usage, 2 bad input or data, 3 run failure."};
  const cli::GlobalFlags& flags =
      cli::start_program(app, argc, argv, "Worker threads for parallel work (0: one per core)");
  std::unique_ptr<tbb::global_control> thread_limit;
  if (flags.threads > 0)
    thread_limit = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism,
                                                         static_cast<std::size_t>(flags.threads));

  // Every family of commands.h that this program runs, registered explicitly.
  cli::add_terrain_commands(app);
  cli::add_coverage_commands(app);
  cli::add_scenario_commands(app);
  cli::add_csfub_commands(app);
  cli::add_dataset_commands(app);
  cli::add_demo_commands(app);
  cli::add_bench_commands(app);

  {
    // The families other programs run (commands.h), so that --help lists every command.
    // Set after the families are added: CLI11 copies a parent's footer into the subcommands
    // made after it.
    std::string others;
    for (const cli::CommandFamily& f : cli::kCommandFamilies)
      if (f.program != cli::kEngineProgram)
        others += "  " + std::string(f.name) + std::string(f.name.size() < 26 ? 26 - f.name.size() : 1, ' ') +
                  std::string(f.summary) + " (" + std::string(f.program) + ")\n";
    if (!others.empty()) app.footer("\nCommands of the other programs (skyrelay runs them alike):\n" + others);
  }

  return cli::run_program(app, argc, argv);
}
