// The supervisor's per-step bound (docs/safety.md, "Guarantees"): every call is one period of the
// control loop, so |torque - previous| <= torque_rate_limit * nominal_dt whatever the sample's
// timestamp says (late, early, reversed), a late sample is stale at a threshold in periods, the
// transition into the safe state is ramped at every fault kind, and a reset never clears an estop.
// Expected values by hand from the parameters.
#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "tandem/core/supervisor.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

// A supervisor at `rate` Hz driven by an on-time sample stream; the joint angle integrates omega.
template <typename S>
struct RateRig {
  SupervisorParams<S> p;
  SupervisorState<S> s;
  double period;
  double t = 0;
  std::uint32_t seq = 0;
  double theta = 0.5, omega = 0.0;
  double prev = 0;       // last command torque
  double max_step = 0;   // largest |d torque| seen by step()/late()

  explicit RateRig(double rate) : period(1.0 / rate) {
    p.nominal_dt = S(period);
    p.soft_start_time = S(0);
    EXPECT_TRUE(p.validate().ok());
    supervisor_enable(s);
  }
  double allowance() const { return 2000.0 * period; }  // torque_rate_limit * nominal_dt, N m
  Sample<S> sample() const {
    Sample<S> in;
    in.t = S(t);
    in.seq = seq;
    in.motor_angle = S(theta * double(p.gear_ratio));
    // a real encoder's velocity is never bit-identical from sample to sample (quantisation noise)
    const double noise = omega != 0 ? 1e-4 * double(int(seq % 3) - 1) : 0.0;
    in.motor_velocity = S((omega + noise) * double(p.gear_ratio));
    return in;
  }
  Command<S> run(const Sample<S>& in, double torque) {
    Command<S> c;
    c.torque = S(torque);
    const Command<S> out = supervise(p, s, in, c);
    const double d = std::fabs(double(out.torque) - prev);
    if (d > max_step) max_step = d;
    prev = double(out.torque);
    return out;
  }
  /// The next on-time sample (gap dt, default one period).
  Command<S> step(double torque, double gap = -1) {
    const double dt = gap > 0 ? gap : period;
    t += dt;
    theta += omega * dt;
    ++seq;
    return run(sample(), torque);
  }
  /// Drives the torque to `target` (many steps).
  void drive(double target) {
    for (int k = 0; k < 2000 && std::fabs(prev - target) > 1e-6; ++k) (void)step(target);
  }
  /// Bound of one step (float: rounding of torque_prev + step at ~100 N m).
  double tol() const { return test::tol<S>(1e-9, 2e-5) * (1.0 + std::fabs(prev) + allowance()); }
};

template <typename S>
class StepBound : public ::testing::Test {};
TYPED_TEST_SUITE(StepBound, test::Scalars);

// The maintainers' case: at 1 kHz the command is at -90.2 N m and one sample arrives 49 ms late
// while the controller proposes +7.8 N m. The step is 2000 N m/s * 1 ms = 2 N m, the sample is
// stale (49 ms > 2.5 periods) and, the gap being longer than fault_latch_time, the fault latches in
// that sample; the safe state is then ramped in at 2 N m per step.
TYPED_TEST(StepBound, ALateSampleNeverWidensTheRateLimit) {
  using S = TypeParam;
  RateRig<S> r(1000);
  r.drive(-90.2);
  ASSERT_NEAR(r.prev, -90.2, 1e-3);
  r.max_step = 0;
  const Command<S> c = r.step(7.8, 0.049);
  EXPECT_NEAR(double(c.torque), -88.2, 1e-3);
  EXPECT_TRUE(c.faults & kFaultStaleInput);
  EXPECT_TRUE(c.faults & kFaultTorqueRateLimited);
  EXPECT_EQ(r.s.mode, SupervisorMode::kFaulted);
  EXPECT_EQ(r.s.latched_cause, std::uint32_t(kFaultStaleInput));
  // the damping safe state (joint at rest: 0 N m) is reached in 45 more steps of 2 N m, never faster
  int steps = 1;
  while (std::fabs(r.prev) > 1e-6 && steps < 200) {
    (void)r.step(7.8);
    ++steps;
  }
  EXPECT_EQ(steps, 46);
  EXPECT_LE(r.max_step, r.allowance() + r.tol());
}

