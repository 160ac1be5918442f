#include "tandem/core/clme.hpp"

#include <cmath>

#include "tandem/core/controller.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

// A small configured CLME: 2 human joints -> 1 prosthetic joint, the paper's level-gait K and k
// (converted to SI by hand here: K is unit-free, k * pi/180).
template <typename S>
ClmeParams<S> paper_level_params(KalmanGainMode mode = KalmanGainMode::kTimeVarying) {
  ClmeParams<S> p;
  p.mapping.n_human = 2;
  p.mapping.n_prosthetic = 1;
  p.mapping.K.resize(2, 4);
  p.mapping.K << S(-0.050), S(0.105), S(-0.125), S(0.012), S(18.481), S(7.911), S(-1.78), S(0.67);
  p.mapping.k.resize(2);
  p.mapping.k << deg2rad(S(21.73)), deg2rad(S(-573.82));
  p.kalman[0].order = 2;
  p.kalman[0].mode = mode;
  p.kalman[0].process_noise = S(200.0);
  p.kalman[0].R = KfMat<S>::Identity(2, 2);
  p.kalman[0].R(0, 0) = S(0.01);
  p.kalman[0].R(1, 1) = S(1.0);
  // The synthetic sine inputs below are not gait, so the paper's mapping gives angle and velocity
  // estimates that disagree far beyond R, and a reference outside the knee's range; gating and
  // bounds are tested in kalman_test.cpp.
  p.kalman[0].gate_chi2 = std::numeric_limits<S>::infinity();
  p.kalman[0].angle_min = -kPi<S>;
  p.kalman[0].angle_max = kPi<S>;
  p.joint.kp = S(50);
  p.joint.kd = S(2);
  p.joint.torque_limit = S(30);
  p.joint.transmission_ratio = S(91);
  EXPECT_TRUE(p.configure().ok());
  return p;
}

template <typename S>
Sample<S> gait_sample(int i, double dt = 0.001) {
  Sample<S> in;
  const double t = i * dt, w = 2 * 3.14159265358979 / 1.1;
  in.t = S(t);
  in.seq = static_cast<std::uint32_t>(i);
  in.human_angle[0] = S(0.35 * std::sin(w * t));
  in.human_velocity[0] = S(0.35 * w * std::cos(w * t));
  in.human_angle[1] = S(0.5 + 0.45 * std::sin(w * t + 1.0));
  in.human_velocity[1] = S(0.45 * w * std::cos(w * t + 1.0));
  in.motor_angle = S(91 * 0.3);
  return in;
}

template <typename S>
class ClmeTyped : public ::testing::Test {};
TYPED_TEST_SUITE(ClmeTyped, test::Scalars);

TYPED_TEST(ClmeTyped, RegressionIsEquationOneByHand) {
  using S = TypeParam;
  const ClmeParams<S> p = paper_level_params<S>();
  RegInVec<S> u(4);
  u << deg2rad(S(10)), deg2rad(S(20)), deg2rad(S(100)), deg2rad(S(-50));
  RegOutVec<S> y(2);
  clme_regress(p.mapping, u, y);
  // angle: -0.05*10 + 0.105*20 - 0.125*100 + 0.012*(-50) + 21.73 = 10.23 deg
  EXPECT_NEAR(double(rad2deg(y(0))), 10.23, test::tol<S>(1e-9, 1e-4));
  // velocity: 18.481*10 + 7.911*20 - 1.78*100 + 0.67*(-50) - 573.82
  //         = 184.81 + 158.22 - 178 - 33.5 - 573.82 = -442.29 deg/s
  EXPECT_NEAR(double(rad2deg(y(1))), -442.29, test::tol<S>(1e-9, 1e-3));
}

TYPED_TEST(ClmeTyped, StepDoesNotAllocate) {
  using S = TypeParam;
  for (KalmanGainMode mode : {KalmanGainMode::kTimeVarying, KalmanGainMode::kSteadyState}) {
    const ClmeParams<S> p = paper_level_params<S>(mode);
    ClmeState<S> s;
    ClmeController<S> ctl(p);
    (void)clme_step(p, s, gait_sample<S>(0));
    test::AllocationCounter guard;
    for (int i = 1; i < 2000; ++i) {
      Sample<S> in = gait_sample<S>(i);
      if (i % 500 == 0) in.human_angle[0] = std::numeric_limits<S>::quiet_NaN();  // fault paths too
      (void)clme_step(p, s, in);
      (void)ctl.step(in);
    }
    EXPECT_EQ(guard.count(), 0u);
  }
}

