#pragma once
// skyrelay error types. Library code never exits or prints: it throws one of
// these, and the app maps each to its documented exit code (see README.md).
#include <stdexcept>
#include <string>
#include <string_view>

namespace skyrelay {

/// Process exit codes used by every skyrelay command.
enum class ExitCode : int {
  kOk = 0,          ///< success
  kUsage = 1,       ///< bad command line (unknown flag, missing argument)
  kBadInput = 2,    ///< bad input file, data or configuration value
  kRunFailure = 3,  ///< the run itself failed (I/O error mid-write, library failure)
};

/// `text` with each control character (a newline, a NUL, a terminal escape's ESC) written
/// as \xNN, other bytes unchanged (so applying it twice changes nothing more): an error
/// echoes file names and file contents, which must neither break its one line, nor end it
/// early at a NUL, nor drive the terminal.
inline std::string escape_control_characters(std::string_view text) {
  static constexpr char kHex[] = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u != 0x7f) {
      out += c;
    } else {
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 15];
    }
  }
  return out;
}

/// Base of all skyrelay errors; carries the exit code the app should use. The message is
/// kept with its control characters escaped (escape_control_characters), so what() is the
/// whole message even where it echoes a NUL byte.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message)
      : std::runtime_error(escape_control_characters(message)), code_(code) {}
  [[nodiscard]] ExitCode code() const noexcept { return code_; }

 private:
  ExitCode code_;
};

/// Bad input: missing or corrupt file, raster without georeferencing, value out of
/// range, unknown config key, stale cache. The message names the file or value and
/// what was expected. Exit code 2.
class InputError : public Error {
 public:
  explicit InputError(const std::string& message) : Error(ExitCode::kBadInput, message) {}
};

/// Failure while running on valid input (write error, disk full, library error). Exit code 3.
class RunError : public Error {
 public:
  explicit RunError(const std::string& message) : Error(ExitCode::kRunFailure, message) {}
};

/// Invariant check: throws RunError naming the failed condition. Used for internal
/// consistency, never for user input (use InputError for that).
#define SKYRELAY_CHECK(cond, msg)                                                        \
  do {                                                                                   \
    if (!(cond))                                                                         \
      throw ::skyrelay::RunError(std::string("internal check failed: ") + #cond + ": " + \
                                 (msg));                                                 \
  } while (0)

}  // namespace skyrelay
