// `skyrelay`: the one command users type. It finds the command family in its arguments
// (commands.h) and replaces itself (execv) with the program that runs it, found beside
// itself, passing every argument on unchanged: exit codes, signals and the process id stay
// those of the command. `skyrelay --version` is answered here, without loading any library
// of the engine; everything else without a family (--help, usage errors) goes to the
// engine program, which prints the full command tree.
// Exit codes: 0 ok, 1 usage, 2 bad input or data, 3 run failure (README.md, ERRORS.md).
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>
#include <string_view>
#include <system_error>

#include "commands.h"
#include "core/error.h"
#include "core/version.h"

namespace {

/// Folder of the running executable.
std::filesystem::path own_folder(const char* argv0) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec) return self.parent_path();
  return std::filesystem::absolute(argv0, ec).parent_path();
}

}  // namespace

int main(int argc, char** argv) {
  using namespace skyrelay;
  std::string_view program = cli::kEngineProgram;
  bool family_found = false;
  for (int i = 1; i < argc && !family_found; ++i) {
    if (const cli::CommandFamily* f = cli::find_family(argv[i])) {
      program = f->program;
      family_found = true;
    }
  }
  if (!family_found && argc == 2 && std::string_view(argv[1]) == "--version") {
    std::printf("skyrelay %s\n", kVersion);
    return 0;
  }
  if (!family_found) {  // a word that names no command (the value of --threads aside)
    for (int i = 1; i < argc; ++i) {
      const std::string_view a = argv[i];
      if (a == "--threads") {
        ++i;
      } else if (!a.starts_with("-")) {
        std::fprintf(stderr, "[error] unknown command '%s'; `skyrelay --help` lists the commands\n", argv[i]);
        return static_cast<int>(ExitCode::kUsage);
      }
    }
  }
  const std::filesystem::path target = own_folder(argv[0]) / std::string(program);
  argv[0] = const_cast<char*>(target.c_str());
  ::execv(target.c_str(), argv);
  std::fprintf(stderr, "[error] %s: cannot run it (%s); it is built beside skyrelay by the same build\n",
               target.c_str(), std::strerror(errno));
  return static_cast<int>(ExitCode::kRunFailure);
}
