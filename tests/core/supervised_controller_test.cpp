// The fallback chain (SupervisedController): switching rules, bumpless transitions, last resort
// safe state, with test-double controllers and with CLME as the primary.
#include "tandem/core/supervised_controller.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "test_util.hpp"

namespace tandem {
namespace {

// A controller whose next command the test sets; counts steps and resets.
template <typename S>
class FakeController final : public Controller<S> {
 public:
  const char* name() const override { return "fake"; }
  void reset() override { ++resets; }
  Command<S> step(const Sample<S>&) override {
    ++steps;
    Command<S> c;
    c.torque = torque;
    c.faults = faults;
    counters_.record(c.faults);
    return c;
  }
  const FaultCounters& counters() const override { return counters_; }
  S torque = S(0);
  std::uint32_t faults = 0;
  int steps = 0;
  int resets = 0;

 private:
  FaultCounters counters_;
};

// A damping controller (-b * joint velocity), the kind of simple fallback a chain ends with.
template <typename S>
class DampingController final : public Controller<S> {
 public:
  explicit DampingController(S gear) : gear_(gear) {}
  const char* name() const override { return "damping"; }
  void reset() override {}
  Command<S> step(const Sample<S>& in) override {
    Command<S> c;
    c.torque = -S(3) * in.motor_velocity / gear_;
    counters_.record(c.faults);
    return c;
  }
  const FaultCounters& counters() const override { return counters_; }

