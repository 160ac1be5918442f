#include "tandem/core/fsm.hpp"

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <vector>

#include "tandem/core/controller.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

// Samples at 128 Hz: dt = 1/128 s is exact in float and double, so both scalars see the same times
// and the minimum-time comparisons (default 0.05 s: first satisfied after 7 samples, 0.0546875 s)
// fall on the same samples.
constexpr double kDt = 1.0 / 128.0;
constexpr double kRatio = 50.0;      // paper 2's harmonic drive, the default transmission
constexpr double kOffset = 20.0;     // Fz0 used by the tests: raw load = relative load + 20 N

double d2r(double deg) { return deg * 3.14159265358979323846 / 180.0; }

// Default parameters (docs/fsm.md) with a non-zero off-ground offset.
template <typename S>
FsmParams<S> default_params() {
  FsmParams<S> p;
  p.load_offset = S(kOffset);
  EXPECT_TRUE(p.configure().ok());
  return p;
}

// One sample: relative load (N), knee angle (deg) and knee velocity (rad/s), joint side; the sample
// carries the motor side (times the transmission ratio).
template <typename S>
Sample<S> make_sample(int i, double load_rel, double knee_deg, double knee_vel) {
  Sample<S> in;
  in.t = S(i * kDt);
  in.seq = static_cast<std::uint32_t>(i);
  in.load_fz = S(load_rel + kOffset);
  in.motor_angle = S(d2r(knee_deg) * kRatio);
  in.motor_velocity = S(knee_vel * kRatio);
  return in;
}

// The scripted gait cycle (131 samples). Load ramps respect the default rate limit (at most 175 N
// per sample = 22400 N/s) and no constant stretch lasts the 0.5 s stuck time.
struct Script {
  double load, deg, vel;
};
Script script_at(int i) {
  double load = 0;
  if (i < 10) load = 0;                                     // off the ground
  else if (i < 14) load = 175.0 * (i - 9);                  // heel strike: 175, 350, 525, 700
  else if (i < 60) load = 700;                              // stance
  else if (i < 65) load = 700 - 140.0 * (i - 59);           // unloading: 560, 420, 280, 140, 0
  else if (i < 110) load = 0;                               // swing
  else if (i < 114) load = 175.0 * (i - 109);               // heel strike again
  else load = 700;
  double deg = 5, vel = 0;
  if (i < 10) { deg = 5; vel = 0; }
  else if (i < 30) { deg = 10; vel = 0.5; }                 // stance flexion
  else if (i < 60) { deg = 8; vel = -0.2; }                 // stance extension
  else if (i < 75) { deg = 40; vel = 4.0; }                 // swing flexion, fast
  else if (i < 85) { deg = 55; vel = 4.0; }                 // above 50 deg but still faster than 3 rad/s
  else if (i < 95) { deg = 58; vel = 2.5; }                 // slowing down
  else if (i < 105) { deg = 40; vel = -4.0; }               // swing extension
  else if (i < 110) { deg = 20; vel = -2.0; }               // below 30 deg
  else { deg = 5; vel = 0; }                                // stance
  return {load, deg, vel};
}
constexpr int kScriptLength = 131;

template <typename S>
std::vector<Command<S>> run_script(const FsmParams<S>& p, FsmState<S>& s) {
  std::vector<Command<S>> out;
  out.reserve(kScriptLength);
  for (int i = 0; i < kScriptLength; ++i) {
    const Script x = script_at(i);
    out.push_back(fsm_step(p, s, make_sample<S>(i, x.load, x.deg, x.vel)));
  }
  return out;
}

template <typename S>
class FsmTyped : public ::testing::Test {};
TYPED_TEST_SUITE(FsmTyped, test::Scalars);

