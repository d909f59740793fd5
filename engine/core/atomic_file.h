#pragma once
// Crash-safe output: write to a temporary file beside the target, then rename.
// A partial output never appears at the final path.
#include <cstddef>
#include <filesystem>
#include <string>

namespace skyrelay {

/// RAII owner of a temporary output file. Write to temp_path(); commit() fsyncs it and
/// renames it onto final_path() atomically. If commit() is never called (an exception,
/// a crash), the destructor removes the temporary file and the final path is untouched.
///
/// The temporary name is "<final>.tmp-<pid>" in the same directory, so the rename never
/// crosses file systems. The constructor checks that the directory exists and is
/// writable, and throws InputError naming it otherwise. It also removes temporary files
/// of the same target left by processes that no longer exist (killed runs). A symbolic
/// link is written through (final_path() is then its target); a device, pipe or socket
/// is refused with InputError. An interrupt (SIGINT, SIGTERM, SIGHUP, where the program
/// left their default action) removes the temporary files open at the time, then ends
/// the process as the signal would have.
class AtomicOutput {
 public:
  explicit AtomicOutput(std::filesystem::path final_path);
  ~AtomicOutput();
  AtomicOutput(const AtomicOutput&) = delete;
  AtomicOutput& operator=(const AtomicOutput&) = delete;

  [[nodiscard]] const std::filesystem::path& temp_path() const { return temp_; }
  [[nodiscard]] const std::filesystem::path& final_path() const { return final_; }
  /// fsync the temporary file, rename it onto the final path, fsync the directory.
  /// Throws RunError on failure (the temporary file is then removed).
  void commit();

 private:
  std::filesystem::path final_;
  std::filesystem::path temp_;
  bool committed_ = false;
  int slot_ = -1;  ///< its entry in the interrupt cleanup list, -1 if none
};

/// Removes the "<final>.tmp-<pid>" files of `final_path` whose process no longer exists
/// (AtomicOutput does it for the target it writes; a run that keeps a finished target
/// instead of writing it calls this).
void remove_stale_temporaries(const std::filesystem::path& final_path);

/// Longest name `final` for which AtomicOutput's "<final>.tmp-<pid>" still fits a file
/// name (255 bytes on Linux's file systems), with room for any pid.
inline constexpr std::size_t kMaxAtomicFileNameBytes = 255 - 16;

/// True if `name` can be used as a file name as it is, on every system skyrelay runs on:
/// letters, digits, '.', '_' and '-' only, and neither "." nor "..".
[[nodiscard]] bool is_file_name_safe(const std::string& name);

/// Write a whole byte string to `path` atomically (temp file + rename).
void write_file_atomic(const std::filesystem::path& path, const void* data, std::size_t bytes);
inline void write_file_atomic(const std::filesystem::path& path, const std::string& text) {
  write_file_atomic(path, text.data(), text.size());
}

}  // namespace skyrelay
