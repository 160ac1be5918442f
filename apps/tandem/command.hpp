// Subcommands of the `tandem` program register themselves here, one file per subcommand.
#pragma once

#include <CLI/CLI.hpp>
#include <functional>
#include <string>
#include <vector>

namespace tandem::app {

/// A subcommand adds itself to the parent app and returns the action to run when it was chosen.
using CommandSetup = std::function<std::function<int()>(CLI::App& parent)>;

struct CommandRegistry {
  static std::vector<std::pair<std::string, CommandSetup>>& entries() {
    static std::vector<std::pair<std::string, CommandSetup>> e;
    return e;
  }
};

struct RegisterCommand {
  RegisterCommand(const std::string& name, CommandSetup setup) { CommandRegistry::entries().emplace_back(name, std::move(setup)); }
};

/// The repository's data and params folders: the source tree when run from a build, else the
/// install's share/tandem.
std::string resource_path(const std::string& relative);

/// The command line this process was started with, shell-quoted (for run records and reports).
const std::string& invocation();

}  // namespace tandem::app