TYPED_TEST(FsmTyped, ScriptedGaitGivesTheDocumentedPhaseSequenceAndTimes) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  std::vector<Command<S>> c;
  std::vector<double> entry_time;  // phase_start after each step
  for (int i = 0; i < kScriptLength; ++i) {
    const Script x = script_at(i);
    c.push_back(fsm_step(p, s, make_sample<S>(i, x.load, x.deg, x.vel)));
    entry_time.push_back(double(s.phase_start));
  }
  // Expected from the rules in fsm.hpp / docs/fsm.md, by hand:
  //  i=30  ES->LS: load 700 >= 183.9 and velocity -0.2 <= 0 for the first time (velocity +0.5 before),
  //                30 samples in ES >= 0.05 s
  //  i=64  LS->SF: load 0 <= 110.4 (140 N at i=63 is above)
  //  i=85  SF->SE: 58 deg >= 50 and 2.5 <= 3 rad/s (at i=75..84 the velocity 4 rad/s is too fast)
  //  i=105 SE->ES: 20 deg <= 30 (no contact: load 0)
  //  i=112 ES->LS: load >= 183.9 from i=111 (350 N) and velocity 0 <= 0 (inclusive), but the minimum
  //                time is first met at i=112: 7 samples = 0.0546875 s >= 0.05 s (i=111: 0.046875 s)
  struct Transition {
    int sample;
    int phase;
  };
  const Transition expected[] = {{30, kFsmLateStance},
                                 {64, kFsmSwingFlexion},
                                 {85, kFsmSwingExtension},
                                 {105, kFsmEarlyStance},
                                 {112, kFsmLateStance}};
  std::vector<Transition> got;
  int prev = kFsmEarlyStance;
  EXPECT_EQ(c[0].phase, kFsmEarlyStance);
  for (int i = 0; i < kScriptLength; ++i) {
    if (c[i].phase != prev) got.push_back({i, c[i].phase});
    prev = c[i].phase;
    EXPECT_EQ(c[i].faults, 0u) << "sample " << i;
  }
  ASSERT_EQ(got.size(), std::size(expected));
  for (std::size_t k = 0; k < got.size(); ++k) {
    EXPECT_EQ(got[k].sample, expected[k].sample) << "transition " << k;
    EXPECT_EQ(got[k].phase, expected[k].phase) << "transition " << k;
    // The phase entry time is the timestamp of the sample that caused the transition (exact:
    // dyadic times, and the script's first sample is at t = 0).
    EXPECT_EQ(entry_time[static_cast<std::size_t>(got[k].sample)], expected[k].sample * kDt) << "transition " << k;
  }
  EXPECT_EQ(s.transitions, 5u);
  // Heel strikes (diagnostic edge): load rising through 50 N after being below it.
  for (int i = 0; i < kScriptLength; ++i) EXPECT_EQ(c[i].heel_strike, i == 10 || i == 110) << "sample " << i;
  // The reference is the current phase's equilibrium, with zero reference velocity.
  EXPECT_NEAR(double(c[70].ref_angle), d2r(60), 1e-6);
  EXPECT_EQ(double(c[70].ref_velocity), 0.0);
}

TYPED_TEST(FsmTyped, ReplayIsBitExact) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s1, s2;
  const std::vector<Command<S>> a = run_script(p, s1);
  const std::vector<Command<S>> b = run_script(p, s2);
  // The same through the common interface after running once and resetting.
  FsmController<S> ctl(p);
  Controller<S>& base = ctl;
  for (int i = 0; i < kScriptLength; ++i) {
    const Script x = script_at(i);
    (void)base.step(make_sample<S>(i, x.load + 3, x.deg, x.vel));
  }
  base.reset();
  ASSERT_EQ(a.size(), b.size());
  for (int i = 0; i < kScriptLength; ++i) {
    const Script x = script_at(i);
    const Command<S> c = base.step(make_sample<S>(i, x.load, x.deg, x.vel));
    for (const Command<S>* o : {&b[static_cast<std::size_t>(i)], &c}) {
      const Command<S>& r = a[static_cast<std::size_t>(i)];
      EXPECT_EQ(std::memcmp(&r.torque, &o->torque, sizeof(S)), 0) << "sample " << i;
      EXPECT_EQ(std::memcmp(&r.ref_angle, &o->ref_angle, sizeof(S)), 0) << "sample " << i;
      EXPECT_EQ(r.phase, o->phase);
      EXPECT_EQ(r.faults, o->faults);
      EXPECT_EQ(r.heel_strike, o->heel_strike);
    }
  }
}

