// The MLCM controller as a whole: reference from the lagged hip, reference velocity, lag slewing,
// start/stop, faults on every input, stance/swing gains, allocation.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <vector>

#include "mlcm_test_gait.hpp"
#include "tandem/core/mlcm.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

// Subject 1 of Table II: Kp 4.5 / 1.6 N m/deg, Kd 0.3 / 0.2 N m s/deg (stance / swing), i = 50.
template <typename S>
MlcmParams<S> subject1(S hip_filter_window = S(0.05)) {
  MlcmParams<S> p;
  const S per_deg = S(1) / deg2rad(S(1));
  p.stance.kp = S(4.5) * per_deg;
  p.swing.kp = S(1.6) * per_deg;
  p.stance.kd = S(0.3) * per_deg;
  p.swing.kd = S(0.2) * per_deg;
  p.stance.torque_limit = p.swing.torque_limit = S(110);
  p.stance.transmission_ratio = p.swing.transmission_ratio = S(50);
  p.heel.fz0_mode = Fz0Mode::kFixed;
  p.hip_filter_window = hip_filter_window;
  EXPECT_TRUE(p.configure().ok());
  return p;
}

struct Rec {
  double t, ref, vel, raw, torque, lag, speed, period, speed_used, stance_w;
  std::uint32_t faults;
  bool hs;
};

template <typename S>
using Hook = std::function<void(Sample<S>&, double)>;

// Runs a controller over `g` from t0 for `dur` seconds at `rate` Hz; `hook` may edit each sample.
template <typename S>
std::vector<Rec> run(MlcmController<S>& c, const test::GaitSim& g, double t0, double dur, double rate,
                     std::uint32_t& seq, const Hook<S>& hook = {}) {
  std::vector<Rec> out;
  const int n = static_cast<int>(std::lround(dur * rate));
  for (int i = 0; i < n; ++i, ++seq) {
    const double t = t0 + i / rate;
    Sample<S> in = test::make_sample<S>(t, seq, g.hip_deg(t), g.fz(t, seq));
    if (hook) hook(in, t);
    const Command<S> cmd = c.step(in);
    out.push_back({t, rad2deg(double(cmd.ref_angle)), rad2deg(double(cmd.ref_velocity)), rad2deg(double(cmd.raw_angle)),
                   double(cmd.torque), double(cmd.lag), double(cmd.speed), double(cmd.period),
                   double(c.state().speed), double(c.state().stance_weight), cmd.faults, cmd.heel_strike});
  }
  return out;
}

void expect_bounded(const std::vector<Rec>& r, const char* what) {
  for (const Rec& x : r) {
    ASSERT_TRUE(std::isfinite(x.ref) && std::isfinite(x.vel) && std::isfinite(x.torque)) << what << " t=" << x.t;
    ASSERT_LE(std::abs(x.torque), 110.0 + 1e-3) << what << " t=" << x.t;
    ASSERT_GE(x.ref, -5.0 - 1e-3) << what;
    ASSERT_LE(x.ref, 100.0 + 1e-3) << what;
  }
}

std::uint32_t faults_in(const std::vector<Rec>& r, double from = -1e9, double to = 1e9) {
  std::uint32_t f = 0;
  for (const Rec& x : r)
    if (x.t >= from && x.t <= to) f |= x.faults;
  return f;
}

double range_in(const std::vector<Rec>& r, double from, double to) {
  double lo = 1e9, hi = -1e9;
  for (const Rec& x : r)
    if (x.t >= from && x.t <= to) {
      lo = std::min(lo, x.ref);
      hi = std::max(hi, x.ref);
    }
  return hi - lo;
}

// the paper's mapping in double, degrees in and out
double map_deg(const MlcmMapping<double>& m, double hip_deg, double v) {
  return std::clamp(rad2deg(mlcm_map(m, deg2rad(hip_deg), v)), -5.0, 100.0);
}

template <typename S>
class MlcmControl : public ::testing::Test {};
TYPED_TEST_SUITE(MlcmControl, test::Scalars);

