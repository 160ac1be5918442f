#include "tandem/fit/clme_fit.hpp"

#include <Eigen/Cholesky>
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
  // Means and standard deviations (Eq. 2, 3).
  const Eigen::VectorXd mean_h = H.colwise().mean().transpose();
  const Eigen::VectorXd mean_p = P.colwise().mean().transpose();
  const Eigen::MatrixXd Hc = H.rowwise() - mean_h.transpose();
  const Eigen::MatrixXd Pc = P.rowwise() - mean_p.transpose();
  const Eigen::VectorXd std_h = (Hc.colwise().squaredNorm() / dof).cwiseSqrt().transpose();
  const Eigen::VectorXd std_p = (Pc.colwise().squaredNorm() / dof).cwiseSqrt().transpose();
  for (Eigen::Index i = 0; i < nin; ++i)
    require(std_h(i) > 1e-12 * (1.0 + std::abs(mean_h(i))),
            "human data column " + std::to_string(i) + " is constant (zero standard deviation)");
  for (Eigen::Index i = 0; i < nout; ++i)
    require(std_p(i) > 1e-12 * (1.0 + std::abs(mean_p(i))),
            "prosthetic data column " + std::to_string(i) + " is constant (zero standard deviation)");
  const Eigen::MatrixXd Xh = Hc * std_h.cwiseInverse().asDiagonal();
  const Eigen::MatrixXd Xp = Pc * std_p.cwiseInverse().asDiagonal();
  // Covariances of the normalised data and C (Eq. 5), by a solve.
  r.M_hh = (Xh.transpose() * Xh) / dof;
  r.M_hp = (Xh.transpose() * Xp) / dof;
  Eigen::LDLT<Eigen::MatrixXd> ldlt(r.M_hh);
  require(ldlt.info() == Eigen::Success && ldlt.isPositive() && ldlt.vectorD().minCoeff() > 1e-12,
          "M_hh is singular: the human inputs are linearly dependent");
  r.C = ldlt.solve(r.M_hp).transpose();
  // Eq. (6)
  const Eigen::MatrixXd K = std_p.asDiagonal() * r.C * std_h.cwiseInverse().asDiagonal();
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

  // Residuals -> Kalman measurement noise per prosthetic joint; fit quality per output.
  const Eigen::MatrixXd E = apply_clme(m, H) - P;
  r.rmse = (E.colwise().squaredNorm() / static_cast<double>(N)).cwiseSqrt().transpose();
  const Eigen::MatrixXd Yc = (P + E).rowwise() - (P + E).colwise().mean();
  r.correlation.resize(nout);
  for (Eigen::Index i = 0; i < nout; ++i)
    r.correlation(i) = Yc.col(i).dot(Pc.col(i)) / std::sqrt(Yc.col(i).squaredNorm() * Pc.col(i).squaredNorm());
  const Eigen::MatrixXd Ec = E.rowwise() - E.colwise().mean();
  for (int j = 0; j < n_prosthetic; ++j) {
    Eigen::MatrixXd Ej(N, output_order);
    for (int d = 0; d < output_order; ++d) Ej.col(d) = Ec.col(d * n_prosthetic + j);
    r.residual_cov.push_back((Ej.transpose() * Ej) / dof);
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
