// Property tests of the safety supervisor: seeded random and adversarial streams (NaN/Inf bursts,
// spikes, frozen sensors, reversed, duplicated, jittered and late time, samples stamped late, missing
// sequence numbers, long gaps, huge and non-finite proposed torques, estop pulses,
// clear/enable/disable/reset requests), many thousands of steps each, at control rates from 50 Hz to
// 2 kHz, with the invariants of supervisor.hpp checked on every step:
//   1. the command torque is finite and |torque| <= torque_limit;
//   2. |torque - previous| <= torque_rate_limit * nominal_dt (the loop's period, never the stream's
//      timestamps), except at the onset of an estop, where |torque| <= torque_rate_limit * nominal_dt
//      from zero;
//   3. at or beyond a hard end stop (on samples the supervisor accepted) the torque never moves
//      further into the stop: torque >= min(prev + rate * dt, 0) at the extension stop (mirrored at
//      the flexion stop), and the soft-limit component always points away from the nearer stop.
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "tandem/core/supervisor.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

enum class Episode { kNone, kNanAngle, kInfVelocity, kNanTime, kSpike, kFrozen, kReverseTime, kDuplicate,
                     kSkipSeq, kGap, kHugeTorque, kNanTorque, kFastJoint, kEstop, kLateStamp, kJitter, kStall };
constexpr int kEpisodeCount = static_cast<int>(Episode::kStall) + 1;

template <typename S>
struct Stream {
  std::mt19937_64 rng;
  explicit Stream(std::uint64_t seed) : rng(seed) {}
  double uni(double a, double b) { return std::uniform_real_distribution<double>(a, b)(rng); }
  int uint(int a, int b) { return std::uniform_int_distribution<int>(a, b)(rng); }
};

struct Stats {
  long steps = 0, usable_at_stop = 0, latched = 0, estops = 0, rate_limited = 0, zone = 0, late = 0;
};

