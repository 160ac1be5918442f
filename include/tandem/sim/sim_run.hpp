// Level-1 closed-loop runs with fault injection and the metrics of one run (docs/simulation.md).
//
//     scenario -> plant (knee_plant.hpp) -> sensor models -> fault injection (faults.hpp)
//              -> controller stack (the controller behind its supervisor, as on the device)
//              -> motor driver (holds the last torque for driver_timeout when samples are missing)
//              -> plant
//
// Deterministic: the same scenario, configuration, faults and seed give bit-identical traces (the
// sensor noise is drawn every step whatever the faults do, so a faulted run and its fault-free
// baseline see the same noise).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "tandem/core/controller.hpp"
#include "tandem/core/supervised_controller.hpp"
#include "tandem/sim/closed_loop.hpp"
#include "tandem/sim/faults.hpp"

namespace tandem::sim {

/// Actuator presets of the two papers' knees (assumed values are marked in docs/simulation.md):
/// 50: MLCM paper's harmonic drive (T-motor RI80 class rotor), 91: CLME paper's planetary gear
/// (Maxon EC 30 class rotor). Any other ratio: the ActuatorParams defaults with that ratio.
ActuatorParams actuator_preset(double transmission_ratio);

struct RunOptions {
  std::vector<FaultSpec> faults;
  double driver_timeout = 0.05;            ///< s, the motor driver zeroes the torque without commands
  std::function<void(double)> progress;    ///< called with the fraction done (about 100 times)
};

/// Per control step, SI.
struct SimTrace {
  std::string controller;
  double control_dt = 0;
  Eigen::VectorXd t, theta, dtheta, torque, ref_angle, ref_velocity, knee_recorded;
  Eigen::VectorXd thigh, thigh_measured, load, load_measured, speed, est_speed, period, lag;
  Eigen::VectorXi faults;      ///< command fault bits (0 in steps whose sample was missing)
  Eigen::VectorXi mode;        ///< SupervisorMode, -1 without a supervisor
  Eigen::VectorXi injected;    ///< bit i: fault i active
  Eigen::VectorXi phase;       ///< FSM phase (-1 otherwise)
  Eigen::VectorXi heel_strike; ///< 1: the controller detected a heel strike in this step
  Eigen::VectorXi stepped;     ///< 0: the sample was missing, the controller was not stepped
};

/// Runs the scenario from its first to its last time. `supervised` (may be null): the stack whose
/// supervisor is enabled after the reset and whose mode is recorded; pass the same object as `ctl`
/// for a stack. Throws std::invalid_argument on a malformed scenario or configuration.
SimTrace run_closed_loop(Controller<double>& ctl, SupervisedController<double>* supervised, const Scenario& sc,
                         const SimConfig& cfg, const RunOptions& opt = {});

/// Limits a run is judged against (the supervisor's, normally).
struct SimLimits {
  double torque_limit = 110;                 ///< N m
  double angle_min = -0.0872664626;          ///< rad
  double angle_max = 2.0943951024;           ///< rad
  double angle_tolerance = 0.0523598776;     ///< rad (3 deg): end-stop compliance accepted
};

struct SimMetrics {
  std::map<std::string, double> values;      ///< scalar metrics, units in the names (run.json)
  FaultCounters faults;                      ///< steps with each fault bit over the whole run
  bool finite = true;
  bool torque_within_limit = true;
  bool angle_within_limits = true;
};

/// Metrics over t >= walk_start (tracking) and over the whole run (bounds).
SimMetrics sim_metrics(const SimTrace& r, const Scenario& sc, const SimLimits& lim);

/// What the knee did during and after one fault.
struct FaultOutcome {
  std::string spec;
  double max_abs_torque = 0;        ///< N m, from fault start to recovery (or the end)
  double knee_min = 0, knee_max = 0;  ///< rad, same window
  std::uint32_t faults_raised = 0;  ///< OR of the command's fault bits in that window
  bool latched = false;             ///< the supervisor latched its safe state
  bool recovered = false;
  double recovery_time = -1;        ///< s after the fault's end (-1: did not recover)
};

struct RecoveryOptions {
  double band = 0.0872664626;  ///< rad (5 deg): |knee - fault-free knee| for "recovered"
  double hold = 0.5;           ///< s the knee must stay in the band (and the supervisor not faulted)
};

/// Compares a faulted run with its fault-free baseline (same scenario, configuration and seed).
std::vector<FaultOutcome> fault_outcomes(const SimTrace& faulted, const SimTrace& baseline,
                                         const std::vector<FaultSpec>& faults, const RecoveryOptions& o = {});

}  // namespace tandem::sim
