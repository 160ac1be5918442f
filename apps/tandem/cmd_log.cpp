// `tandem log export LOG --csv OUT | --sto OUT [--events OUT]`: a binary run log (tandem run --log)
// as text any tool reads (docs/runtime.md, "Log format"). The engine is tandem::runtime
// (log.hpp reads, log_export.hpp writes); this file parses options and prints what was written.
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "command.hpp"
#include "tandem/io/files.hpp"
#include "tandem/runtime/log_export.hpp"

namespace tandem::app {
namespace {

struct LogExportOptions {
  std::string log, csv, sto, events;
  bool force = false;
};

int run_log_export(LogExportOptions o) {
  if (o.csv.empty() && o.sto.empty() && o.events.empty()) throw UsageError("log export: give --csv, --sto and/or --events");
  o.log = resolve_input(o.log);
  const std::vector<std::pair<std::string, std::string>> outs = {{"--csv", o.csv}, {"--sto", o.sto}, {"--events", o.events}};
  for (std::size_t i = 0; i < outs.size(); ++i) {
    if (outs[i].second.empty()) continue;
    refuse_output_is_input(outs[i].first, outs[i].second, {{"LOG", o.log}});
    for (std::size_t j = i + 1; j < outs.size(); ++j)
      if (!outs[j].second.empty() && io::absolute_path(outs[i].second) == io::absolute_path(outs[j].second))
        throw UsageError(outs[i].first + " and " + outs[j].first + " name the same file (" + outs[i].second + ")");
  }
  const io::Overwrite ow = o.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
  for (const auto& out : outs)
    if (!out.second.empty()) io::check_output_free(out.second, ow);  // before the work
  const runtime::Log log = runtime::read_log(o.log);
  const std::size_t ticks = runtime::count_records(log, runtime::RecordKind::kTick);
  const std::size_t faults = runtime::count_records(log, runtime::RecordKind::kFault);
  std::printf("tandem log export: %s: %zu tick records, %zu supervisor fault events (controller %s, %.6g Hz%s)\n",
              o.log.c_str(), ticks, faults, log.header.controller, log.header.rate_hz,
              log.header.dropped ? (", " + std::to_string(log.header.dropped) + " records dropped by the writer").c_str()
                                 : "");
  if (!o.csv.empty()) std::printf("  wrote %zu rows to %s\n", runtime::write_log_csv(log, o.csv, ow), o.csv.c_str());
  if (!o.sto.empty()) std::printf("  wrote %zu rows to %s\n", runtime::write_log_sto(log, o.sto, ow), o.sto.c_str());
  if (!o.events.empty())
    std::printf("  wrote %zu fault events to %s\n", runtime::write_log_events_csv(log, o.events, ow), o.events.c_str());
  else if (faults > 0)
    std::printf("  note: the %zu fault events are not in the tick table; --events FILE writes them\n", faults);
  return 0;
}

const RegisterCommand reg("log", [](CLI::App& app) -> std::function<int()> {
  CLI::App* logc = app.add_subcommand("log", "Work with binary run logs (tandem run --log)");
  logc->require_subcommand(1);
  auto o = std::make_shared<LogExportOptions>();
  CLI::App* ex = logc->add_subcommand(
      "export", "Write a log's tick records as CSV or OpenSim .sto, and its fault events as CSV (docs/runtime.md)");
  ex->add_option("log", o->log, "The log file (.tlog; data:<path> for a bundled one)")->required();
  ex->add_option("--csv", o->csv, "CSV of the tick records (one row per tick, units in the column names)");
  ex->add_option("--sto", o->sto, "OpenSim Storage file of the tick records (time first, tab-separated)");
  ex->add_option("--events", o->events, "CSV of the supervisor fault events (kind, cause bits and names, value)");
  ex->add_flag("--force", o->force, kForceHelp);
  return [o, ex]() -> int {
    if (!ex->parsed()) return 1;
    return run_log_export(*o);
  };
});

}  // namespace
}  // namespace tandem::app