// At 100 Hz a sample 45 ms late (just below 50 ms) allows one period's step, 20 N m, not 90 N m.
TYPED_TEST(StepBound, At100HzALateSampleAllowsOnePeriod) {
  using S = TypeParam;
  RateRig<S> r(100);
  r.drive(90);
  const Command<S> c = r.step(-90, 0.045);
  EXPECT_NEAR(double(c.torque), 70.0, 1e-3);
  EXPECT_TRUE(c.faults & kFaultStaleInput);
}

// An early sample (timestamp 1 us after the last) still allows a full period's step: the bound is
// per call, the timestamp never scales it (up or down).
TYPED_TEST(StepBound, AnEarlySampleAllowsOnePeriodToo) {
  using S = TypeParam;
  RateRig<S> r(500);
  r.drive(10);
  const Command<S> c = r.step(50, 1e-6);
  EXPECT_NEAR(double(c.torque), 14.0, 1e-3);  // 2000 N m/s * 2 ms = 4 N m
  EXPECT_EQ(double(r.s.dt), double(S(0.002)));
}

// The stale threshold is stale_periods (2.5) periods at every rate: 2 periods is a missed sample
// at most, 3 periods is stale.
TYPED_TEST(StepBound, TheStaleThresholdScalesWithTheRate) {
  using S = TypeParam;
  for (const double rate : {50.0, 100.0, 1000.0, 2000.0}) {
    RateRig<S> r(rate);
    for (int k = 0; k < 5; ++k) (void)r.step(0);
    EXPECT_FALSE(r.step(0, 2.0 / rate).faults & kFaultStaleInput) << rate;
    EXPECT_TRUE(r.step(0, 3.0 / rate).faults & kFaultStaleInput) << rate;
    EXPECT_FALSE(r.step(0).faults & kFaultStaleInput) << rate;
  }
}

