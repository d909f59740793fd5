#include "cli.h"

#include "commands.h"
#include "core/atomic_file.h"
#include "core/parallel.h"
#include "core/parse_text.h"
#include "core/version.h"

#include <unistd.h>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <limits>
#include <cstdlib>
#include <cstdio>
#include <sstream>
#include <vector>

#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

namespace skyrelay::cli {

namespace {
Progress* g_progress = nullptr;
}  // namespace

Progress* progress() { return g_progress; }

const GlobalFlags& start_program(CLI::App& app, int argc, char** argv, const std::string& threads_help) {
  spdlog::set_default_logger(spdlog::stderr_color_mt("skyrelay"));
  spdlog::set_pattern("[%H:%M:%S] [%^%l%$] %v");
  app.name("skyrelay");
  app.set_version_flag("--version", std::string("skyrelay ") + kVersion);
  app.require_subcommand(1);
  app.fallthrough();  // global flags after the subcommand too: `skyrelay coverage -q ...`
  app.option_defaults()->always_capture_default();
  // CLI11 writes the flags again while it parses, so they live as long as the program.
  static GlobalFlags g;
  app.add_flag("-v,--verbose", g.verbose, "Log debug messages");
  app.add_flag("-q,--quiet", g.quiet, "Log warnings and errors only; no progress bar");
  app.add_flag("--no-progress", g.no_progress, "Do not draw progress bars");
  app.add_option("--threads", g.threads, threads_help)->check(thread_count());
  for (int i = 1; i < argc; ++i) {
    const std::string_view a = argv[i];
    if (a == "--threads" && i + 1 < argc) g.threads = std::atoi(argv[i + 1]);
    g.verbose |= (a == "-v" || a == "--verbose");
    g.quiet |= (a == "-q" || a == "--quiet");
    g.no_progress |= (a == "--no-progress");
  }
  spdlog::set_level(g.verbose ? spdlog::level::debug : g.quiet ? spdlog::level::warn : spdlog::level::info);
  static TerminalProgress bar;
  g_progress = (g.quiet || g.no_progress) ? nullptr : &bar;
  return g;
}

int run_program(CLI::App& app, int argc, char** argv) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == static_cast<int>(CLI::ExitCodes::Success)) return app.exit(e);  // --help, --version
    // One line, as every other error: the message, then where the options are explained.
    std::string command = app.get_name();
    for (const CLI::App* a = &app; !a->get_subcommands().empty();) {
      a = a->get_subcommands().front();
      command += " " + a->get_name();
    }
    spdlog::error("{}; `{} --help` lists the options", escape_control_characters(e.what()), command);
    return static_cast<int>(ExitCode::kUsage);
  } catch (const Error& e) {
    spdlog::error("{}", escape_control_characters(e.what()));
    return static_cast<int>(e.code());
  } catch (const std::exception& e) {
    spdlog::error("{}", escape_control_characters(e.what()));
    return static_cast<int>(ExitCode::kRunFailure);
  }
  return 0;
}

CLI::App* add_family(CLI::App& root, std::string_view name) {
  const CommandFamily* f = find_family(name);
  if (!f) throw RunError("command family '" + std::string(name) + "' is missing from commands.h");
  return root.add_subcommand(std::string(f->name), std::string(f->summary));
}

TerminalProgress::TerminalProgress() : tty_(::isatty(STDERR_FILENO) != 0) {}

void TerminalProgress::begin(std::string_view stage, std::size_t total) {
  std::lock_guard lock(mutex_);
  stage_ = stage;
  total_ = total;
  done_ = 0;
  last_decile_ = -1;
  active_ = true;
  start_ = last_draw_ = std::chrono::steady_clock::now();
  if (!tty_) spdlog::info("{}: {} units", stage_, total_);
}

void TerminalProgress::advance(std::size_t units) {
  done_ += units;
  const auto now = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_, std::try_to_lock);
  if (!lock.owns_lock() || !active_) return;
  if (tty_ && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  draw(false);
}

void TerminalProgress::end() {
  std::lock_guard lock(mutex_);
  if (!active_) return;
  done_ = total_;
  draw(true);
  active_ = false;
}

