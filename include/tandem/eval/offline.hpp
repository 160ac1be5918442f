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

/// The errors of the offline CLME on one trial against its other knee: RMSE of the raw Eq. 1 angle,
/// of the Kalman-filtered angle (deg) and velocity (deg/s), and the samples whose estimate carried
/// fault bits.
struct ClmeOfflineErrors {
  double raw_deg = 0, kf_deg = 0, kf_degps = 0;
  int faulty = 0;
};
ClmeOfflineErrors clme_offline_errors(const ClmeParams<double>& p, const SagittalTrial& t);

/// CLME fitted (BLUE, Eq. 2-6; fit::fit_clme) on the trials, the Kalman measurement noise R from
/// its residuals, every other setting from `preset`; configured (std::runtime_error "fitted CLME:
/// ..." if the result is not a valid parameter set).
ClmeParams<double> fit_clme_on(const std::vector<SagittalTrial>& train, const ClmeParams<double>& preset);

/// One row of compare_clme_offline.
struct ClmeOfflineRow {
  std::string trial;
  Eigen::Index samples = 0;
  ClmeOfflineErrors errors;
};

/// The offline CLME of `tandem demo` (docs/simulation.md, "make demo"): `preset` on every trial, and
/// leave one file out (fit_clme_on the other files' trials, scored on the held-out file's; only with
/// two files or more). `per_file`: the trials of each recording (both legs as the sound side).
struct ClmeOfflineComparison {
  std::vector<ClmeOfflineRow> preset, leave_one_file_out;
};
ClmeOfflineComparison compare_clme_offline(const ClmeParams<double>& preset,
                                           const std::vector<std::vector<SagittalTrial>>& per_file);

}  // namespace tandem::eval
