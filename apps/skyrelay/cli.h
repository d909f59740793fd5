#pragma once
// Shared plumbing of the skyrelay CLI: subcommand registration, a terminal progress
// bar, and validation helpers. Every subcommand runs parse -> validate -> open -> run;
// errors are thrown as skyrelay::Error and mapped to exit codes in main.cpp.
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cmath>
#include <functional>
#include <mutex>
#include <string>

#include "core/error.h"
#include "core/progress.h"

namespace skyrelay::cli {

/// A function that adds one subcommand (or a family) to the root app.
using CommandAdder = std::function<void(CLI::App& root)>;

/// Registers a subcommand family; `order` sorts them in --help (lower first).
struct CommandRegistrar {
  CommandRegistrar(int order, CommandAdder adder);
};

/// Adds every registered subcommand to `root`, in order.
void add_registered_commands(CLI::App& root);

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

/// Seconds of wall time since t0.
inline double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

/// Throws InputError unless v is finite: "<what>: expected a finite number, got nan".
void require_finite(double v, const std::string& what);
/// Parses "A,B" into two finite doubles; throws InputError naming `what` otherwise.
std::pair<double, double> parse_pair(const std::string& text, const std::string& what);

}  // namespace skyrelay::cli
