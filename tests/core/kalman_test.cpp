#include "tandem/core/kalman.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <cmath>
#include <limits>

#include "test_util.hpp"

namespace tandem {
namespace {

// Independent solution of the filter DARE  P = F P F' - F P H' (H P H' + R)^-1 H P F' + Q from the
// stable invariant subspace of the symplectic matrix (Laub's method; test code may invert).
Eigen::MatrixXd dare_symplectic(const Eigen::MatrixXd& F, const Eigen::MatrixXd& H, const Eigen::MatrixXd& Q,
                                const Eigen::MatrixXd& R) {
  // Dual control problem: A = F', B = H'.
  const Eigen::Index n = F.rows();
  const Eigen::MatrixXd A = F.transpose();
  const Eigen::MatrixXd G = H.transpose() * R.inverse() * H;  // B R^-1 B'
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

// The rows `rows` of M (and, for a square M, the same columns).
Eigen::MatrixXd pick_rows(const Eigen::MatrixXd& M, const std::vector<int>& rows) {
  Eigen::MatrixXd out(rows.size(), M.cols());
  for (std::size_t a = 0; a < rows.size(); ++a) out.row(a) = M.row(rows[a]);
  return out;
}
Eigen::MatrixXd pick_block(const Eigen::MatrixXd& M, const std::vector<int>& rows) {
  Eigen::MatrixXd out(rows.size(), rows.size());
  for (std::size_t a = 0; a < rows.size(); ++a)
    for (std::size_t b = 0; b < rows.size(); ++b) out(a, b) = M(rows[a], rows[b]);
  return out;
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
  // with the velocity offset: F_bb = 1, Q_bb = q_b dt, H = [1 0 0; 0 1 1]
  KalmanParams<double> p;
  p.order = 2;
  p.process_noise = q;
  p.velocity_bias = true;
  p.bias_process_noise = 0.7;
  const KfMat<double> Fb = kalman_transition<double>(p, dt), Qb = kalman_process_noise<double>(p, dt);
  const KfMat<double> H = kalman_measurement_matrix<double>(p);
  ASSERT_EQ(Fb.rows(), 3);
  EXPECT_EQ(Fb(2, 2), 1.0);
  EXPECT_EQ(Fb(0, 2), 0.0);
  EXPECT_EQ(Fb(1, 2), 0.0);
  EXPECT_NEAR(Qb(2, 2), 0.7 * dt, 1e-18);
  EXPECT_EQ(Qb(0, 2), 0.0);
  EXPECT_EQ(Qb(1, 2), 0.0);
  Eigen::Matrix<double, 2, 3> Hx;
  Hx << 1, 0, 0, 0, 1, 1;
  EXPECT_EQ((Eigen::MatrixXd(H) - Eigen::MatrixXd(Hx)).cwiseAbs().maxCoeff(), 0.0);
}

// Steady-state mode: P_inf is the DARE's solution with every channel measured; the gain of an
// accepted subset that holds the angle is the steady-state gain of the filter measuring exactly that
// subset (its own DARE; with the offset but no velocity channel the offset is unobservable: solved
// without it, gain 0), that of a subset without the angle the nominal prior's,
// P_inf H_A' (H_A P_inf H_A' + R_AA)^-1.
TYPED_TEST(KalmanTyped, SteadyStateGainsEqualIndependentRiccatiSolutionForEverySubset) {
  using S = TypeParam;
  for (int order : {2, 3}) {
    for (bool bias : {false, true}) {
      KalmanParams<S> p;
      p.order = order;
      p.nominal_dt = S(0.001);
      p.process_noise = S(50.0);
      p.R = KfMat<S>::Zero(order, order);
      p.R(0, 0) = S(0.004);
      p.R(1, 1) = S(0.3);
      p.R(0, 1) = p.R(1, 0) = S(0.01);
      if (order == 3) p.R(2, 2) = S(40.0);
      p.velocity_bias = bias;
      p.bias_process_noise = S(2.0);
      p.bias_initial_sd = S(1.0);
      p.mode = KalmanGainMode::kSteadyState;
      ASSERT_TRUE(kalman_configure(p).ok());
      KalmanParams<double> pd;
      pd.order = order;
      pd.process_noise = 50.0;
      pd.velocity_bias = bias;
      pd.bias_process_noise = 2.0;
      const Eigen::MatrixXd F = kalman_transition<double>(pd, 0.001);
      const Eigen::MatrixXd Q = kalman_process_noise<double>(pd, 0.001);
      const Eigen::MatrixXd H = kalman_measurement_matrix<double>(pd);
      const Eigen::MatrixXd R = p.R.template cast<double>();
      const Eigen::MatrixXd P = dare_symplectic(F, H, Q, R);
      const double scale = P.cwiseAbs().maxCoeff();
      const std::string where = "order " + std::to_string(order) + (bias ? " with offset" : "");
      ASSERT_EQ(p.P_inf.rows(), order + (bias ? 1 : 0));
      EXPECT_LT((p.P_inf.template cast<double>() - P).cwiseAbs().maxCoeff() / scale, test::tol<S>(1e-7, 1e-5)) << where;
      const Eigen::MatrixXd Sm = H * P * H.transpose() + R;
      for (int i = 0; i < order; ++i)
        EXPECT_NEAR(double(p.S_inf_diag[i]), Sm(i, i), test::tol<S>(1e-8, 1e-5) * Sm(i, i)) << where;
      for (int mask = 1; mask < (1 << order); ++mask) {
        std::vector<int> rows;
        for (int c = 0; c < order; ++c)
          if (mask & (1 << c)) rows.push_back(c);
        KalmanParams<double> pm = pd;
        if (bias && (mask & 1) && !(mask & 2)) pm.velocity_bias = false;
        const Eigen::MatrixXd Hm = kalman_measurement_matrix<double>(pm);
        const Eigen::MatrixXd HA = pick_rows(Hm, rows), RA = pick_block(R, rows);
        const Eigen::MatrixXd Pm = (mask & 1) ? dare_symplectic(kalman_transition<double>(pm, 0.001), HA,
                                                                kalman_process_noise<double>(pm, 0.001), RA)
                                              : P;
        const Eigen::MatrixXd K = Pm * HA.transpose() * (HA * Pm * HA.transpose() + RA).inverse();
        for (int i = 0; i < P.rows(); ++i)
          for (int c = 0; c < order; ++c) {
            const auto it = std::find(rows.begin(), rows.end(), c);
            const double want = it == rows.end() || i >= K.rows() ? 0.0 : K(i, it - rows.begin());
            EXPECT_NEAR(double(p.K_gate[mask][i][c]), want, test::tol<S>(1e-8, 1e-5) * (1 + std::abs(want)))
                << where << " mask " << mask << " K(" << i << ", " << c << ")";
          }
      }
    }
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

// The velocity-offset state: a velocity channel that measures v + b with b constant (10 standard
// deviations of its noise) is explained by the offset, observed through the angle: b is learnt,
// the velocity and the angle are tracked without bias, and the velocity channel is not rejected.
TYPED_TEST(KalmanTyped, VelocityOffsetStateLearnsAConstantBiasThroughTheAngle) {
  using S = TypeParam;
  for (KalmanGainMode mode : {KalmanGainMode::kTimeVarying, KalmanGainMode::kSteadyState}) {
    KalmanParams<S> p;
    p.order = 2;
    p.nominal_dt = S(0.001);
    p.process_noise = S(10.0);
    p.R = KfMat<S>::Identity(2, 2) * S(0.01);
    p.velocity_bias = true;
    p.bias_process_noise = S(0.01);
    p.bias_initial_sd = S(2.0);
    p.mode = mode;
    ASSERT_TRUE(kalman_configure(p).ok());
    KalmanState<S> s;
    const double w = 2 * kPi<double>, b = 1.0;  // 1 rad/s offset, the velocity noise is 0.1 rad/s
    std::uint32_t any = 0;
    double err_a = 0, err_v = 0;
    for (int i = 0; i <= 20000; ++i) {
      const double t = i * 0.001;
      KfVec<S> z(2);
      z << S(0.5 * std::sin(w * t)), S(0.5 * w * std::cos(w * t) + b);
      any |= kalman_step(p, s, z, S(0.001));
      err_a = std::abs(double(s.x(0)) - 0.5 * std::sin(w * t));
      err_v = std::abs(double(s.x(1)) - 0.5 * w * std::cos(w * t));
    }
    EXPECT_EQ(any, 0u) << "mode " << int(mode);
    EXPECT_NEAR(double(s.x(2)), b, 0.01) << "mode " << int(mode);
    EXPECT_LT(err_a, 1e-3) << "mode " << int(mode);
    EXPECT_LT(err_v, 0.02) << "mode " << int(mode);
  }
}

// Per-channel gates: a velocity 10 sigma off (a biased regression) is rejected on its own, the
// angle keeps updating the state, and no run of velocity rejections ever resets the filter.
TYPED_TEST(KalmanTyped, BiasedVelocityIsRejectedAloneAndNeverResetsTheFilter) {
  using S = TypeParam;
  for (KalmanGainMode mode : {KalmanGainMode::kTimeVarying, KalmanGainMode::kSteadyState}) {
    KalmanParams<S> p;
    p.order = 2;
    p.process_noise = S(1.0);
    p.R = KfMat<S>::Identity(2, 2) * S(1e-4);
    p.R(0, 1) = p.R(1, 0) = S(-3e-5);  // correlated
    p.max_consecutive_gated = 5;
    p.mode = mode;
    ASSERT_TRUE(kalman_configure(p).ok());
    KalmanState<S> s;
    KfVec<S> z(2);
    z << S(0), S(0);
    (void)kalman_step(p, s, z, S(0.001));
    int gated = 0;
    std::uint32_t any = 0;
    for (int i = 1; i <= 5000; ++i) {
      const double t = i * 0.001;
      z << S(0.3 * t), S(0.3 + 1.0);  // the angle ramps at 0.3 rad/s; the velocity claims 1.3 rad/s
      const std::uint32_t f = kalman_step(p, s, z, S(0.001));
      gated += (f & kFaultInnovationGated) != 0;
      any |= f;
    }
    EXPECT_FALSE(any & kFaultFilterReset) << "mode " << int(mode);
    EXPECT_GT(gated, 4900) << "mode " << int(mode);
    EXPECT_NEAR(double(s.x(0)), 1.5, 2e-3) << "the angle follows its measurement, mode " << int(mode);
    EXPECT_NEAR(double(s.x(1)), 0.3, 0.05) << "the velocity follows the angle, mode " << int(mode);
    EXPECT_EQ(s.consecutive_gated, 0);
  }
}

// An angle rejected for max_consecutive_gated samples in a row is divergence: the angle restarts from
// its measurement (variance R_00, uncorrelated), the velocity keeps its estimate.
TYPED_TEST(KalmanTyped, AngleRejectedForARunRestartsTheAngleFromItsMeasurement) {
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
  z << S(1.0), S(0);  // a 1 rad jump of the angle: 100 sigma
  std::uint32_t f = kalman_step(p, s, z, S(0.001));
  EXPECT_TRUE(f & kFaultInnovationGated);
  EXPECT_NEAR(double(s.x(0)), 0.0, 1e-6);  // the outlier did not move the estimate
  for (int i = 0; i < 3; ++i) f = kalman_step(p, s, z, S(0.001));
  EXPECT_FALSE(f & kFaultFilterReset);
  EXPECT_EQ(s.consecutive_gated, 4);
  f = kalman_step(p, s, z, S(0.001));
  EXPECT_TRUE(f & kFaultFilterReset);  // the 5th rejection in a row: the angle measurement is believed
  EXPECT_EQ(double(s.x(0)), double(S(1.0)));
  EXPECT_EQ(s.P(0, 0), p.R(0, 0));
  EXPECT_EQ(double(s.P(0, 1)), 0.0);
  EXPECT_NEAR(double(s.x(1)), 0.0, 1e-3);  // the velocity was not reset (nor moved by the angle)
  EXPECT_EQ(s.consecutive_gated, 0);
}

// One step by hand, time-varying gain, correlated R, from a known prior. Both channels pass: the
// joint update (K = P (P + R)^-1 with an explicit inverse). One channel passes: the scalar update
// of that channel alone, with its marginal variance: K = P e_i / (P_ii + R_ii), P+ = P - K e_i' P.
TYPED_TEST(KalmanTyped, OneStepEqualsTheJointUpdateOrTheScalarUpdateOfTheAcceptedChannel) {
  using S = TypeParam;
  KalmanParams<S> p;
  p.order = 2;
  p.process_noise = S(3.0);
  p.R = KfMat<S>::Zero(2, 2);
  p.R << S(0.02), S(-0.01), S(-0.01), S(0.5);
  ASSERT_TRUE(kalman_configure(p).ok());
  const double dt = 0.01;
  Eigen::Matrix2d P0;
  P0 << 0.03, 0.01, 0.01, 0.4;
  const Eigen::Vector2d x0(0.2, -1.0);
  // prior of the step
  Eigen::Matrix2d F, Q, R;
  F << 1, dt, 0, 1;
  Q << 3.0 * dt * dt * dt / 3, 3.0 * dt * dt / 2, 3.0 * dt * dt / 2, 3.0 * dt;
  R << 0.02, -0.01, -0.01, 0.5;
  const Eigen::Vector2d xp = F * x0;
  const Eigen::Matrix2d Pp = F * P0 * F.transpose() + Q;
  struct Case {
    Eigen::Vector2d z;
    std::uint32_t faults;
  };
  // z within the gates; the angle 30 sigma off; the velocity 30 sigma off
  const double sa = std::sqrt(Pp(0, 0) + R(0, 0)), sv = std::sqrt(Pp(1, 1) + R(1, 1));
  for (const Case& c : {Case{xp + Eigen::Vector2d(0.5 * sa, -0.7 * sv), 0u},
                        Case{xp + Eigen::Vector2d(30 * sa, 0.4 * sv), kFaultInnovationGated},
                        Case{xp + Eigen::Vector2d(-0.3 * sa, 30 * sv), kFaultInnovationGated}}) {
    Eigen::Vector2d xw;
    Eigen::Matrix2d Pw;
    const Eigen::Vector2d y = c.z - xp;
    if (c.faults == 0) {
      const Eigen::Matrix2d K = Pp * (Pp + R).inverse();
      xw = xp + K * y;
      Pw = (Eigen::Matrix2d::Identity() - K) * Pp;
    } else {
      const int i = std::abs(y(0)) > 10 * sa ? 1 : 0;  // the accepted channel
      const Eigen::Vector2d K = Pp.col(i) / (Pp(i, i) + R(i, i));
      xw = xp + K * y(i);
      Pw = Pp - K * Pp.row(i);
    }
    for (bool generic : {false, true}) {
      KalmanState<S> s;
      s.x = KfVec<S>(x0.template cast<S>());
      s.P = KfMat<S>(P0.template cast<S>());
      s.initialised = true;
      KfVec<S> z = KfVec<S>(c.z.template cast<S>());
      const std::uint32_t f = generic ? kalman_step_generic(p, s, z, S(dt)) : kalman_step(p, s, z, S(dt));
      EXPECT_EQ(f, c.faults);
      for (int r = 0; r < 2; ++r) {
        EXPECT_NEAR(double(s.x(r)), xw(r), test::tol<S>(1e-12, 1e-5)) << (generic ? "generic" : "fast");
        for (int k = 0; k < 2; ++k)
          EXPECT_NEAR(double(s.P(r, k)), Pw(r, k), test::tol<S>(1e-12, 1e-6)) << (generic ? "generic" : "fast");
      }
    }
  }
}

// The state is bounded to the joint's range: an angle measurement beyond the upper bound gives the
// bound, with kFaultReferenceLimited, and a velocity pointing out of the range is zeroed; the
// velocity magnitude is bounded too.
TYPED_TEST(KalmanTyped, StateIsBoundedToTheJointRange) {
  using S = TypeParam;
  KalmanParams<S> p;
  p.order = 2;
  p.process_noise = S(100.0);
  p.R = KfMat<S>::Identity(2, 2) * S(1e-3);
  p.angle_min = S(-0.1);
  p.angle_max = S(2.0);
  p.velocity_abs_max = S(10);
  ASSERT_TRUE(kalman_configure(p).ok());
  KalmanState<S> s;
  KfVec<S> z(2);
  z << S(1.9), S(1.0);
  EXPECT_EQ(kalman_step(p, s, z, S(0.001)), 0u);
  std::uint32_t f = 0;
  for (int i = 0; i < 500; ++i) {
    z << S(1.9 + 0.001 * (i + 1)), S(1.0);  // moving past the bound at 1 rad/s
    f = kalman_step(p, s, z, S(0.001));
    ASSERT_LE(double(s.x(0)), 2.0);
  }
  EXPECT_TRUE(f & kFaultReferenceLimited);
  EXPECT_EQ(double(s.x(0)), double(S(2.0)));
  EXPECT_EQ(double(s.x(1)), 0.0);
  z << S(-0.5), S(-50);
  KalmanState<S> r;
  f = kalman_step(p, r, z, S(0.001));  // starting beyond both bounds
  EXPECT_EQ(f, std::uint32_t(kFaultReferenceLimited));
  EXPECT_EQ(double(r.x(0)), double(S(-0.1)));
  EXPECT_EQ(double(r.x(1)), 0.0);
  // a velocity measured beyond the bound, inside the angle range: |velocity| is bounded
  p.R = KfMat<S>::Identity(2, 2) * S(10);
  ASSERT_TRUE(kalman_configure(p).ok());
  KalmanState<S> v;
  for (int i = 0; i < 20; ++i) {
    z << S(0.5), S(-12);
    f = kalman_step(p, v, z, S(0.001));
    ASSERT_GE(double(v.x(1)), -10.0);
  }
  EXPECT_TRUE(f & kFaultReferenceLimited);
  EXPECT_EQ(double(v.x(1)), -10.0);
  EXPECT_GT(double(v.x(0)), -0.1);
}

TYPED_TEST(KalmanTyped, CovarianceStaysSymmetricAndPositive) {
  using S = TypeParam;
  for (bool bias : {false, true}) {
    KalmanParams<S> p;
    p.order = 3;
    p.process_noise = S(1000.0);
    p.R = KfMat<S>::Identity(3, 3);
    p.R(0, 0) = S(1e-3);
    p.R(2, 2) = S(100);
    p.velocity_bias = bias;
    p.bias_process_noise = S(0.5);
    p.bias_initial_sd = S(1);
    ASSERT_TRUE(kalman_configure(p).ok());
    KalmanState<S> s;
    KfVec<S> z(3);
    for (int i = 0; i < 5000; ++i) {
      const double t = i * 0.001;
      z << S(std::sin(6 * t)), S(6 * std::cos(6 * t) + 0.5), S(-36 * std::sin(6 * t));
      (void)kalman_step(p, s, z, S(0.001));
      ASSERT_EQ((s.P - s.P.transpose()).cwiseAbs().maxCoeff(), S(0));
    }
    Eigen::SelfAdjointEigenSolver<KfMat<double>> es(s.P.template cast<double>());
    EXPECT_GT(es.eigenvalues().minCoeff(), 0.0);
  }
}

// A (re)start with the velocity prior is the Bayesian posterior of the first measurement: prior
// v ~ N(0, sv^2), b ~ N(0, sd^2), the angle (and acceleration) flat, z = H x + noise(R). The second
// method is the textbook joint update from a prior whose flat entries have variance 1e7 (so the
// two agree to about 1e-7 relative), with a correlated R; with sv = 0 (no prior) the start is x = z,
// b = 0, the covariance of kalman_initial_covariance's prior-free case.
TEST(Kalman, AStartWithAVelocityPriorIsThePosteriorOfTheFirstMeasurement) {
  for (int order : {2, 3}) {
    KalmanParams<double> p;
    p.order = order;
    p.process_noise = 1.0;
    p.velocity_bias = true;
    p.bias_process_noise = 1.0;
    p.bias_initial_sd = 10.0;     // rad/s
    p.velocity_prior_sd = 3.0;    // rad/s
    p.R = KfMat<double>::Identity(order, order);
    p.R(0, 0) = 0.04;
    p.R(1, 1) = 0.5;
    p.R(0, 1) = p.R(1, 0) = 0.08;  // correlation 0.57
    if (order == 3) {
      p.R(2, 2) = 9.0;
      p.R(1, 2) = p.R(2, 1) = -0.6;
    }
    ASSERT_TRUE(kalman_configure(p).ok());
    const double z[3] = {0.3, -7.0, 20.0};
    KalmanState<double> s;
    kalman_reset(p, s, z, order);

    const int n = order + 1, b = order;
    Eigen::MatrixXd P0 = Eigen::MatrixXd::Zero(n, n), H = Eigen::MatrixXd::Zero(order, n);
    for (int i = 0; i < order; ++i) P0(i, i) = 1e7;
    P0(1, 1) = 9.0;
    P0(b, b) = 100.0;
    for (int i = 0; i < order; ++i) H(i, i) = 1;
    H(1, b) = 1;
    const Eigen::MatrixXd R = Eigen::MatrixXd(p.R);
    const Eigen::MatrixXd K = P0 * H.transpose() * (H * P0 * H.transpose() + R).inverse();
    const Eigen::VectorXd x = K * Eigen::Map<const Eigen::VectorXd>(z, order);
    const Eigen::MatrixXd P = (Eigen::MatrixXd::Identity(n, n) - K * H) * P0;
    ASSERT_EQ(s.x.size(), n);
    for (int i = 0; i < n; ++i) {
      EXPECT_NEAR(s.x(i), x(i), 1e-6 * (1 + std::abs(x(i)))) << "order " << order << " x" << i;
      for (int j = 0; j < n; ++j) EXPECT_NEAR(s.P(i, j), P(i, j), 1e-6 * (1 + std::abs(P(i, j)))) << i << "," << j;
    }
    // by hand (order 2): kv = 9 / 109.5, the velocity starts at -7 kv, the offset at -7 * 100 / 109.5
    if (order == 2) {
      EXPECT_NEAR(s.x(1), -7.0 * 9.0 / 109.5, 1e-12);
      EXPECT_NEAR(s.x(2), -7.0 * 100.0 / 109.5, 1e-12);
      EXPECT_NEAR(s.P(1, 1), 9.0 * 100.5 / 109.5, 1e-12);
    }
    // without the prior: x = z, b = 0 and P_vv = R_vv + sd^2
    p.velocity_prior_sd = 0.0;
    kalman_reset(p, s, z, order);
    EXPECT_EQ(s.x(1), -7.0);
    EXPECT_EQ(s.x(b), 0.0);
    EXPECT_DOUBLE_EQ(s.P(1, 1), 0.5 + 100.0);
    EXPECT_DOUBLE_EQ(s.P(1, b), -100.0);
  }
}

TEST(Kalman, ConfigureRejectsBadNoiseOffsetAndBounds) {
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
  p.process_noise = 1.0;
  p.velocity_bias = true;
  p.bias_initial_sd = 1.0;
  EXPECT_STREQ(kalman_configure(p).error, "velocity_bias.process_noise: expected a finite value > 0");
  p.bias_process_noise = 1.0;
  p.bias_initial_sd = -1.0;
  EXPECT_STREQ(kalman_configure(p).error, "velocity_bias.initial_sd: expected a finite value > 0");
  p.bias_initial_sd = 1.0;
  p.velocity_prior_sd = -1.0;
  EXPECT_STREQ(kalman_configure(p).error, "velocity_bias.velocity_prior_sd: expected a finite value >= 0");
  p.velocity_prior_sd = std::numeric_limits<double>::infinity();
  EXPECT_STREQ(kalman_configure(p).error, "velocity_bias.velocity_prior_sd: expected a finite value >= 0");
  p.velocity_prior_sd = 0.0;
  ASSERT_TRUE(kalman_configure(p).ok());
  for (double b : {-0.1, 10.5, std::numeric_limits<double>::quiet_NaN()}) {
    p.start_blend = b;
    EXPECT_STREQ(kalman_configure(p).error, "velocity_bias.start_blend_s: expected a finite value in 0..10 s") << b;
  }
  p.start_blend = 1.0;
  ASSERT_TRUE(kalman_configure(p).ok());
  p.start_blend = 0.0;
  p.angle_min = 1.0;
  p.angle_max = 1.0;
  EXPECT_STREQ(kalman_configure(p).error, "state bounds: expected angle_min < angle_max");
  p.angle_min = 0.0;
  p.velocity_abs_max = std::nan("");
  EXPECT_STREQ(kalman_configure(p).error, "state bounds: expected velocity_abs_max > 0");
}

}  // namespace
}  // namespace tandem
