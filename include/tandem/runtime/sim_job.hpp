// One simulation run as `tandem sim`, `tandem demo` and tandem.simulate (Python) do it: the
// controller stack from a parameter file (make_controller_stack), a scenario, optional faults (then a
// fault-free baseline first, for the recovery times), the run directory written with io::write_run
// (docs/simulation.md, "tandem sim"). Level 1 (the knee plant of tandem::sim) is built in; level 2
// (the MuJoCo walker) is the job tandem::sim_mujoco registers with set_level2_job()
// (tandem/sim/walker_job.hpp), so this library never needs MuJoCo.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/io/files.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/io/side.hpp"
#include "tandem/sim/sim_run.hpp"

namespace tandem::runtime {

struct SimJob {
  std::string controller;          ///< "clme" | "mlcm" | "fsm" | "phase"; empty: the parameter file's method
  std::string params;              ///< parameter file or preset:<name> (resolve()); empty: the controller's default preset
  std::string supervisor;          ///< optional supervisor file (make_controller_stack)
  std::string scenario = "steady"; ///< name (sim::scenario_names) or angle CSV (a path or data:<path>)
  std::vector<std::string> faults; ///< specs (sim::parse_fault)
  int level = 1;                   ///< 1: knee plant; 2: MuJoCo walker (recorded trials only, no faults)
  std::uint64_t seed = 1;
  double rate_hz = 0;              ///< Hz; 0: the parameter file's control_rate (any other value is checked)
  double body_mass = 75;           ///< kg, synthesised loads
  std::string prosthetic_side = "right";  ///< left or right (io::parse_side): the simulated leg (the other is the sound side)
  std::string out;                 ///< run directory
  bool force = false;              ///< replace an existing run directory (only a run directory)
  std::string data_root;           ///< folder of the bundled params/ and data/ (preset: and data: names)
  std::string command;             ///< the invocation, for the run record ("": "tandem sim")
  /// Progress of runs of more than 20 s simulated: the run's label ("clme baseline", "clme faulted
  /// steady") and the fraction done (0..1, about 100 calls per run). Empty: none.
  std::function<void(const std::string& label, double fraction)> progress;

  /// A file argument resolved under data_root (io::resolve_input); an unknown preset is an
  /// io::OptionError listing the presets. "" stays "".
  std::string resolve(const std::string& spec) const;
  /// The bundled file `relative` ("data/...") under data_root.
  std::string bundled(const std::string& relative) const;
};

struct SimJobResult {
  std::string dir, controller, params_name, scenario;
  double rate_hz = 0, transmission_ratio = 0;
  sim::SimMetrics metrics;
  std::vector<sim::FaultOutcome> outcomes;
  /// {"run_dir", "controller", "params", "scenario", "rate_hz", "transmission_ratio", "metrics" (non-finite:
  /// null), "faults" (one outcome per fault), "fault_summary", "fault_bits"}: what `tandem sim --json` prints.
  nlohmann::json to_json() const;
};

/// The default preset of a controller ("preset:<method>/<name>", for resolve()); io::OptionError for
/// an unknown controller.
std::string default_params(const std::string& controller);

/// Runs the job and writes its run directory. Throws io::OptionError on bad options, io::ParamError
/// or io::DataError on bad files, each with a one-line message naming the option or the file;
/// nothing is written then.
SimJobResult run_sim_job(const SimJob& job);

// ---- level 2 ----------------------------------------------------------------------------------

/// What run_sim_job has checked and resolved when it hands a level-2 job on.
struct ResolvedSimJob {
  std::string params;      ///< parameter file path
  std::string supervisor;  ///< supervisor file path or ""
  double rate_hz = 0;      ///< the control rate, checked against the file
  io::Side side = io::Side::kRight;
};

/// The level-2 job: called by run_sim_job after its checks (level, output, files, side, rate).
using Level2Job = SimJobResult (*)(const SimJob& job, const ResolvedSimJob& resolved);

/// Registers the level-2 job (sim::register_walker_job() does, in builds with MuJoCo); nullptr removes it.
void set_level2_job(Level2Job job);

/// Whether a level-2 job is registered in this process.
bool level2_available();

/// The run-record note on the controller stack, the same for both levels.
std::string sim_stack_note(const std::string& controller, double rate_hz, double transmission_ratio,
                           std::uint64_t seed);

/// Every file a simulation read, with its hash, for the run record.
std::vector<io::UsedFile> sim_used_files(const std::string& params, const std::string& supervisor,
                                         const std::vector<std::string>& inputs);

}  // namespace tandem::runtime
