// Safety supervisor: one test per limit, per fault, per safe state and per lifecycle rule, with
// expected values computed by hand from the parameters (docs/safety.md).
#include "tandem/core/supervisor.hpp"

#include <atomic>
#include <cmath>
#include <limits>
#include <thread>
#include <vector>

#include "test_util.hpp"

namespace tandem {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A supervisor driven by a 100 Hz sample stream. The joint angle integrates the velocity unless set.
template <typename S>
struct Rig {
  SupervisorParams<S> p;
  SupervisorState<S> s;
  int i = 0;
  double theta = 0.5;  // rad, joint
  double dt = 0.01;

  Rig() { p.soft_start_time = S(0); }
  void start() {
    EXPECT_TRUE(p.validate().ok());
    supervisor_enable(s);
  }
  Sample<S> sample(double omega) const {
    Sample<S> in;
    in.t = S(i * dt);
    in.seq = static_cast<std::uint32_t>(i);
    in.motor_angle = S(theta * double(p.gear_ratio));
    in.motor_velocity = S(omega * double(p.gear_ratio));
    return in;
  }
  Command<S> run(const Sample<S>& in, double torque) {
    Command<S> c;
    c.torque = S(torque);
    ++i;
    return supervise(p, s, in, c);
  }
  Command<S> step(double torque, double omega = 0.0, bool estop = false) {
    Sample<S> in = sample(omega);
    in.estop = estop;
    theta += omega * dt;
    return run(in, torque);
  }
};

template <typename S>
std::vector<FaultLogEntry<S>> drain(SupervisorState<S>& s) {
  std::vector<FaultLogEntry<S>> v;
  FaultLogEntry<S> e;
  while (s.log.pop(e)) v.push_back(e);
  return v;
}

template <typename S>
class SupervisorTyped : public ::testing::Test {};
TYPED_TEST_SUITE(SupervisorTyped, test::Scalars);

TYPED_TEST(SupervisorTyped, DefaultsAreTheMlcmHardwareAndValidate) {
  using S = TypeParam;
  const SupervisorParams<S> p;
  EXPECT_TRUE(p.validate().ok());
  EXPECT_NEAR(double(p.angle_min) / kDeg, -5.0, 1e-5);   // paper 2, Sec. II-A: -5..120 deg
  EXPECT_NEAR(double(p.angle_max) / kDeg, 120.0, 1e-4);
  EXPECT_EQ(double(p.gear_ratio), 50.0);                 // harmonic drive, ratio 50
  EXPECT_EQ(double(p.torque_limit), 110.0);              // sustained torque ~110 N m
  // the continuous current reproduces the sustained torque: Kt * N * I_cont = 0.1273 * 50 * 17.3
  EXPECT_NEAR(double(p.torque_constant * p.gear_ratio * p.current_continuous), 110.0, 0.2);
  // KV 75 rpm/V -> Kt = 60 / (2 pi 75) N m/A
  EXPECT_NEAR(double(p.torque_constant), 60.0 / (2 * 3.14159265358979 * 75), 1e-4);
}

TYPED_TEST(SupervisorTyped, ValidationRejectsEachImpossibleField) {
  using S = TypeParam;
  const S nan = std::numeric_limits<S>::quiet_NaN();
  struct Case {
    const char* field;
    void (*mutate)(SupervisorParams<S>&, S);
  };
  const Case cases[] = {
      {"gear_ratio", [](SupervisorParams<S>& p, S) { p.gear_ratio = S(0); }},
      {"torque_constant", [](SupervisorParams<S>& p, S) { p.torque_constant = S(-1); }},
      {"current_continuous", [](SupervisorParams<S>& p, S n) { p.current_continuous = n; }},
      {"current_peak", [](SupervisorParams<S>& p, S) { p.current_peak = S(1); }},
      {"thermal_tau", [](SupervisorParams<S>& p, S) { p.thermal_tau = S(0); }},
      {"thermal_release", [](SupervisorParams<S>& p, S) { p.thermal_release = S(1); }},
      {"angle_min", [](SupervisorParams<S>& p, S) { p.angle_min = p.angle_max; }},
      {"angle_min", [](SupervisorParams<S>& p, S n) { p.angle_max = n; }},
      {"soft_zone", [](SupervisorParams<S>& p, S) { p.soft_zone = S(2); }},
      {"soft_zone", [](SupervisorParams<S>& p, S) { p.soft_zone = S(0); }},
      {"soft_stiffness", [](SupervisorParams<S>& p, S) { p.soft_stiffness = S(-1); }},
      {"soft_damping", [](SupervisorParams<S>& p, S n) { p.soft_damping = n; }},
      {"velocity_limit", [](SupervisorParams<S>& p, S) { p.velocity_limit = S(0); }},
      {"velocity_damping", [](SupervisorParams<S>& p, S) { p.velocity_damping = S(-1); }},
      {"torque_limit", [](SupervisorParams<S>& p, S) { p.torque_limit = std::numeric_limits<S>::infinity(); }},
      {"torque_rate_limit", [](SupervisorParams<S>& p, S) { p.torque_rate_limit = S(0); }},
      {"angle_margin", [](SupervisorParams<S>& p, S) { p.angle_margin = S(-0.1); }},
      {"velocity_plausible", [](SupervisorParams<S>& p, S) { p.velocity_plausible = S(5); }},
      {"accel_plausible", [](SupervisorParams<S>& p, S n) { p.accel_plausible = n; }},
      {"angle_jump_tolerance", [](SupervisorParams<S>& p, S) { p.angle_jump_tolerance = S(-1); }},
      {"velocity_jump_tolerance", [](SupervisorParams<S>& p, S n) { p.velocity_jump_tolerance = n; }},
      {"frozen_time", [](SupervisorParams<S>& p, S) { p.frozen_time = S(0); }},
      {"frozen_velocity", [](SupervisorParams<S>& p, S) { p.frozen_velocity = S(0); }},
      {"nominal_dt", [](SupervisorParams<S>& p, S) { p.nominal_dt = S(0); }},
      {"nominal_dt", [](SupervisorParams<S>& p, S) { p.nominal_dt = S(1); }},      // 1 Hz
      {"nominal_dt", [](SupervisorParams<S>& p, S) { p.nominal_dt = S(1e-6); }},   // 1 MHz
      {"nominal_dt", [](SupervisorParams<S>& p, S n) { p.nominal_dt = n; }},
      {"stale_periods", [](SupervisorParams<S>& p, S) { p.stale_periods = S(1); }},
      {"stale_periods", [](SupervisorParams<S>& p, S) { p.stale_periods = S(1e3); }},
      {"stale_periods", [](SupervisorParams<S>& p, S n) { p.stale_periods = n; }},
      {"fault_latch_time", [](SupervisorParams<S>& p, S) { p.fault_latch_time = S(-1); }},
      {"safe_state", [](SupervisorParams<S>& p, S) { p.safe_state = static_cast<SafeState>(7); }},
      {"estop_action", [](SupervisorParams<S>& p, S) { p.estop_action = static_cast<EstopAction>(9); }},
      {"safe_damping", [](SupervisorParams<S>& p, S n) { p.safe_damping = n; }},
      {"hold_stiffness", [](SupervisorParams<S>& p, S) { p.hold_stiffness = S(-1); }},
      {"hold_damping", [](SupervisorParams<S>& p, S) { p.hold_damping = S(-1); }},
      {"safe_torque_limit", [](SupervisorParams<S>& p, S) { p.safe_torque_limit = S(111); }},
      {"soft_start_time", [](SupervisorParams<S>& p, S) { p.soft_start_time = S(-1); }},
      {"fade_out_time", [](SupervisorParams<S>& p, S n) { p.fade_out_time = n; }},
  };
  for (const Case& c : cases) {
    SupervisorParams<S> p;
    c.mutate(p, nan);
    const Status st = p.validate();
    ASSERT_FALSE(st.ok()) << c.field;
    EXPECT_NE(std::string(st.error).find(c.field), std::string::npos) << st.error;
  }
}

TYPED_TEST(SupervisorTyped, DisabledSendsZeroTorque) {
  using S = TypeParam;
  Rig<S> r;
  ASSERT_TRUE(r.p.validate().ok());
  for (int k = 0; k < 10; ++k) EXPECT_EQ(double(r.step(50).torque), 0.0);
  EXPECT_EQ(r.s.mode, SupervisorMode::kDisabled);
}

TYPED_TEST(SupervisorTyped, TorqueRateLimitRampsAStepAtRateTimesDt) {
  using S = TypeParam;
  Rig<S> r;
  r.start();
  // 2000 N m/s * 0.01 s = 20 N m per step: 0 -> 20 -> 40 -> 50
  Command<S> c = r.step(50);  // first sample: dt = nominal_dt = 0.01
  EXPECT_NEAR(double(c.torque), 20.0, 1e-4);
  EXPECT_TRUE(c.faults & kFaultTorqueRateLimited);
  EXPECT_NEAR(double(r.step(50).torque), 40.0, 1e-4);
  c = r.step(50);
  EXPECT_NEAR(double(c.torque), 50.0, 1e-4);
  EXPECT_FALSE(c.faults & kFaultTorqueRateLimited);
  // a sample 5 ms after the last one (t = 0.02 s) is still one call: 20 N m, not 10 N m
  Sample<S> in = r.sample(0);
  in.t = S(0.025);
  in.seq = 3;
  Command<S> p;
  p.torque = S(0);
  c = supervise(r.p, r.s, in, p);
  EXPECT_NEAR(double(c.torque), 30.0, 1e-3);
  // the extremes of the rate: 10 Hz and 10 kHz are valid periods, 9 Hz and 11 kHz are not
  SupervisorParams<S> q;
  q.nominal_dt = S(0.1);
  EXPECT_TRUE(q.validate().ok());
  q.nominal_dt = S(1e-4);
  EXPECT_TRUE(q.validate().ok());
  q.nominal_dt = S(1.0 / 9);
  EXPECT_FALSE(q.validate().ok());
  q.nominal_dt = S(1.0 / 11000);
  EXPECT_FALSE(q.validate().ok());
}

TYPED_TEST(SupervisorTyped, TorqueLimitClampsHugeProposedTorques) {
  using S = TypeParam;
  Rig<S> r;
  r.start();
  Command<S> c;
  for (int k = 0; k < 10; ++k) c = r.step(1e30);
  EXPECT_EQ(double(c.torque), 110.0);
  EXPECT_TRUE(c.faults & kFaultTorqueLimited);
  for (int k = 0; k < 15; ++k) c = r.step(-1e30);
  EXPECT_EQ(double(c.torque), -110.0);
}

TYPED_TEST(SupervisorTyped, VelocityLimitRemovesAcceleratingTorqueAndBrakes) {
  using S = TypeParam;
  {
    Rig<S> r;
    r.theta = 1.0;
    r.start();
    // omega 12 > 10 rad/s: +30 N m (accelerating) removed, braking 5 * (12 - 10) = 10 N m
    const Command<S> c = r.step(30, 12.0);
    EXPECT_NEAR(double(c.torque), -10.0, 1e-4);
    EXPECT_TRUE(c.faults & kFaultVelocityLimit);
    EXPECT_TRUE(c.faults & kFaultLimitViolation);
  }
  {
    Rig<S> r;
    r.theta = 1.0;
    r.start();
    // torque already opposing the motion is kept and the braking added: -8 - 10 = -18
    EXPECT_NEAR(double(r.step(-8, 12.0).torque), -18.0, 1e-4);
  }
  {
    Rig<S> r;
    r.theta = 1.0;
    r.start();
    EXPECT_NEAR(double(r.step(-30, -12.0).torque), 10.0, 1e-4);  // mirror image
  }
  {
    Rig<S> r;
    r.theta = 1.0;
    r.start();
    const Command<S> c = r.step(7, 9.0);  // below the limit: untouched
    EXPECT_NEAR(double(c.torque), 7.0, 1e-5);
    EXPECT_FALSE(c.faults & kFaultVelocityLimit);
  }
}

// One fresh supervisor step at angle theta (rad) with proposed torque and velocity: the target.
template <typename S>
double soft_target(double theta, double torque, double omega = 0.0) {
  Rig<S> r;
  r.theta = theta;
  r.p.torque_rate_limit = S(1e6);  // look at the limit law, not the ramp
  r.start();
  const Command<S> c = r.step(torque, omega);
  EXPECT_TRUE(c.faults & kFaultAngleLimit);
  EXPECT_NEAR(double(c.torque), double(r.s.target), 1e-4);
  return double(c.torque);
}

TYPED_TEST(SupervisorTyped, SoftLimitRestoringTorqueByHandAtTheExtensionStop) {
  using S = TypeParam;
  // zone: -5..0 deg. At -2 deg the penetration is 2 deg = 0.034907 rad.
  const double pen = 2 * kDeg, k = 200, zone = 5 * kDeg;
  EXPECT_NEAR(soft_target<S>(-2 * kDeg, 0), k * pen, 1e-4);  // 6.981 N m, pushing into flexion
  // torque toward the stop is attenuated by 1 - pen/zone = 0.6, then the restoring torque added
  EXPECT_NEAR(soft_target<S>(-2 * kDeg, -10), -10 * (1 - pen / zone) + k * pen, 1e-4);
  // torque away from the stop is kept
  EXPECT_NEAR(soft_target<S>(-2 * kDeg, 10), 10 + k * pen, 1e-4);
  // moving toward the stop at 0.3 rad/s: + soft_damping * 0.3
  EXPECT_NEAR(soft_target<S>(-2 * kDeg, 0, -0.3), k * pen + 2 * 0.3, 1e-4);
}

TYPED_TEST(SupervisorTyped, SoftLimitRestoringTorqueByHandAtTheFlexionStop) {
  using S = TypeParam;
  const double pen = 3 * kDeg, k = 200, zone = 5 * kDeg;  // 118 deg: 3 deg into the 115..120 zone
  EXPECT_NEAR(soft_target<S>(118 * kDeg, 0), -k * pen, 1e-4);
  EXPECT_NEAR(soft_target<S>(118 * kDeg, 20), 20 * (1 - pen / zone) - k * pen, 1e-4);
  EXPECT_NEAR(soft_target<S>(118 * kDeg, 0, 0.3), -k * pen - 2 * 0.3, 1e-4);
}

TYPED_TEST(SupervisorTyped, BeyondTheHardStopNoTorquePushesFurtherIn) {
  using S = TypeParam;
  // -7 deg: 7 deg into the zone, beyond the -5 deg stop (but within the 10 deg plausibility margin)
  EXPECT_NEAR(soft_target<S>(-7 * kDeg, -100), 200 * 7 * kDeg, 1e-4);
  EXPECT_NEAR(soft_target<S>(123 * kDeg, 100), -200 * 8 * kDeg, 1e-4);
}

TYPED_TEST(SupervisorTyped, ThermalFoldbackAtTheHandComputedTimeAndRelease) {
  using S = TypeParam;
  Rig<S> r;
  r.p.torque_limit = S(200);  // above the continuous torque 110.1 N m, so the i^2 t model matters
  r.start();
  const double ktn = 0.1273 * 50, ic2 = 17.3 * 17.3, i2 = (200 / ktn) * (200 / ktn), tau = 30;
  // x(t) = i^2 (1 - exp(-t / tau)) reaches I_cont^2 at t* = -tau ln(1 - I_cont^2 / i^2) = 10.83 s
  // (the 10-step ramp to 200 N m delays it by ~0.05 s)
  const double t_star = -tau * std::log(1 - ic2 / i2);
  EXPECT_NEAR(t_star, 10.83, 0.01);
  double t_fold = -1;
  Command<S> c;
  for (int k = 0; k < 1500; ++k) {
    c = r.step(200);
    if (t_fold < 0 && (c.faults & kFaultThermalLimit)) t_fold = k * 0.01;
  }
  EXPECT_NEAR(t_fold, t_star + 0.05, 0.03);
  auto log = drain(r.s);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0].kind, FaultLogKind::kThermal);
  EXPECT_NEAR(double(log[0].value), ic2, 0.5);
  // folded back: the torque settles at the continuous rating Kt * N * I_cont = 110.13 N m
  for (int k = 0; k < 3000; ++k) c = r.step(200);
  EXPECT_NEAR(double(c.torque), ktn * 17.3, 1e-3);
  EXPECT_TRUE(c.faults & kFaultThermalLimit);
  EXPECT_LE(double(r.s.i2), ic2 * 1.02);
  // zero torque: the estimate decays and the foldback ends below 0.9 I_cont^2, after
  // tau * ln(x0 / (0.9 I_cont^2)) (x0 slightly above I_cont^2: a bit more than 3.16 s)
  const double x0 = double(r.s.i2);
  double t_rel = -1;
  for (int k = 0; k < 600; ++k) {
    c = r.step(0);
    if (t_rel < 0 && !(c.faults & kFaultThermalLimit)) t_rel = (k + 1) * 0.01;
  }
  EXPECT_NEAR(t_rel, tau * std::log(x0 / (0.9 * ic2)), 0.05);
}