 private:
  S gear_;
  FaultCounters counters_;
};

template <typename S>
Sample<S> sample_at(int i, double theta = 0.5, double omega = 0.0) {
  Sample<S> in;
  in.t = S(i * 0.01);
  in.seq = static_cast<std::uint32_t>(i);
  in.motor_angle = S(50 * theta);
  in.motor_velocity = S(50 * omega);
  return in;
}

template <typename S>
SupervisorParams<S> quick_params() {
  SupervisorParams<S> p;
  p.soft_start_time = S(0);
  return p;
}

template <typename S>
class ChainTyped : public ::testing::Test {};
TYPED_TEST_SUITE(ChainTyped, test::Scalars);

TYPED_TEST(ChainTyped, PersistentInputFaultSwitchesToTheFallbackBumplessly) {
  using S = TypeParam;
  FakeController<S> primary, fallback;
  primary.torque = S(30);
  fallback.torque = S(10);
  Controller<S>* chain[] = {&primary, &fallback};
  SupervisedController<S> sc;
  ASSERT_TRUE(sc.configure(quick_params<S>(), FallbackParams<S>{}, chain, 2).ok());
  sc.enable();
  int i = 0;
  Command<S> c;
  for (; i < 10; ++i) c = sc.step(sample_at<S>(i));
  ASSERT_NEAR(double(c.torque), 30.0, 1e-4);
  ASSERT_EQ(sc.active(), 0);
  // the primary's inputs fail: it still proposes 30 N m (held), flagged; switch after > 0.1 s
  primary.faults = kFaultNonFiniteInput;
  int switched_after = -1;
  for (int k = 0; k < 20 && switched_after < 0; ++k, ++i) {
    c = sc.step(sample_at<S>(i));
    EXPECT_NEAR(double(c.torque), 30.0, 1e-4);
    if (sc.active() == 1) switched_after = k + 1;
  }
  // 0.01 s per faulty step must exceed 0.1 s: 11 steps (10 when float rounds 0.1 upward)
  EXPECT_GE(switched_after, 10);
  EXPECT_LE(switched_after, 11);
  // bumpless: the first command after the switch carries the 20 N m offset (30 N m, no step), then
  // the offset decays at 200 N m/s = 2 N m per step: 30 -> 10 in 10 more steps
  double prev = double(c.torque);
  for (int k = 0; k < 11; ++k, ++i) {
    c = sc.step(sample_at<S>(i));
    EXPECT_NEAR(prev - double(c.torque), k == 0 ? 0.0 : 2.0, 1e-3) << k;
    EXPECT_TRUE(c.faults & kFaultFallback);
    prev = double(c.torque);
  }
  EXPECT_NEAR(double(c.torque), 10.0, 1e-3);
  EXPECT_EQ(double(sc.transition_offset()), 0.0);
  FaultLogEntry<S> e;
  ASSERT_TRUE(sc.supervisor().log.pop(e));
  EXPECT_EQ(e.kind, FaultLogKind::kFallback);
  EXPECT_EQ(e.cause, std::uint32_t(kFaultNonFiniteInput));
  EXPECT_EQ(double(e.value), 1.0);
  // never switches back by itself; reset() returns to the primary
  primary.faults = 0;
  for (int k = 0; k < 50; ++k, ++i) c = sc.step(sample_at<S>(i));
  EXPECT_EQ(sc.active(), 1);
  sc.reset();
  EXPECT_EQ(sc.active(), 0);
  EXPECT_EQ(primary.resets, 2);  // configure() and reset()
}

TYPED_TEST(ChainTyped, ShortFaultBurstsDoNotSwitch) {
  using S = TypeParam;
  FakeController<S> primary, fallback;
  Controller<S>* chain[] = {&primary, &fallback};
  SupervisedController<S> sc;
  ASSERT_TRUE(sc.configure(quick_params<S>(), FallbackParams<S>{}, chain, 2).ok());
  sc.enable();
  for (int i = 0; i < 1000; ++i) {
    primary.faults = (i % 10 < 8) ? std::uint32_t(kFaultHipJump) : 0u;  // 80 ms bursts, then clean
    (void)sc.step(sample_at<S>(i));
  }
  EXPECT_EQ(sc.active(), 0);
  // bits outside the mask never count
  primary.faults = kFaultTorqueLimited | kFaultInnovationGated | kFaultSpeedLimited;
  for (int i = 1000; i < 1100; ++i) (void)sc.step(sample_at<S>(i));
  EXPECT_EQ(sc.active(), 0);
}

TYPED_TEST(ChainTyped, SkipsAFailingFallbackAndEndsInTheSafeState) {
  using S = TypeParam;
  FakeController<S> a, b, c3;
  a.torque = S(20);
  b.faults = kFaultLoadCellStuck;  // the first fallback is unhealthy too
  c3.torque = S(5);
  Controller<S>* chain[] = {&a, &b, &c3};
  SupervisedController<S> sc;
  ASSERT_TRUE(sc.configure(quick_params<S>(), FallbackParams<S>{}, chain, 3).ok());
  sc.enable();
  int i = 0;
  for (; i < 5; ++i) (void)sc.step(sample_at<S>(i));
  a.faults = kFaultHeelStrikeMissing;
  for (int k = 0; k < 15; ++k, ++i) (void)sc.step(sample_at<S>(i));
  EXPECT_EQ(sc.active(), 2);
  // the last one fails as well: the supervisor's safe state (damping), cause logged
  c3.faults = kFaultStaleInput;
  Command<S> out;
  for (int k = 0; k < 15; ++k, ++i) {
    out = sc.step(sample_at<S>(i, 0.5 + 0.01 * (k + 1), 1.0));
  }
  EXPECT_EQ(sc.supervisor().mode, SupervisorMode::kFaulted);
  EXPECT_TRUE(sc.supervisor().latched_cause & kFaultStaleInput);
  EXPECT_TRUE(sc.supervisor().latched_cause & kFaultFallback);
  EXPECT_TRUE(out.faults & kFaultSafeState);
  EXPECT_NEAR(double(out.torque), -2.0, 1e-4);  // -safe_damping * 1 rad/s
}

// The switch between controllers commanding opposite torques, with late samples around it (12 ms:
// stale at 1 kHz, too short to latch even twice in a row), and the last resort after it, at 1 kHz:
// every step moves at most torque_rate_limit * nominal_dt = 2 N m (the offset's own decay is made
// instant here, so only the supervisor bounds the step).
TYPED_TEST(ChainTyped, SwitchAndLastResortAreRampedEvenWithLateSamples) {
  using S = TypeParam;
  FakeController<S> primary, fallback;
  primary.torque = S(90);
  fallback.torque = S(-90);
  Controller<S>* chain[] = {&primary, &fallback};
  SupervisorParams<S> sp = quick_params<S>();
  sp.nominal_dt = S(0.001);
  FallbackParams<S> fp;
  fp.transition_rate = S(1e6);
  SupervisedController<S> sc;
  ASSERT_TRUE(sc.configure(sp, fp, chain, 2).ok());
  sc.enable();
  double t = 0, prev = 0, max_step = 0;
  std::uint32_t seq = 0;
  auto step = [&](double gap) {
    t += gap;
    Sample<S> in;
    in.t = S(t);
    in.seq = seq++;
    in.motor_angle = S(50 * 0.5);
    const Command<S> c = sc.step(in);
    max_step = std::max(max_step, std::fabs(double(c.torque) - prev));
    prev = double(c.torque);
    return c;
  };
  for (int k = 0; k < 100; ++k) (void)step(0.001);
  ASSERT_NEAR(prev, 90.0, 1e-3);
  primary.faults = kFaultNonFiniteInput;
  int k = 0;
  for (; k < 200 && sc.active() == 0; ++k) (void)step(k % 10 == 9 ? 0.012 : 0.001);  // every 10th sample late
  ASSERT_EQ(sc.active(), 1);
  for (int i = 0; i < 30; ++i) (void)step(i % 3 == 0 ? 0.012 : 0.001);  // late samples during the transition
  EXPECT_EQ(sc.supervisor().mode, SupervisorMode::kActive);
  for (int i = 0; i < 100; ++i) (void)step(0.001);
  EXPECT_NEAR(prev, -90.0, 1e-3);
  // the fallback fails too: the last resort latches the safe state (damping, joint at rest: 0 N m)
  fallback.faults = kFaultLoadCellStuck;
  for (int i = 0; i < 300; ++i) (void)step(i % 7 == 0 ? 0.012 : 0.001);
  EXPECT_EQ(sc.supervisor().mode, SupervisorMode::kFaulted);
  EXPECT_NEAR(prev, 0.0, 1e-3);
  EXPECT_LE(max_step, 2.0 * (1 + test::tol<S>(1e-9, 2e-5)) + 1e-9);
  EXPECT_GT(max_step, 1.9);
}

TYPED_TEST(ChainTyped, ColdStandbyResetsTheFallbackAtTheSwitch) {
  using S = TypeParam;
  FakeController<S> a, b;
  Controller<S>* chain[] = {&a, &b};
  FallbackParams<S> fp;
  fp.hot_standby = false;
  SupervisedController<S> sc;
  ASSERT_TRUE(sc.configure(quick_params<S>(), fp, chain, 2).ok());
  sc.enable();
  int i = 0;
  for (; i < 10; ++i) (void)sc.step(sample_at<S>(i));
  EXPECT_EQ(b.steps, 0);
  const int resets_before = b.resets;
  a.faults = kFaultNonFiniteInput;
  for (int k = 0; k < 15; ++k, ++i) (void)sc.step(sample_at<S>(i));
  EXPECT_EQ(sc.active(), 1);
  EXPECT_EQ(b.resets, resets_before + 1);
  EXPECT_GT(b.steps, 0);
}

TYPED_TEST(ChainTyped, EstopWinsWhateverControllerIsActive) {
  using S = TypeParam;
  FakeController<S> a;
  a.torque = S(80);
  Controller<S>* chain[] = {&a};
  SupervisedController<S> sc;
  ASSERT_TRUE(sc.configure(quick_params<S>(), FallbackParams<S>{}, chain, 1).ok());
  sc.enable();
  for (int i = 0; i < 10; ++i) (void)sc.step(sample_at<S>(i));
  Sample<S> in = sample_at<S>(10);
  in.estop = true;
  const Command<S> c = sc.step(in);
  EXPECT_EQ(double(c.torque), 0.0);
  EXPECT_TRUE(c.faults & kFaultEstop);
  EXPECT_EQ(double(sc.step(sample_at<S>(11)).torque), 0.0);  // latched
}

TYPED_TEST(ChainTyped, ConfigureRejectsBadChainsAndUnconfiguredStepIsSafe) {
  using S = TypeParam;
  FakeController<S> a, b;
  SupervisedController<S> sc;
  Controller<S>* one[] = {&a};
  Controller<S>* twice[] = {&a, &a};
  Controller<S>* null[] = {&a, nullptr};
  Controller<S>* five[] = {&a, &b, &a, &b, &a};
  EXPECT_FALSE(sc.configure(quick_params<S>(), FallbackParams<S>{}, one, 0).ok());
  EXPECT_FALSE(sc.configure(quick_params<S>(), FallbackParams<S>{}, five, 5).ok());
  EXPECT_FALSE(sc.configure(quick_params<S>(), FallbackParams<S>{}, twice, 2).ok());
  EXPECT_FALSE(sc.configure(quick_params<S>(), FallbackParams<S>{}, null, 2).ok());
  EXPECT_FALSE(sc.configure(quick_params<S>(), FallbackParams<S>{}, nullptr, 1).ok());
  SupervisorParams<S> bad = quick_params<S>();
  bad.torque_limit = S(-1);
  EXPECT_FALSE(sc.configure(bad, FallbackParams<S>{}, one, 1).ok());
  FallbackParams<S> badf;
  badf.transition_rate = std::numeric_limits<S>::quiet_NaN();
  EXPECT_FALSE(sc.configure(quick_params<S>(), badf, one, 1).ok());
  a.torque = S(50);
  const Command<S> c = sc.step(sample_at<S>(0));
  EXPECT_EQ(double(c.torque), 0.0);
  EXPECT_TRUE(c.faults & kFaultSafeState);
}

// CLME with the paper's level-walking mapping (as in clme_test.cpp), gear 91.
template <typename S>
ClmeParams<S> clme_params() {
  ClmeParams<S> p;
  p.mapping.n_human = 2;
  p.mapping.n_prosthetic = 1;
  p.mapping.K.resize(2, 4);
  p.mapping.K << S(-0.050), S(0.105), S(-0.125), S(0.012), S(18.481), S(7.911), S(-1.78), S(0.67);
  p.mapping.k.resize(2);
  p.mapping.k << deg2rad(S(21.73)), deg2rad(S(-573.82));
  p.kalman[0].order = 2;
  p.kalman[0].process_noise = S(200.0);
  p.kalman[0].R = KfMat<S>::Identity(2, 2);
  p.kalman[0].R(0, 0) = S(0.01);
  p.kalman[0].R(1, 1) = S(1.0);
  p.kalman[0].nominal_dt = S(0.01);
  p.kalman[0].gate_chi2 = std::numeric_limits<S>::infinity();
  p.joint.kp = S(50);
  p.joint.kd = S(2);
  p.joint.torque_limit = S(30);
  p.joint.transmission_ratio = S(91);
  EXPECT_TRUE(p.configure().ok());
  return p;
}

template <typename S>
Sample<S> gait(int i) {
  Sample<S> in;
  const double t = i * 0.01, w = 2 * 3.14159265358979 / 1.1;
  in.t = S(t);
  in.seq = static_cast<std::uint32_t>(i);
  in.human_angle[0] = S(0.35 * std::sin(w * t));
  in.human_velocity[0] = S(0.35 * w * std::cos(w * t));
  in.human_angle[1] = S(0.5 + 0.45 * std::sin(w * t + 1.0));
  in.human_velocity[1] = S(0.45 * w * std::cos(w * t + 1.0));
  in.motor_angle = S(91 * 0.3);
  in.motor_velocity = S(0);
  return in;
}

TYPED_TEST(ChainTyped, ClmePrimaryFallsBackToDampingWhenTheHipSensorFails) {
  using S = TypeParam;
  ClmeController<S> clme(clme_params<S>());
  DampingController<S> damping(S(91));
  Controller<S>* chain[] = {&clme, &damping};
  SupervisorParams<S> sp = quick_params<S>();
  sp.gear_ratio = S(91);
  SupervisedController<S> sc;
  ASSERT_TRUE(sc.configure(sp, FallbackParams<S>{}, chain, 2).ok());
  sc.enable();
  int i = 0;
  Command<S> c, direct;
  ClmeController<S> reference(clme_params<S>());
  for (; i < 300; ++i) {
    c = sc.step(gait<S>(i));
    direct = reference.step(gait<S>(i));
  }
  EXPECT_EQ(sc.active(), 0);
  // unsaturated, unlimited CLME torque passes unchanged once the ramp is over
  if (!(c.faults & (kFaultTorqueRateLimited | kFaultAngleLimit))) {
    EXPECT_NEAR(double(c.torque), double(direct.torque), 1e-4);
  }
  // NaN hip from now on: CLME flags kFaultNonFiniteInput on every step
  double prev = double(c.torque);
  for (int k = 0; k < 40; ++k, ++i) {
    Sample<S> in = gait<S>(i);
    in.human_angle[0] = std::numeric_limits<S>::quiet_NaN();
    c = sc.step(in);
    ASSERT_TRUE(std::isfinite(double(c.torque)));
    ASSERT_LE(std::abs(double(c.torque) - prev), 2000 * 0.01 + 1e-3);
    prev = double(c.torque);
  }
  EXPECT_EQ(sc.active(), 1);
  for (int k = 0; k < 100; ++k, ++i) {
    Sample<S> in = gait<S>(i);
    in.human_angle[0] = std::numeric_limits<S>::quiet_NaN();
    c = sc.step(in);
  }
  EXPECT_NEAR(double(c.torque), 0.0, 1e-4);  // the damping controller at rest, offset decayed
  EXPECT_EQ(sc.supervisor().mode, SupervisorMode::kActive);
  // the chain counts the bits of what it sent: CLME's kFaultNonFiniteInput only until the switch
  EXPECT_GE(sc.counters().count[0], 10u);
  EXPECT_LE(sc.counters().count[0], 12u);
  // hot standby: CLME was stepped on every sample and saw all 140 bad ones
  EXPECT_EQ(clme.counters().count[0], 140u);
}

TYPED_TEST(ChainTyped, ChainStepDoesNotAllocate) {
  using S = TypeParam;
  ClmeController<S> clme(clme_params<S>());
  DampingController<S> damping(S(91));
  Controller<S>* chain[] = {&clme, &damping};
  SupervisorParams<S> sp = quick_params<S>();
  sp.gear_ratio = S(91);
  SupervisedController<S> sc;
  ASSERT_TRUE(sc.configure(sp, FallbackParams<S>{}, chain, 2).ok());
  sc.enable();
  (void)sc.step(gait<S>(0));
  test::AllocationCounter guard;
  for (int i = 1; i < 3000; ++i) {
    Sample<S> in = gait<S>(i);
    if (i > 1500) in.human_angle[0] = std::numeric_limits<S>::quiet_NaN();
    if (i == 2500) in.estop = true;
    (void)sc.step(in);
  }
  EXPECT_EQ(guard.count(), 0u);
  EXPECT_EQ(sc.active(), 1);
}

}  // namespace
}  // namespace tandem
