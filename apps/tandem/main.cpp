// The tandem command-line program: `tandem <subcommand> --help`.
//
// Exit codes: 0 success, 1 runtime error (a file missing, unreadable or malformed, an output that
// exists, a failed run), 2 usage error (the command line itself is wrong), 5 tandem run's CAN motor
// reported a fault (docs/can.md). Every failure prints exactly one line on stderr, "tandem: error:
// ..." or "tandem: usage error: ...", naming the file or option and the problem.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>

#include "command.hpp"
#include "tandem/io/run_record.hpp"
#ifdef TANDEM_HAVE_MUJOCO
#include "tandem/sim/walker_job.hpp"
#endif

namespace tandem::app {

namespace {
std::string g_invocation;

/// A message on one line (a file's bytes or a library's text may hold line breaks).
std::string one_line(std::string s) {
  for (char& c : s)
    if (c == '\n' || c == '\r') c = ' ';
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}
}  // namespace

const std::string& invocation() { return g_invocation; }

}  // namespace tandem::app

int main(int argc, char** argv) {
  using namespace tandem::app;
  g_invocation = tandem::io::command_line(argc, argv);
#ifdef TANDEM_HAVE_MUJOCO
  tandem::sim::register_walker_job();  // `tandem sim --level 2`, the demo's walker runs
#endif
  CLI::App app{"tandem: coordination-based control of powered knee prostheses (CLME, MLCM, FSM)"};
  app.require_subcommand(1);
  app.fallthrough();  // --data-dir also after the subcommand
  app.set_version_flag("--version", "tandem 0.1.0");
  std::string data_dir;
  app.add_option("--data-dir", data_dir,
                 "Folder holding the bundled presets (params/) and data (data/) that preset: and data: names refer "
                 "to (default: the source tree of this build, or the install's share/tandem)");
  app.add_flag_callback(
      "--print-data-dir",
      [&data_dir] {
        set_data_dir(data_dir);
        std::printf("%s\n", data_root().c_str());
        throw CLI::Success();
      },
      "Print the folder of the bundled presets and data (the install's share/tandem) and exit");
  auto& entries = CommandRegistry::entries();
  std::sort(entries.begin(), entries.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  std::map<std::string, std::function<int()>> actions;
  std::map<std::string, CLI::App*> subs;
  for (auto& [name, setup] : entries) {
    actions[name] = setup(app);
    subs[name] = app.get_subcommand(name);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);  // --help, --version
    std::string sub;
    for (auto& [name, s] : subs)
      if (s->parsed()) sub = " " + name;
    std::fprintf(stderr, "tandem: usage error: %s (see tandem%s --help)\n", one_line(e.what()).c_str(), sub.c_str());
    return 2;
  }
  try {
    set_data_dir(data_dir);
    for (auto& [name, sub] : subs)
      if (sub->parsed()) {
        // 0 ok, 1 error, 2 usage error; a command may return its own documented code (tandem run on a
        // CAN motor that faulted: 5); anything else becomes 1
        const int rc = actions[name]();
        return rc == 0 || rc == 1 || rc == 5 ? rc : 1;
      }
  } catch (const UsageError& e) {
    std::fprintf(stderr, "tandem: usage error: %s\n", one_line(e.what()).c_str());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tandem: error: %s\n", one_line(e.what()).c_str());
    return 1;
  }
  return 0;
}