TYPED_TEST(MlcmControl, ReferenceIsTheMappingOfTheLaggedHipAtAnySampleRate) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>(S(0));  // no averaging: the delay line alone
  const MlcmMapping<double> m;
  for (double rate : {100.0, 200.0, 50.0}) {  // the delay line is sized for 100 Hz nominal x 2
    MlcmController<S> c(p);
    ASSERT_TRUE(c.init_status().ok());
    test::GaitSim g;
    g.t0 = 0.3;
    g.hip_amp = 17;  // extremes 22 / -12 deg: v = 3.8 km/h, inside the speed limits
    std::uint32_t seq = 0;
    const std::vector<Rec> r = run<S>(c, g, 0.0, 12.0, rate, seq);
    expect_bounded(r, "walk");
    EXPECT_EQ(faults_in(r, 0.4) & ~std::uint32_t(kFaultTorqueLimited | kFaultPeriodAssumed), 0u)
        << rate << " Hz (after the first lag)";
    // the start values (T = 0.9 s) are in use, and flagged, exactly until the first measured period
    // (1.1 s, heel strikes at 0.3 and 1.4 s)
    for (const Rec& x : r)
      ASSERT_EQ((x.faults & kFaultPeriodAssumed) != 0, x.period == double(S(0.9))) << rate << " Hz, t = " << x.t;
    EXPECT_TRUE(r.front().faults & kFaultPeriodAssumed);
    EXPECT_EQ(faults_in(r, 1.5) & ~std::uint32_t(kFaultTorqueLimited), 0u) << rate << " Hz (after the first period)";
    double worst = 0;
    for (const Rec& x : r) {
      if (x.t < 6.0) continue;  // the rate estimate and the gait estimates have settled
      worst = std::max(worst, std::abs(x.ref - map_deg(m, g.hip_deg(x.t - x.lag), x.speed_used)));
    }
    // linear interpolation of the delay line between samples, and float timestamps
    EXPECT_LT(worst, test::tol<S>(0.05, 0.15) * (rate < 100 ? 4 : 1)) << rate << " Hz";
    // the lag in use is Eq. 9 of the estimates
    const Rec& last = r.back();
    EXPECT_NEAR(last.period, 1.1, 1.5 / rate + 1e-3) << rate;
    EXPECT_NEAR(last.lag, 0.2681 - 0.1116 * last.speed * last.period + 0.1077 * last.period, 2e-3) << rate;
  }
}

TYPED_TEST(MlcmControl, TheFirstLagIsFlaggedNotReadyAndNothingElseIs) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>(S(0));  // no averaging filter: the lag is the delay line's alone
  MlcmController<S> c(p);
  test::GaitSim g;
  g.hip_amp = 17;
  std::uint32_t seq = 0;
  const std::vector<Rec> r = run<S>(c, g, 0.0, 6.0, 100.0, seq);
  // Before the first cycle the lag is Eq. 9 of the start values (T = 0.9 s, v of the limit hip
  // extremes): 0.2681 - 0.1116 v 0.9 + 0.1077 0.9. The delayed hip needs lag / dt + 1 stored samples
  // behind the newest (the previous sample of the velocity difference).
  const GaitEstimate<S> fb = gait_fallback(p.gait);
  const double lag0 = 0.2681 - 0.1116 * double(fb.speed) * 0.9 + 0.1077 * 0.9;
  const int need = static_cast<int>(std::ceil(lag0 * 100.0 + 1.0 - 1e-4));
  int flagged = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    const bool nr = (r[k].faults & kFaultNotReady) != 0;
    flagged += nr;
    EXPECT_EQ(nr, static_cast<int>(k) < need) << "sample " << k << " of a lag of " << lag0 << " s";
  }
  EXPECT_EQ(flagged, need);
  EXPECT_EQ(faults_in(r) & ~std::uint32_t(kFaultNotReady | kFaultTorqueLimited | kFaultPeriodAssumed), 0u);
  // a reset starts over: the first lag is not ready again
  c.reset();
  const std::vector<Rec> again = run<S>(c, g, 6.0, 1.0, 100.0, seq);
  EXPECT_TRUE(again.front().faults & kFaultNotReady);
}

