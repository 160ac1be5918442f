// `tandem run`: a controller with its parameter file, behind the safety supervisor, on a backend
// (the level-1 simulator by default, or a log replay), at a given rate for a given time; prints the
// timing statistics and writes the log (docs/runtime.md).
#include <atomic>
#include <csignal>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "command.hpp"
#include "tandem/eval/fault_summary.hpp"
#include "run_can.hpp"
#include "tandem/io/files.hpp"
#include "tandem/core/supervisor.hpp"
#include "tandem/runtime/runner.hpp"

namespace tandem::app {
namespace {

std::atomic<bool> g_stop{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");
extern "C" void on_signal(int) { g_stop.store(true, std::memory_order_relaxed); }

struct RunOptions {
  runtime::RunConfig cfg;
  std::string trial = "data:btk_plugingait/PiG_Motion3_FF_angles.csv";
  std::string prosthetic_side = "right";  // add_prosthetic_side_option: "left" | "right"
  bool json = false;
  bool no_rt = false;
  bool rate_given = false, duration_given = false;
  std::shared_ptr<CanRunOptions> can = std::make_shared<CanRunOptions>();
};

nlohmann::json timing_json(const runtime::TimingStats& s) {
  nlohmann::json h = nlohmann::json::array();
  for (std::size_t b = 0; b < s.histogram.size(); ++b)
    if (s.histogram[b]) h.push_back({{"bin_start_ns", static_cast<std::int64_t>(b) * s.bin_width_ns}, {"count", s.histogram[b]}});
  return {{"nominal_period_ns", s.nominal_ns},  {"ticks", s.ticks},
          {"overruns", s.overruns},             {"missed_deadlines", s.missed_deadlines},
          {"jitter_p50_ns", s.jitter_p50_ns},   {"jitter_p99_ns", s.jitter_p99_ns},
          {"jitter_p999_ns", s.jitter_p999_ns}, {"jitter_max_ns", s.jitter_max_ns},
          {"latency_p50_ns", s.latency_p50_ns}, {"latency_p99_ns", s.latency_p99_ns},
          {"latency_p999_ns", s.latency_p999_ns}, {"latency_max_ns", s.latency_max_ns},
          {"period_mean_ns", s.period_mean_ns}, {"period_min_ns", s.period_min_ns},
          {"period_max_ns", s.period_max_ns},   {"histogram_bin_width_ns", s.bin_width_ns},
          {"histogram", h}};
}

int run_cmd(RunOptions& o) {
  runtime::RunConfig cfg = o.cfg;
  cfg.params = resolve_input(cfg.params);
  cfg.supervisor = resolve_input(cfg.supervisor);
  cfg.input_log = resolve_input(cfg.input_log);
  cfg.trial_csv = resolve_input(o.trial);
  cfg.realtime = !o.no_rt;
  cfg.prosthetic_side = prosthetic_side_of(o.prosthetic_side);
  // a given rate is checked as given (0, negative, NaN are errors, never "the default"); without
  // --rate: the parameter file's control_rate (replay: the log's rate)
  if (o.rate_given)
    (void)checked_rate_option("--rate", cfg.rate_hz);
  else
    cfg.rate_hz = 0;
  if (cfg.backend == "replay" && !o.duration_given) cfg.duration_s = -1;  // the whole log
  if (cfg.backend == "can") finish_can_options(cfg.can, *o.can);
  if (!cfg.log_path.empty()) {
    refuse_output_is_input("--log", cfg.log_path,
                           {{"--input", cfg.input_log}, {"--params", cfg.params}, {"--supervisor", cfg.supervisor},
                            {"--trial", cfg.trial_csv}});
    io::check_output_free(cfg.log_path, cfg.replace_log ? io::Overwrite::kReplace : io::Overwrite::kRefuse);
  }
  // every file the run reads, with its hash (the log header holds the parameter file's only)
  std::vector<io::UsedFile> files{io::used_file("params", cfg.params)};
  if (!cfg.supervisor.empty()) files.push_back(io::used_file("supervisor", cfg.supervisor));
  if (cfg.backend == "replay" && !cfg.input_log.empty()) files.push_back(io::used_file("input", cfg.input_log));
  if (cfg.backend == "sim") files.push_back(io::used_file("trial", cfg.trial_csv));
  // Ctrl-C / SIGTERM: stop after the current tick and close the log properly
  cfg.stop = &g_stop;
  std::signal(SIGINT, on_signal);
  std::signal(SIGTERM, on_signal);
  const runtime::RunSummary s = runtime::run(cfg);
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  if (g_stop.load()) std::fprintf(stderr, "tandem run: interrupted after %llu steps\n", static_cast<unsigned long long>(s.ticks));
  for (const std::string& w : s.loop.warnings) std::fprintf(stderr, "tandem run: warning: %s\n", w.c_str());
  for (const std::string& w : s.warnings) std::fprintf(stderr, "tandem run: warning: %s\n", w.c_str());
  if (o.json) {
    nlohmann::json j;
    j["controller"] = s.controller;
    j["backend"] = s.backend;
    j["prosthetic_side"] = io::to_string(cfg.prosthetic_side);
    j["params"] = {{"path", io::absolute_path(cfg.params)}, {"hash", s.params_hash}};
    for (const auto& u : files) j["files"].push_back({{"role", u.role}, {"path", u.path}, {"hash", u.hash}});
    j["rate_hz"] = s.rate_hz;
    j["virtual_clock"] = cfg.virtual_clock;
    j["steps"] = s.ticks;
    j["timing"] = timing_json(s.loop.timing);
    j["warnings"] = s.loop.warnings;
    j["realtime_applied"] = s.loop.applied;
    j["faulty_steps"] = s.counters.faulty_steps;
    nlohmann::json fc = nlohmann::json::object();
    for (int b = 0; b < kFaultBitCount; ++b)
      if (s.counters.count[b]) fc[fault_name(1u << b)] = s.counters.count[b];
    j["fault_counts"] = fc;
    j["faults"] = eval::fault_summary_json(s.counters);
    j["fault_bits"] = eval::fault_bit_table_json();
    j["fault_events"] = s.fault_events;
    j["max_abs_torque_nm"] = s.max_abs_torque;
    j["final_supervisor_mode"] = to_string(s.final_mode);
    j["log"] = {{"path", cfg.log_path}, {"records", s.log_records}, {"dropped", s.log_dropped}};
    if (cfg.backend == "replay")
      j["replay"] = {{"samples", s.replay_samples}, {"torque_mismatches", s.replay_mismatches},
                     {"first_mismatch", s.replay_first_mismatch}};
    if (cfg.backend == "can") j["can"] = can_json(cfg, s);
    std::printf("%s\n", j.dump(2).c_str());
  } else {
    std::printf("tandem run: %s (supervised) on %s, %.1f Hz, %s clock, %llu steps\n", s.controller.c_str(),
                s.backend.c_str(), s.rate_hz, cfg.virtual_clock ? "virtual" : "real",
                static_cast<unsigned long long>(s.ticks));
    if (!cfg.virtual_clock) {
      std::string a;
      for (const std::string& x : s.loop.applied) a += (a.empty() ? "" : ", ") + x;
      std::printf("real-time set-up: %s\n", a.empty() ? "none (normal scheduler)" : a.c_str());
    }
    for (const auto& u : files) std::printf("file: %s %s (hash %s)\n", u.role.c_str(), u.path.c_str(), u.hash.c_str());
    std::printf("%s", runtime::format_timing(s.loop.timing).c_str());
    std::printf("%s\nsupervisor: final mode %s, %llu fault-log events, max |torque| %.3f N m\n",
                eval::fault_summary_text(s.counters).c_str(), to_string(s.final_mode),
                static_cast<unsigned long long>(s.fault_events), s.max_abs_torque);
    if (!cfg.log_path.empty())
      std::printf("log: %s, %llu records, %llu dropped\n", cfg.log_path.c_str(),
                  static_cast<unsigned long long>(s.log_records), static_cast<unsigned long long>(s.log_dropped));
    if (cfg.backend == "replay")
      std::printf("replay: %zu logged samples, %llu torques differ from the log (first at %lld)\n", s.replay_samples,
                  static_cast<unsigned long long>(s.replay_mismatches), static_cast<long long>(s.replay_first_mismatch));
    if (cfg.backend == "can") print_can_summary(cfg, s);
  }
  if (s.log_dropped > 0)
    throw std::runtime_error(cfg.log_path + ": " + std::to_string(s.log_dropped) +
                             " log records were dropped (the writer's queue was full): the log is incomplete");
  if (cfg.backend == "replay" && s.replay_mismatches > 0)
    throw std::runtime_error(cfg.input_log + ": the replay differs from the log in " + std::to_string(s.replay_mismatches) +
                             " torques (first at sample " + std::to_string(s.replay_first_mismatch) +
                             "): another controller, parameter file or build");
  if (cfg.backend == "can") return can_exit_code(s);
  return 0;
}

const RegisterCommand reg("run", [](CLI::App& app) -> std::function<int()> {
  auto o = std::make_shared<RunOptions>();
  CLI::App* sub = app.add_subcommand("run", "Run a controller (behind the supervisor) on a backend at a fixed rate");
  sub->add_option("--params", o->cfg.params, "Controller parameter file, or preset:<method>/<name> (bundled)")->required();
  sub->add_option("--supervisor", o->cfg.supervisor,
                  "Supervisor file or preset:supervisor/<name> (default: the params file's block, else defaults within the controller's torque limit)");
  sub->add_option("--backend", o->cfg.backend, "sim (level-1 knee plant), replay or can (T-Motor AK motor, docs/can.md)")
      ->check(CLI::IsMember({"sim", "replay", "can"}))
      ->capture_default_str();
  sub->add_option("--input", o->cfg.input_log, "Replay backend: the log to feed");
  sub->add_option("--trial", o->trial, "Sim backend: recorded trial (angle CSV; data:<path> for bundled data)")
      ->capture_default_str();
  add_prosthetic_side_option(sub, o->prosthetic_side,
                             "The prosthetic leg: left or right (also l, r; any case). Sim and can backends: its hip "
                             "in --trial is the thigh, the other leg the sound side; recorded in the log header; a "
                             "parameter file or --input log recorded for the other leg is refused")
      ->capture_default_str();
  sub->add_option_function<double>("--rate", [o](double v) { o->cfg.rate_hz = v; o->rate_given = true; },
                                   "Control rate, Hz (default: the parameter file's control_rate; replay: the log's)");
  sub->add_option_function<double>("--duration", [o](double v) { o->cfg.duration_s = v; o->duration_given = true; },
                                   "Run time, s (default 10; replay: the whole log)")
      ->check(finite_range(0, 1e6, "s", true));
  sub->add_option("--slow-rate", o->cfg.slow_rate_hz, "Rate of the slow task (fault-log drain), Hz")
      ->check(finite_range(0.1, 1e4, "Hz"))
      ->capture_default_str();
  sub->add_flag("--virtual-clock", o->cfg.virtual_clock, "As fast as possible, deterministic (no sleeping)");
  sub->add_flag("--no-rt", o->no_rt, "Do not try SCHED_FIFO / mlockall");
  sub->add_option("--priority", o->cfg.rt.priority, "SCHED_FIFO priority")->capture_default_str();
  sub->add_option("--cpu", o->cfg.rt.cpu, "Pin the loop to this CPU (-1: no)")->capture_default_str();
  sub->add_option("--log", o->cfg.log_path, "Write the binary log here (refused if it exists, unless --force)");
  sub->add_flag("--force", o->cfg.replace_log, kForceHelp);
  sub->add_flag("--json", o->json, "Machine-readable output");
  add_can_options(sub, o->cfg.can, o->can);
  return [o] { return run_cmd(*o); };
});

}  // namespace
}  // namespace tandem::app
