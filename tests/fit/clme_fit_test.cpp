#include "tandem/fit/clme_fit.hpp"

#include <Eigen/QR>
#include <random>

#include "test_util.hpp"

namespace tandem::fit {
namespace {

TEST(ClmeFit, BlueRecoversKnownLinearMapAndEqualsLeastSquares) {
  std::mt19937 rng(7);
  std::normal_distribution<double> nd(0.0, 1.0);
  const int N = 5000, nin = 4, nout = 2;
  Eigen::MatrixXd H(N, nin);
  for (int i = 0; i < N; ++i) {
    const double a = nd(rng), b = nd(rng);
    H(i, 0) = 0.3 * a + 0.1;
    H(i, 1) = 0.2 * a + 0.5 * b - 0.4;
    H(i, 2) = 2.0 * nd(rng);
    H(i, 3) = 1.5 * b + 0.7 * nd(rng);
  }
  Eigen::MatrixXd K(nout, nin);
  K << -0.05, 0.105, -0.125, 0.012, 18.481, 7.911, -1.78, 0.67;
  Eigen::VectorXd k(nout);
  k << 0.379, -10.0;
  const Eigen::MatrixXd P = (H * K.transpose()).rowwise() + k.transpose();
  const ClmeFitResult r = fit_clme(H, P, 2, 2, 1, 2);
  EXPECT_LT((Eigen::MatrixXd(r.mapping.K) - K).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((Eigen::VectorXd(r.mapping.k) - k).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(r.rmse.maxCoeff(), 1e-9);

  // With noise: BLUE through normalised covariances == ordinary least squares with intercept (QR).
  Eigen::MatrixXd Pn = P;
  for (int i = 0; i < N; ++i) {
    Pn(i, 0) += 0.05 * nd(rng);
    Pn(i, 1) += 0.5 * nd(rng);
  }
  const ClmeFitResult rn = fit_clme(H, Pn, 2, 2, 1, 2);
  Eigen::MatrixXd A(N, nin + 1);
  A << H, Eigen::VectorXd::Ones(N);
  const Eigen::MatrixXd X = A.colPivHouseholderQr().solve(Pn);  // (nin+1) x nout
  EXPECT_LT((Eigen::MatrixXd(rn.mapping.K) - X.topRows(nin).transpose()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((Eigen::VectorXd(rn.mapping.k) - X.row(nin).transpose()).cwiseAbs().maxCoeff(), 1e-9);
  // Residual covariance -> measurement noise: the injected noise variances.
  ASSERT_EQ(rn.residual_cov.size(), 1u);
  EXPECT_NEAR(rn.residual_cov[0](0, 0), 0.05 * 0.05, 0.05 * 0.05 * 0.1);
  EXPECT_NEAR(rn.residual_cov[0](1, 1), 0.25, 0.25 * 0.1);
  // Means and deviations as Eq. (2): sample statistics
  EXPECT_NEAR(rn.mapping.mean_h(0), H.col(0).mean(), 1e-12);
}

TEST(ClmeFit, RejectsBadData) {
  Eigen::MatrixXd H = Eigen::MatrixXd::Random(100, 4), P = Eigen::MatrixXd::Random(100, 2);
  EXPECT_THROW(fit_clme(H, P.leftCols(1), 2, 2, 1, 2), std::invalid_argument);
  Eigen::MatrixXd Hd = H;
  Hd.col(3) = 2.0 * Hd.col(0);  // linearly dependent inputs
  EXPECT_THROW(fit_clme(Hd, P, 2, 2, 1, 2), std::invalid_argument);
  Eigen::MatrixXd Hn = H;
  Hn(5, 1) = std::nan("");
  EXPECT_THROW(fit_clme(Hn, P, 2, 2, 1, 2), std::invalid_argument);
  Eigen::MatrixXd Hc = H;
  Hc.col(2).setConstant(1.0);
  try {
    fit_clme(Hc, P, 2, 2, 1, 2);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("column 2 is constant"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tandem::fit

namespace tandem::fit {
namespace {

// fit_clme accumulates its statistics in blocks of rows; over several blocks (N = 9001 > 2 x 4096)
// its RMSE, correlation and residual covariance equal the direct formulas on the whole residual.
TEST(ClmeFit, BlockedStatisticsEqualDirectComputationOverSeveralBlocks) {
  std::mt19937 rng(9);
  std::normal_distribution<double> nd(0.0, 1.0);
  const int N = 9001;
  Eigen::MatrixXd H(N, 4), P(N, 2);
  for (int i = 0; i < N; ++i) {
    const double x = 0.01 * i;
    H.row(i) << 0.3 * std::sin(x) + 0.2, 0.5 + 0.4 * std::cos(1.3 * x), 0.3 * std::cos(x), -0.52 * std::sin(1.3 * x);
    P.row(i) << 0.6 + 0.5 * H(i, 1) - 0.1 * H(i, 2) + 0.05 * nd(rng), 3.0 * H(i, 0) + 0.4 * H(i, 3) + 0.3 * nd(rng);
  }
  const ClmeFitResult r = fit_clme(H, P, 2, 2, 1, 2);
  const Eigen::MatrixXd Y = apply_clme(r.mapping, H), E = Y - P;
  const Eigen::MatrixXd Ec = E.rowwise() - E.colwise().mean();
  const Eigen::MatrixXd R = Ec.transpose() * Ec / (N - 1.0);
  EXPECT_LT((r.residual_cov[0] - R).cwiseAbs().maxCoeff(), 1e-12 * R.cwiseAbs().maxCoeff());
  for (int c = 0; c < 2; ++c) {
    EXPECT_NEAR(r.rmse(c), std::sqrt(E.col(c).squaredNorm() / N), 1e-12);
    const Eigen::VectorXd a = Y.col(c).array() - Y.col(c).mean(), b = P.col(c).array() - P.col(c).mean();
    EXPECT_NEAR(r.correlation(c), a.dot(b) / std::sqrt(a.squaredNorm() * b.squaredNorm()), 1e-12);
  }
  EXPECT_NEAR(r.mapping.std_h(1), std::sqrt((H.col(1).array() - H.col(1).mean()).square().sum() / (N - 1.0)), 1e-14);
}

}  // namespace
}  // namespace tandem::fit