// Entering the safe state after a fault is rate limited at every fault kind (the estop is the one
// exception, tested in supervisor_test.cpp): from +90 N m with the joint moving at 1 rad/s, the
// fault is injected until it latches, then the joint recovers; every step stays within
// torque_rate_limit * nominal_dt and the command reaches the damping safe state (-2 N m).
TYPED_TEST(StepBound, EnteringTheSafeStateIsRampedAtEveryFaultKind) {
  using S = TypeParam;
  enum Kind { kNanAngle, kNanTime, kOutOfRange, kReversed, kRepeated, kJump, kFrozen, kStallGap, kLateStamps,
              kSeqSkips, kNanTorque, kExternal, kCount };
  const char* names[kCount] = {"nan angle", "nan time", "out of range", "reversed time", "repeated time", "jump",
                               "frozen", "stall gap", "late stamps", "sequence skips", "nan torque", "external latch"};
  const S nan = std::numeric_limits<S>::quiet_NaN();
  for (const double rate : {100.0, 1000.0}) {
    for (int kind = 0; kind < kCount; ++kind) {
      RateRig<S> r(rate);
      r.omega = 1.0;
      r.drive(90);
      ASSERT_NEAR(r.prev, 90.0, 1e-3);
      r.max_step = 0;
      const double t_good = r.t, theta_good = r.theta;  // the last sample before the fault
      double t_stamp_max = r.t;
      int injected = 0;
      for (; injected < 400 && r.s.mode != SupervisorMode::kFaulted; ++injected) {
        r.t += r.period;
        r.theta += r.omega * r.period;
        ++r.seq;
        Sample<S> in = r.sample();
        double torque = 90;
        switch (kind) {
          case kNanAngle: in.motor_angle = nan; break;
          case kNanTime: in.t = nan; break;
          case kOutOfRange: in.motor_angle = S(3.0 * double(r.p.gear_ratio)); break;
          case kReversed: in.t = S(r.t - 1.0); break;
          case kRepeated: in.t = S(t_good); break;
          case kJump: in.motor_angle = S((r.theta + 1.5) * double(r.p.gear_ratio)); break;
          case kFrozen: in.motor_angle = S(theta_good * double(r.p.gear_ratio)); break;
          case kStallGap:  // the loop stalls for 0.5 s while the joint keeps moving
            r.t += 0.5;
            r.theta += r.omega * 0.5;
            in = r.sample();
            break;
          case kLateStamps: in.t = S(r.t + 2.0 * r.period * (injected + 1)); break;  // every gap 3 periods
          case kSeqSkips: r.seq += 2; in.seq = r.seq; break;
          case kNanTorque: torque = double(nan); break;
          case kExternal: supervisor_latch(r.p, r.s, kFaultHeelStrikeMissing | kFaultFallback, in.t, in.seq, S(0)); break;
          default: break;
        }
        if (std::isfinite(double(in.t)) && double(in.t) > t_stamp_max) t_stamp_max = double(in.t);
        (void)r.run(in, torque);
      }
      r.t = std::max(r.t, t_stamp_max);  // the recovered samples are on time again
      ASSERT_EQ(r.s.mode, SupervisorMode::kFaulted) << names[kind] << " at " << rate << " Hz";
      // the sensors recover (the latch stays): the damping safe state is ramped in
      const int n = static_cast<int>(std::ceil(92.0 / r.allowance())) + 5;
      for (int k = 0; k < n; ++k) (void)r.step(90);
      EXPECT_NEAR(r.prev, -2.0, 1e-3) << names[kind] << " at " << rate << " Hz";
      EXPECT_LE(r.max_step, r.allowance() + r.tol()) << names[kind] << " at " << rate << " Hz";
      EXPECT_GT(r.max_step, 0.5 * r.allowance()) << names[kind];  // the ramp did run at the limit
    }
  }
}

// A reset never clears a latched estop: only the release and a clear request do (that sample is
// checked as for any clear).
TYPED_TEST(StepBound, ResetNeverClearsALatchedEstop) {
  using S = TypeParam;
  RateRig<S> r(100);
  r.drive(50);
  r.t += r.period;
  ++r.seq;
  Sample<S> in = r.sample();
  in.estop = true;
  EXPECT_EQ(double(r.run(in, 50).torque), 0.0);
  EXPECT_EQ(r.s.mode, SupervisorMode::kEstop);
  // released, then reset and enabled: still in estop, zero torque
  for (int k = 0; k < 3; ++k) EXPECT_EQ(double(r.step(50).torque), 0.0);
  supervisor_reset(r.s);
  EXPECT_EQ(r.s.mode, SupervisorMode::kEstop);
  supervisor_enable(r.s);
  for (int k = 0; k < 3; ++k) EXPECT_EQ(double(r.step(50).torque), 0.0);
  EXPECT_EQ(r.s.mode, SupervisorMode::kEstop);
  // a reset while the estop is still pressed, then a clear while pressed: refused
  r.t += r.period;
  ++r.seq;
  in = r.sample();
  in.estop = true;
  supervisor_reset(r.s);
  supervisor_request_clear(r.s);
  (void)r.run(in, 50);
  EXPECT_EQ(r.s.mode, SupervisorMode::kEstop);
  // released + clear: disabled, then enable ramps in again at the rate limit
  supervisor_request_clear(r.s);
  (void)r.step(50);
  EXPECT_EQ(r.s.mode, SupervisorMode::kDisabled);
  supervisor_enable(r.s);
  EXPECT_NEAR(double(r.step(50).torque), 20.0, 1e-4);
}

}  // namespace
}  // namespace tandem