TYPED_TEST(MlcmControl, AThighOutsideTheNormalisationRangeIsNotExtrapolated) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>();
  const MlcmMapping<double> m;  // the paper's Phi, hip range -20..35 deg
  for (double hip : {-33.0, 50.0}) {
    MlcmController<S> c(p);
    test::GaitSim still;
    still.hip_amp = 0;
    still.hip_mean = hip;
    still.stance = 1.0;
    std::uint32_t seq = 0;
    const std::vector<Rec> r = run<S>(c, still, 0.0, 2.0, 100.0, seq);
    const double v = r.back().speed_used;
    // the mapping at the nearest end of the range (h = -1 or +1), not the quadratic's extrapolation
    const double edge = map_deg(m, hip < 0 ? -20.0 : 35.0, v);
    EXPECT_NEAR(r.back().ref, edge, test::tol<S>(1e-6, 1e-3)) << hip;
    EXPECT_GT(std::abs(map_deg(m, hip, v) - edge), 5.0) << "the extrapolation would differ: " << hip;
  }
}

TYPED_TEST(MlcmControl, RateFarAboveTheSizedHeadroomSaturatesTheLagWithAFault) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>();  // sized for 100 Hz x rate_headroom 2
  MlcmController<S> c(p);
  test::GaitSim g;
  g.t0 = 0.3;
  g.hip_amp = 17;
  std::uint32_t seq = 0;
  const std::vector<Rec> r = run<S>(c, g, 0.0, 6.0, 1000.0, seq);  // 1 kHz
  expect_bounded(r, "1 kHz");
  EXPECT_TRUE(faults_in(r, 3.0, 6.0) & kFaultLimitViolation);
}

TYPED_TEST(MlcmControl, AveragingFilterDelayIsTakenOutOfTheLag) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>(S(0.05));  // 5 samples: (5 - 1)/2 = 2 samples of delay
  ASSERT_EQ(p.filter_window, 5);
  const MlcmMapping<double> m;
  MlcmController<S> c(p);
  test::GaitSim g;
  g.t0 = 0.3;
  std::uint32_t seq = 0;
  const std::vector<Rec> r = run<S>(c, g, 0.0, 10.0, 100.0, seq);
  double worst = 0;
  for (const Rec& x : r)
    if (x.t > 6.0) worst = std::max(worst, std::abs(x.ref - map_deg(m, g.hip_deg(x.t - x.lag), x.speed_used)));
  // the 50 ms average of a 1.1 s cycle attenuates by ~0.3 %: < 0.1 deg of hip; no lag error
  EXPECT_LT(worst, 0.3);
}

TYPED_TEST(MlcmControl, ReferenceVelocityIsTheDifferenceOfTheNextAndPreviousSample) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>();
  MlcmController<S> c(p);
  test::GaitSim g;
  g.t0 = 0.3;
  std::uint32_t seq = 0;
  const std::vector<Rec> r = run<S>(c, g, 0.0, 10.0, 100.0, seq);
  int n = 0;
  for (std::size_t k = 1; k + 1 < r.size(); ++k) {
    if (r[k].t < 6.0) continue;
    // only where lag and speed in use are constant across the three samples
    if (r[k - 1].lag != r[k + 1].lag || r[k - 1].speed_used != r[k + 1].speed_used) continue;
    const double diff = (r[k + 1].ref - r[k - 1].ref) / 0.02;
    EXPECT_NEAR(r[k].vel, diff, test::tol<S>(1e-6, 0.5) + 1e-6 * std::abs(diff)) << r[k].t;
    ++n;
  }
  EXPECT_GT(n, 100);
}