TYPED_TEST(SupervisorTyped, NonFiniteEncoderHoldsThenLatchesIntoTheSafeState) {
  using S = TypeParam;
  Rig<S> r;
  r.p.fault_latch_time = S(0.025);
  r.start();
  Command<S> c;
  for (int k = 0; k < 5; ++k) c = r.step(30);
  ASSERT_NEAR(double(c.torque), 30.0, 1e-4);
  r.theta = std::numeric_limits<double>::quiet_NaN();
  // two samples: transient, the last torque is held
  for (int k = 0; k < 2; ++k) {
    c = r.step(30);
    EXPECT_TRUE(c.faults & kFaultNonFiniteInput);
    EXPECT_FALSE(c.faults & kFaultSafeState);
    EXPECT_NEAR(double(c.torque), 30.0, 1e-4);
  }
  // third: 0.03 s > 0.025 s -> latched; no trusted velocity, so the safe torque is 0, ramped
  c = r.step(30);
  EXPECT_TRUE(c.faults & kFaultSafeState);
  EXPECT_EQ(r.s.mode, SupervisorMode::kFaulted);
  EXPECT_EQ(r.s.latched_cause, std::uint32_t(kFaultNonFiniteInput));
  EXPECT_NEAR(double(c.torque), 10.0, 1e-4);
  EXPECT_NEAR(double(r.step(30).torque), 0.0, 1e-4);
  // the encoder returns: still latched (damping, -2 N m s/rad * 1 rad/s), the controller is ignored
  r.theta = 0.5;
  for (int k = 0; k < 5; ++k) c = r.step(30, 1.0);
  EXPECT_NEAR(double(c.torque), -2.0, 1e-4);
  EXPECT_EQ(r.s.mode, SupervisorMode::kFaulted);
  const auto log = drain(r.s);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[0].kind, FaultLogKind::kRaised);
  EXPECT_EQ(log[0].cause, std::uint32_t(kFaultNonFiniteInput));
  EXPECT_EQ(log[0].seq, 5u);
  EXPECT_TRUE(std::isnan(double(log[0].value)));
  EXPECT_EQ(log[1].kind, FaultLogKind::kLatched);
  EXPECT_EQ(log[1].seq, 7u);
  EXPECT_NEAR(double(log[1].t), 0.07, 1e-6);
}

