// `tandem sim`: one closed-loop simulation of a controller on a scenario, with optional faults; writes
// the run directory (run.json + timeseries.csv, the format `tandem report` reads) and prints the
// metrics (docs/simulation.md). The job is runtime::run_sim_job (tandem/runtime/sim_job.hpp, also
// tandem.simulate in Python); this file parses options and prints.
#include <unistd.h>

#include <cstdio>
#include <memory>

#include "command.hpp"
#include "tandem/eval/fault_summary.hpp"
#include "tandem/runtime/sim_job.hpp"
#include "tandem/sim/scenarios.hpp"

namespace tandem::app {
namespace {

using runtime::SimJob;
using runtime::SimJobResult;
using eval::fault_mask_names;
using eval::fault_summary_text;

/// The progress bar of a long run on stderr (terminals only), one line per run label.
struct ProgressBar {
  std::string label;
  int last = -1;
  void operator()(const std::string& run, double f) {
    if (run != label) {
      label = run;
      last = -1;
    }
    const int pct = static_cast<int>(f * 100.0);
    if (pct == last) return;
    last = pct;
    const int w = 30, fill = pct * w / 100;
    std::fprintf(stderr, "\r%-24s [%.*s%*s] %3d%%", label.c_str(), fill, "##############################", w - fill, "",
                 pct);
    if (pct >= 100) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }
};

struct SimOptions {
  SimJob job;
  bool json = false;
  bool no_progress = false;
  bool rate_given = false;
};

void print_text(const SimJobResult& r) {
  std::printf("tandem sim: %s (%s) on '%s', %.0f Hz, transmission %.0f:1 -> %s\n", r.controller.c_str(),
              r.params_name.c_str(), r.scenario.c_str(), r.rate_hz, r.transmission_ratio, r.dir.c_str());
  for (const auto& [k, v] : r.metrics.values) std::printf("  %-40s %12.4g\n", k.c_str(), v);
  for (std::size_t i = 0; i < r.outcomes.size(); ++i) {
    const auto& o = r.outcomes[i];
    std::printf("  fault %zu %-28s max|M| %6.1f N m, knee %6.1f..%6.1f deg, %s, %s", i + 1, o.spec.c_str(),
                o.max_abs_torque, o.knee_min * 180 / kPi<double>, o.knee_max * 180 / kPi<double>,
                o.latched ? "supervisor latched" : "no latch", o.recovered ? "recovered after" : "not recovered");
    if (o.recovered) std::printf(" %.3f s", o.recovery_time);
    std::printf("; bits raised: %s\n", fault_mask_names(o.faults_raised).c_str());
  }
  std::printf("  %s\n", fault_summary_text(r.metrics.faults).c_str());
  std::printf("  bounds: torque %s, knee angle %s, values %s\n", r.metrics.torque_within_limit ? "held" : "VIOLATED",
              r.metrics.angle_within_limits ? "held" : "VIOLATED", r.metrics.finite ? "finite" : "NOT FINITE");
}

const RegisterCommand reg("sim", [](CLI::App& app) -> std::function<int()> {
  auto o = std::make_shared<SimOptions>();
  std::string scen_help = "Scenario name or angle CSV:";
  for (const auto& [k, d] : sim::scenario_names()) scen_help += "\n  " + k + ": " + d;
  CLI::App* sub = app.add_subcommand("sim", "Closed-loop simulation of one controller on a scenario (level 1: knee plant)");
  sub->add_option("--controller", o->job.controller, "clme | mlcm | fsm | phase (default: the --params file's method)")
      ->check(CLI::IsMember({"clme", "mlcm", "fsm", "phase"}));
  sub->add_option("--params", o->job.params,
                  "Controller parameter file, or preset:<method>/<name> (default: the controller's preset)");
  sub->add_option("--supervisor", o->job.supervisor,
                  "Supervisor parameter file, or preset:supervisor/<name> (default: the params file's block or defaults)");
  sub->add_option("--scenario", o->job.scenario, scen_help)->capture_default_str();
  sub->add_option("--fault", o->job.faults,
                  "Fault KIND[:CHANNEL]@T0-T1[=VALUE], repeatable; kinds dropout, missing, nan, stuck, bias, delay, "
                  "missed_heel_strike, saturation; channels knee, thigh, load, human, all (docs/simulation.md)");
  sub->add_option("--level", o->job.level, "1: knee on a prescribed thigh; 2: MuJoCo planar walker")
      ->capture_default_str();
  add_prosthetic_side_option(sub, o->job.prosthetic_side,
                             "The simulated (prosthetic) leg: left or right (also l, r; any case); the recorded "
                             "trial's other leg is the sound side")
      ->capture_default_str();
  sub->add_option("--seed", o->job.seed, "Seed of the sensor noise")->capture_default_str();
  sub->add_option_function<double>(
      "--rate", [o](double v) { o->job.rate_hz = v; o->rate_given = true; },
      "Control rate, Hz (default: the parameter file's control_rate)");
  sub->add_option("--body-mass", o->job.body_mass, "Body mass for the synthesised loads, kg")
      ->check(finite_range(20, 300, "kg"))
      ->capture_default_str();
  sub->add_option("--out", o->job.out, "Run directory to write (run.json + timeseries.csv); refused if it exists, unless --force")
      ->required();
  sub->add_flag("--force", o->job.force, kForceHelp);
  sub->add_flag("--json", o->json, "Print the metrics as JSON");
  sub->add_flag("--no-progress", o->no_progress, "No progress bar on stderr");
  return [o] {
    o->job.data_root = data_root();
    o->job.command = invocation();
    if (!o->no_progress && isatty(STDERR_FILENO)) {
      auto bar = std::make_shared<ProgressBar>();
      o->job.progress = [bar](const std::string& label, double f) { (*bar)(label, f); };
    }
    if (o->rate_given) (void)checked_rate_option("--rate", o->job.rate_hz);  // 0 or NaN never mean the default
    const SimJobResult r = runtime::run_sim_job(o->job);
    if (o->json)
      std::printf("%s\n", r.to_json().dump(2).c_str());
    else
      print_text(r);
    if (!r.metrics.finite)
      throw std::runtime_error("the simulation became non-finite (see " + r.dir + "/timeseries.csv): the controller "
                               "or the plant diverged on this input");
    return 0;
  };
});

}  // namespace
}  // namespace tandem::app
