// Runs the tandem program (TANDEM_CLI, the build's binary) for the end-to-end tests of tests/apps: one
// shell command line with stdout and stderr redirected to files in a folder, read back after it ends.
#pragma once

#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "io/temp_files.hpp"
#include "test_util.hpp"

namespace tandem::test {

/// What one run of the program gave.
struct CliRun {
  /// What std::system returned, the raw wait status: 0 exactly when the program exited with 0, else
  /// not 0 (exit code 1 is 256, a signal its number, -1 when no shell could be started).
  int status = -1;
  /// The exit code (0 success, 1 runtime error, 2 usage error, ...), -1 when the program did not exit
  /// by itself (killed by a signal) or no shell could be started.
  int rc = -1;
  std::string out, err;  ///< what it wrote on stdout and on stderr
};

/// Runs the shell command line `cmd` with stdout and stderr redirected to stdout.txt and stderr.txt in
/// `folder` (overwritten by each run).
inline CliRun run_shell(const std::string& folder, const std::string& cmd) {
  const std::string o = (std::filesystem::path(folder) / "stdout.txt").string();
  const std::string e = (std::filesystem::path(folder) / "stderr.txt").string();
  const int st = std::system((cmd + " >" + o + " 2>" + e).c_str());
  return {st, st != -1 && WIFEXITED(st) ? WEXITSTATUS(st) : -1, slurp(o), slurp(e)};
}

/// `tandem ARGS`, its output captured in `folder`.
inline CliRun run_cli(const std::string& folder, const std::string& args) {
  return run_shell(folder, std::string(TANDEM_CLI) + " " + args);
}

/// `tandem ARGS`, its output captured in the test's temporary folder.
inline CliRun run_cli(const TempDir& dir, const std::string& args) { return run_cli(dir.path(""), args); }

/// `tandem ARGS` run with `cwd` as the current directory (relative paths name its files), its output
/// captured there.
inline CliRun run_cli_in(const TempDir& cwd, const std::string& args) {
  return run_shell(cwd.path(""), "cd '" + cwd.path("") + "' && " + std::string(TANDEM_CLI) + " " + args);
}

/// The number of lines of s (its newline characters): an error is one line on stderr.
inline int count_lines(const std::string& s) {
  int n = 0;
  for (char c : s) n += c == '\n';
  return n;
}

}  // namespace tandem::test