TYPED_TEST(MlcmControl, ChangingLagIsRateLimitedAndTheReferenceDoesNotJump) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>();
  MlcmController<S> c(p);
  test::GaitSim g;
  g.t0 = 0.3;
  std::uint32_t seq = 0;
  std::vector<Rec> r = run<S>(c, g, 0.0, 8.0, 100.0, seq);
  // switch to a slow, short-stride gait: T 1.1 -> 1.8 s, tau 0.233 -> 0.318 s (+85 ms)
  test::GaitSim slow = g;
  slow.period = 1.8;
  slow.hip_amp = 12;
  slow.t0 = 8.0;
  const std::vector<Rec> r2 = run<S>(c, slow, 8.0, 12.0, 100.0, seq);
  r.insert(r.end(), r2.begin(), r2.end());
  expect_bounded(r, "speed change");
  const MlcmMapping<double> m;
  double max_lag_step = 0, worst = 0;
  for (std::size_t k = 1; k < r.size(); ++k) {
    max_lag_step = std::max(max_lag_step, std::abs(r[k].lag - r[k - 1].lag));
    // the reference follows the continuously lagged hip through the whole change
    const test::GaitSim& gk = r[k].t - r[k].lag < 8.0 ? g : slow;
    const double tl = r[k].t - r[k].lag;  // (the hip itself steps at 8 s: the average smooths it)
    if (r[k].t > 6.0 && std::abs(tl - 8.0) > 0.06) worst = std::max(worst, std::abs(r[k].ref - map_deg(m, gk.hip_deg(r[k].t - r[k].lag), r[k].speed_used)));
  }
  EXPECT_LE(max_lag_step, 0.1 * 0.01 + 1e-6);  // rate_max 0.1 s/s at 100 Hz: <= 1 ms per sample
  EXPECT_GT(r.back().lag - r[790].lag, 0.06);  // while tau grew by > 60 ms in steps at heel strikes
  EXPECT_NEAR(r.back().lag, 0.2681 - 0.1116 * r.back().speed * r.back().period + 0.1077 * r.back().period, 1e-3);
  EXPECT_LT(worst, test::tol<S>(0.3, 0.4));
}

TYPED_TEST(MlcmControl, StandingStillBeforeTheFirstCycleGivesLimitValuesAndAConstantKnee) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>();
  MlcmController<S> c(p);
  test::GaitSim still;
  still.hip_amp = 0;   // hip constant at 5 deg
  still.stance = 1.0;  // loaded all the time (standing)
  std::uint32_t seq = 0;
  const std::vector<Rec> r = run<S>(c, still, 0.0, 5.0, 100.0, seq);
  expect_bounded(r, "standing");
  const GaitEstimate<S> fb = gait_fallback(p.gait);
  for (const Rec& x : r) {
    EXPECT_EQ(x.period, double(S(0.9)));
    EXPECT_EQ(x.speed, double(fb.speed));
  }
  // Subject 1 (l = 1.0 m): 4.1253 km/h; the knee stays where the mapping puts a 5 deg hip
  EXPECT_NEAR(ms2kmh(r.back().speed), 4.1253, 1e-3);
  EXPECT_LT(range_in(r, 0.0, 5.0), 1e-3);
  EXPECT_NEAR(r.back().ref, map_deg(MlcmMapping<double>{}, 5.0, double(fb.speed)), test::tol<S>(1e-6, 1e-3));
  // after the first lag (not ready before it) the start values stay in use, flagged on every sample
  EXPECT_EQ(faults_in(r, 0.4), std::uint32_t(kFaultPeriodAssumed)) << "after the first lag (not ready before it)";
  for (const Rec& x : r) ASSERT_TRUE(x.faults & kFaultPeriodAssumed) << "t = " << x.t;
}