TYPED_TEST(SupervisorTyped, OutOfRangeEncoderValuesAreFaults) {
  using S = TypeParam;
  {
    Rig<S> r;
    r.theta = 131 * kDeg;  // beyond 120 + 10 deg
    r.start();
    EXPECT_TRUE(r.step(0).faults & kFaultInputOutOfRange);
  }
  {
    Rig<S> r;
    r.theta = -16 * kDeg;
    r.start();
    EXPECT_TRUE(r.step(0).faults & kFaultInputOutOfRange);
  }
  {
    Rig<S> r;
    r.start();
    EXPECT_TRUE(r.step(0, 31.0).faults & kFaultInputOutOfRange);  // 31 rad/s > 30 plausible
  }
  {
    Rig<S> r;
    r.theta = 128 * kDeg;  // beyond the stop but within the margin: a limit, not a sensor fault
    r.start();
    const Command<S> c = r.step(0);
    EXPECT_FALSE(c.faults & kFaultInputOutOfRange);
    EXPECT_TRUE(c.faults & kFaultAngleLimit);
  }
}

TYPED_TEST(SupervisorTyped, SpikeIsASensorJumpAndHeldNotLatched) {
  using S = TypeParam;
  Rig<S> r;
  r.start();
  for (int k = 0; k < 3; ++k) (void)r.step(10);
  // 0.5 rad in 10 ms: 50 rad/s > 30 rad/s plausible (+ 1 deg tolerance)
  r.theta += 0.5;
  Command<S> c = r.step(-50);
  EXPECT_TRUE(c.faults & kFaultSensorJump);
  EXPECT_NEAR(double(c.torque), 10.0, 1e-4);  // held
  r.theta -= 0.5;
  c = r.step(10);
  EXPECT_EQ(c.faults & kSupervisorLatching, 0u);
  EXPECT_EQ(r.s.mode, SupervisorMode::kActive);
  // velocity changes: plausible up to accel_plausible * dt + tolerance = 5000 * 0.01 + 1 = 51 rad/s
  (void)r.step(10, -25.0);
  c = r.step(10, 25.0);
  EXPECT_FALSE(c.faults & kFaultSensorJump);  // 50 < 51 rad/s per step
  c = r.step(10, -28.0);                      // 53 > 51
  EXPECT_TRUE(c.faults & kFaultSensorJump);
}

