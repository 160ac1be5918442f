#include "tandem/eval/metrics.hpp"

#include <cmath>

#include "test_util.hpp"

namespace tandem::eval {
namespace {

TEST(Metrics, TrackingErrorOfKnownSignals) {
  Eigen::VectorXd m(4), e(4);
  m << 0, 1, 2, 3;
  e << 1, 2, 3, 4;  // constant offset 1: RMSE 1, correlation 1
  TrackingError r = tracking_error(e, m);
  EXPECT_DOUBLE_EQ(r.rmse, 1.0);
  EXPECT_NEAR(r.correlation, 1.0, 1e-15);
  e << 3, 2, 1, 0;  // reversed: errors 3,1,-1,-3 -> RMSE sqrt(20/4)=sqrt(5); r = -1
  r = tracking_error(e, m);
  EXPECT_DOUBLE_EQ(r.rmse, std::sqrt(5.0));
  EXPECT_NEAR(r.correlation, -1.0, 1e-15);
  EXPECT_DOUBLE_EQ(r.max_abs, 3.0);
  EXPECT_THROW(tracking_error(e.head(3), m), std::invalid_argument);
}

TEST(Metrics, PeakFlexionValueAndTimingError) {
  // Two 1 s cycles at 100 Hz; measured peak at 70 % with 1.0 rad, estimate peak at 75 % with 0.9 rad.
  const int n = 201;
  Eigen::VectorXd t(n), m(n), e(n);
  for (int i = 0; i < n; ++i) {
    t(i) = i * 0.01;
    const double ph = std::fmod(t(i), 1.0);
    m(i) = std::exp(-std::pow((ph - 0.70) / 0.05, 2));
    e(i) = 0.9 * std::exp(-std::pow((ph - 0.75) / 0.05, 2));
  }
  const PeakFlexionError r = peak_flexion_error(t, e, m, {{0.0, 1.0}, {1.0, 2.0}});
  ASSERT_EQ(r.cycles, 2);
  EXPECT_NEAR(r.mean_peak_error, -0.1, 1e-12);
  EXPECT_NEAR(r.mean_timing_error, 5.0, 1e-9);
  EXPECT_NEAR(r.mean_abs_timing_error, 5.0, 1e-9);
}

TEST(Metrics, StanceToSwingRatioAndStancePercentFromEvents) {
  // Right: HS 0.0, TO 0.6, HS 1.0, TO 1.62, HS 2.0 -> ratios 0.6/0.4 = 1.5, 0.62/0.38; stance 60 %, 62 %
  std::vector<GaitEvent> ev = {{0.0, 'R', GaitEvent::kHeelStrike}, {0.6, 'R', GaitEvent::kToeOff},
                               {1.0, 'R', GaitEvent::kHeelStrike}, {1.62, 'R', GaitEvent::kToeOff},
                               {2.0, 'R', GaitEvent::kHeelStrike}, {0.5, 'L', GaitEvent::kHeelStrike},
                               {0.1, 'L', GaitEvent::kToeOff}};
  const StanceSwing r = stance_swing(ev, 'R');
  ASSERT_EQ(r.cycles, 2);
  EXPECT_NEAR(r.stance_to_swing, 0.5 * (1.5 + 0.62 / 0.38), 1e-12);
  EXPECT_NEAR(r.stance_percent, 61.0, 1e-9);
  EXPECT_NEAR(r.stance_percent_sd, std::sqrt(2.0), 1e-9);  // sd of {60, 62}
  EXPECT_EQ(stance_swing(ev, 'L').cycles, 0);  // no complete left cycle
  EXPECT_EQ(gait_cycles(ev, 'R').size(), 2u);
}

TEST(Metrics, StrideLengthFromProgression) {
  // pelvis at 1.2 m/s: a 1.1 s cycle is a 1.32 m stride
  const int n = 400;
  Eigen::VectorXd t(n), x(n);
  for (int i = 0; i < n; ++i) {
    t(i) = i * 0.01;
    x(i) = 1.2 * t(i) + 0.01 * std::sin(12 * t(i));  // small sway: sampled at the events
  }
  const std::vector<double> s = stride_lengths(t, x, {{0.3, 1.4}, {1.4, 2.5}, {3.5, 4.6}});
  ASSERT_EQ(s.size(), 2u);  // the third cycle lies outside the recording
  EXPECT_NEAR(s[0], 1.32 + 0.01 * (std::sin(12 * 1.4) - std::sin(12 * 0.3)), 1e-4);
}

TEST(Metrics, SpeedEstimationErrorAsTableIII) {
  // estimates 1.0, 1.2, 0.8 m/s against 1.0: |e| = 0, 0.2, 0.2 -> mean 0.1333, sd 0.1155
  const SpeedError r = speed_error({1.0, 1.2, 0.8}, 1.0);
  EXPECT_NEAR(r.mean_abs, 0.4 / 3, 1e-12);
  EXPECT_NEAR(r.sd_abs, std::sqrt((2 * std::pow(0.2 - 0.4 / 3, 2) + std::pow(0.4 / 3, 2)) / 2), 1e-12);
  EXPECT_NEAR(r.mean_signed, 0.0, 1e-12);
  EXPECT_THROW(speed_error({std::nan("")}, 1.0), std::invalid_argument);
}

}  // namespace
}  // namespace tandem::eval
