// Offline runs of a controller's estimator over recorded gait, sample by sample through the same
// real-time step function the device runs (same code path, dt from the samples).
#pragma once

#include <Eigen/Core>

#include <string>
#include <vector>

#include "tandem/core/clme.hpp"

namespace tandem::eval {

struct ClmeOfflineResult {
  Eigen::VectorXd t;
  Eigen::MatrixXd raw;       ///< N x (output_order*m): Eq. (1) output, SI
  Eigen::MatrixXd filtered;  ///< N x (2*m): Kalman angle and velocity per prosthetic joint, SI
  Eigen::VectorXi faults;    ///< per-sample fault bits
};

/// One recorded trial prepared for CLME: the "sound" side's hip and knee as inputs, the other knee as
/// the ground truth. Velocities by central differences (fit::derivative). SI units.
struct SagittalTrial {
  std::string name;
  Eigen::VectorXd t;  ///< s
  Eigen::MatrixXd H;  ///< N x 4: sound hip, sound knee angle (rad), their velocities (rad/s)
  Eigen::MatrixXd P;  ///< N x 2: other knee angle (rad), velocity (rad/s)
};

/// From an angle CSV with columns time_s, hip_flexion_<side>_deg, knee_flexion_<side>_deg (degrees,
/// flexion positive) for side l and r, as in data/btk_plugingait/. `sound` is "l" or "r".
SagittalTrial sagittal_trial_from_csv(const std::string& path, const std::string& sound);

/// Stacks the trials' rows (for fitting on several trials).
void stack_trials(const std::vector<SagittalTrial>& trials, Eigen::MatrixXd& H, Eigen::MatrixXd& P);

/// Runs the CLME estimator. H: N x inputs (layout of clme.hpp), SI; t: N timestamps (s).
template <typename S>
ClmeOfflineResult run_clme_offline(const ClmeParams<S>& p, const Eigen::VectorXd& t, const Eigen::MatrixXd& H);

}  // namespace tandem::eval