TYPED_TEST(FsmTyped, TorqueIsTheImpedanceLawOfEachPhaseByHand) {
  using S = TypeParam;
  FsmParams<S> p = default_params<S>();
  for (S& m : p.min_time) m = S(100);  // no transition in these single steps
  p.swing_timeout = S(1000);
  ASSERT_TRUE(p.configure().ok());
  // tau = -k (theta - theta_eq) - b dtheta, defaults (SI: N m/rad, N m s/rad):
  //  ES: -99.372 * (12-5) deg  - 3.180 * 0.4    = -12.14058 - 1.2720  = -13.41258
  //  LS: -99.372 * (3-8) deg   - 1.272 * (-0.7) =   8.67194 + 0.89040 =   9.56224
  //  SF: -39.749 * (35-60) deg - 0.063 * 5.0    =  17.34377 - 0.31500 =  17.02877
  //  SE: -15.899 * (45-5) deg  - 3.816 * (-6.0) = -11.09960 + 22.8960 =  11.79640
  struct Case {
    int phase;
    double load, deg, vel, torque;
  };
  const Case cases[] = {{kFsmEarlyStance, 300, 12, 0.4, -13.412580090042637},
                        {kFsmLateStance, 500, 3, -0.7, 9.562242921459026},
                        {kFsmSwingFlexion, 0, 35, 5.0, 17.02877310938065},
                        {kFsmSwingExtension, 0, 45, -6.0, 11.796404089016864}};
  for (const Case& k : cases) {
    FsmState<S> s;
    s.phase = k.phase;
    const Command<S> c = fsm_step(p, s, make_sample<S>(0, k.load, k.deg, k.vel));
    EXPECT_EQ(c.phase, k.phase);
    EXPECT_NEAR(double(c.torque), k.torque, test::tol<S>(1e-9, 2e-4)) << fsm_phase_name(k.phase);
    EXPECT_EQ(c.faults, 0u);
  }
  // Torque limit (110 N m): ES at 80 deg would be -99.372 * 75 deg = -130.078 N m.
  FsmState<S> s;
  const Command<S> c = fsm_step(p, s, make_sample<S>(0, 300, 80, 0));
  EXPECT_EQ(double(c.torque), -110.0);
  EXPECT_EQ(c.faults, std::uint32_t(kFaultTorqueLimited));
}

TYPED_TEST(FsmTyped, MinimumTimeDelaysATransitionToTheFirstSampleThatMeetsIt) {
  using S = TypeParam;
  FsmParams<S> p = default_params<S>();
  p.min_time[kFsmEarlyStance] = S(0.125);  // 16 samples exactly
  ASSERT_TRUE(p.configure().ok());
  FsmState<S> s;
  int changed_at = -1;
  for (int i = 0; i < 40 && changed_at < 0; ++i) {
    const Command<S> c = fsm_step(p, s, make_sample<S>(i, 400 + (i % 2), 5, 0));  // ES->LS holds from i=0
    if (c.phase == kFsmLateStance) changed_at = i;
  }
  EXPECT_EQ(changed_at, 16);
}

TYPED_TEST(FsmTyped, ContactInSwingFlexionWinsOverExtensionAndIsNotLostDuringTheMinimumTime) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  s.phase = kFsmLateStance;
  int i = 0;
  auto step = [&](double load, double deg, double vel) { return fsm_step(p, s, make_sample<S>(i++, load, deg, vel)); };
  for (int k = 0; k < 10; ++k) (void)step(300 + k, 10, 0);
  EXPECT_EQ(step(100, 20, 1).phase, kFsmSwingFlexion);  // i=10: toe-off (100 <= 110.4)
  EXPECT_EQ(step(40, 30, 1).phase, kFsmSwingFlexion);   // below 50 N: the foot left the ground
  // Early landing on a flexed knee at 55 deg, slow: contact and the SF->SE condition both hold,
  // but the minimum time (7 samples after i=10) is not met until i=17.
  int phase = -1;
  for (int k = 12; k < 17; ++k) {
    phase = step(120 + k, 55, 1).phase;
    EXPECT_EQ(phase, kFsmSwingFlexion) << k;
  }
  EXPECT_EQ(step(140, 55, 1).phase, kFsmEarlyStance);  // contact has priority over SF->SE
}

