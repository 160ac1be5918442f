// The simulated AK motor (sim_motor.hpp) on the virtual bus: reply timing, the MIT law, the plant
// driven through the codec compared with the plant stepped directly (a second method), quantisation,
// wrapping, motor mode, and the fault injections.
#include "tandem/runtime/sim_motor.hpp"

#include <gtest/gtest.h>

#include <cmath>

#include "test_util.hpp"

namespace tandem::runtime {
namespace {

constexpr double kRatio = 83.0 / 18.0;

SimMotorConfig motor_config() {
  SimMotorConfig c;
  c.transmission_ratio = kRatio;
  c.plant.trial_csv = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv");
  return c;
}

struct Rig {
  VirtualCanBus bus;
  SimulatedAkMotor motor;
  VirtualCanPort& host;
  explicit Rig(const SimMotorConfig& c = motor_config()) : motor(c, bus), host(bus.add_port("host")) {}
  const tmotor::MitRanges& r() const { return motor.model().mit; }
  /// Advances to t and returns the replies that arrived by then (the last one in *last).
  int replies(std::int64_t t, tmotor::MitReply* last = nullptr, std::int64_t* arrival = nullptr) {
    bus.advance_to(t);
    int n = 0;
    CanFrame f;
    tmotor::MitReply rep;
    while (host.receive(f, 0) == CanStatus::kOk) {
      if (!tmotor::unpack_reply(r(), f, rep)) continue;
      ++n;
      if (last) *last = rep;
      if (arrival) *arrival = f.t_ns;
    }
    return n;
  }
};

TEST(SimMotor, AnswersEnterMotorModeAfterItsLatency) {
  Rig g;
  ASSERT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kEnterMotorMode)), CanStatus::kOk);
  tmotor::MitReply rep;
  std::int64_t at = 0;
  EXPECT_EQ(g.replies(484999, &rep), 0);
  ASSERT_EQ(g.replies(600000, &rep, &at), 1);
  // the frame arrives at 135 us, acts at the 250 us grid point, the reply starts 100 us later and
  // takes 135 us on the wire
  EXPECT_EQ(at, 485000);
  EXPECT_TRUE(g.motor.motor_mode());
  EXPECT_EQ(rep.motor_id, 1);
  EXPECT_TRUE(rep.has_status);
  EXPECT_EQ(rep.temperature_raw, 30);
  EXPECT_EQ(rep.error, 0);
  // the position is the module angle ratio * knee (the trial starts at -2.605 deg), quantised
  const double expect = kRatio * (-2.6050 * 3.14159265358979323846 / 180.0);
  EXPECT_NEAR(rep.position, expect, 0.01);
  EXPECT_EQ(g.motor.replies_sent(), 1u);
  // a frame for another id is ignored
  ASSERT_EQ(g.host.send(tmotor::special_frame(2, tmotor::Special::kEnterMotorMode)), CanStatus::kOk);
  EXPECT_EQ(g.replies(2000000), 0);
}

TEST(SimMotor, TorqueThroughTheCodecDrivesThePlantLikeTheDirectSimulation) {
  Rig g;
  ASSERT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kEnterMotorMode)), CanStatus::kOk);
  g.bus.advance_to(1000000);
  const double tau = 3.3;  // N m at the module output
  ASSERT_EQ(g.host.send(tmotor::command_frame(g.r(), 1, {0, 0, 0, 0, tau})), CanStatus::kOk);  // at 1 ms
  g.bus.advance_to(200000000);                                                                  // 200 ms
  // The second method: the same plant stepped directly, zero torque up to the grid point after the
  // command's arrival (1.135 ms -> 1.25 ms), then the decoded command torque times the ratio.
  SimBackendConfig pc = motor_config().plant;
  pc.control_dt = static_cast<double>(250000) * 1e-9;  // as the motor computes it from ns
  pc.stance_moment = false;  // as the motor's plant: a bench test, no wearer's moment on the shank
  pc.actuator.transmission_ratio = kRatio;
  pc.actuator.torque_limit = kRatio * 18.0;
  pc.stance_moment = false;  // the motor is a bench test: no wearer's moment on the shank
  SimBackend ref(pc);
  const double tau_q = tmotor::decode(tmotor::encode(tau, -18, 18, 12), -18, 18, 12);
  for (int k = 1; k <= 800; ++k) {
    ref.actuator().command(k <= 5 ? 0.0 : kRatio * tau_q);
    ref.begin_tick(static_cast<double>(std::int64_t{250000} * k) * 1e-9);
  }
  EXPECT_EQ(g.motor.plant().theta, ref.plant().theta) << "bit-identical integration";
  EXPECT_EQ(g.motor.plant().dtheta, ref.plant().dtheta);
  EXPECT_EQ(g.motor.applied_torque(), tau_q);
  EXPECT_GT(std::fabs(g.motor.plant().theta - (-2.6050 * 3.14159265358979323846 / 180.0)), 0.01) << "it moved";
}

