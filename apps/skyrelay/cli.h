#pragma once
// Shared plumbing of the skyrelay CLI: the command families, a terminal progress
// bar, and validation helpers. Every subcommand runs parse -> validate -> open -> run;
// errors are thrown as skyrelay::Error and mapped to exit codes in main.cpp.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <string_view>
#include <mutex>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/progress.h"

namespace skyrelay::cli {

/// Adds the command family `name` of commands.h to `root`, with its summary from there.
CLI::App* add_family(CLI::App& root, std::string_view name);

/// The engine's command families, one function each (cmd_<family>.cpp). main.cpp calls
/// them explicitly, in the order of commands.h.
void add_terrain_commands(CLI::App& root);
void add_coverage_commands(CLI::App& root);
void add_scenario_commands(CLI::App& root);
void add_csfub_commands(CLI::App& root);
void add_dataset_commands(CLI::App& root);
void add_demo_commands(CLI::App& root);
void add_bench_commands(CLI::App& root);

/// Progress bar on stderr. Redraws at most 10 times a second; when stderr is not a
/// terminal it logs one line per 10 % instead. Thread-safe.
class TerminalProgress : public Progress {
 public:
  TerminalProgress();
  void begin(std::string_view stage, std::size_t total) override;
  void advance(std::size_t units) override;
  void end() override;

 private:
  void draw(bool final);
  std::mutex mutex_;
  std::string stage_;
  std::size_t total_ = 0;
  std::atomic<std::size_t> done_{0};
  std::chrono::steady_clock::time_point start_, last_draw_;
  int last_decile_ = -1;
  bool tty_ = false;
  bool active_ = false;
};

/// Global progress sink chosen by --quiet/--no-progress; may be null.
Progress* progress();

/// The global flags of every skyrelay program, before or after the subcommand.
struct GlobalFlags {
  bool verbose = false;      ///< -v: debug log
  bool quiet = false;        ///< -q: warnings and errors only, no progress bar
  bool no_progress = false;  ///< --no-progress
  int threads = 0;           ///< --threads N (0: the program's default)
};

/// Start-up shared by the programs: the stderr logger, the root app's name, version,
/// required subcommand, fallthrough of global flags and printed defaults, the global flags
/// themselves (`threads_help` documents --threads), the log level and the progress bar.
/// The flags are read from argv at once, so that logging and progress are set before any
/// subcommand callback runs; CLI11 still validates and documents them.
/// The flags live as long as the program (CLI11 writes them again while it parses).
const GlobalFlags& start_program(CLI::App& app, int argc, char** argv, const std::string& threads_help);

/// Parses `argv` and runs the chosen subcommand: CLI11 usage errors exit 1, skyrelay::Error
/// its own code, anything else 3, each as one log line.
int run_program(CLI::App& app, int argc, char** argv);

/// Seconds of wall time since t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// CLI11 check of a whole number >= 0 ("--seed: expected a whole number >= 0, got '-1'"),
/// in place of CLI::NonNegativeNumber, whose message prints the whole double range.
const CLI::Validator& non_negative_integer();
/// A user-trajectory seed: a whole number 0..2^64-1 (such seeds are recorded in no TOML config).
const CLI::Validator& trajectory_seed();
/// CLI11 check of --threads: 0 (one per core) to parallel::kMaxThreads.
const CLI::Validator& thread_count();

/// Throws InputError unless v is finite: "<what>: expected a finite number, got nan".
void require_finite(double v, const std::string& what);
/// A command's file flag (or what names the file) and its path.
using FileFlag = std::pair<std::string, std::string>;
/// Throws InputError if two of `outputs` are one file, which the later write would
/// silently replace ("--png a.tif: the same file as --out"), or if an output is one of
/// `inputs`, which the write would destroy ("--out t.tif: the same file as the input
/// --terrain"). Empty paths are skipped; links are resolved.
void require_distinct_outputs(const std::vector<FileFlag>& outputs, const std::vector<FileFlag>& inputs = {});
/// Checks, before any work, that every output (empty paths skipped) can be written where it
/// is named (AtomicOutput's checks: its folder exists and is writable, it is not a folder),
/// so that a command with several outputs never writes one and then fails on another.
void probe_outputs(const std::vector<FileFlag>& outputs);
/// Both of the above on the same outputs: the check of a command whose outputs are all new files.
void require_usable_outputs(const std::vector<FileFlag>& outputs, const std::vector<FileFlag>& inputs = {});
/// Parses "A,B" into two finite doubles; throws InputError naming `what` otherwise.
std::pair<double, double> parse_pair(const std::string& text, const std::string& what);

}  // namespace skyrelay::cli