void TerminalProgress::draw(bool final) {
  const std::size_t done = std::min<std::size_t>(done_.load(), total_);
  const double frac = total_ ? static_cast<double>(done) / total_ : 1.0;
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (tty_) {
    constexpr int kWidth = 30;
    const int fill = static_cast<int>(frac * kWidth);
    std::string bar(fill, '#');
    bar.resize(kWidth, '.');
    const double eta_s = frac > 0 ? elapsed_s * (1 - frac) / frac : 0.0;
    std::fprintf(stderr, "\r%-28.28s [%s] %5.1f%% %zu/%zu  %.1fs elapsed, %.1fs left   ",
                 stage_.c_str(), bar.c_str(), 100 * frac, done, total_, elapsed_s, eta_s);
    if (final) std::fputc('\n', stderr);
    std::fflush(stderr);
  } else {
    const int decile = static_cast<int>(frac * 10);
    if (decile != last_decile_ || final) {
      last_decile_ = decile;
      if (final)
        spdlog::info("{}: done in {:.2f} s", stage_, elapsed_s);
      else if (decile > 0)
        spdlog::info("{}: {}%", stage_, decile * 10);
    }
  }
}

void require_distinct_outputs(const std::vector<FileFlag>& outputs, const std::vector<FileFlag>& inputs) {
  auto resolved = [](const std::string& path) {
    std::error_code ec;
    std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
    if (ec) p = std::filesystem::absolute(path).lexically_normal();
    return p;
  };
  std::vector<std::pair<std::string, std::filesystem::path>> in, seen;
  for (const auto& [flag, path] : inputs)
    if (!path.empty()) in.emplace_back(flag, resolved(path));
  for (const auto& [flag, path] : outputs) {
    if (path.empty()) continue;
    const std::filesystem::path p = resolved(path);
    for (const auto& [input_flag, input] : in)
      if (p == input) throw InputError(flag + " " + path + ": the same file as the input " + input_flag);
    for (const auto& [other_flag, other] : seen)
      if (p == other) throw InputError(flag + " " + path + ": the same file as " + other_flag);
    seen.emplace_back(flag, p);
  }
}

void probe_outputs(const std::vector<FileFlag>& outputs) {
  for (const auto& [flag, path] : outputs)
    if (!path.empty()) AtomicOutput probe(path);
}

void require_usable_outputs(const std::vector<FileFlag>& outputs, const std::vector<FileFlag>& inputs) {
  require_distinct_outputs(outputs, inputs);
  probe_outputs(outputs);
}

namespace {
/// Whether `text` is a whole number in lo..hi, written in decimal digits alone.
template <class Int>
bool whole_number_within(const std::string& text, Int lo, Int hi) {
  Int v = 0;
  const auto r = std::from_chars(text.data(), text.data() + text.size(), v);
  return !text.empty() && text.find_first_not_of("0123456789") == std::string::npos && r.ec == std::errc() &&
         r.ptr == text.data() + text.size() && v >= lo && v <= hi;
}
}  // namespace

const CLI::Validator& non_negative_integer() {
  // The bound is TOML's largest integer: every value is recorded in a config or profile.
  static const CLI::Validator check(
      [](std::string& text) -> std::string {
        return whole_number_within<std::int64_t>(text, 0, std::numeric_limits<std::int64_t>::max())
                   ? std::string()
                   : "expected a whole number 0..9223372036854775807, got '" + text + "'";
      },
      "");
  return check;
}

const CLI::Validator& trajectory_seed() {
  // A trajectory seed is a 64-bit value and goes into no config: every value of one is
  // valid (a dataset's episodes draw theirs over the whole range).
  static const CLI::Validator check(
      [](std::string& text) -> std::string {
        return whole_number_within<std::uint64_t>(text, 0, std::numeric_limits<std::uint64_t>::max())
                   ? std::string()
                   : "expected a whole number 0..18446744073709551615, got '" + text + "'";
      },
      "");
  return check;
}

const CLI::Validator& thread_count() {
  static const CLI::Validator check(
      [](std::string& text) -> std::string {
        return whole_number_within<std::int64_t>(text, 0, parallel::kMaxThreads)
                   ? std::string()
                   : "expected 0 (one per core) to " + std::to_string(parallel::kMaxThreads) + " threads, got '" + text + "'";
      },
      "");
  return check;
}

void require_finite(double v, const std::string& what) {
  if (!std::isfinite(v)) {
    std::ostringstream os;
    os << what << ": expected a finite number, got " << v;
    throw InputError(os.str());
  }
}

std::pair<double, double> parse_pair(const std::string& text, const std::string& what) {
  const auto comma = text.find(',');
  if (comma == std::string::npos) throw InputError(what + ": expected 'A,B', got '" + text + "'");
  const std::optional<double> a = parse_decimal(std::string_view(text).substr(0, comma));
  const std::optional<double> b = parse_decimal(std::string_view(text).substr(comma + 1));
  if (!a || !b) throw InputError(what + ": expected two numbers 'A,B', got '" + text + "'");
  require_finite(*a, what);
  require_finite(*b, what);
  return {*a, *b};
}

}  // namespace skyrelay::cli
