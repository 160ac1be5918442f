// CLME training by Best Linear Unbiased Estimation, exactly as paper 1, Eq. (2)-(6):
//   means and standard deviations (diagonal S) of every column; normalised data x_h, x_p (Eq. 2, 3);
//   covariance matrices M_hh, M_hp; C = (M_hh^-1 M_hp)^T by a Cholesky (LDLT) solve, no inverse (Eq. 5);
//   K = S_p C S_h^-1, k = -K mean_h + mean_p (Eq. 6).
// Plus the Kalman measurement noise of every prosthetic joint: the covariance of the regression
// residuals of its angle and velocity (and acceleration).
// Not real-time code: allocates, throws std::invalid_argument with a message naming the problem.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "tandem/core/clme.hpp"

namespace tandem::fit {

struct ClmeFitResult {
  ClmeMapping<double> mapping;        ///< K, k and the statistics, SI
  Eigen::MatrixXd C;                  ///< normalised coupling matrix (Eq. 5)
  Eigen::MatrixXd M_hh, M_hp;         ///< covariance matrices of the normalised data
  std::vector<Eigen::MatrixXd> residual_cov;  ///< per prosthetic joint, output_order x output_order
  Eigen::VectorXd rmse;               ///< per output column, in-sample
  Eigen::VectorXd correlation;        ///< per output column, Pearson r of estimate vs. data
  std::size_t samples = 0;
};

/// Fits the mapping. H: N x (input_order*n_human) human data, P: N x (output_order*n_prosthetic)
/// prosthetic data, columns in the layout of clme.hpp (angles, then velocities, [accelerations]).
ClmeFitResult fit_clme(const Eigen::MatrixXd& H, const Eigen::MatrixXd& P, int n_human, int input_order,
                       int n_prosthetic, int output_order);

/// Applies a mapping to a data matrix (rows = samples): Eq. (1) for every row.
Eigen::MatrixXd apply_clme(const ClmeMapping<double>& m, const Eigen::MatrixXd& H);

}  // namespace tandem::fit