TYPED_TEST(SupervisorTyped, FrozenEncoderIsDetectedAfterFrozenTime) {
  using S = TypeParam;
  Rig<S> r;
  r.start();
  Command<S> c;
  // velocity says 2 rad/s, the angle never changes (the rig integrates omega unless told otherwise)
  int first = -1;
  for (int k = 0; k < 12; ++k) {
    Sample<S> in = r.sample(2.0);
    c = r.run(in, 5);
    if (first < 0 && (c.faults & kFaultSensorFrozen)) first = k;
  }
  // the first sample has no predecessor; frozen_timer grows 0.01 s per sample after it and must
  // exceed 0.05 s: sample 6 (float rounding may make it sample 5)
  EXPECT_GE(first, 5);
  EXPECT_LE(first, 6);
  // and a legitimately resting joint (velocity 0) is not frozen
  Rig<S> rest;
  rest.start();
  for (int k = 0; k < 50; ++k) EXPECT_FALSE(rest.step(5).faults & kFaultSensorFrozen);
  // nor a joint at constant speed whose velocity reading is bit-identical but consistent
  Rig<S> cruise;
  cruise.start();
  for (int k = 0; k < 50; ++k) EXPECT_FALSE(cruise.step(5, 2.0).faults & kFaultSensorFrozen);
  // a velocity stuck at 1 rad/s while the angle moves at 3 rad/s is frozen
  Rig<S> v;
  v.start();
  bool seen = false;
  for (int k = 0; k < 12; ++k) {
    Sample<S> in = v.sample(1.0);
    v.theta += 3.0 * v.dt;
    seen = seen || (v.run(in, 5).faults & kFaultSensorFrozen);
  }
  EXPECT_TRUE(seen);
}