// clme_estimate runs the paper's shape (2 joints, orders 2/2, 1 knee) on a path with compile-time
// sizes and every other shape on the generic one. The same mapping padded to 3 observed joints
// (a third joint fixed at 0 with zero gains) takes the generic path; adding exact zeros changes no
// sum, so both paths must give bit-identical commands, faults and states, with gating, resets and
// the invalid-input paths (NaN, out of range, repeated and stale samples) exercised.
TYPED_TEST(ClmeTyped, PaperShapePathEqualsGenericPathBitForBit) {
  using S = TypeParam;
  for (const S gate : {std::numeric_limits<S>::infinity(), S(13.816)}) {
    ClmeParams<S> fixed = paper_level_params<S>();
    fixed.kalman[0].gate_chi2 = gate;
    ASSERT_TRUE(fixed.configure().ok());
    ClmeParams<S> generic = fixed;
    generic.mapping.n_human = 3;
    generic.mapping.K = RegMat<S>::Zero(2, 6);
    for (int r = 0; r < 2; ++r) {
      generic.mapping.K(r, 0) = fixed.mapping.K(r, 0);  // (phi_0, phi_1, phi_2, dphi_0, dphi_1, dphi_2)
      generic.mapping.K(r, 1) = fixed.mapping.K(r, 1);
      generic.mapping.K(r, 3) = fixed.mapping.K(r, 2);
      generic.mapping.K(r, 4) = fixed.mapping.K(r, 3);
    }
    ASSERT_TRUE(generic.configure().ok());
    ClmeState<S> sf, sg;
    int gated = 0, faulty = 0;
    for (int i = 0; i < 3000; ++i) {
      Sample<S> in = gait_sample<S>(i < 1500 ? i : i - 1);      // i = 1500 repeats a timestamp
      if (i % 700 == 350) in.human_velocity[1] = std::numeric_limits<S>::quiet_NaN();
      if (i >= 900 && i < 1200) in.human_angle[0] = S(4);      // out of range past hold_time: safe state
      if (i == 2000) in.seq += 5;                              // a gap in the sequence
      const Command<S> cf = clme_step(fixed, sf, in);
      const Command<S> cg = clme_step(generic, sg, in);
      ASSERT_EQ(cf.faults, cg.faults) << i;
      ASSERT_EQ(cf.torque, cg.torque) << i;
      ASSERT_EQ(cf.ref_angle, cg.ref_angle) << i;
      ASSERT_EQ(cf.ref_velocity, cg.ref_velocity) << i;
      ASSERT_EQ(cf.raw_angle, cg.raw_angle) << i;
      ASSERT_EQ(cf.raw_velocity, cg.raw_velocity) << i;
      for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 2; ++c) ASSERT_EQ(sf.kf[0].P(r, c), sg.kf[0].P(r, c)) << i;
      gated += (cf.faults & kFaultInnovationGated) != 0;
      faulty += cf.faults != 0;
    }
    for (int b = 0; b < kFaultBitCount; ++b) EXPECT_EQ(sf.counters.count[b], sg.counters.count[b]) << b;
    EXPECT_GT(faulty, 300);  // the fault paths ran
    if (!std::isfinite(double(gate))) EXPECT_EQ(gated, 0);
    else EXPECT_GT(gated, 0);
  }
}