template <typename S>
void run_stream(std::uint64_t seed, double rate, SafeState safe, EstopAction ea, int n_steps, Stats& st) {
  SupervisorParams<S> p;
  p.nominal_dt = S(1.0 / rate);
  p.safe_state = safe;
  p.estop_action = ea;
  p.soft_start_time = S(0.2);
  p.fade_out_time = S(0.2);
  EXPECT_TRUE(p.validate().ok());
  SupervisorState<S> s;
  supervisor_enable(s);
  Stream<S> g(seed);
  const S nan = std::numeric_limits<S>::quiet_NaN(), inf = std::numeric_limits<S>::infinity();
  const double gear = double(p.gear_ratio);
  const double lo = double(p.angle_min), hi = double(p.angle_max);

  const double period = 1.0 / rate;
  double t = 0, phase = 0, torque_walk = 0;
  std::uint32_t seq = 0;
  Episode ep = Episode::kNone;
  int ep_left = 0;
  double frozen_angle = 0, frozen_vel = 0;
  // the test's own bookkeeping of time (mirrors the documented rule, not the implementation)
  bool has_prev = false;
  S t_prev = S(0);
  double prev_torque = 0;
  const double amp = g.uni(1.05, 1.2), mid = 0.95, w = 2 * 3.14159265358979 / g.uni(0.8, 1.6);

  for (int k = 0; k < n_steps; ++k) {
    if (ep_left <= 0) {
      ep = Episode::kNone;
      if (g.uni(0, 1) < 0.04) {
        ep = static_cast<Episode>(g.uint(1, kEpisodeCount - 1));
        ep_left = g.uint(1, ep == Episode::kEstop ? 3 : 40);
        frozen_angle = mid + amp * std::sin(phase);
        frozen_vel = amp * w * std::cos(phase) + 1.0;
      }
    }
    --ep_left;
    double dt_true = period * g.uni(0.8, 1.2);
    if (ep == Episode::kStall) dt_true = g.uni(0, 1) < 0.7 ? period * g.uni(1.05, 60) : g.uni(0.02, 1.0);
    t += dt_true;
    phase += w * dt_true;
    ++seq;
    double theta = mid + amp * std::sin(phase);  // sweeps both soft zones and beyond both stops
    double omega = amp * w * std::cos(phase);
    torque_walk += g.uni(-15, 15) * period / 0.01;
    torque_walk = std::clamp(torque_walk, -160.0, 160.0);
    double proposed = torque_walk + (g.uni(0, 1) < 0.02 ? g.uni(-400, 400) : 0.0);  // occasional jumps

    Sample<S> in;
    in.t = S(t);
    in.seq = seq;
    switch (ep) {
      case Episode::kNone: break;
      case Episode::kNanAngle: theta = std::numeric_limits<double>::quiet_NaN(); break;
      case Episode::kInfVelocity: omega = g.uni(0, 1) < 0.5 ? HUGE_VAL : -HUGE_VAL; break;
      case Episode::kNanTime: break;
      case Episode::kSpike: theta += g.uni(-3, 3); break;
      case Episode::kFrozen:
        theta = frozen_angle;
        if (g.uni(0, 1) < 0.5) omega = frozen_vel;
        break;
      case Episode::kReverseTime: break;
      case Episode::kDuplicate: break;
      case Episode::kSkipSeq: seq += static_cast<std::uint32_t>(g.uint(1, 5)); break;
      case Episode::kGap: break;
      case Episode::kHugeTorque: proposed = (g.uni(0, 1) < 0.5 ? -1 : 1) * std::pow(10.0, g.uni(3, 30)); break;
      case Episode::kNanTorque: proposed = g.uni(0, 1) < 0.5 ? std::nan("") : -HUGE_VAL; break;
      case Episode::kFastJoint: omega *= 3; break;
      case Episode::kEstop: in.estop = true; break;
      case Episode::kLateStamp:  // the timestamp is set below
      case Episode::kJitter:
      case Episode::kStall: break;
    }
    in.seq = seq;
    in.t = S(t);
    if (ep == Episode::kNanTime) in.t = g.uni(0, 1) < 0.5 ? nan : inf;
    if (ep == Episode::kReverseTime) in.t = S(t - g.uni(0.001, 0.5));
    if (ep == Episode::kDuplicate) {
      in.t = t_prev;
      in.seq = seq - 1;
    }
    if (ep == Episode::kGap && ep_left == 0) {
      t += g.uni(0.05, 2.0);
      in.t = S(t);
    }
    if (ep == Episode::kLateStamp) in.t = S(t + period * g.uni(0.5, 60));  // one sample stamped late
    if (ep == Episode::kJitter) in.t = S(t + period * g.uni(-0.9, 0.9));
    in.motor_angle = S(theta * gear);
    in.motor_velocity = S(omega * gear);
    Command<S> prop;
    prop.torque = S(proposed);
    prop.ref_angle = g.uni(0, 1) < 0.01 ? nan : S(0.3);

    // occasional lifecycle requests from the "user"
    const double u = g.uni(0, 1);
    if (u < 0.004) supervisor_request_clear(s);
    if (u > 0.996) supervisor_enable(s);
    if (u > 0.4995 && u < 0.5005) supervisor_disable(s);
    if (u > 0.3 && u < 0.3006) supervisor_reset(s);

    // the bound of the documented rule: one loop period per call, whatever the timestamps say
    const double dt_rule = period;
    if (std::isfinite(double(in.t)) && has_prev && double(in.t) - double(t_prev) > 1.5 * period) ++st.late;
    if (std::isfinite(double(in.t))) {
      t_prev = in.t;
      has_prev = true;
    }
    const bool estop_onset = in.estop && s.mode != SupervisorMode::kEstop;

    const Command<S> c = supervise(p, s, in, prop);
    const double tau = double(c.torque);
    ++st.steps;

    // 1. finite and within the torque limit
    ASSERT_TRUE(std::isfinite(tau)) << "step " << k;
    ASSERT_LE(std::abs(tau), double(p.torque_limit)) << "step " << k;
    ASSERT_TRUE(std::isfinite(double(c.ref_angle)));
    // 2. rate
    const double r = double(p.torque_rate_limit) * dt_rule;
    const double eps = test::tol<S>(1e-9, 2e-4) * (1 + r + std::abs(prev_torque));
    const double base = estop_onset ? 0.0 : prev_torque;
    ASSERT_LE(std::abs(tau - base), r + eps) << "step " << k << " estop_onset " << estop_onset;
    // 3. end stops, on accepted samples
    const bool accepted = (s.faults & kSupervisorUnusable) == 0;
    if (accepted && std::isfinite(theta)) {
      if (theta <= lo) {
        ++st.usable_at_stop;
        ASSERT_GE(tau, std::min(base + r, 0.0) - eps) << "step " << k << " theta " << theta;
      }
      if (theta >= hi) {
        ++st.usable_at_stop;
        ASSERT_LE(tau, std::max(base - r, 0.0) + eps) << "step " << k << " theta " << theta;
      }
      if (theta < lo + double(p.soft_zone)) {
        ASSERT_GE(double(s.soft_limit_torque), 0.0);
      }
      if (theta > hi - double(p.soft_zone)) {
        ASSERT_LE(double(s.soft_limit_torque), 0.0);
      }
      if (s.soft_limit_torque != S(0)) ++st.zone;
    }
    if (s.mode == SupervisorMode::kFaulted || s.mode == SupervisorMode::kEstop) {
      ASSERT_TRUE(c.faults & kFaultSafeState);
      ++st.latched;
    }
    if (estop_onset) ++st.estops;
    if (c.faults & kFaultTorqueRateLimited) ++st.rate_limited;
    prev_torque = tau;
    // 0 torque with the zero-torque safe state and estop action once latched
    if (s.mode == SupervisorMode::kEstop && ea == EstopAction::kZeroTorque) {
      ASSERT_EQ(tau, 0.0);
    }
  }
}

