// What `tandem run` does, as a library call (docs/runtime.md): a controller from its parameter
// file, always behind the safety supervisor (SupervisedController), stepped by the fixed-rate loop
// on a backend, every tick logged through the lock-free queue.
#pragma once

#include <atomic>
#include <memory>
#include <string>

#include "tandem/core/controller.hpp"
#include "tandem/core/supervised_controller.hpp"
#include "tandem/io/params.hpp"
#include "tandem/runtime/can_backend.hpp"
#include "tandem/runtime/hal.hpp"
#include "tandem/runtime/loop.hpp"

namespace tandem::runtime {

/// A controller and the supervisor wrapping it. Not copyable or movable (the supervisor holds a
/// pointer to the controller).
struct ControllerStack {
  std::unique_ptr<Controller<double>> primary;
  SupervisedController<double> supervised;
  io::ParamInfo info;
  SupervisorParams<double> supervisor_params;
  double transmission_ratio = 1;  ///< motor rad per joint rad of the controller (and the supervisor)
  ControllerStack() = default;
  ControllerStack(const ControllerStack&) = delete;
  ControllerStack& operator=(const ControllerStack&) = delete;
};

/// Loads the controller (io::load_controller) and the supervisor: from `supervisor_path` if not
/// empty, else the "supervisor" block of the parameter file if it has one, else the defaults of
/// SupervisorParams with gear_ratio set to the controller's transmission ratio and torque_limit
/// lowered to the controller's own torque limit (never a larger default; safe_torque_limit at most
/// that). The supervisor's nominal_dt is set to 1/rate_hz (the loop's period). The rate must be
/// finite, in 10..10000 Hz (else std::invalid_argument) and within the parameter file's declared
/// rates (control_rate, control_rate_range; else io::ParamError naming file, rate and range). Throws
/// io::ParamError when a file is bad or the supervisor's gear_ratio differs from the controller's
/// transmission ratio. The stack is configured and disabled: call supervised.enable() to start.
std::unique_ptr<ControllerStack> make_controller_stack(const std::string& params_path, double rate_hz,
                                                       const std::string& supervisor_path = "");

struct RunConfig {
  std::string params;             ///< controller parameter file
  std::string supervisor;         ///< optional supervisor file (see make_controller_stack)
  std::string backend = "sim";    ///< "sim", "replay" or "can"
  std::string input_log;          ///< replay backend: the log to feed
  std::string trial_csv;          ///< sim backend: recorded trial driving the thigh and human inputs
  /// The prosthetic leg (left or right; docs/glossary.md): sim and can backends take its hip from the
  /// trial as the thigh and the other leg as the sound side; recorded in the log header. A parameter
  /// file or replayed log recorded for the other leg is refused (io::ParamError / io::DataError).
  io::Side prosthetic_side = io::Side::kRight;
  double rate_hz = 0;             ///< control rate, Hz; 0: the parameter file's control_rate (replay: the log's)
  double duration_s = 10;         ///< replay: < 0 runs the whole log
  double slow_rate_hz = 100;      ///< the slow task (drains the supervisor's fault log into the log)
  bool virtual_clock = false;
  bool realtime = true;           ///< try SCHED_FIFO / mlockall (degrade with a warning)
  RtOptions rt;
  std::string log_path;           ///< empty: no log; never one of the inputs (io::DataError)
  bool replace_log = false;       ///< false: an existing log_path is an io::DataError (the CLI's --force sets it)
  std::size_t log_queue = 1 << 14;
  /// If set, the run stops after the tick in which it reads true (e.g. set by a SIGINT handler); the
  /// log is still closed properly. With the can backend the torque is faded out first.
  const std::atomic<bool>* stop = nullptr;
  /// can backend: interface, motor, watchdogs (its transmission_ratio, rate_hz and trial_csv are set
  /// by run() from the controller, the rate and trial_csv above).
  CanBackendConfig can;
};

struct RunSummary {
  LoopResult loop;
  std::string controller, backend, params_hash;
  double rate_hz = 0;
  std::uint64_t ticks = 0;             ///< controller steps
  std::uint64_t fault_events = 0;      ///< supervisor fault-log entries moved to the log
  std::uint64_t log_records = 0;       ///< written to the file
  std::uint64_t log_dropped = 0;       ///< lost because the queue was full (also in the log header)
  FaultCounters counters;              ///< of the supervised controller
  double max_abs_torque = 0;           ///< N m
  SupervisorMode final_mode = SupervisorMode::kDisabled;
  // replay only
  std::size_t replay_samples = 0;
  std::uint64_t replay_mismatches = 0; ///< ticks whose torque differs bitwise from the logged one
  std::int64_t replay_first_mismatch = -1;
  // can only
  CanStats can;
  std::uint64_t device_fault_ticks = 0;  ///< ticks in which the device reported a fault
  std::vector<std::string> warnings;     ///< set-up warnings of the backend
};

/// Runs one configuration. A backend that wants_fade_out() (the can backend) runs on after the
/// duration or a stop request with the supervisor disabled until the torque has faded out (at most
/// fade_out_time + torque_limit / torque_rate_limit + 10 periods); every backend's shutdown() is
/// called when the loop ends. Throws (io::ParamError, io::DataError, std::invalid_argument) with a
/// clear message on bad files or options.
RunSummary run(const RunConfig& cfg);

}  // namespace tandem::runtime