TYPED_TEST(ClmeTyped, NonFiniteInputHoldsThenDecaysToSafeAndRecovers) {
  using S = TypeParam;
  ClmeParams<S> p = paper_level_params<S>();
  p.safe_angle[0] = S(0.05);
  ASSERT_TRUE(p.configure().ok());
  ClmeState<S> s, undisturbed;
  int i = 0;
  Command<S> c;
  for (; i < 3000; ++i) {
    c = clme_step(p, s, gait_sample<S>(i));
    (void)clme_step(p, undisturbed, gait_sample<S>(i));
  }
  ASSERT_EQ(c.faults & ~kFaultTorqueLimited, 0u);
  const double held = double(c.ref_angle), v0 = double(c.ref_velocity);
  // 150 ms of NaN on the hip: holding (velocity decays with velocity_hold_tau), no safe state yet
  for (int k = 0; k < 150; ++k, ++i) {
    Sample<S> in = gait_sample<S>(i);
    in.human_angle[0] = std::numeric_limits<S>::quiet_NaN();
    c = clme_step(p, s, in);
    (void)clme_step(p, undisturbed, gait_sample<S>(i));
    ASSERT_TRUE(c.faults & kFaultNonFiniteInput);
    ASSERT_FALSE(c.faults & kFaultSafeState);
    ASSERT_TRUE(std::isfinite(double(c.torque)) && std::isfinite(double(c.ref_angle)));
    ASSERT_LE(std::abs(double(c.torque)), 30.0);
  }
  // the angle moves at most v0 * tau (the integral of the decaying velocity), velocity ~ 0
  EXPECT_LE(std::abs(double(c.ref_angle) - held), std::abs(v0) * double(p.velocity_hold_tau) + 1e-4);
  EXPECT_LT(std::abs(double(c.ref_velocity)), std::abs(v0) * 1e-3 + 1e-6);
  // then 3 s of Inf: safe state, approaching 0.05 rad
  for (int k = 0; k < 3000; ++k, ++i) {
    Sample<S> in = gait_sample<S>(i);
    in.human_velocity[1] = std::numeric_limits<S>::infinity();
    c = clme_step(p, s, in);
    (void)clme_step(p, undisturbed, gait_sample<S>(i));
    ASSERT_TRUE(std::isfinite(double(c.ref_angle)));
  }
  EXPECT_TRUE(c.faults & kFaultSafeState);
  EXPECT_NEAR(double(c.ref_angle), 0.05, 0.01);
  // valid samples return: the fault clears and the estimate re-joins the undisturbed filter's
  Command<S> u;
  for (int k = 0; k < 3000; ++k, ++i) {
    c = clme_step(p, s, gait_sample<S>(i));
    u = clme_step(p, undisturbed, gait_sample<S>(i));
  }
  EXPECT_EQ(c.faults & ~(kFaultTorqueLimited), 0u);
  EXPECT_NEAR(double(c.ref_angle), double(u.ref_angle), 1e-3);
  EXPECT_NEAR(double(c.ref_velocity), double(u.ref_velocity), 1e-2);
  EXPECT_EQ(s.counters.count[0], 3150u);  // every invalid sample was counted
}

TYPED_TEST(ClmeTyped, OutOfRangeRepeatedAndStaleSamplesAreFlagged) {
  using S = TypeParam;
  const ClmeParams<S> p = paper_level_params<S>();
  ClmeState<S> s;
  for (int i = 0; i < 100; ++i) (void)clme_step(p, s, gait_sample<S>(i));
  Sample<S> in = gait_sample<S>(100);
  in.human_angle[1] = S(10);  // 573 deg
  EXPECT_TRUE(clme_step(p, s, in).faults & kFaultInputOutOfRange);
  in = gait_sample<S>(100);
  in.human_velocity[0] = S(1e6);
  EXPECT_TRUE(clme_step(p, s, in).faults & kFaultInputOutOfRange);
  in = gait_sample<S>(101);
  (void)clme_step(p, s, in);
  Command<S> c = clme_step(p, s, in);  // same timestamp again
  EXPECT_TRUE(c.faults & kFaultTimeNonMonotonic);
  in = gait_sample<S>(50);  // time going backwards
  EXPECT_TRUE(clme_step(p, s, in).faults & kFaultTimeNonMonotonic);
  in = gait_sample<S>(300);  // 199 ms gap, missing sequence numbers
  c = clme_step(p, s, in);
  EXPECT_TRUE(c.faults & kFaultStaleInput);
  EXPECT_TRUE(std::isfinite(double(c.torque)));
}

TYPED_TEST(ClmeTyped, EstopZeroesTorque) {
  using S = TypeParam;
  const ClmeParams<S> p = paper_level_params<S>();
  ClmeState<S> s;
  Sample<S> in = gait_sample<S>(0);
  in.estop = true;
  in.motor_angle = S(0);
  const Command<S> c = clme_step(p, s, in);
  EXPECT_EQ(double(c.torque), 0.0);
  EXPECT_TRUE(c.faults & kFaultEstop);
}