TYPED_TEST(SupervisorTyped, RepeatedReversedMissingAndLateSamples) {
  using S = TypeParam;
  Rig<S> r;
  r.p.fault_latch_time = S(0.1);  // four faulty samples in a row below: flagged, not latched
  r.start();
  for (int k = 0; k < 5; ++k) (void)r.step(10);
  Command<S> p;
  p.torque = S(40);
  Sample<S> in = r.sample(0);
  in.t = S(0.04);  // same as the last sample
  in.seq = 4;
  Command<S> c = supervise(r.p, r.s, in, p);
  EXPECT_TRUE(c.faults & kFaultTimeNonMonotonic);
  EXPECT_NEAR(double(c.torque), 10.0, 1e-4);  // unusable: held
  in.t = S(0.01);                              // reversed
  in.seq = 99;
  c = supervise(r.p, r.s, in, p);
  EXPECT_TRUE(c.faults & kFaultTimeNonMonotonic);
  EXPECT_NEAR(double(r.s.dt), 0.01, 1e-7);  // nominal_dt where the timestamp is unusable
  // sequence numbers 5, 6 missing: stale, but the sample is usable (the command moves)
  in.t = S(0.05);
  in.seq = 7;
  c = supervise(r.p, r.s, in, p);
  EXPECT_TRUE(c.faults & kFaultStaleInput);
  EXPECT_NEAR(double(c.torque), 30.0, 1e-3);
  EXPECT_EQ(r.s.log.size(), 2u);  // raised: non-monotonic, then stale
  // a 200 ms gap: stale; the gap is longer than fault_latch_time (0.1 s), so the fault latches in
  // this sample, and the step is still one period's, 20 N m (towards the damping safe state, 0 N m)
  in.t = S(0.25);
  in.seq = 8;
  p.torque = S(-110);
  c = supervise(r.p, r.s, in, p);
  EXPECT_TRUE(c.faults & kFaultStaleInput);
  EXPECT_EQ(r.s.mode, SupervisorMode::kFaulted);
  EXPECT_NEAR(double(r.s.elapsed), 0.2, 1e-5);
  EXPECT_NEAR(double(c.torque), 30.0 - 20.0, 1e-3);
}

