// One simulation run as `tandem sim` and `tandem demo` do it: the controller stack from a parameter
// file, a scenario, optional faults (then a fault-free baseline first, for the recovery times), the
// run directory written with io::write_run (docs/simulation.md, "tandem sim").
#pragma once

#include <cstdint>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/sim/sim_run.hpp"

namespace tandem::app {

struct SimJob {
  std::string controller;          ///< "clme" | "mlcm" | "fsm" | "phase"; empty: the parameter file's method
  std::string params;              ///< parameter file or preset:<name> (resolve_input); empty: the controller's default preset
  std::string supervisor;          ///< optional supervisor file (runtime::make_controller_stack)
  std::string scenario = "steady"; ///< name (sim::scenario_names) or angle CSV (a path or data:<path>)
  std::vector<std::string> faults; ///< specs (sim::parse_fault)
  int level = 1;                   ///< 1: knee plant; 2: MuJoCo walker (recorded trials only, no faults)
  std::uint64_t seed = 1;
  double rate_hz = 0;              ///< Hz; 0: the parameter file's control_rate (any other value is checked)
  double body_mass = 75;           ///< kg, synthesised loads
  std::string prosthetic_side = "right";  ///< "left" | "right": the simulated leg (the other is the sound side)
  std::string out;                 ///< run directory
  bool force = false;              ///< replace an existing run directory (only a run directory)
  bool progress = false;           ///< progress bar on stderr
};

struct SimJobResult {
  std::string dir, controller, params_name, scenario;
  double rate_hz = 0, transmission_ratio = 0;
  sim::SimMetrics metrics;
  std::vector<sim::FaultOutcome> outcomes;
  nlohmann::json to_json() const;
};

/// Whether this build has the level-2 MuJoCo walker (tandem::sim_mujoco).
bool level2_available();

/// The default preset of a controller ("preset:<method>/<name>", for resolve_input()).
std::string default_params(const std::string& controller);

/// Runs the job and writes its run directory. Throws (std::invalid_argument, io::ParamError,
/// io::DataError) with a one-line message on bad options or files; nothing is written then.
SimJobResult run_sim_job(const SimJob& job);

}  // namespace tandem::app