TYPED_TEST(FsmTyped, SwingExtensionEndsOnContactBeforeTheAngleThreshold) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  s.phase = kFsmSwingFlexion;
  s.swing_unloaded = true;
  int i = 0;
  auto step = [&](double load, double deg, double vel) { return fsm_step(p, s, make_sample<S>(i++, load, deg, vel)); };
  for (int k = 0; k < 7; ++k) EXPECT_EQ(step(0, 40 + k, 4).phase, kFsmSwingFlexion);
  EXPECT_EQ(step(0, 60, 1).phase, kFsmSwingExtension);  // i=7
  for (int k = 0; k < 7; ++k) EXPECT_EQ(step(10 + k, 45, -3).phase, kFsmSwingExtension);
  const Command<S> c = step(60, 45, -3);  // i=15: 60 N >= 50 N at 45 deg (> 30 deg)
  EXPECT_EQ(c.phase, kFsmEarlyStance);
  EXPECT_TRUE(c.heel_strike);
}

TYPED_TEST(FsmTyped, SwingTimeoutReturnsToStanceWithAFault) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();  // swing_timeout 1.5 s = 192 samples
  FsmState<S> s;
  s.phase = kFsmLateStance;
  int i = 0;
  for (; i < 10; ++i) (void)fsm_step(p, s, make_sample<S>(i, 300 + i, 10, 0));
  EXPECT_EQ(fsm_step(p, s, make_sample<S>(i++, 100, 10, 0)).phase, kFsmSwingFlexion);  // i=10
  // The knee never reaches 50 deg and the foot never lands (load varies so it is not frozen).
  Command<S> c;
  for (; i < 10 + 192; ++i) {
    c = fsm_step(p, s, make_sample<S>(i, (i % 2) ? 1 : 2, 40, 0));
    ASSERT_EQ(c.phase, kFsmSwingFlexion) << i;
    ASSERT_EQ(c.faults & kFaultHeelStrikeMissing, 0u);
  }
  c = fsm_step(p, s, make_sample<S>(i, 1, 40, 0));  // 192 samples = 1.5 s after entering SF
  EXPECT_EQ(c.phase, kFsmEarlyStance);
  EXPECT_NE(c.faults & kFaultHeelStrikeMissing, 0u);
}

// ---- bad input ------------------------------------------------------------------------------

TYPED_TEST(FsmTyped, NonFiniteLoadIsIgnoredUntilPlausibleAndMovingForTheRecoveryTime) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  for (const double bad : {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::infinity()}) {
    FsmState<S> s;
    s.phase = kFsmLateStance;
    int i = 0;
    for (; i < 10; ++i) (void)fsm_step(p, s, make_sample<S>(i, 600 + i, 10, 0));
    Sample<S> in = make_sample<S>(i++, 0, 10, 0);
    in.load_fz = S(bad);
    const Command<S> c = fsm_step(p, s, in);
    EXPECT_NE(c.faults & kFaultNonFiniteInput, 0u);
    EXPECT_NE(c.faults & kFaultLoadCellStuck, 0u);
    EXPECT_EQ(c.phase, kFsmLateStance);
    EXPECT_TRUE(std::isfinite(double(c.torque)));
    // After the bad sample the load reads 0 / 1 N alternately (toe-off level): ignored until it has
    // moved out of the stuck band (k=1) and been plausible for the recovery time, counted from the
    // first plausible sample k=0: (k+1) dt >= 0.1 s first at k=12 (0.1015625 s).
    int used_at = -1;
    for (int k = 0; k < 40 && used_at < 0; ++k, ++i) {
      const Command<S> ck = fsm_step(p, s, make_sample<S>(i, k % 2, 10, 0));
      if (ck.phase == kFsmSwingFlexion) used_at = k;
      else EXPECT_NE(ck.faults & kFaultLoadCellStuck, 0u) << k;
    }
    EXPECT_EQ(used_at, 12);
  }
}