TYPED_TEST(SupervisorTyped, AGarbageFutureTimestampLatchesAndAClearReAnchorsTheClock) {
  using S = TypeParam;
  Rig<S> r;
  r.start();
  for (int k = 0; k < 5; ++k) (void)r.step(10);
  Sample<S> in = r.sample(0);
  in.t = S(1e6);  // one corrupt timestamp far ahead: stale, accepted as the newest time
  Command<S> p;
  p.torque = S(10);
  EXPECT_TRUE(supervise(r.p, r.s, in, p).faults & kFaultStaleInput);
  ++r.i;
  // every true sample now looks reversed: held, then latched
  Command<S> c;
  for (int k = 0; k < 10; ++k) c = r.step(10);
  EXPECT_TRUE(c.faults & kFaultTimeNonMonotonic);
  EXPECT_EQ(r.s.mode, SupervisorMode::kFaulted);
  // a clear re-anchors the clock at the next sample and is granted; then enable and run again
  supervisor_request_clear(r.s);
  c = r.step(10);
  EXPECT_EQ(r.s.mode, SupervisorMode::kDisabled);
  EXPECT_EQ(c.faults & kSupervisorLatching, 0u);
  supervisor_enable(r.s);
  for (int k = 0; k < 5; ++k) c = r.step(10);
  EXPECT_EQ(c.faults & kSupervisorLatching, 0u);
  EXPECT_NEAR(double(c.torque), 10.0, 1e-4);
}

TYPED_TEST(SupervisorTyped, NonFiniteProposedTorqueIsHeldThenLatches) {
  using S = TypeParam;
  Rig<S> r;
  r.p.fault_latch_time = S(0.025);
  r.start();
  for (int k = 0; k < 3; ++k) (void)r.step(12);
  Command<S> c = r.step(std::numeric_limits<double>::quiet_NaN());
  EXPECT_TRUE(c.faults & kFaultNonFiniteOutput);
  EXPECT_NEAR(double(c.torque), 12.0, 1e-4);
  c = r.step(std::numeric_limits<double>::infinity());
  EXPECT_NEAR(double(c.torque), 12.0, 1e-4);
  c = r.step(-std::numeric_limits<double>::infinity());
  EXPECT_EQ(r.s.mode, SupervisorMode::kFaulted);
  EXPECT_EQ(r.s.latched_cause, std::uint32_t(kFaultNonFiniteOutput));
  EXPECT_NEAR(double(c.torque), 0.0, 1e-4);  // damping at rest: 0
}

TYPED_TEST(SupervisorTyped, SafeStatesByHand) {
  using S = TypeParam;
  {  // damping: -2 N m s/rad * 3 rad/s
    Rig<S> r;
    r.start();
    supervisor_latch(r.p, r.s, kFaultLoadCellStuck, S(0), 0u, S(0));
    EXPECT_NEAR(double(r.step(50, 3.0).torque), -6.0, 1e-4);
    // 12 rad/s: -24 capped at safe_torque_limit -20, then the velocity limit brakes 5 * (12 - 10):
    // -30, reached from -6 at 20 N m per step
    EXPECT_NEAR(double(r.step(50, 12.0).torque), -26.0, 1e-4);
    EXPECT_NEAR(double(r.step(50, 12.0).torque), -30.0, 1e-4);
  }
  {  // hold at the angle of the latch with limited stiffness
    Rig<S> r;
    r.p.safe_state = SafeState::kHold;
    r.p.hold_stiffness = S(300);
    r.start();
    (void)r.step(0);
    supervisor_latch(r.p, r.s, kFaultLoadCellStuck, S(0), 0u, S(0));
    EXPECT_NEAR(double(r.s.hold_angle), 0.5, 1e-6);
    r.theta = 0.51;  // 300 N m/rad * (0.5 - 0.51) = -3 N m
    EXPECT_NEAR(double(r.step(50).torque), -3.0, 1e-3);
    r.theta = 0.6;  // -30 N m -> -20 (safe_torque_limit)
    Command<S> c = r.step(50);
    EXPECT_NEAR(double(c.torque), -20.0, 1e-4);
    c = r.step(50, 0.5);  // - hold_damping * 0.5 = -1 more, still capped
    EXPECT_NEAR(double(c.torque), -20.0, 1e-4);
  }
  {  // zero torque, no soft limits even inside a zone
    Rig<S> r;
    r.p.safe_state = SafeState::kZeroTorque;
    r.theta = -3 * kDeg;
    r.start();
    supervisor_latch(r.p, r.s, kFaultLoadCellStuck, S(0), 0u, S(0));
    const Command<S> c = r.step(50, 2.0);
    EXPECT_EQ(double(c.torque), 0.0);
    EXPECT_TRUE(c.faults & kFaultSafeState);
  }
  {  // damping keeps the soft limits: at -2 deg at rest, 200 * 2 deg
    Rig<S> r;
    r.theta = -2 * kDeg;
    r.start();
    supervisor_latch(r.p, r.s, kFaultLoadCellStuck, S(0), 0u, S(0));
    EXPECT_NEAR(double(r.step(50).torque), 200 * 2 * kDeg, 1e-4);
  }
}

