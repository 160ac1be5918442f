#include "tandem/core/kalman.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>

#include "test_util.hpp"

namespace tandem {
namespace {

// Independent solution of the filter DARE  P = F P F' - F P (P + R)^-1 P F' + Q  (H = I) from the
// stable invariant subspace of the symplectic matrix (Laub's method; test code may invert).
Eigen::MatrixXd dare_symplectic(const Eigen::MatrixXd& F, const Eigen::MatrixXd& Q, const Eigen::MatrixXd& R) {
  // Dual control problem: A = F', B = I.
  const Eigen::Index n = F.rows();
  const Eigen::MatrixXd A = F.transpose();
  const Eigen::MatrixXd G = R.inverse();  // B R^-1 B'
  const Eigen::MatrixXd Ait = A.inverse().transpose();
  Eigen::MatrixXd Z(2 * n, 2 * n);
  Z << A + G * Ait * Q, -G * Ait, -Ait * Q, Ait;
  Eigen::EigenSolver<Eigen::MatrixXd> es(Z);
  Eigen::MatrixXcd U(2 * n, n);
  int c = 0;
  for (Eigen::Index i = 0; i < 2 * n; ++i)
    if (std::abs(es.eigenvalues()(i)) < 1.0) U.col(c++) = es.eigenvectors().col(i);
  EXPECT_EQ(c, n);
  const Eigen::MatrixXcd X = U.bottomRows(n) * U.topRows(n).inverse();
  return X.real();
}

template <typename S>
class KalmanTyped : public ::testing::Test {};
TYPED_TEST_SUITE(KalmanTyped, test::Scalars);

TEST(Kalman, DiscretisationMatchesClosedFormForDoubleIntegrator) {
  const double dt = 0.01, q = 3.0;
  const KfMat<double> F = integrator_transition<double>(2, dt);
  const KfMat<double> Q = integrator_process_noise<double>(2, q, dt);
  EXPECT_DOUBLE_EQ(F(0, 1), dt);
  EXPECT_DOUBLE_EQ(F(1, 0), 0.0);
  EXPECT_NEAR(Q(0, 0), q * dt * dt * dt / 3.0, 1e-18);
  EXPECT_NEAR(Q(0, 1), q * dt * dt / 2.0, 1e-18);
  EXPECT_NEAR(Q(1, 1), q * dt, 1e-18);
  const KfMat<double> Q3 = integrator_process_noise<double>(3, q, dt);
  EXPECT_NEAR(Q3(0, 0), q * std::pow(dt, 5) / 20.0, 1e-22);
  EXPECT_NEAR(Q3(0, 2), q * std::pow(dt, 3) / 6.0, 1e-20);
  EXPECT_NEAR(integrator_transition<double>(3, dt)(0, 2), dt * dt / 2.0, 1e-18);
}

TYPED_TEST(KalmanTyped, SteadyStateGainEqualsIndependentRiccatiSolution) {
  using S = TypeParam;
  for (int order : {2, 3}) {
    KalmanParams<S> p;
    p.order = order;
    p.nominal_dt = S(0.001);
    p.process_noise = S(50.0);
    p.R = KfMat<S>::Zero(order, order);
    p.R(0, 0) = S(0.004);
    p.R(1, 1) = S(0.3);
    p.R(0, 1) = p.R(1, 0) = S(0.01);
    if (order == 3) p.R(2, 2) = S(40.0);
    p.mode = KalmanGainMode::kSteadyState;
    ASSERT_TRUE(kalman_configure(p).ok());
    const Eigen::MatrixXd F = integrator_transition<double>(order, 0.001);
    const Eigen::MatrixXd Q = integrator_process_noise<double>(order, 50.0, 0.001);
    const Eigen::MatrixXd R = p.R.template cast<double>();
    const Eigen::MatrixXd P = dare_symplectic(F, Q, R);
    const Eigen::MatrixXd K = P * (P + R).inverse();
    const double scale = P.cwiseAbs().maxCoeff();
    EXPECT_LT((p.P_inf.template cast<double>() - P).cwiseAbs().maxCoeff() / scale, test::tol<S>(1e-7, 1e-5))
        << "order " << order;
    EXPECT_LT((p.K_inf.template cast<double>() - K).cwiseAbs().maxCoeff(), test::tol<S>(1e-8, 1e-5))
        << "order " << order;
  }
}

TYPED_TEST(KalmanTyped, TracksConstantVelocityWithZeroSteadyStateError) {
  using S = TypeParam;
  for (KalmanGainMode mode : {KalmanGainMode::kTimeVarying, KalmanGainMode::kSteadyState}) {
    KalmanParams<S> p;
    p.order = 2;
    p.nominal_dt = S(0.001);
    p.process_noise = S(10.0);
    p.R = KfMat<S>::Identity(2, 2) * S(0.01);
    p.mode = mode;
    ASSERT_TRUE(kalman_configure(p).ok());
    KalmanState<S> s;
    KfVec<S> z(2);
    const double v = 1.5, a0 = 0.2;
    z << S(0.0), S(0.0);
    // start far off, then feed the exact ramp
    ASSERT_EQ(kalman_step(p, s, z, S(0.001)), 0u);
    double err = 1e9;
    for (int i = 1; i <= 20000; ++i) {
      const double t = i * 0.001;
      z << S(a0 + v * t), S(v);
      const std::uint32_t f = kalman_step(p, s, z, S(0.001));
      (void)f;
      err = std::abs(double(s.x(0)) - (a0 + v * t)) + std::abs(double(s.x(1)) - v);
    }
    EXPECT_LT(err, test::tol<S>(1e-9, 2e-3));
  }
}

TYPED_TEST(KalmanTyped, RejectsOutliersByGateAndResetsAfterARun) {
  using S = TypeParam;
  KalmanParams<S> p;
  p.order = 2;
  p.process_noise = S(1.0);
  p.R = KfMat<S>::Identity(2, 2) * S(1e-4);
  p.max_consecutive_gated = 5;
  ASSERT_TRUE(kalman_configure(p).ok());
  KalmanState<S> s;
  KfVec<S> z(2);
  z << S(0), S(0);
  for (int i = 0; i < 100; ++i) (void)kalman_step(p, s, z, S(0.001));
  z << S(1.0), S(0);  // a 1 rad jump: 100 sigma
  std::uint32_t f = kalman_step(p, s, z, S(0.001));
  EXPECT_TRUE(f & kFaultInnovationGated);
  EXPECT_NEAR(double(s.x(0)), 0.0, 1e-6);  // the outlier did not move the estimate
  for (int i = 0; i < 3; ++i) f = kalman_step(p, s, z, S(0.001));
  EXPECT_FALSE(f & kFaultFilterReset);
  f = kalman_step(p, s, z, S(0.001));
  EXPECT_TRUE(f & kFaultFilterReset);  // the 5th rejection in a row: the measurement is believed
  EXPECT_NEAR(double(s.x(0)), 1.0, 1e-6);
}

TYPED_TEST(KalmanTyped, CovarianceStaysSymmetricAndPositive) {
  using S = TypeParam;
  KalmanParams<S> p;
  p.order = 3;
  p.process_noise = S(1000.0);
  p.R = KfMat<S>::Identity(3, 3);
  p.R(0, 0) = S(1e-3);
  p.R(2, 2) = S(100);
  ASSERT_TRUE(kalman_configure(p).ok());
  KalmanState<S> s;
  KfVec<S> z(3);
  for (int i = 0; i < 5000; ++i) {
    const double t = i * 0.001;
    z << S(std::sin(6 * t)), S(6 * std::cos(6 * t)), S(-36 * std::sin(6 * t));
    (void)kalman_step(p, s, z, S(0.001));
    ASSERT_EQ((s.P - s.P.transpose()).cwiseAbs().maxCoeff(), S(0));
  }
  Eigen::SelfAdjointEigenSolver<KfMat<double>> es(s.P.template cast<double>());
  EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
}

TEST(Kalman, ConfigureRejectsBadNoise) {
  KalmanParams<double> p;
  p.order = 2;
  p.process_noise = 1.0;
  p.R = KfMat<double>::Identity(2, 2);
  p.R(0, 0) = -1;
  EXPECT_STREQ(kalman_configure(p).error, "measurement_noise: negative or zero variance");
  p.R = KfMat<double>::Identity(2, 2);
  p.R(0, 1) = p.R(1, 0) = 2.0;  // |corr| > 1
  EXPECT_STREQ(kalman_configure(p).error, "measurement_noise: not positive definite");
  p.R = KfMat<double>::Identity(2, 2);
  p.process_noise = std::nan("");
  EXPECT_STREQ(kalman_configure(p).error, "process_noise: expected a finite value > 0");
}

}  // namespace
}  // namespace tandem