TYPED_TEST(MlcmControl, AfterWalkingStopsTheEstimatesFallBackAndTheKneeStaysNearlyConstant) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>();
  MlcmController<S> c(p);
  test::GaitSim g;
  g.t0 = 0.3;
  std::uint32_t seq = 0;
  std::vector<Rec> r = run<S>(c, g, 0.0, 10.0, 100.0, seq);
  ASSERT_NEAR(r.back().period, 1.1, 0.011);
  // stop at t = 10 s (in stance, shortly after a heel strike) and stand, hip held where it was
  test::GaitSim stand = g;
  stand.hip_amp = 0;
  stand.hip_mean = g.hip_deg(10.0);
  stand.stance = 1.0;
  stand.t0 = 10.0;
  const std::vector<Rec> r2 = run<S>(c, stand, 10.0, 8.0, 100.0, seq);
  expect_bounded(r2, "stop");
  const GaitEstimate<S> fb = gait_fallback(p.gait);
  EXPECT_EQ(r2.back().period, double(S(0.9)));
  EXPECT_EQ(r2.back().speed, double(fb.speed));
  // walking: the measured period, no status; standing: the start values again, flagged
  EXPECT_EQ(faults_in(r, 2.0) & kFaultPeriodAssumed, 0u);
  EXPECT_TRUE(r2.back().faults & kFaultPeriodAssumed);
  // the knee reference: constant once the lag has passed, apart from C_m(v) following v slowly
  EXPECT_LT(range_in(r2, 10.5, 18.0), 0.5);
  EXPECT_EQ(faults_in(r2) & (kFaultHeelStrikeMissing | kFaultLoadCellStuck), 0u);
  // and it walks off again
  test::GaitSim again = g;
  again.t0 = 18.3;
  const std::vector<Rec> r3 = run<S>(c, again, 18.0, 8.0, 100.0, seq);
  EXPECT_NEAR(r3.back().period, 1.1, 0.011);
  EXPECT_EQ(faults_in(r3) & (kFaultHeelStrikeMissing | kFaultLoadCellStuck), 0u);
  EXPECT_EQ(faults_in(r3, 21.0) & kFaultPeriodAssumed, 0u) << "measured again from the second heel strike";
}

TYPED_TEST(MlcmControl, ControllerPeriodOnRealTreadmillLoadDataMatchesTheCheckedMedian) {
  // The vendored vertical force of belt 1 (data/fukuchi2018, 300 Hz) decimated to 100 Hz as the
  // controller's load cell, with a synthetic thigh angle: the controller's own period estimate.
  using S = TypeParam;
  const char* files[2] = {"T05", "T06"};       // (T07, T08 have strides below the 0.9 s limit)
  const double medians[2] = {1.013, 0.953};
  for (int f = 0; f < 2; ++f) {
    std::ifstream in(test::repo_path(std::string("data/fukuchi2018/WBDS04walk") + files[f] + "_Fy1.txt"));
    std::string line;
    std::getline(in, line);
    std::vector<double> fy;
    double frame = 0, v = 0;
    while (in >> frame >> v) fy.push_back(v);
    ASSERT_EQ(fy.size(), 9000u);
    MlcmController<S> c(subject1<S>());
    std::vector<double> periods;
    std::uint32_t seq = 0;
    for (std::size_t i = 0; i < fy.size(); i += 3, ++seq) {
      const double t = double(i) / 300.0;
      Sample<S> x = test::make_sample<S>(t, seq, 5 + 17 * std::cos(2 * M_PI * t / medians[f]), fy[i]);
      const Command<S> cmd = c.step(x);
      ASSERT_TRUE(std::isfinite(double(cmd.torque)));
      if (cmd.heel_strike && c.state().gait.cycles > 0) periods.push_back(double(cmd.period));
    }
    ASSERT_GE(periods.size(), 25u) << files[f];
    std::sort(periods.begin(), periods.end());
    EXPECT_NEAR(periods[periods.size() / 2], medians[f], 0.01 * medians[f]) << files[f];
  }
}

// ---- bad input -------------------------------------------------------------------------------

template <typename S>
std::vector<Rec> walk_with(const Hook<S>& hook, double dur = 14.0, MlcmParams<S> p = subject1<S>()) {
  MlcmController<S> c(p);
  test::GaitSim g;
  g.t0 = 0.3;
  std::uint32_t seq = 0;
  return run<S>(c, g, 0.0, dur, 100.0, seq, hook);
}

