// Level-1 closed-loop simulation: any Controller<double> drives the knee plant (knee_plant.hpp)
// through the same step() the device runs, with the sensors modelled, while the thigh follows a
// recorded motion. Deterministic for a seed.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tandem/core/controller.hpp"
#include "tandem/sim/knee_plant.hpp"

namespace tandem::sim {

/// A prescribed scenario, sampled at arbitrary increasing times (interpolated to the control rate).
struct Scenario {
  std::string name;
  Eigen::VectorXd t;            ///< s
  Eigen::VectorXd thigh;        ///< rad, prosthetic-side thigh inclination (flexion positive)
  Eigen::MatrixXd human;        ///< N x 2n: sound-side joint angles then velocities (rad, rad/s), CLME inputs
  Eigen::VectorXd grf_y;        ///< N, vertical ground reaction on the prosthetic foot (empty: none)
  Eigen::VectorXd knee_recorded;  ///< rad, the recorded knee of the prosthetic side (for metrics; may be empty)
  // Added for the scenario library (scenarios.hpp); simulate() ignores them, run_closed_loop() uses them.
  Eigen::VectorXd grf_x;        ///< N, fore-aft ground reaction on the prosthetic foot (empty: none)
  Eigen::VectorXd speed;        ///< m/s, walking speed the scenario was built for (empty: unknown)
  struct Event {
    double t = 0;               ///< s
    char side = 'R';            ///< 'L' or 'R'
    bool heel_strike = true;    ///< false: toe off
  };
  std::vector<Event> events;    ///< gait events of both sides (sorted by time)
  char prosthetic_side = 'R';   ///< the simulated knee's side ('L' or 'R')
  double walk_start = 0;        ///< s, end of the off-ground pre-roll: metrics are taken from here on
  std::vector<std::string> notes;  ///< where the scenario differs from a recording (for reports)
  std::vector<std::string> files;  ///< the files it was built from (make_scenario: angles and events CSV)
};

struct SimConfig {
  ShankParams shank;
  ActuatorParams actuator;
  EndStopParams stops;
  SensorParams sensors;
  double control_dt = 0.001;    ///< s, controller period
  int substeps = 1;             ///< RK4 steps per control period
  double initial_knee = 0.0;    ///< rad
  /// run_closed_loop(): the stance load acts as knee_load_moment(grf_y, recorded knee) (a prescribed
  /// moment, see docs/simulation.md) when the scenario has a recorded knee; false: as a force on the
  /// foot's contact point at the simulated geometry (as simulate() does; unstable under body weight).
  bool load_at_recorded_knee = true;
};

struct SimResult {
  Eigen::VectorXd t, theta, dtheta, torque, ref_angle, ref_velocity, knee_recorded;
  Eigen::VectorXi faults;
  double knee_rmse = 0;        ///< rad, simulated knee vs recorded knee (0 if none)
  double ref_rmse = 0;         ///< rad, simulated knee vs the controller's reference
  double max_abs_torque = 0;   ///< N m
  double min_theta = 0, max_theta = 0;
  bool finite = true;          ///< every state and command stayed finite
};

/// Runs the scenario from its first to its last time. Throws std::invalid_argument on a malformed
/// scenario (sizes, non-increasing time, non-finite values).
SimResult simulate(Controller<double>& controller, const Scenario& sc, const SimConfig& cfg);

}  // namespace tandem::sim