TYPED_TEST(SupervisorTyped, EstopWinsAtOnceAndStaysLatchedUntilReleasedAndCleared) {
  using S = TypeParam;
  Rig<S> r;
  r.start();
  Command<S> c;
  for (int k = 0; k < 6; ++k) c = r.step(100);
  ASSERT_NEAR(double(c.torque), 100.0, 1e-4);
  c = r.step(100, 0.0, true);
  EXPECT_EQ(double(c.torque), 0.0);  // the one step allowed beyond the rate limit
  EXPECT_TRUE(c.faults & kFaultEstop);
  EXPECT_TRUE(c.faults & kFaultSafeState);
  EXPECT_EQ(r.s.mode, SupervisorMode::kEstop);
  // released: still latched
  for (int k = 0; k < 5; ++k) EXPECT_EQ(double(r.step(100).torque), 0.0);
  // clear refused while pressed
  supervisor_request_clear(r.s);
  EXPECT_EQ(double(r.step(100, 0.0, true).torque), 0.0);
  EXPECT_EQ(r.s.mode, SupervisorMode::kEstop);
  // released + clear: disabled (not active); enabling ramps again
  supervisor_request_clear(r.s);
  EXPECT_EQ(double(r.step(100).torque), 0.0);
  EXPECT_EQ(r.s.mode, SupervisorMode::kDisabled);
  supervisor_enable(r.s);
  EXPECT_NEAR(double(r.step(100).torque), 20.0, 1e-4);
  const auto log = drain(r.s);
  ASSERT_EQ(log.size(), 3u);
  EXPECT_EQ(log[0].kind, FaultLogKind::kEstop);
  EXPECT_NEAR(double(log[0].value), 100.0, 1e-4);  // the torque it cut
  EXPECT_EQ(log[1].kind, FaultLogKind::kClearRefused);
  EXPECT_EQ(log[2].kind, FaultLogKind::kCleared);
}

TYPED_TEST(SupervisorTyped, EstopBeatsALatchedFaultAndEnableDoesNotUnlatch) {
  using S = TypeParam;
  Rig<S> r;
  r.p.estop_action = EstopAction::kSafeState;
  r.start();
  for (int k = 0; k < 6; ++k) (void)r.step(100);
  // estop with safe-state action: zero at once, then damping (-2 * 8 = -16) ramped in from zero
  Command<S> c = r.step(100, 8.0, true);
  EXPECT_NEAR(double(c.torque), -16.0, 1e-4);
  supervisor_latch(r.p, r.s, kFaultLoadCellStuck, S(0), 0u, S(0));
  EXPECT_EQ(r.s.mode, SupervisorMode::kEstop);
  supervisor_enable(r.s);
  EXPECT_EQ(r.s.mode, SupervisorMode::kEstop);
}

TYPED_TEST(SupervisorTyped, SoftStartAndFadeOutRampTheScaleLinearly) {
  using S = TypeParam;
  Rig<S> r;
  r.p.soft_start_time = S(1);
  r.p.fade_out_time = S(0.5);
  r.start();
  Command<S> c;
  for (int k = 1; k <= 50; ++k) c = r.step(10);
  EXPECT_NEAR(double(c.torque), 5.0, 1e-3);  // 0.5 s of 1 s
  EXPECT_EQ(r.s.mode, SupervisorMode::kSoftStart);
  for (int k = 0; k < 51; ++k) c = r.step(10);
  EXPECT_NEAR(double(c.torque), 10.0, 1e-3);
  EXPECT_EQ(r.s.mode, SupervisorMode::kActive);
  supervisor_disable(r.s);
  for (int k = 1; k <= 25; ++k) c = r.step(10);
  EXPECT_NEAR(double(c.torque), 5.0, 1e-3);  // 0.25 s of 0.5 s
  for (int k = 0; k < 26; ++k) c = r.step(10);
  EXPECT_EQ(double(c.torque), 0.0);
  EXPECT_EQ(r.s.mode, SupervisorMode::kDisabled);
}

TYPED_TEST(SupervisorTyped, ResetKeepsTheLogAndClearsEverythingElse) {
  using S = TypeParam;
  Rig<S> r;
  r.start();
  (void)r.step(10);
  supervisor_latch(r.p, r.s, kFaultLoadCellStuck, S(0), 0u, S(0));
  EXPECT_EQ(r.s.mode, SupervisorMode::kFaulted);
  EXPECT_EQ(r.s.log.size(), 1u);
  supervisor_reset(r.s);
  EXPECT_EQ(r.s.mode, SupervisorMode::kDisabled);
  EXPECT_EQ(r.s.latched_cause, 0u);
  EXPECT_EQ(r.s.counters.steps, 0u);
  EXPECT_EQ(r.s.log.size(), 1u);
}