// The start blend (kalman.velocity_bias.start_blend_s = T): the output angle is the raw regression
// moved linearly to the filtered angle, raw + (age / T) (filtered - raw), age the time since the
// filter's start (0 at the first sample), and the filtered angle itself from T on; the filter's state,
// its velocity output and the raw outputs are those of the same filter without the blend, bit for bit.
TYPED_TEST(ClmeTyped, TheStartBlendMovesTheAngleFromTheRawRegressionToTheFilterOverItsTime) {
  using S = TypeParam;
  ClmeParams<S> a = paper_level_params<S>(), b = paper_level_params<S>();
  for (ClmeParams<S>* p : {&a, &b}) {
    p->kalman[0].velocity_bias = true;
    p->kalman[0].bias_process_noise = S(100);
    p->kalman[0].bias_initial_sd = S(5);
  }
  b.kalman[0].start_blend = S(0.25);
  ASSERT_TRUE(a.configure().ok());
  ASSERT_TRUE(b.configure().ok());
  ClmeState<S> sa, sb;
  int blended = 0;
  for (int i = 0; i < 600; ++i) {
    const Sample<S> in = gait_sample<S>(i);
    const Command<S> ca = clme_step(a, sa, in), cb = clme_step(b, sb, in);
    ASSERT_EQ(ca.raw_angle, cb.raw_angle) << i;
    ASSERT_EQ(ca.ref_velocity, cb.ref_velocity) << i;
    ASSERT_EQ(sa.kf[0].x, sb.kf[0].x) << i;
    const S age = S(i) * S(0.001);  // every sample 1 ms after the previous one, age 0 at the first
    if (age < S(0.25)) {
      const S w = age / S(0.25);
      EXPECT_NEAR(cb.ref_angle, ca.raw_angle + w * (ca.ref_angle - ca.raw_angle), S(1e-5)) << i;
      blended += std::abs(cb.ref_angle - ca.ref_angle) > S(1e-4) ? 1 : 0;
    } else {
      EXPECT_EQ(cb.ref_angle, ca.ref_angle) << i;
    }
  }
  EXPECT_GT(blended, 200);  // the raw and filtered angles differ: the blend shows
  // a reset starts the blend again: the first output is the raw regression
  clme_reset(sb);
  const Command<S> c0 = clme_step(b, sb, gait_sample<S>(0));
  EXPECT_EQ(c0.ref_angle, c0.raw_angle);
  // without the offset state the blend is ignored: the plain filter's output
  ClmeParams<S> plain = paper_level_params<S>(), off = paper_level_params<S>();
  off.kalman[0].start_blend = S(0.25);
  ASSERT_TRUE(off.configure().ok());
  ClmeState<S> sp, so;
  for (int i = 0; i < 100; ++i) {
    const Sample<S> in = gait_sample<S>(i);
    ASSERT_EQ(clme_step(plain, sp, in).ref_angle, clme_step(off, so, in).ref_angle) << i;
  }
}

TEST(JointController, PdLawWithTransmissionAndLimit) {
  JointControllerParams<double> p;
  p.kp = 4.5 * 180 / M_PI;  // Table II, Subject 1: 4.5 N m/deg
  p.kd = 0.3 * 180 / M_PI;
  p.torque_limit = 60;
  p.transmission_ratio = 50;
  ASSERT_TRUE(p.validate().ok());
  // theta = 500 deg motor / 50 = 10 deg; theta_d = 12 deg -> 4.5 * 2 = 9 N m;
  // dtheta = 1000 deg/s / 50 = 20 deg/s; dtheta_d = 30 -> 0.3 * 10 = 3 N m. Sum 12 N m.
  const JointState<double> q = joint_from_motor(p, 500 * M_PI / 180, 1000 * M_PI / 180);
  std::uint32_t f = 0;
  EXPECT_NEAR(joint_torque(p, 12 * M_PI / 180, 30 * M_PI / 180, q, f), 12.0, 1e-12);
  EXPECT_EQ(f, 0u);
  EXPECT_DOUBLE_EQ(joint_torque(p, 40 * M_PI / 180, 0.0, q, f), 60.0);
  EXPECT_TRUE(f & kFaultTorqueLimited);
  f = 0;
  EXPECT_DOUBLE_EQ(joint_torque(p, std::nan(""), 0.0, q, f), 0.0);
  EXPECT_TRUE(f & kFaultNonFiniteInput);
  p.torque_limit = -1;
  EXPECT_FALSE(p.validate().ok());
}

}  // namespace
}  // namespace tandem
