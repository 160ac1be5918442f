// The tandem command-line program: `tandem <subcommand> --help`.
#include <algorithm>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <map>

#include "command.hpp"
#include "tandem/io/run_record.hpp"

namespace tandem::app {

namespace {
std::string g_invocation;
}

const std::string& invocation() { return g_invocation; }

std::string resource_path(const std::string& relative) {
  namespace fs = std::filesystem;
  const fs::path src = fs::path(TANDEM_SOURCE_DIR) / relative;
  if (fs::exists(src)) return src.string();
  return relative;
}

}  // namespace tandem::app

int main(int argc, char** argv) {
  using namespace tandem::app;
  g_invocation = tandem::io::command_line(argc, argv);
  CLI::App app{"tandem: coordination-based control of powered knee prostheses (CLME, MLCM, FSM)"};
  app.require_subcommand(1);
  app.set_version_flag("--version", "tandem 0.1.0");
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
    return app.exit(e);
  }
  try {
    for (auto& [name, sub] : subs)
      if (sub->parsed()) return actions[name]();
  } catch (const std::exception& e) {
    std::fprintf(stderr, "tandem: error: %s\n", e.what());
    return 1;
  }
  return 0;
}