TYPED_TEST(SupervisorTyped, ResetWhileDrivenRampsDownAndKeepsTheThermalEstimate) {
  using S = TypeParam;
  Rig<S> r;
  r.start();
  for (int k = 0; k < 100; ++k) (void)r.step(100);
  const double i2 = double(r.s.i2);
  ASSERT_GT(i2, 0.0);
  supervisor_reset(r.s);
  EXPECT_EQ(double(r.s.i2), i2);
  // disabled after the reset: 100 N m ramps to zero at 20 N m per step, no step to zero
  EXPECT_NEAR(double(r.step(100).torque), 80.0, 1e-4);
  EXPECT_NEAR(double(r.step(100).torque), 60.0, 1e-4);
}

TEST(FaultBits, EveryBitHasANameAndTheCountMatches) {
  for (int b = 0; b < kFaultBitCount; ++b) EXPECT_STRNE(fault_name(1u << b), "unknown") << b;
  EXPECT_STREQ(fault_name(1u << kFaultBitCount), "unknown");
  EXPECT_STREQ(fault_name(kFaultSensorFrozen), "sensor_frozen");
  EXPECT_EQ(std::uint32_t(kFaultFallback), 1u << 22);
  EXPECT_EQ(std::uint32_t(kFaultLimitViolation), 1u << 15);  // the existing bits keep their values
}

TEST(FaultBits, CountersCountEveryRaisedBitOnceAndIgnoreUnknownBits) {
  FaultCounters c;
  c.record(0);
  c.record(kFaultNonFiniteInput | kFaultTorqueLimited | kFaultFallback);  // lowest, middle, highest bit
  c.record(kFaultTorqueLimited);
  c.record(0xFFFFFFFFu);  // every known bit once; bits >= kFaultBitCount are not counted (no slot)
  c.record(1u << 31);     // only an unknown bit: a faulty step, no count
  EXPECT_EQ(c.steps, 5u);
  EXPECT_EQ(c.faulty_steps, 4u);
  for (int b = 0; b < kFaultBitCount; ++b) {
    const std::uint32_t bit = 1u << b;
    const std::uint32_t expected = 1u + (bit == kFaultNonFiniteInput || bit == kFaultFallback ? 1u : 0u) +
                                   (bit == kFaultTorqueLimited ? 2u : 0u);
    EXPECT_EQ(c.count[b], expected) << fault_name(bit);
  }
}

TEST(FaultLog, FullLogDropsAndCountsNewEntries) {
  FaultLog<double, 4> log;
  FaultLogEntry<double> e;
  for (int k = 0; k < 6; ++k) {
    e.seq = static_cast<std::uint32_t>(k);
    EXPECT_EQ(log.push(e), k < 4);
  }
  EXPECT_EQ(log.dropped(), 2u);
  EXPECT_EQ(log.size(), 4u);
  for (std::uint32_t k = 0; k < 4; ++k) {
    ASSERT_TRUE(log.pop(e));
    EXPECT_EQ(e.seq, k);  // oldest first, the dropped ones are the newest
  }
  EXPECT_FALSE(log.pop(e));
}

TEST(FaultLog, ADrainingThreadSeesEveryEntryInOrderOrADropCount) {
  FaultLog<float, 64> log;
  constexpr std::uint32_t kN = 200000;
  std::vector<std::uint32_t> got;
  got.reserve(kN);
  std::atomic<bool> done{false};
  std::thread consumer([&] {
    FaultLogEntry<float> e;
    for (;;) {
      if (log.pop(e)) {
        got.push_back(e.seq);
      } else if (done.load()) {
        while (log.pop(e)) got.push_back(e.seq);
        break;
      }
    }
  });
  FaultLogEntry<float> e;
  for (std::uint32_t k = 0; k < kN; ++k) {
    e.seq = k;
    e.value = float(k);
    (void)log.push(e);
  }
  done.store(true);
  consumer.join();
  EXPECT_EQ(got.size() + log.dropped(), std::size_t(kN));
  for (std::size_t k = 1; k < got.size(); ++k) ASSERT_LT(got[k - 1], got[k]);
}

TYPED_TEST(SupervisorTyped, SuperviseDoesNotAllocate) {
  using S = TypeParam;
  Rig<S> r;
  r.p.fault_latch_time = S(0.02);
  r.start();
  test::AllocationCounter guard;
  for (int k = 0; k < 5000; ++k) {
    const double omega = 3 * std::cos(k * 0.01);
    Command<S> c;
    if (k % 700 == 0) r.theta = std::numeric_limits<double>::quiet_NaN();
    if (k % 700 == 5) r.theta = 0.5;
    c = r.step(k % 300 == 0 ? 1e9 : 40 * std::sin(k * 0.05), omega, k % 1000 == 999);
    if (k % 500 == 0) supervisor_request_clear(r.s);
    if (k % 500 == 1) supervisor_enable(r.s);
    FaultLogEntry<S> e;
    while (r.s.log.pop(e)) {
    }
  }
  EXPECT_EQ(guard.count(), 0u);
}

}  // namespace
}  // namespace tandem
