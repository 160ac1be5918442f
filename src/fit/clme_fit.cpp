#include "tandem/fit/clme_fit.hpp"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tandem::fit {

namespace {
void require(bool cond, const std::string& msg) {
  if (!cond) throw std::invalid_argument("fit_clme: " + msg);
}
}  // namespace

ClmeFitResult fit_clme(const Eigen::MatrixXd& H, const Eigen::MatrixXd& P, int n_human, int input_order,
                       int n_prosthetic, int output_order) {
  require(n_human >= 1 && n_human <= kMaxHumanJoints, "n_human: expected 1..6, got " + std::to_string(n_human));
  require(n_prosthetic >= 1 && n_prosthetic <= kMaxProstheticJoints,
          "n_prosthetic: expected 1..2, got " + std::to_string(n_prosthetic));
  require(input_order == 2 || input_order == 3, "input_order: expected 2 or 3");
  require(output_order == 2 || output_order == 3, "output_order: expected 2 or 3");
  const Eigen::Index nin = input_order * n_human, nout = output_order * n_prosthetic;
  require(H.cols() == nin, "human data: expected " + std::to_string(nin) + " columns, got " + std::to_string(H.cols()));
  require(P.cols() == nout,
          "prosthetic data: expected " + std::to_string(nout) + " columns, got " + std::to_string(P.cols()));
  require(H.rows() == P.rows(), "human and prosthetic data: different sample counts (" + std::to_string(H.rows()) +
                                    " vs " + std::to_string(P.rows()) + ")");
  const Eigen::Index N = H.rows();
  require(N > nin + 1, "too few samples: " + std::to_string(N) + " for " + std::to_string(nin) + " inputs");
  require(H.allFinite(), "human data: non-finite value");
  require(P.allFinite(), "prosthetic data: non-finite value");

  ClmeFitResult r;
  r.samples = static_cast<std::size_t>(N);
  const double dof = static_cast<double>(N - 1);
  // Three passes over the data in blocks of rows, without N-row temporaries (1e6 samples: tens of ms,
  // docs/training.md): (1) the means; (2) the covariance of the centred data Z = (H P) - mean, as
  // sum Z^T Z; (3) the residuals E of the fitted mapping, for R, RMSE and correlation.
  constexpr Eigen::Index kBlock = 4096;
  const Eigen::VectorXd mean_h = H.colwise().mean().transpose();
  const Eigen::VectorXd mean_p = P.colwise().mean().transpose();
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(nin + nout, nin + nout);
  {
    Eigen::MatrixXd Z(kBlock, nin + nout);
    for (Eigen::Index r0 = 0; r0 < N; r0 += kBlock) {
      const Eigen::Index b = std::min(kBlock, N - r0);
      Z.topLeftCorner(b, nin) = H.middleRows(r0, b).rowwise() - mean_h.transpose();
      Z.topRightCorner(b, nout) = P.middleRows(r0, b).rowwise() - mean_p.transpose();
      G.noalias() += Z.topRows(b).transpose() * Z.topRows(b);
    }
  }
  const Eigen::MatrixXd Sigma = G / dof;
  // Means and standard deviations (Eq. 2, 3).
  const Eigen::VectorXd std_h = Sigma.diagonal().head(nin).cwiseSqrt();
  const Eigen::VectorXd std_p = Sigma.diagonal().tail(nout).cwiseSqrt();
  for (Eigen::Index i = 0; i < nin; ++i)
    require(std_h(i) > 1e-12 * (1.0 + std::abs(mean_h(i))),
            "human data column " + std::to_string(i) + " is constant (zero standard deviation)");
  for (Eigen::Index i = 0; i < nout; ++i)
    require(std_p(i) > 1e-12 * (1.0 + std::abs(mean_p(i))),
            "prosthetic data column " + std::to_string(i) + " is constant (zero standard deviation)");
  // Covariances of the normalised data x_h, x_p (Eq. 2, 3) and C (Eq. 5), by a solve.
  const Eigen::VectorXd ih = std_h.cwiseInverse(), ip = std_p.cwiseInverse();
  r.M_hh = ih.asDiagonal() * Sigma.topLeftCorner(nin, nin) * ih.asDiagonal();
  r.M_hp = ih.asDiagonal() * Sigma.topRightCorner(nin, nout) * ip.asDiagonal();
  r.M_hh = (0.5 * (r.M_hh + r.M_hh.transpose())).eval();
  Eigen::LDLT<Eigen::MatrixXd> ldlt(r.M_hh);
  require(ldlt.info() == Eigen::Success && ldlt.isPositive() && ldlt.vectorD().minCoeff() > 1e-12,
          "M_hh is singular: the human inputs are linearly dependent");
  r.C = ldlt.solve(r.M_hp).transpose();
  // Eq. (6)
  const Eigen::MatrixXd K = std_p.asDiagonal() * r.C * ih.asDiagonal();
  const Eigen::VectorXd k = -K * mean_h + mean_p;

  ClmeMapping<double>& m = r.mapping;
  m.n_human = n_human;
  m.n_prosthetic = n_prosthetic;
  m.input_order = input_order;
  m.output_order = output_order;
  m.K = K;
  m.k = k;
  m.mean_h = mean_h;
  m.std_h = std_h;
  m.mean_p = mean_p;
  m.std_p = std_p;

  // Residuals E = estimate - P -> Kalman measurement noise per prosthetic joint; fit quality per
  // output. Accumulated: sum E, sum E E^T, sum (Y - mean_p) * Pc and sum (Y - mean_p)^2 per column
  // (Y = P + E the estimate, Pc = P - mean_p).
  Eigen::VectorXd sum_e = Eigen::VectorXd::Zero(nout), sum_yp = Eigen::VectorXd::Zero(nout),
                  sum_yy = Eigen::VectorXd::Zero(nout);
  Eigen::MatrixXd sum_ee = Eigen::MatrixXd::Zero(nout, nout);
  {
    Eigen::MatrixXd Eb(kBlock, nout), Yb(kBlock, nout), Pb(kBlock, nout);
    const Eigen::MatrixXd Kt = K.transpose();
    for (Eigen::Index r0 = 0; r0 < N; r0 += kBlock) {
      const Eigen::Index b = std::min(kBlock, N - r0);
      Yb.topRows(b).noalias() = H.middleRows(r0, b) * Kt;
      Yb.topRows(b).rowwise() += (k - mean_p).transpose();       // Y - mean_p
      Pb.topRows(b) = P.middleRows(r0, b).rowwise() - mean_p.transpose();
      Eb.topRows(b) = Yb.topRows(b) - Pb.topRows(b);               // Y - P
      sum_e += Eb.topRows(b).colwise().sum().transpose();
      sum_ee.noalias() += Eb.topRows(b).transpose() * Eb.topRows(b);
      sum_yp += Yb.topRows(b).cwiseProduct(Pb.topRows(b)).colwise().sum().transpose();
      sum_yy += Yb.topRows(b).colwise().squaredNorm().transpose();
    }
  }
  const double n = static_cast<double>(N);
  r.rmse = (sum_ee.diagonal() / n).cwiseSqrt();
  const Eigen::VectorXd mean_e = sum_e / n;  // ~0 (least squares with an intercept)
  r.correlation.resize(nout);
  for (Eigen::Index i = 0; i < nout; ++i) {
    // centre Y on its own mean mean_p + mean_e; sum Pc = 0
    const double syy = sum_yy(i) - n * mean_e(i) * mean_e(i);
    r.correlation(i) = sum_yp(i) / std::sqrt(syy * G(nin + i, nin + i));
  }
  const Eigen::MatrixXd Sc = (sum_ee - n * mean_e * mean_e.transpose()) / dof;  // covariance of E - mean(E)
  for (int j = 0; j < n_prosthetic; ++j) {
    Eigen::MatrixXd Rj(output_order, output_order);
    for (int d = 0; d < output_order; ++d)
      for (int e = 0; e < output_order; ++e) Rj(d, e) = Sc(d * n_prosthetic + j, e * n_prosthetic + j);
    r.residual_cov.push_back(Rj);
  }
  return r;
}

Eigen::MatrixXd apply_clme(const ClmeMapping<double>& m, const Eigen::MatrixXd& H) {
  if (H.cols() != m.inputs())
    throw std::invalid_argument("apply_clme: expected " + std::to_string(m.inputs()) + " columns, got " +
                                std::to_string(H.cols()));
  const Eigen::MatrixXd K = m.K;
  const Eigen::VectorXd k = m.k;
  return (H * K.transpose()).rowwise() + k.transpose();
}

}  // namespace tandem::fit
