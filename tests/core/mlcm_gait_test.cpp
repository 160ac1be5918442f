// MLCM gait estimators: heel strikes from the load cell (on real treadmill GRF data), the gait
// period, the walking speed, and their start/stop behaviour (paper 2, Sec. III-A.2, A.3, IV-B.3).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "mlcm_test_gait.hpp"
#include "tandem/core/gait_estimators.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

// data/fukuchi2018/WBDS04walkT0x_Fy1.txt: frame index (300 Hz) and the vertical force of belt 1.
std::vector<double> read_fy1(const std::string& path) {
  std::ifstream f(path);
  EXPECT_TRUE(f.good()) << path;
  std::string line;
  std::getline(f, line);  // header
  std::vector<double> fy;
  while (std::getline(f, line)) {
    std::istringstream ss(line);
    double frame = 0, v = 0;
    ss >> frame >> v;
    fy.push_back(v);
  }
  return fy;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

template <typename S>
HeelStrikeParams<S> treadmill_params() {
  HeelStrikeParams<S> p;          // the paper's Fz0 + 50 N with the defaults of the presets
  p.fz0_mode = Fz0Mode::kFixed;   // the treadmill plates are zeroed: Fz0 = 0 N
  p.fz0 = S(0);
  EXPECT_TRUE(p.validate().ok());
  return p;
}

template <typename S>
class MlcmGait : public ::testing::Test {};
TYPED_TEST_SUITE(MlcmGait, test::Scalars);

TYPED_TEST(MlcmGait, HeelStrikesOnRealTreadmillDataMatchTheCheckedStrideTimes) {
  using S = TypeParam;
  const char* files[4] = {"T05", "T06", "T07", "T08"};
  const double medians[4] = {1.013, 0.953, 0.908, 0.883};  // shared data README, checked independently
  // Golden heel-strike counts of this detector (change indication). 30 s / median stride allows
  // 29.6, 31.5, 33.0, 34.0 strides; each file starts in mid-stance of belt 1, and that first,
  // already loaded contact is (rightly) not a heel strike.
  const std::size_t counts[4] = {29, 31, 33, 34};
  for (int decimation : {1, 3}) {  // 300 Hz as recorded, and 100 Hz (the paper's control rate)
    for (int k = 0; k < 4; ++k) {
      const std::vector<double> fy =
          read_fy1(test::repo_path(std::string("data/fukuchi2018/WBDS04walk") + files[k] + "_Fy1.txt"));
      ASSERT_EQ(fy.size(), 9000u);
      HeelStrikeDetector<S> det(treadmill_params<S>());  // heel_strike_step(), as in mlcm_step()
      std::vector<double> hs;
      int faults = 0;
      for (std::size_t i = 0; i < fy.size(); i += static_cast<std::size_t>(decimation)) {
        const double t = double(i) / 300.0;
        const HeelStrikeOutput o = det.step(S(t), S(fy[i]));
        if (o.heel_strike) hs.push_back(t);
        if (o.faults) ++faults;
      }
      std::vector<double> periods;
      for (std::size_t i = 1; i < hs.size(); ++i) periods.push_back(hs[i] - hs[i - 1]);
      const std::string what = std::string(files[k]) + " at " + std::to_string(300 / decimation) + " Hz";
      EXPECT_EQ(faults, 0) << what;
      EXPECT_EQ(hs.size(), counts[k]) << what;
      EXPECT_GT(hs.front(), 0.0) << what;
      EXPECT_NEAR(median(periods), medians[k], 0.01 * medians[k]) << what;
      // never one contact counted twice: every period is a whole stride
      EXPECT_GT(*std::min_element(periods.begin(), periods.end()), 0.8) << what;
      EXPECT_LT(*std::max_element(periods.begin(), periods.end()), 1.1) << what;
    }
  }
}

TYPED_TEST(MlcmGait, BareThresholdWouldDoubleCountTheRealData) {
  // The check above is not trivially passed: without the release debounce the dropouts at contact
  // onset and toe-off of the real data give extra "heel strikes".
  using S = TypeParam;
  const std::vector<double> fy = read_fy1(test::repo_path("data/fukuchi2018/WBDS04walkT05_Fy1.txt"));
  HeelStrikeParams<S> p = treadmill_params<S>();
  p.release_time = S(0);
  p.min_interval = S(1e-3);
  HeelStrikeState<S> s;
  int n = 0;
  for (std::size_t i = 0; i < fy.size(); ++i) n += heel_strike_step(p, s, S(double(i) / 300.0), S(fy[i])).heel_strike;
  EXPECT_GT(n, 35);
}

TYPED_TEST(MlcmGait, StartupCalibrationSetsFz0AndThresholdIsFz0Plus50N) {
  using S = TypeParam;
  HeelStrikeParams<S> p;  // kStartup, 1 s
  HeelStrikeState<S> s;
  const double off = 37.0;  // unloaded reading of an un-zeroed cell
  std::uint32_t k = 0;
  for (; k <= 100; ++k) {
    const HeelStrikeOutput o = heel_strike_step(p, s, S(k * 0.01), S(off + test::ripple(k)));
    EXPECT_FALSE(o.heel_strike);
    EXPECT_EQ(o.faults, 0u);
  }
  ASSERT_TRUE(s.calibrated);
  EXPECT_FALSE(s.calibration_failed);
  EXPECT_NEAR(double(s.fz0), off, 0.3);
  // 80 N above zero is only 43 N above Fz0: no contact; 90 N is 53 N above: contact
  EXPECT_FALSE(heel_strike_step(p, s, S(k * 0.01), S(80)).heel_strike);
  ++k;
  EXPECT_TRUE(heel_strike_step(p, s, S(k * 0.01), S(90)).heel_strike);
}

TYPED_TEST(MlcmGait, CalibrationWithTheFootLoadedFallsBackToTheConfiguredFz0) {
  using S = TypeParam;
  HeelStrikeParams<S> p;
  p.fz0 = S(5);
  HeelStrikeState<S> s;
  std::uint32_t faults = 0;
  for (std::uint32_t k = 0; k <= 100; ++k)
    faults |= heel_strike_step(p, s, S(k * 0.01), S(k < 50 ? 0.0 : 600.0)).faults;  // stepped on
  EXPECT_TRUE(s.calibration_failed);
  EXPECT_EQ(s.fz0, S(5));
  EXPECT_TRUE(faults & kFaultInputOutOfRange);
}

TYPED_TEST(MlcmGait, ALoadedSampleEndsTheCalibrationAtOnceAndItsHeelStrikeCounts) {
  using S = TypeParam;
  HeelStrikeParams<S> p;  // kStartup, 1 s window, spread limit 40 N, Fz0 fallback 0 N
  HeelStrikeState<S> s;
  // a short recording that starts in swing: 0.3 s unloaded, then the heel strike at 0.3 s
  int strikes = 0;
  std::uint32_t k = 0;
  for (; k < 30; ++k) strikes += heel_strike_step(p, s, S(k * 0.01), S(2.0 + test::ripple(k))).heel_strike;
  EXPECT_EQ(strikes, 0);
  EXPECT_FALSE(s.calibrated) << "0.3 s of a 1 s window: still calibrating";
  const HeelStrikeOutput o = heel_strike_step(p, s, S(0.30), S(300));
  // 298 N of spread cannot be a foot held off the ground: the window ends here, Fz0 = the configured
  // 0 N, and 300 N > 0 + 50 N after an unloaded phase is the heel strike of this very sample
  EXPECT_TRUE(s.calibrated);
  EXPECT_TRUE(s.calibration_failed);
  EXPECT_EQ(s.fz0, S(0));
  EXPECT_TRUE(o.heel_strike);
  EXPECT_TRUE(o.faults & kFaultInputOutOfRange) << "the failed calibration is reported";
  // a recording that starts in stance: the first contact seen is no heel strike (no swing before
  // it), the one after the swing is
  HeelStrikeState<S> st;
  strikes = 0;
  double t = 0;
  for (int i = 0; i < 40; ++i, t += 0.01) strikes += heel_strike_step(p, st, S(t), S(600.0 + i)).heel_strike;
  EXPECT_FALSE(st.calibrated) << "a steady load has a small spread: the window goes on";
  for (int i = 0; i < 40; ++i, t += 0.01) strikes += heel_strike_step(p, st, S(t), S(1.0 + 0.1 * i)).heel_strike;
  EXPECT_TRUE(st.calibration_failed);
  EXPECT_EQ(strikes, 0);
  const HeelStrikeOutput o2 = heel_strike_step(p, st, S(t), S(500));
  EXPECT_TRUE(o2.heel_strike);
}

TYPED_TEST(MlcmGait, HysteresisAndMinimumIntervalCountABouncingContactOnce) {
  using S = TypeParam;
  HeelStrikeParams<S> p;
  p.fz0_mode = Fz0Mode::kFixed;
  HeelStrikeState<S> s;
  // swing, then a contact that bounces: 60, 10, 60, 10 N (10 ms each), then stance
  const double fz[] = {0, 0, 0, 0, 60, 10, 60, 10, 10, 60, 400, 600, 600, 30, 45, 600, 600};
  int n = 0;
  std::uint32_t faults = 0;
  for (std::uint32_t k = 0; k < sizeof fz / sizeof fz[0]; ++k) {
    const HeelStrikeOutput o = heel_strike_step(p, s, S(k * 0.01), S(fz[k] + 0.01 * k));
    n += o.heel_strike;
    faults |= o.faults;
  }
  EXPECT_EQ(n, 1);
  EXPECT_EQ(faults, 0u);
  // a full release (> release_time) and a new contact only 0.3 s after the heel strike: same step,
  // rejected with a fault (an impossible gait period)
  double t = 0.2;
  for (int k = 0; k < 5; ++k, t += 0.01) (void)heel_strike_step(p, s, S(t), S(1.0 + k * 0.1));
  EXPECT_FALSE(s.contact);
  const HeelStrikeOutput o = heel_strike_step(p, s, S(0.34), S(500));
  EXPECT_FALSE(o.heel_strike);
  EXPECT_TRUE(o.faults & kFaultPeriodOutOfRange);
}

TYPED_TEST(MlcmGait, FirstContactWithoutASwingBeforeIsNoHeelStrike) {
  using S = TypeParam;
  HeelStrikeParams<S> p;
  p.fz0_mode = Fz0Mode::kFixed;
  HeelStrikeState<S> s;
  // starts standing (loaded): the first sample above the threshold is not a heel strike
  for (std::uint32_t k = 0; k < 50; ++k)
    EXPECT_FALSE(heel_strike_step(p, s, S(k * 0.01), S(700 + test::ripple(k))).heel_strike);
  EXPECT_TRUE(s.contact);
}

TYPED_TEST(MlcmGait, LoadCellNanOutOfRangeAndFrozenAreFaultsAndNeverHeelStrikes) {
  using S = TypeParam;
  HeelStrikeParams<S> p;
  p.fz0_mode = Fz0Mode::kFixed;
  HeelStrikeState<S> s;
  for (std::uint32_t k = 0; k < 10; ++k) (void)heel_strike_step(p, s, S(k * 0.01), S(test::ripple(k)));
  HeelStrikeOutput o = heel_strike_step(p, s, S(0.10), std::numeric_limits<S>::quiet_NaN());
  EXPECT_TRUE(o.faults & kFaultNonFiniteInput);
  EXPECT_FALSE(o.heel_strike || o.valid);
  o = heel_strike_step(p, s, S(0.11), S(1e6));
  EXPECT_TRUE(o.faults & kFaultInputOutOfRange);
  EXPECT_FALSE(o.heel_strike || o.valid);
  // bit-identical for longer than stuck_time (1 s): frozen
  std::uint32_t f = 0;
  for (std::uint32_t k = 0; k <= 120; ++k) f |= heel_strike_step(p, s, S(0.12 + k * 0.01), S(3.25)).faults;
  EXPECT_TRUE(f & kFaultLoadCellStuck);
}

// ---- period and speed -------------------------------------------------------------------------

template <typename S>
struct Driver {
  GaitEstimatorParams<S> p;
  GaitEstimatorState<S> s;
  std::uint32_t faults = 0;
  Driver() { gait_estimator_reset(p, s); }
  // run from t0 to t1 at 100 Hz with the synthetic gait; heel strikes at phase 0
  void walk(const test::GaitSim& g, double t0, double t1, bool strikes = true) {
    for (double t = t0; t < t1 - 1e-9; t += 0.01) {
      const double ph = g.phase(t), ph_prev = g.phase(t - 0.01);
      const bool hs = strikes && t >= g.t0 && ph < ph_prev;
      faults |= gait_estimator_step(p, s, S(t), deg2rad(S(g.hip_deg(t))), true, hs).faults;
    }
  }
  void stand(double t0, double t1, double hip_deg = 2) {
    for (double t = t0; t < t1 - 1e-9; t += 0.01)
      faults |= gait_estimator_step(p, s, S(t), deg2rad(S(hip_deg)), true, false).faults;
  }
};

TYPED_TEST(MlcmGait, PeriodAndSpeedFromSteadyWalkingByHand) {
  using S = TypeParam;
  Driver<S> d;
  test::GaitSim g;  // T = 1.1 s, hip 25 / -15 deg
  g.t0 = 0.505;
  d.walk(g, 0.0, 6.0);
  ASSERT_TRUE(d.s.est.walking);
  EXPECT_NEAR(double(d.s.est.period), 1.1, 0.011);  // sampled at 100 Hz
  EXPECT_NEAR(double(rad2deg(d.s.est.hip_max)), 25.0, 0.05);
  EXPECT_NEAR(double(rad2deg(d.s.est.hip_min)), -15.0, 0.05);
  // x = 1.3628746 m (l = 1 m), v = x / T = 1.2390 m/s
  EXPECT_NEAR(double(d.s.est.stride), 1.3628746, 2e-3);
  EXPECT_NEAR(double(d.s.est.speed), double(d.s.est.stride / d.s.est.period), 1e-5);
  EXPECT_NEAR(double(ms2kmh(d.s.est.speed)), 4.4603, 0.06);
  EXPECT_EQ(d.faults, 0u);
}

TYPED_TEST(MlcmGait, ExtremesPeriodAndSpeedAreLimitedToThePapersRanges) {
  using S = TypeParam;
  {  // hip 40 / -30 deg: limited to 35 / -25; T = 1.6 s
    Driver<S> d;
    test::GaitSim g;
    g.period = 1.6;
    g.hip_amp = 35;
    g.t0 = 0.3;
    d.walk(g, 0.0, 6.0);
    EXPECT_NEAR(double(rad2deg(d.s.est.hip_max)), 35.0, 1e-4);
    EXPECT_NEAR(double(rad2deg(d.s.est.hip_min)), -25.0, 1e-4);
    EXPECT_NEAR(double(d.s.est.period), 1.6, 0.011);
  }
  {  // a 0.8 s cycle: the period is limited to 0.9 s (fault), and the speed to 4.5 km/h
    Driver<S> d;
    test::GaitSim g;
    g.period = 0.8;
    g.t0 = 0.3;
    d.walk(g, 0.0, 5.0);
    EXPECT_NEAR(double(d.s.est.period), 0.9, 1e-6);
    EXPECT_TRUE(d.faults & kFaultPeriodOutOfRange);
    EXPECT_TRUE(d.faults & kFaultSpeedLimited);
    EXPECT_NEAR(double(ms2kmh(d.s.est.speed)), 4.5, 1e-4);
  }
  {  // tiny hip motion at a slow cycle: speed limited to 1.5 km/h
    Driver<S> d;
    d.p.leg_length = S(0.3);
    test::GaitSim g;
    g.period = 1.9;
    g.t0 = 0.3;
    d.walk(g, 0.0, 8.0);
    EXPECT_NEAR(double(ms2kmh(d.s.est.speed)), 1.5, 1e-4);
    EXPECT_TRUE(d.faults & kFaultSpeedLimited);
  }
}

TYPED_TEST(MlcmGait, BeforeTheFirstCycleAndAfterStoppingTheEstimatesAreThePapersLimitValues) {
  using S = TypeParam;
  Driver<S> d;
  const GaitEstimate<S> fb = gait_fallback(d.p);
  d.stand(0.0, 3.0);
  EXPECT_FALSE(d.s.est.walking);
  EXPECT_EQ(d.s.est.period, S(0.9));
  EXPECT_EQ(d.s.est.speed, fb.speed);
  test::GaitSim g;
  g.t0 = 3.2;
  d.walk(g, 3.0, 4.25);  // the first heel strike at 3.2 s: still no cycle
  EXPECT_FALSE(d.s.est.walking);
  EXPECT_EQ(d.s.est.period, S(0.9));
  d.walk(g, 4.25, 10.0);
  EXPECT_TRUE(d.s.est.walking);
  EXPECT_NEAR(double(d.s.est.period), 1.1, 0.011);
  // stop: no heel strike for more than 2 s -> back to the limit values, no fault (hip still)
  const double t_last_hs = double(d.s.t_last_hs);
  d.stand(10.0, t_last_hs + 2.0 - 0.005);
  EXPECT_TRUE(d.s.est.walking);
  d.stand(t_last_hs + 2.0 - 0.005, 14.0);
  EXPECT_FALSE(d.s.est.walking);
  EXPECT_EQ(d.s.est.period, S(0.9));
  EXPECT_EQ(d.s.est.speed, fb.speed);
  EXPECT_EQ(d.s.est.hip_max, d.p.hip_max_lo);
  EXPECT_EQ(d.s.est.hip_min, d.p.hip_min_hi);
  EXPECT_EQ(d.faults & kFaultHeelStrikeMissing, 0u);
  // the first heel strike after the stop closes no cycle (period > 2 s): still the limit values
  d.walk(g, 14.0, 14.0 + 1.1 * 0.9);
  EXPECT_FALSE(d.s.est.walking);
}

TYPED_TEST(MlcmGait, HipSwingingWithoutHeelStrikesIsAMissingHeelStrikeFault) {
  using S = TypeParam;
  Driver<S> d;
  test::GaitSim g;
  g.t0 = 0.3;
  d.walk(g, 0.0, 5.0);
  ASSERT_TRUE(d.s.est.walking);
  d.faults = 0;
  d.walk(g, 5.0, 10.0, /*strikes=*/false);  // load cell lost while walking on
  EXPECT_TRUE(d.faults & kFaultHeelStrikeMissing);
  EXPECT_FALSE(d.s.est.walking);  // the estimates fall back to the limit values
  EXPECT_EQ(d.s.est.period, S(0.9));
  // standing still afterwards: the fault clears after one window
  d.stand(10.0, 13.0);
  d.faults = 0;
  d.stand(13.0, 15.0);
  EXPECT_EQ(d.faults & kFaultHeelStrikeMissing, 0u);
}

TYPED_TEST(MlcmGait, InvalidHipSamplesAreLeftOutOfTheExtremes) {
  using S = TypeParam;
  Driver<S> d;
  test::GaitSim g;
  g.t0 = 0.3;
  for (double t = 0.0; t < 6.0; t += 0.01) {
    const bool hs = t >= g.t0 && g.phase(t) < g.phase(t - 0.01);
    const bool bad = std::fmod(t, 0.37) < 0.011;  // a spike now and then, flagged invalid
    const S hip = bad ? deg2rad(S(80)) : deg2rad(S(g.hip_deg(t)));
    (void)gait_estimator_step(d.p, d.s, S(t), hip, !bad, hs);
  }
  EXPECT_LT(double(rad2deg(d.s.est.hip_max)), 25.01);
}

TYPED_TEST(MlcmGait, ParametersAreValidated) {
  using S = TypeParam;
  GaitEstimatorParams<S> g;
  EXPECT_TRUE(g.validate().ok());
  g.period_fallback = S(2.5);
  EXPECT_FALSE(g.validate().ok());
  g = GaitEstimatorParams<S>{};
  g.leg_length = S(-1);
  EXPECT_FALSE(g.validate().ok());
  HeelStrikeParams<S> h;
  EXPECT_TRUE(h.validate().ok());
  h.off_delta = S(60);  // above on_delta: no hysteresis
  EXPECT_FALSE(h.validate().ok());
}

}  // namespace
}  // namespace tandem