TYPED_TEST(MlcmControl, HipNanShortIsHeldLongGoesToTheSafeReferenceAndBack) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  // 0.15 s bursts (shorter than hold_time): held, then bridged by a straight line in the delay line
  // when the hip returns, so the reference (read a lag later) barely differs from a clean run
  const std::vector<Rec> clean = walk_with<S>({});
  std::vector<Rec> r = walk_with<S>([&](Sample<S>& in, double t) {
    if ((t >= 6.0 && t < 6.15) || (t >= 7.3 && t < 7.45) || (t >= 9.1 && t < 9.25)) in.thigh_angle = nan;
  });
  expect_bounded(r, "nan burst");
  EXPECT_TRUE(faults_in(r, 6.0, 6.1) & kFaultNonFiniteInput);
  EXPECT_EQ(faults_in(r) & kFaultSafeState, 0u);
  // against the mapping of the true lagged hip (the estimates differ a little from the clean run,
  // because the dropouts remove samples from the cycles' extremes)
  test::GaitSim g;
  g.t0 = 0.3;
  const MlcmMapping<double> m;
  double worst = 0, worst_clean = 0;
  for (std::size_t k = 0; k < r.size(); ++k) {
    if (r[k].t < 5.0) continue;
    worst = std::max(worst, std::abs(r[k].ref - map_deg(m, g.hip_deg(r[k].t - r[k].lag), r[k].speed_used)));
    worst_clean = std::max(worst_clean,
                           std::abs(clean[k].ref - map_deg(m, g.hip_deg(clean[k].t - clean[k].lag), clean[k].speed_used)));
  }
  EXPECT_LT(worst_clean, 0.5);
  // A straight line through 0.16 s of this gait errs by at most hip'' h^2 / 8 = 652 deg/s^2 x
  // 0.16^2 / 8 = 2.1 deg of hip, times the mapping's slope (< 4 deg/deg): 8.4 deg of knee.
  // (Holding the last value instead would err by up to 7 deg of hip, i.e. ~28 deg of knee.)
  EXPECT_LT(worst, 8.4);
  // 2 s outage: after hold_time (0.2 s) the reference ramps to the safe angle (0 deg) within
  // safe_tau (0.5 s), then back to the mapping when the hip returns, without a jump
  r = walk_with<S>([&](Sample<S>& in, double t) {
    if (t >= 6.0 && t < 8.0) in.thigh_angle = nan;
  });
  expect_bounded(r, "nan outage");
  EXPECT_TRUE(faults_in(r, 6.3, 7.9) & kFaultSafeState);
  for (const Rec& x : r) {
    if (x.t > 6.8 && x.t < 8.0) {
      EXPECT_NEAR(x.ref, 0.0, 1e-3) << x.t;
    }
  }
  EXPECT_EQ(faults_in(r, 9.0, 14.0) & kFaultSafeState, 0u);
  double max_step = 0;
  for (std::size_t k = 1; k < r.size(); ++k) max_step = std::max(max_step, std::abs(r[k].ref - r[k - 1].ref));
  EXPECT_LT(max_step, 3.0);
}

TYPED_TEST(MlcmControl, HipJumpIsRejectedAndTheReferenceBarelyNotices) {
  using S = TypeParam;
  const std::vector<Rec> clean = walk_with<S>({});
  const std::vector<Rec> r = walk_with<S>([&](Sample<S>& in, double t) {
    if (std::abs(t - 7.0) < 0.005) in.thigh_angle += deg2rad(S(40));  // one glitch sample
    if (std::abs(t - 9.0) < 0.005) in.thigh_angle = deg2rad(S(150));  // out of the plausible range
  });
  expect_bounded(r, "hip jump");
  EXPECT_TRUE(faults_in(r, 6.99, 7.01) & kFaultHipJump);
  EXPECT_TRUE(faults_in(r, 8.99, 9.01) & kFaultInputOutOfRange);
  double worst = 0;
  for (std::size_t k = 0; k < r.size(); ++k) worst = std::max(worst, std::abs(r[k].ref - clean[k].ref));
  EXPECT_LT(worst, 1.0);  // one held sample inside the 5-sample average
}

TYPED_TEST(MlcmControl, LoadCellStuckHighOrLowIsDetectedAndTheEstimatesFallBack) {
  using S = TypeParam;
  for (double level : {700.0, 0.0}) {
    const std::vector<Rec> r = walk_with<S>([&](Sample<S>& in, double t) {
      if (t >= 6.0) in.load_fz = S(level + test::ripple(in.seq));  // noisy but stuck
    });
    expect_bounded(r, "stuck");
    const std::uint32_t f = faults_in(r, 10.0, 14.0);
    EXPECT_TRUE(f & kFaultHeelStrikeMissing) << level;
    EXPECT_TRUE(f & kFaultLoadCellStuck) << level;
    EXPECT_EQ(r.back().period, double(S(0.9))) << level;
    EXPECT_EQ(faults_in(r, 0.0, 5.9) & (kFaultHeelStrikeMissing | kFaultLoadCellStuck), 0u);
    EXPECT_GT(r.back().stance_w, 0.999) << level;  // no usable contact: the stiffer stance gains
  }
  // bit-identical (frozen) reading
  const std::vector<Rec> r = walk_with<S>([&](Sample<S>& in, double t) {
    if (t >= 6.0) in.load_fz = S(512.0);
  });
  expect_bounded(r, "frozen");
  EXPECT_TRUE(faults_in(r, 7.1, 14.0) & kFaultLoadCellStuck);
}