TYPED_TEST(FsmTyped, LoadCellDroppingToZeroInOneSampleDoesNotStartSwing) {
  // "Stuck low": a cable break reads the off-ground value. The drop (700 N in 7.8 ms = 89600 N/s)
  // is faster than load_rate_max; afterwards the reading is frozen: it never moves, so it is never
  // used again, and after load_stuck_time it is reported as frozen as well.
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  s.phase = kFsmLateStance;
  int i = 0;
  for (; i < 10; ++i) (void)fsm_step(p, s, make_sample<S>(i, 700 + (i % 3), 8, 0));
  for (int k = 0; k < 256; ++k, ++i) {  // 2 s
    const Command<S> c = fsm_step(p, s, make_sample<S>(i, 0, 8, 0));
    ASSERT_EQ(c.phase, kFsmLateStance) << k;
    ASSERT_NE(c.faults & kFaultLoadCellStuck, 0u) << k;
    ASSERT_TRUE(std::isfinite(double(c.torque)));
  }
  EXPECT_EQ(s.transitions, 0u);
}

TYPED_TEST(FsmTyped, LoadCellStuckHighKeepsStanceAndIsReportedAfterTheStuckTime) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  s.phase = kFsmLateStance;
  int i = 0;
  int first_fault = -1;
  for (; i < 256; ++i) {  // frozen at exactly 650 N while the knee swings through 60 deg
    const Command<S> c = fsm_step(p, s, make_sample<S>(i, 650, 30 + 30 * std::sin(i * 0.05), 0));
    ASSERT_EQ(c.phase, kFsmLateStance) << i;
    if (first_fault < 0 && (c.faults & kFaultLoadCellStuck)) first_fault = i;
  }
  // Frozen time grows by dt from i=1; 0.5 s = 64 samples.
  EXPECT_EQ(first_fault, 64);
  // Saturated (above load_cell.max): reported at once.
  const Command<S> c = fsm_step(p, s, make_sample<S>(i, 5000, 10, 0));
  EXPECT_NE(c.faults & kFaultLoadCellStuck, 0u);
  EXPECT_EQ(c.phase, kFsmLateStance);
}

TYPED_TEST(FsmTyped, FaultyLoadStillLetsSwingEndByAngleAndThenHoldsStance) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  s.phase = kFsmSwingFlexion;
  int i = 0;
  auto nan_load = [&](double deg, double vel) {
    Sample<S> in = make_sample<S>(i++, 0, deg, vel);
    in.load_fz = std::numeric_limits<S>::quiet_NaN();
    return fsm_step(p, s, in);
  };
  for (int k = 0; k < 7; ++k) (void)nan_load(45, 4);
  EXPECT_EQ(nan_load(58, 1).phase, kFsmSwingExtension);
  for (int k = 0; k < 7; ++k) (void)nan_load(40, -3);
  EXPECT_EQ(nan_load(25, -3).phase, kFsmEarlyStance);
  for (int k = 0; k < 100; ++k) ASSERT_EQ(nan_load(5, 0).phase, kFsmEarlyStance);
}

TYPED_TEST(FsmTyped, NonFiniteKneeAngleGivesDampingOnlyAndNonFiniteVelocityZeroTorque) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  const S inf = std::numeric_limits<S>::infinity(), nan = std::numeric_limits<S>::quiet_NaN();
  for (const S bad : {inf, -inf, nan}) {
    FsmState<S> s;
    s.phase = kFsmSwingExtension;
    Sample<S> in = make_sample<S>(0, 0, 40, -6.0);
    in.motor_angle = bad;
    Command<S> c = fsm_step(p, s, in);
    // tau = -b_SE * dtheta = -3.816 * (-6) = 22.896 N m
    EXPECT_NEAR(double(c.torque), 22.896, test::tol<S>(1e-9, 1e-4));
    EXPECT_EQ(c.faults, std::uint32_t(kFaultNonFiniteInput | kFaultSafeState));
    EXPECT_EQ(c.phase, kFsmSwingExtension);  // angle conditions are false: no SE->ES
    in.motor_velocity = bad;
    in.t = S(kDt);
    in.seq = 1;
    c = fsm_step(p, s, in);
    EXPECT_EQ(double(c.torque), 0.0);
    EXPECT_EQ(c.faults, std::uint32_t(kFaultNonFiniteInput | kFaultSafeState));
  }
  // Out of the plausible range (200 deg): the same damping-only behaviour, input_out_of_range.
  FsmState<S> s;
  s.phase = kFsmSwingExtension;
  const Command<S> c = fsm_step(p, s, make_sample<S>(0, 0, 200, -6.0));
  EXPECT_NEAR(double(c.torque), 22.896, test::tol<S>(1e-9, 1e-4));
  EXPECT_EQ(c.faults, std::uint32_t(kFaultInputOutOfRange | kFaultSafeState));
}

