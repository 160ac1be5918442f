#include "tandem/eval/metrics.hpp"

#include <cmath>

#include "tandem/io/csv_reader.hpp"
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

// per_cycle_tracking and peak_flexion_error find each cycle's samples by bisection; here they are
// compared with the definition computed the plain way (every sample tested against every cycle) on
// the bundled Plug-in-Gait trial repeated 20 times (measured left knee; the right knee as the
// "estimate"), with cycles from its events plus ones that end outside the data, are empty, reversed,
// overlap, fall exactly on sample times or have a NaN bound. Bit for bit: the same samples in the
// same order.
TEST(Metrics, PerCycleMetricsEqualTheScanOfEverySampleOnARealTrial) {
  const io::ColumnMap map = io::load_column_map(test::repo_path("data/btk_plugingait/angles_map.json"));
  const io::Trial one = io::read_csv(test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv"), map);
  const std::vector<io::Event> ev = io::read_events_csv(test::repo_path("data/btk_plugingait/PiG_Motion3_FF_events.csv"));
  const Eigen::Index n = one.time.size();
  const double span = one.time(n - 1) - one.time(0) + 0.01;
  const int tiles = 20;
  Eigen::VectorXd t(n * tiles), est(n * tiles), meas(n * tiles);
  std::vector<GaitEvent> events;
  for (int k = 0; k < tiles; ++k) {
    t.segment(k * n, n) = one.time.array() + k * span;
    est.segment(k * n, n) = one.get(io::Joint::kKnee, io::Side::kRight).values;
    meas.segment(k * n, n) = one.get(io::Joint::kKnee, io::Side::kLeft).values;
    for (const io::Event& e : ev)
      if (e.label == io::kFootStrike && e.side == io::Side::kLeft) events.push_back({e.time + k * span, 'L'});
  }
  std::vector<std::pair<double, double>> cycles = gait_cycles(events, 'L');
  ASSERT_GE(cycles.size(), 40u);
  const double nan = std::nan("");
  cycles.insert(cycles.end(), {{t(0) - 1, t(5)}, {t(t.size() - 3), t(t.size() - 1) + 1}, {t(10), t(10)}, {t(40), t(20)},
                               {t(100) + 1e-4, t(100) + 2e-4}, {t(30), t(90)}, {t(60), t(150)}, {nan, t(50)},
                               {t(t.size() - 50), nan}, {nan, nan}, {t(0) - 2, t(0) - 1}});
  // the definitions, scanning every sample for every cycle
  std::vector<double> rmse, corr, peak, timing;
  for (const auto& [t0, t1] : cycles) {
    Eigen::Index a = -1, b = -1, ie = -1, im = -1;
    for (Eigen::Index i = 0; i < t.size(); ++i) {
      if (t(i) < t0 || t(i) > t1) continue;
      if (a < 0) a = i;
      b = i;
      if (ie < 0 || est(i) > est(ie)) ie = i;
      if (im < 0 || meas(i) > meas(im)) im = i;
    }
    if (ie >= 0) {
      peak.push_back(est(ie) - meas(im));
      timing.push_back(100.0 * (t(ie) - t(im)) / (t1 - t0));
    }
    if (a >= 0 && b - a + 1 >= 2) {
      const TrackingError te = tracking_error(est.segment(a, b - a + 1), meas.segment(a, b - a + 1));
      rmse.push_back(te.rmse);
      corr.push_back(te.correlation);
    }
  }
  const CycleTracking ct = per_cycle_tracking(t, est, meas, cycles);
  const PeakFlexionError pf = peak_flexion_error(t, est, meas, cycles);
  ASSERT_EQ(ct.rmse.size(), rmse.size());
  ASSERT_EQ(pf.peak_error.size(), peak.size());
  EXPECT_GT(rmse.size(), cycles.size() - 11);  // the real cycles all count
  for (std::size_t c = 0; c < rmse.size(); ++c) {
    EXPECT_EQ(ct.rmse[c], rmse[c]) << c;
    EXPECT_EQ(ct.correlation[c], corr[c]) << c;
  }
  for (std::size_t c = 0; c < peak.size(); ++c) {
    EXPECT_EQ(pf.peak_error[c], peak[c]) << c;
    if (std::isnan(timing[c])) EXPECT_TRUE(std::isnan(pf.timing_error[c])) << c;  // a NaN bound
    else EXPECT_EQ(pf.timing_error[c], timing[c]) << c;
  }
}

}  // namespace
}  // namespace tandem::eval