TYPED_TEST(MlcmControl, LoadCellNanAndImpossiblePeriodsAreFaultsWithDefinedEstimates) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  std::vector<Rec> r = walk_with<S>([&](Sample<S>& in, double t) {
    if (t >= 6.0 && t < 6.5) in.load_fz = nan;
  });
  expect_bounded(r, "fz nan");
  EXPECT_TRUE(faults_in(r, 6.0, 6.5) & kFaultNonFiniteInput);
  // contacts every 0.6 s: the period is limited to 0.9 s and flagged
  MlcmController<S> c(subject1<S>());
  test::GaitSim fast;
  fast.period = 0.6;
  fast.t0 = 0.3;
  std::uint32_t seq = 0;
  r = run<S>(c, fast, 0.0, 8.0, 100.0, seq);
  expect_bounded(r, "fast");
  EXPECT_TRUE(faults_in(r) & kFaultPeriodOutOfRange);
  EXPECT_EQ(r.back().period, double(S(0.9)));
  // contacts every 0.3 s (less than min_interval): every other one is rejected as the same step
  test::GaitSim bounce = fast;
  bounce.period = 0.3;
  bounce.stance = 0.5;
  MlcmController<S> c2(subject1<S>());
  seq = 0;
  r = run<S>(c2, bounce, 0.0, 8.0, 100.0, seq);
  expect_bounded(r, "bounce");
  EXPECT_TRUE(faults_in(r) & kFaultPeriodOutOfRange);
  EXPECT_EQ(r.back().period, double(S(0.9)));
}

TYPED_TEST(MlcmControl, BadTimestampsMotorValuesAndEstopNeverGiveAnUnboundedTorque) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  std::vector<Rec> r = walk_with<S>([&](Sample<S>& in, double t) {
    if (std::abs(t - 6.0) < 0.005) in.t = nan;
    if (std::abs(t - 6.5) < 0.005) in.t = S(6.0);        // goes back in time
    if (t >= 7.0 && t < 7.2) in.motor_angle = inf;        // encoder broken
    if (t >= 7.5 && t < 7.6) in.motor_angle = S(50) * deg2rad(S(-90));  // huge error
    if (t >= 8.0 && t < 8.1) in.estop = true;
  });
  expect_bounded(r, "bad channels");
  EXPECT_TRUE(faults_in(r, 5.99, 6.01) & kFaultNonFiniteInput);
  EXPECT_TRUE(faults_in(r, 6.49, 6.51) & kFaultTimeNonMonotonic);
  for (const Rec& x : r) {
    if (x.t >= 7.0 && x.t < 7.19) {
      EXPECT_EQ(x.torque, 0.0);
    }
    if (x.t >= 8.0 && x.t < 8.09) {
      EXPECT_EQ(x.torque, 0.0);
    }
    if (x.t >= 7.5 && x.t < 7.59) {
      EXPECT_NEAR(std::abs(x.torque), 110.0, 1e-3);
    }
  }
  EXPECT_TRUE(faults_in(r, 7.5, 7.6) & kFaultTorqueLimited);
  EXPECT_TRUE(faults_in(r, 8.0, 8.1) & kFaultEstop);
  // a gap in the stream
  r = walk_with<S>([&](Sample<S>& in, double t) {
    if (t > 6.0) in.t += S(0.3);
  });
  expect_bounded(r, "gap");
  EXPECT_TRUE(faults_in(r, 6.0, 6.02) & kFaultStaleInput);
}

