#include "core/atomic_file.h"

#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <cstring>
#include <mutex>
#include <string>
#include <system_error>

#include "core/error.h"

namespace skyrelay {
namespace fs = std::filesystem;

// A run killed by SIGKILL or a power cut cannot clean up after itself.
void remove_stale_temporaries(const fs::path& final_path) {
  std::error_code ec;
  fs::path dir = final_path.parent_path();
  if (dir.empty()) dir = ".";
  const std::string prefix = final_path.filename().string() + ".tmp-";
  for (const auto& entry : fs::directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string pid_text = name.substr(prefix.size());
    if (pid_text.empty() || pid_text.find_first_not_of("0123456789") != std::string::npos) continue;
    const long pid = std::stol(pid_text);
    if (pid == ::getpid()) continue;
    if (::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) fs::remove(entry.path(), ec);
  }
}

namespace {

// Temporary files open at this moment, so that an interrupt (Ctrl-C, SIGTERM, a closed
// terminal) removes them before the process ends. The signal handler may only read
// plain memory and call async-signal-safe functions, so each path is copied into a fixed
// slot; beyond kSlots open at once, a temporary file is left to the next run's
// remove_stale_temporaries.
struct TempSlot {
  std::atomic<bool> taken{false};
  std::atomic<bool> live{false};
  char path[4096];
};
std::array<TempSlot, 64> g_temp_slots;

extern "C" void remove_temporaries_and_reraise(int sig) {
  for (TempSlot& s : g_temp_slots)
    if (s.live.load(std::memory_order_acquire)) ::unlink(s.path);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void install_interrupt_cleanup() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
      struct sigaction old {};
      if (::sigaction(sig, nullptr, &old) != 0 || old.sa_handler != SIG_DFL) continue;  // keep a caller's own
      struct sigaction sa {};
      sa.sa_handler = remove_temporaries_and_reraise;
      sigemptyset(&sa.sa_mask);
      ::sigaction(sig, &sa, nullptr);
    }
  });
}

int claim_temp_slot(const fs::path& temp) {
  std::error_code ec;
  const std::string p = fs::absolute(temp, ec).string();
  if (ec || p.size() >= sizeof(TempSlot::path)) return -1;
  for (std::size_t i = 0; i < g_temp_slots.size(); ++i) {
    bool free = false;
    TempSlot& s = g_temp_slots[i];
    if (!s.taken.compare_exchange_strong(free, true, std::memory_order_acq_rel)) continue;
    std::memcpy(s.path, p.c_str(), p.size() + 1);
    s.live.store(true, std::memory_order_release);
    return static_cast<int>(i);
  }
  return -1;
}

void release_temp_slot(int i) {
  if (i < 0) return;
  g_temp_slots[static_cast<std::size_t>(i)].live.store(false, std::memory_order_release);
  g_temp_slots[static_cast<std::size_t>(i)].taken.store(false, std::memory_order_release);
}

void fsync_path(const fs::path& p, int flags) {
  const int fd = ::open(p.c_str(), flags);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}
}  // namespace

AtomicOutput::AtomicOutput(fs::path final_path) : final_(std::move(final_path)) {
  if (final_.empty()) throw InputError("output path is empty");
  std::error_code ec;
  // A device, a pipe or a socket (/dev/stdout, say) cannot be replaced by a rename; as root
  // the rename would even replace the device node.
  const fs::file_status st = fs::status(final_, ec);
  if (fs::exists(st) && !fs::is_regular_file(st) && !fs::is_directory(st))
    throw InputError(final_.string() + ": output path is not a regular file (a device or a pipe cannot be written "
                                       "atomically)");
  // A symbolic link is written through: the temporary file goes beside the link's target,
  // and the rename replaces the target (renamed onto the link, it would replace the link).
  for (int hops = 0; fs::is_symlink(fs::symlink_status(final_, ec)); ++hops) {
    if (hops == 40) throw InputError(final_.string() + ": too many levels of symbolic links");
    const fs::path target = fs::read_symlink(final_, ec);
    if (ec) break;
    final_ = target.is_absolute() ? target : final_.parent_path() / target;
  }
  fs::path dir = final_.parent_path();
  if (dir.empty()) dir = ".";
  if (!fs::is_directory(dir, ec)) {
    // Name the first component that is missing or is not a directory.
    fs::path p = dir;
    while (p.has_parent_path() && p.parent_path() != p && !fs::exists(p.parent_path(), ec)) p = p.parent_path();
    if (fs::exists(p, ec))
      throw InputError(final_.string() + ": output directory '" + dir.string() + "' cannot be created: '" +
                       p.string() + "' is not a directory");
    throw InputError(final_.string() + ": output directory '" + dir.string() + "' does not exist");
  }
  if (::access(dir.c_str(), W_OK) != 0)
    throw InputError(final_.string() + ": output directory '" + dir.string() + "' is not writable");
  if (fs::is_directory(final_, ec))
    throw InputError(final_.string() + ": output path is a directory");
  remove_stale_temporaries(final_);
  temp_ = final_;
  temp_ += ".tmp-" + std::to_string(::getpid());
  fs::remove(temp_, ec);
  install_interrupt_cleanup();
  slot_ = claim_temp_slot(temp_);
}

AtomicOutput::~AtomicOutput() {
  if (!committed_) {
    std::error_code ec;
    fs::remove(temp_, ec);
  }
  release_temp_slot(slot_);
}

void AtomicOutput::commit() {
  std::error_code ec;
  if (!fs::exists(temp_, ec)) throw RunError(final_.string() + ": nothing was written to " + temp_.string());
  fsync_path(temp_, O_RDONLY);
  fs::rename(temp_, final_, ec);
  if (ec) {
    fs::remove(temp_, ec);
    throw RunError(final_.string() + ": cannot rename temporary output: " + ec.message());
  }
  committed_ = true;
  release_temp_slot(slot_);
  slot_ = -1;
  fs::path dir = final_.parent_path();
  fsync_path(dir.empty() ? fs::path(".") : dir, O_RDONLY | O_DIRECTORY);
}

void write_file_atomic(const fs::path& path, const void* data, std::size_t bytes) {
  AtomicOutput out(path);
  const int fd = ::open(out.temp_path().c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw RunError(path.string() + ": cannot create temporary file: " + std::strerror(errno));
  const auto* p = static_cast<const char*>(data);
  std::size_t left = bytes;
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const std::string why = std::strerror(errno);
      ::close(fd);
      throw RunError(path.string() + ": write failed: " + why);
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  const int sync_rc = ::fsync(fd);
  const int sync_errno = errno;
  const int close_rc = ::close(fd);  // always close, even when fsync failed
  if (sync_rc != 0 || close_rc != 0)
    throw RunError(path.string() + ": write failed: " + std::strerror(sync_rc != 0 ? sync_errno : errno));
  out.commit();
}

bool is_file_name_safe(const std::string& name) {
  if (name.empty() || name == "." || name == "..") return false;
  for (const char c : name)
    if (!((c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' || c == '_' ||
          c == '-'))
      return false;
  return true;
}

}  // namespace skyrelay
