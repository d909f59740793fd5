#pragma once
// Helpers shared by skyrelay's test suites.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace skyrelay::test {

/// A fresh temporary directory, removed (recursively) when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

/// Result of running the skyrelay binary.
struct CommandResult {
  int exit_code = -1;
  std::string output;  ///< stdout and stderr together
};

/// Runs `build/skyrelay <args>` (args are passed through /bin/sh, quote as needed),
/// capturing its output.
CommandResult run_skyrelay(const std::string& args);
/// Runs `shell_command` through /bin/sh, capturing stdout and stderr together.
CommandResult run_command(const std::string& shell_command);

/// The Ireland data folder that ships in the checkout (assets/data/ireland). Throws if it
/// is missing: every real-data test runs, none skips.
std::filesystem::path ireland_data_dir();

/// Source tree root (for assets/).
std::filesystem::path source_dir();

/// Files in a directory (names only), to assert that no partial output was left.
std::vector<std::string> list_dir(const std::filesystem::path& dir);

/// Every byte of a file; "" when it cannot be opened.
std::string read_file_bytes(const std::filesystem::path& path);

}  // namespace skyrelay::test