TYPED_TEST(FsmTyped, TimeGoingBackwardsIsFlaggedHoldsThePhaseAndReanchors) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  for (int i = 0; i < 10; ++i) (void)fsm_step(p, s, make_sample<S>(100 + i, 0, 5, 0));  // t = 0.78 .. 0.85 s
  const S clock = s.clock;  // 9 dt
  // Backwards to t = 0: the conditions for ES->LS hold (load, velocity, 9 dt >= 0.05 s in ES), yet
  // nothing is evaluated on this sample.
  Command<S> c = fsm_step(p, s, make_sample<S>(0, 200, 5, 0));
  EXPECT_EQ(c.faults & kFaultTimeNonMonotonic, std::uint32_t(kFaultTimeNonMonotonic));
  EXPECT_EQ(c.phase, kFsmEarlyStance);
  EXPECT_EQ(s.clock, clock);
  EXPECT_TRUE(std::isfinite(double(c.torque)));
  // Repeated timestamp: flagged too.
  c = fsm_step(p, s, make_sample<S>(0, 200, 5, 0));
  EXPECT_NE(c.faults & kFaultTimeNonMonotonic, 0u);
  EXPECT_EQ(c.phase, kFsmEarlyStance);
  // The restarted clock is followed: the next sample is a normal step of dt (sequence 1 after 0).
  c = fsm_step(p, s, make_sample<S>(1, 201, 5, 0));
  EXPECT_EQ(c.faults, 0u);
  EXPECT_EQ(double(s.clock - clock), kDt);
  EXPECT_EQ(c.phase, kFsmLateStance);
  // Non-finite time: flagged, clock unchanged.
  Sample<S> in = make_sample<S>(2, 202, 5, 0);
  in.t = std::numeric_limits<S>::quiet_NaN();
  const S clock2 = s.clock;
  c = fsm_step(p, s, in);
  EXPECT_NE(c.faults & kFaultNonFiniteInput, 0u);
  EXPECT_EQ(s.clock, clock2);
}

TYPED_TEST(FsmTyped, StaleGapIsFlaggedAndAdvancesTheClockByAtMostMaxDt) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  (void)fsm_step(p, s, make_sample<S>(0, 0, 5, 0));
  const Command<S> c = fsm_step(p, s, make_sample<S>(128, 1, 5, 0));  // 1 s later, 127 samples missing
  EXPECT_NE(c.faults & kFaultStaleInput, 0u);
  EXPECT_NEAR(double(s.clock), 0.05, 1e-7);
}

TYPED_TEST(FsmTyped, EstopGivesZeroTorque) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  Sample<S> in = make_sample<S>(0, 300, 40, 1);
  in.estop = true;
  const Command<S> c = fsm_step(p, s, in);
  EXPECT_EQ(double(c.torque), 0.0);
  EXPECT_NE(c.faults & kFaultEstop, 0u);
}