TEST(SimMotor, RunsTheMitLawOnItsOwnPositionAndVelocity) {
  Rig g;
  ASSERT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kEnterMotorMode)), CanStatus::kOk);
  tmotor::MitReply start;
  ASSERT_EQ(g.replies(1000000, &start), 1);
  // a spring and damper about a point 0.5 rad away: tau = kp (p_des - p) + kd (v_des - v)
  const tmotor::MitCommand c{start.position + 0.5, 1.0, 2.0, 0.05, 0.25};
  ASSERT_EQ(g.host.send(tmotor::command_frame(g.r(), 1, c)), CanStatus::kOk);
  tmotor::MitReply rep;
  ASSERT_EQ(g.replies(2000000, &rep), 1);
  tmotor::MitCommand q;  // what the motor decoded
  ASSERT_TRUE(tmotor::unpack_command(g.r(), tmotor::command_frame(g.r(), 1, c), q));
  const double expect = q.kp * (q.p_des - rep.position) + q.kd * (q.v_des - rep.velocity) + q.t_ff;
  // the reply's position, velocity and torque are each one quantisation step from the true values
  const double tol = 36.0 / 4096 + q.kp * 25.0 / 65536 + q.kd * 100.0 / 4096;
  EXPECT_NEAR(rep.torque, expect, tol);
  EXPECT_GT(rep.torque, 0.9) << "about 2 * 0.5 + 0.25 - 0.05 v";
  // saturation at the model's torque range
  ASSERT_EQ(g.host.send(tmotor::command_frame(g.r(), 1, {start.position + 10, 0, 500, 0, 18})), CanStatus::kOk);
  ASSERT_EQ(g.replies(3000000, &rep), 1);
  EXPECT_EQ(rep.torque, 18.0);
  EXPECT_EQ(g.motor.applied_torque(), 18.0);
}

TEST(SimMotor, IgnoresCommandsOutsideMotorModeAndStopsOnExit) {
  Rig g;
  ASSERT_EQ(g.host.send(tmotor::command_frame(g.r(), 1, {0, 0, 0, 0, 5.0})), CanStatus::kOk);
  EXPECT_EQ(g.replies(2000000), 0) << "no motor mode: no answer";
  EXPECT_EQ(g.motor.applied_torque(), 0.0);
  ASSERT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kEnterMotorMode)), CanStatus::kOk);
  ASSERT_EQ(g.host.send(tmotor::command_frame(g.r(), 1, {0, 0, 0, 0, 5.0})), CanStatus::kOk);
  EXPECT_EQ(g.replies(4000000), 2);
  EXPECT_NEAR(g.motor.applied_torque(), 5.0, 36.0 / 4096);
  ASSERT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kExitMotorMode)), CanStatus::kOk);
  EXPECT_EQ(g.replies(6000000), 1) << "the exit is answered";
  EXPECT_FALSE(g.motor.motor_mode());
  EXPECT_EQ(g.motor.applied_torque(), 0.0);
  EXPECT_EQ(g.motor.exits(), 1u);
  const std::vector<CanFrame> seen = g.motor.recent_frames();
  ASSERT_EQ(seen.size(), 3u);
  tmotor::Special s;
  EXPECT_TRUE(tmotor::is_special(seen.back(), &s) && s == tmotor::Special::kExitMotorMode);
}

TEST(SimMotor, PositionWrapsAroundTheRangeAndSetZeroMovesIt) {
  SimMotorConfig c = motor_config();
  // the joint offset puts the start 0.1 rad below the top of the +-12.5 rad range
  const double theta0 = -2.6050 * 3.14159265358979323846 / 180.0;
  c.joint_offset = theta0 - 12.4 / kRatio;
  Rig g(c);
  ASSERT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kEnterMotorMode)), CanStatus::kOk);
  tmotor::MitReply rep;
  ASSERT_EQ(g.replies(1000000, &rep), 1);
  EXPECT_NEAR(rep.position, 12.4, 0.02);
  // push the joint so the module turns past +12.5: the reply wraps to the bottom of the range
  ASSERT_EQ(g.host.send(tmotor::command_frame(g.r(), 1, {0, 0, 0, 0, 18.0})), CanStatus::kOk);
  g.bus.advance_to(60000000);
  const double module = g.motor.module_position();
  ASSERT_GT(module, 12.5) << "the joint moved far enough";
  ASSERT_LT(module, 37.5);
  ASSERT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kEnterMotorMode)), CanStatus::kOk);  // a state read
  ASSERT_EQ(g.replies(61000000, &rep), 2);
  EXPECT_NEAR(rep.position, g.motor.module_position() - 25.0, 0.2) << "one range (25 rad) below";
  // set zero: the current position reads 0
  ASSERT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kSetZero)), CanStatus::kOk);
  ASSERT_EQ(g.replies(62000000, &rep), 1);
  EXPECT_NEAR(rep.position, 0.0, 25.0 / 65535 + 1e-9);
}

TEST(SimMotor, InjectsLostLateAndFaultyReplies) {
  Rig g;
  auto ask = [&] { ASSERT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kEnterMotorMode)), CanStatus::kOk); };
  ask();
  ASSERT_EQ(g.replies(1000000), 1);
  g.motor.drop_replies(1);
  ask();
  EXPECT_EQ(g.replies(2000000), 0) << "lost";
  EXPECT_EQ(g.motor.replies_dropped(), 1u);
  g.motor.delay_replies(1, 2000000);
  ask();  // at 2 ms: acts at 2.25 ms, sent at 2.35 + 2 ms, arrives 4.485 ms
  tmotor::MitReply rep;
  std::int64_t at = 0;
  EXPECT_EQ(g.replies(4400000), 0);
  ASSERT_EQ(g.replies(5000000, &rep, &at), 1);
  EXPECT_EQ(at, 4485000);
  g.motor.set_temperature_raw(95);
  g.motor.set_error(2);
  ask();
  ASSERT_EQ(g.replies(6000000, &rep), 1);
  EXPECT_EQ(rep.temperature_raw, 95);
  EXPECT_EQ(rep.error, 2);
  g.bus.set_bus_off(true);
  EXPECT_EQ(g.host.send(tmotor::special_frame(1, tmotor::Special::kEnterMotorMode)), CanStatus::kBusOff);
  EXPECT_EQ(g.replies(7000000), 0);
}

}  // namespace
}  // namespace tandem::runtime