TYPED_TEST(MlcmControl, StanceAndSwingGainsFollowTheLoadCellInEquationThirteen) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>();
  MlcmController<S> c(p);
  test::GaitSim g;
  g.t0 = 0.3;
  std::uint32_t seq = 0;
  int stance_checked = 0, swing_checked = 0;
  for (int i = 0; i < 1000; ++i, ++seq) {
    const double t = i * 0.01;
    const double knee_deg = 12.0;  // encoder: motor at 50 x 12 deg, at rest
    Sample<S> in = test::make_sample<S>(t, seq, g.hip_deg(t), g.fz(t, seq), knee_deg);
    const Command<S> cmd = c.step(in);
    if (t < 3.0 || (cmd.faults & kFaultTorqueLimited)) continue;
    const double ph = g.phase(t);
    const double err = rad2deg(double(cmd.ref_angle)) - knee_deg, derr = rad2deg(double(cmd.ref_velocity));
    if (ph > 0.2 && ph < 0.55) {  // loaded for > gain_blend_time
      EXPECT_NEAR(double(cmd.torque), 4.5 * err + 0.3 * derr, test::tol<S>(1e-6, 2e-3)) << t;
      ++stance_checked;
    } else if (ph > 0.7 && ph < 0.95) {
      EXPECT_NEAR(double(cmd.torque), 1.6 * err + 0.2 * derr, test::tol<S>(1e-6, 2e-3)) << t;
      ++swing_checked;
    }
  }
  EXPECT_GT(stance_checked, 50);
  EXPECT_GT(swing_checked, 50);
}

TYPED_TEST(MlcmControl, StepDoesNotAllocateAndResetIsDeterministic) {
  using S = TypeParam;
  const MlcmParams<S> p = subject1<S>();
  MlcmController<S> ctl(p);
  Controller<S>& c = ctl;  // through the common interface
  EXPECT_STREQ(c.name(), "mlcm");
  test::GaitSim g;
  g.t0 = 0.3;
  std::vector<double> first, second;
  for (int pass = 0; pass < 2; ++pass) {
    c.reset();
    std::vector<double>& out = pass == 0 ? first : second;
    out.reserve(3000);
    test::AllocationCounter guard;
    for (std::uint32_t k = 0; k < 3000; ++k) {
      const double t = k * 0.01;
      Sample<S> in = test::make_sample<S>(t, k, g.hip_deg(t), g.fz(t, k));
      if (k % 500 == 7) in.thigh_angle = std::numeric_limits<S>::quiet_NaN();
      if (k % 700 == 3) in.load_fz = std::numeric_limits<S>::infinity();
      const Command<S> cmd = c.step(in);
      out.push_back(double(cmd.torque));
    }
    EXPECT_EQ(guard.count(), 0u);
  }
  EXPECT_EQ(first, second);
  EXPECT_GT(c.counters().steps, 0u);
}

TYPED_TEST(MlcmControl, ConfigureRejectsImpossibleParametersWithTheFieldName) {
  using S = TypeParam;
  MlcmParams<S> p = subject1<S>();
  p.lag.a0 = S(-1);  // Eq. 9 negative over the whole range
  Status st = p.configure();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(std::string(st.error).find("lag"), std::string::npos);
  p = subject1<S>();
  p.mapping.hip_min = p.mapping.hip_max;
  st = p.configure();
  ASSERT_FALSE(st.ok());
  EXPECT_NE(std::string(st.error).find("mapping.hip_range"), std::string::npos);
  p = subject1<S>();
  p.swing.transmission_ratio = S(91);
  EXPECT_FALSE(p.configure().ok());
  p = subject1<S>();
  p.hip_filter_window = S(1.0);  // 100 samples
  EXPECT_FALSE(p.configure().ok());
  // an unconfigured controller commands nothing
  MlcmParams<S> raw;
  MlcmController<S> c(raw);
  EXPECT_FALSE(c.init_status().ok());
  const Command<S> cmd = c.step(test::make_sample<S>(0.0, 0, 10.0, 0.0));
  EXPECT_EQ(cmd.torque, S(0));
  EXPECT_TRUE(cmd.faults & kFaultSafeState);
}

}  // namespace
}  // namespace tandem
