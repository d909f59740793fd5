#pragma once
// Starting and killing the skyrelay binary, for crash-safety tests.
#include <sys/types.h>

#include <string>
#include <vector>

namespace skyrelay::test {

/// Starts build/skyrelay with `args` (no shell), output to /dev/null. Returns its pid.
pid_t spawn_skyrelay(const std::vector<std::string>& args);
/// Waits for `pid`; returns its exit code, or 128 + signal number.
int wait_exit(pid_t pid);
/// Runs to completion and returns the exit code.
int run_to_completion(const std::vector<std::string>& args);

}  // namespace skyrelay::test