TYPED_TEST(FsmTyped, GarbageInputNeverGivesANonFiniteOrUnboundedTorque) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  std::mt19937 rng(7);
  const S specials[] = {std::numeric_limits<S>::quiet_NaN(), std::numeric_limits<S>::infinity(),
                        -std::numeric_limits<S>::infinity(), std::numeric_limits<S>::max(),
                        -std::numeric_limits<S>::max(), S(0), S(1e-30)};
  std::uniform_real_distribution<double> u(-1, 1);
  auto pick = [&](double scale) {
    return (rng() % 4 == 0) ? specials[rng() % std::size(specials)] : S(u(rng) * scale);
  };
  for (int i = 0; i < 20000; ++i) {
    Sample<S> in;
    in.t = (rng() % 10 == 0) ? pick(10) : S(i * kDt);
    in.seq = static_cast<std::uint32_t>(rng() % 3 == 0 ? rng() : static_cast<unsigned>(i));
    in.load_fz = pick(2000);
    in.motor_angle = pick(100);
    in.motor_velocity = pick(1000);
    const Command<S> c = fsm_step(p, s, in);
    ASSERT_TRUE(std::isfinite(double(c.torque))) << i;
    ASSERT_LE(std::fabs(double(c.torque)), 110.0) << i;
    ASSERT_TRUE(std::isfinite(double(c.ref_angle))) << i;
    ASSERT_GE(c.phase, 0);
    ASSERT_LT(c.phase, kFsmPhaseCount);
  }
  EXPECT_GT(s.counters.faulty_steps, 0u);
  EXPECT_EQ(s.counters.steps, 20000u);
}

TYPED_TEST(FsmTyped, StepDoesNotAllocate) {
  using S = TypeParam;
  const FsmParams<S> p = default_params<S>();
  FsmState<S> s;
  FsmController<S> ctl(p);
  Controller<S>& base = ctl;
  (void)fsm_step(p, s, make_sample<S>(0, 0, 5, 0));
  test::AllocationCounter guard;
  for (int rep = 0; rep < 10; ++rep) {
    for (int i = 0; i < kScriptLength; ++i) {
      const Script x = script_at(i);
      const Sample<S> in = make_sample<S>(rep * kScriptLength + i, x.load, x.deg, x.vel);
      const Command<S> c = fsm_step(p, s, in);
      const Command<S> d = base.step(in);
      ASSERT_TRUE(std::isfinite(double(c.torque + d.torque)));
    }
  }
  EXPECT_EQ(guard.count(), 0u);
}

TYPED_TEST(FsmTyped, ConfigureRejectsImpossibleParametersNamingTheField) {
  using S = TypeParam;
  struct Case {
    void (*mutate)(FsmParams<S>&);
    const char* field;
  };
  const Case cases[] = {
      {[](FsmParams<S>& p) { p.phase[1].stiffness = S(-1); }, "phases.late_stance.stiffness"},
      {[](FsmParams<S>& p) { p.phase[2].damping = std::numeric_limits<S>::quiet_NaN(); }, "phases.swing_flexion.damping"},
      {[](FsmParams<S>& p) { p.phase[3].equilibrium = S(3); }, "phases.swing_extension.equilibrium"},
      {[](FsmParams<S>& p) { p.min_time[0] = S(-0.1); }, "transitions.min_time.early_stance"},
      {[](FsmParams<S>& p) { p.toe_off_load = S(500); }, "transitions.late_stance_to_swing_flexion.load_max"},
      {[](FsmParams<S>& p) { p.se_es_angle = S(1.0); }, "transitions.swing_extension_to_early_stance.angle_max"},
      {[](FsmParams<S>& p) { p.heel_strike_load = S(0); }, "transitions.heel_strike_load"},
      {[](FsmParams<S>& p) { p.swing_timeout = S(0.05); }, "transitions.swing_timeout"},
      {[](FsmParams<S>& p) { p.load_offset = S(4000); }, "load_cell.offset"},
      {[](FsmParams<S>& p) { p.load_rate_max = S(0); }, "load_cell.rate_max"},
      {[](FsmParams<S>& p) { p.joint.torque_limit = S(0); }, "controller"},
      {[](FsmParams<S>& p) { p.joint.transmission_ratio = S(0); }, "controller"},
      {[](FsmParams<S>& p) { p.angle_max = p.angle_min; }, "limits.angle_min"},
  };
  for (const Case& k : cases) {
    FsmParams<S> p;
    k.mutate(p);
    const Status st = p.configure();
    ASSERT_FALSE(st.ok()) << k.field;
    EXPECT_EQ(std::string(st.error).rfind(k.field, 0), 0u) << st.error;
  }
  FsmParams<S> ok;
  EXPECT_TRUE(ok.configure().ok());
}

}  // namespace
}  // namespace tandem
