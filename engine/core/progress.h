#pragma once
// Progress reporting. Library code reports through a Progress sink and never prints;
// apps pass a terminal progress bar, tests pass nothing.
#include <cstddef>
#include <string_view>

namespace skyrelay {

/// Receives progress of a long operation. Implementations must be thread-safe:
/// advance() may be called from worker threads.
class Progress {
 public:
  virtual ~Progress() = default;
  /// A new stage begins with `total` units of work.
  virtual void begin(std::string_view stage, std::size_t total) = 0;
  /// `units` more units of the current stage are done.
  virtual void advance(std::size_t units) = 0;
  /// The current stage is finished.
  virtual void end() = 0;
};

/// Null-safe helpers so library code can take `Progress*` that may be null.
inline void progress_begin(Progress* p, std::string_view stage, std::size_t total) {
  if (p) p->begin(stage, total);
}
inline void progress_advance(Progress* p, std::size_t units = 1) {
  if (p) p->advance(units);
}
inline void progress_end(Progress* p) {
  if (p) p->end();
}

}  // namespace skyrelay
