// The can backend's options and summary for `tandem run` (docs/can.md), kept out of cmd_run.cpp.
#pragma once

#include <CLI/CLI.hpp>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/runtime/runner.hpp"

namespace tandem::app {

struct CanRunOptions {
  double joint_offset_deg = 0;
  std::vector<std::string> inject;
};

/// Adds --iface, --motor, --id, --motor-kp, --motor-kd, --direction, --joint-offset, --set-zero,
/// --max-temperature, --max-missed-replies, --inject to `sub`, writing into cfg / o.
void add_can_options(CLI::App* sub, runtime::CanBackendConfig& cfg, const std::shared_ptr<CanRunOptions>& o);
/// Moves the options into the config (degrees to rad, the injections parsed); throws
/// std::invalid_argument on a bad injection.
void finish_can_options(runtime::CanBackendConfig& cfg, const CanRunOptions& o);
/// The text lines of the can summary (after the common ones).
void print_can_summary(const runtime::RunConfig& cfg, const runtime::RunSummary& s);
nlohmann::json can_json(const runtime::RunConfig& cfg, const runtime::RunSummary& s);
/// 5 when the device reported a fault during the run (the joint went to its safe state), else 0.
int can_exit_code(const runtime::RunSummary& s);

}  // namespace tandem::app
