// Offline runs of a controller's estimator over recorded gait, sample by sample through the same
// real-time step function the device runs (same code path, dt from the samples).
#pragma once

#include <Eigen/Core>

#include "tandem/core/clme.hpp"

namespace tandem::eval {

struct ClmeOfflineResult {
  Eigen::VectorXd t;
  Eigen::MatrixXd raw;       ///< N x (output_order*m): Eq. (1) output, SI
  Eigen::MatrixXd filtered;  ///< N x (2*m): Kalman angle and velocity per prosthetic joint, SI
  Eigen::VectorXi faults;    ///< per-sample fault bits
};

/// Runs the CLME estimator. H: N x inputs (layout of clme.hpp), SI; t: N timestamps (s).
template <typename S>
ClmeOfflineResult run_clme_offline(const ClmeParams<S>& p, const Eigen::VectorXd& t, const Eigen::MatrixXd& H);

}  // namespace tandem::eval