template <typename S>
class SupervisorProperty : public ::testing::Test {};
TYPED_TEST_SUITE(SupervisorProperty, test::Scalars);

TYPED_TEST(SupervisorProperty, AdversarialStreamsNeverBreakTheInvariants) {
  using S = TypeParam;
  const SafeState safes[] = {SafeState::kDamping, SafeState::kZeroTorque, SafeState::kHold};
  const double rates[] = {50, 100, 200, 500, 1000, 2000};
  Stats total;
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    for (const double rate : rates) {
      for (SafeState safe : safes) {
        const EstopAction ea = seed % 2 ? EstopAction::kZeroTorque : EstopAction::kSafeState;
        Stats st;
        SCOPED_TRACE(::testing::Message() << "rate " << rate << " Hz, seed " << seed);
        run_stream<S>(seed * 7919 + static_cast<std::uint64_t>(safe) + static_cast<std::uint64_t>(rate), rate, safe,
                      ea, 10000, st);
        if (::testing::Test::HasFatalFailure()) return;
        total.steps += st.steps;
        total.usable_at_stop += st.usable_at_stop;
        total.latched += st.latched;
        total.estops += st.estops;
        total.rate_limited += st.rate_limited;
        total.zone += st.zone;
        total.late += st.late;
      }
    }
  }
  // the streams reach every branch the invariants are about (otherwise they would prove nothing)
  EXPECT_EQ(total.steps, 2 * 6 * 3 * 10000);
  EXPECT_GT(total.usable_at_stop, 1000);
  EXPECT_GT(total.zone, 10000);
  EXPECT_GT(total.latched, 1000);
  EXPECT_GT(total.estops, 20);
  EXPECT_GT(total.rate_limited, 1000);
  EXPECT_GT(total.late, 1000);
}

// A clean stream without faults stays active; the invariants hold with nothing latched.
TYPED_TEST(SupervisorProperty, CleanStreamNeverLatches) {
  using S = TypeParam;
  SupervisorParams<S> p;
  p.soft_start_time = S(0.5);
  SupervisorState<S> s;
  supervisor_enable(s);
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-150, 150);
  double t = 0, prev = 0;
  for (int k = 0; k < 20000; ++k) {
    t += 0.01;
    Sample<S> in;
    in.t = S(t);
    in.seq = static_cast<std::uint32_t>(k);
    const double theta = 1.0 + 0.9 * std::sin(6 * t), omega = 5.4 * std::cos(6 * t);
    in.motor_angle = S(50 * theta);
    in.motor_velocity = S(50 * omega);
    Command<S> prop;
    prop.torque = S(u(rng));
    const Command<S> c = supervise(p, s, in, prop);
    ASSERT_EQ(c.faults & kSupervisorLatching, 0u) << k;
    // float timestamps near t = 200 s carry ~1e-5 s of rounding in dt
    ASSERT_LE(std::abs(double(c.torque) - prev), 2000 * 0.01 * (1 + test::tol<S>(1e-9, 5e-3)) + 1e-4);
    prev = double(c.torque);
  }
  EXPECT_EQ(s.mode, SupervisorMode::kActive);
  EXPECT_EQ(s.log.size(), 0u);
}

}  // namespace
}  // namespace tandem
