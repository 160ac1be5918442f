// The CAN actuator backend (can_backend.hpp) on the virtual bus with the simulated AK80-9, behind the
// supervised CLME of params/clme/vallery2009_level_ak80-9.json, ticked as `tandem run` ticks it
// (ControlTicker): tracking, the torque path, every watchdog reaching the safe state in the tick it
// is detected, impedance mode, shutdown, no allocation, and run() end to end.
#include "tandem/runtime/can_backend.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <vector>

#include "tandem/runtime/control_tick.hpp"
#include "tandem/runtime/runner.hpp"
#include "test_util.hpp"

namespace tandem::runtime {
namespace {

constexpr double kRate = 1000;
const char* kParams = "params/clme/vallery2009_level_ak80-9.json";

std::string trial() { return test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv"); }

struct Stack {
  std::unique_ptr<ControllerStack> ctl;
  std::unique_ptr<CanBackend> be;
  std::unique_ptr<ControlTicker> ticker;
  std::uint32_t k = 0;
  explicit Stack(CanBackendConfig cc = {}) {
    ctl = make_controller_stack(test::repo_path(kParams), kRate);
    cc.transmission_ratio = ctl->transmission_ratio;
    cc.rate_hz = kRate;
    cc.trial_csv = trial();
    be = std::make_unique<CanBackend>(cc);
    ctl->supervised.enable();
    ticker = std::make_unique<ControlTicker>(*be, ctl->supervised);
  }
  void tick() {
    ASSERT_TRUE(ticker->tick(k / kRate, k));
    ++k;
  }
  SupervisorMode mode() const { return ctl->supervised.supervisor().mode; }
  SimulatedAkMotor& motor() { return *be->sim_motor(); }
  double ratio() const { return ctl->transmission_ratio; }
};

TEST(CanBackend, TracksThePlantAndSendsTheSupervisedTorque) {
  Stack s;
  ASSERT_NE(s.be->sim_motor(), nullptr);
  EXPECT_NEAR(s.ratio(), 83.0 / 18.0, 1e-12);
  double prev_cmd = 0, worst_angle = 0, worst_torque = 0;
  for (int i = 0; i < 3000; ++i) {
    s.tick();
    ASSERT_EQ(s.ticker->device_faults(), 0u) << "tick " << i << ": " << can_fault_names(s.be->can_faults());
    const Sample<double>& in = s.ticker->sample();
    const sim::PlantState& x = s.motor().plant();
    // the reply was sampled 0.75 ms before the tick: the joint moved by at most |w| 0.75 ms since
    ASSERT_TRUE(std::isfinite(in.motor_angle)) << i;
    const double err = std::fabs(in.motor_angle / s.ratio() - x.theta);
    ASSERT_LE(err, 0.001 * (std::fabs(x.dtheta) + 5.0)) << "tick " << i;
    worst_angle = std::max(worst_angle, err);
    // the motor applies the previous tick's supervised torque / ratio, quantised to 12 bits
    if (i > 0 && std::fabs(prev_cmd / s.ratio()) < 18.0) {
      const double e = std::fabs(s.motor().applied_torque() - prev_cmd / s.ratio());
      ASSERT_LE(e, 36.0 / 4096) << "tick " << i;
      worst_torque = std::max(worst_torque, e);
    }
    prev_cmd = s.ticker->command().torque;
  }
  EXPECT_EQ(s.mode(), SupervisorMode::kActive);
  const CanStats& st = s.be->stats();
  EXPECT_EQ(st.commands, 3000u);
  EXPECT_EQ(st.replies, 3000u) << "the answer to enter-motor-mode and one per command but the last (on the wire)";
  EXPECT_EQ(st.missed, 0u);
  EXPECT_EQ(st.late, 0u);
  EXPECT_EQ(st.faults_seen, 0u);
  EXPECT_GT(worst_torque, 0.0);
  RecordProperty("worst_angle_rad", std::to_string(worst_angle));
}

TEST(CanBackend, UnwrapsThePositionAcrossManyTurnsOfTheRange) {
  // a large transmission makes the module turn through its +-12.5 rad range several times (its
  // velocity field saturates: fine here, only the position is checked); no controller: a 1 Hz
  // sinusoidal torque swings the knee
  CanBackendConfig cc;
  cc.transmission_ratio = 60;
  cc.rate_hz = kRate;
  cc.trial_csv = trial();
  CanBackend be(cc);
  double lo = 1e9, hi = -1e9;
  for (int k = 0; k < 3000; ++k) {
    ASSERT_TRUE(be.begin_tick(k / kRate));
    double a = 0, v = 0;
    ASSERT_TRUE(be.encoder().read(a, v)) << k;
    const double theta = be.sim_motor()->plant().theta;
    ASSERT_NEAR(a / 60.0, theta, 0.002 * (std::fabs(be.sim_motor()->plant().dtheta) + 2.0)) << k;
    lo = std::min(lo, a);
    hi = std::max(hi, a);
    be.actuator().command(15.0 * std::sin(2 * 3.14159265358979323846 * k / kRate));  // N m at the joint
  }
  EXPECT_GT(hi - lo, 2 * 25.0) << "the module went around its range more than twice";
  double value = 0;
  EXPECT_EQ(be.device_faults(value), 0u);
}

struct FaultCase {
  const char* name;
  CanInjection::Kind kind;
  std::uint32_t can_bit;
  bool stale;       ///< kFaultStaleInput with kFaultActuator
  bool nan_sample;  ///< the encoder reads NaN in the tick of the fault
};

TEST(CanBackend, EveryInjectedFaultReachesTheSafeStateInTheTickItIsDetected) {
  const FaultCase cases[] = {
      {"lost reply", CanInjection::kLostReply, kCanReplyMissing, true, true},
      {"2 ms late reply", CanInjection::kLateReply, kCanReplyMissing, true, true},
      {"bus-off", CanInjection::kBusOff, kCanBusOff, true, true},  // and its reply is missing
      {"over-temperature", CanInjection::kOverTemperature, kCanOverTemperature, false, false},
      {"motor error", CanInjection::kMotorError, kCanMotorError, false, false},
  };
  for (const FaultCase& fc : cases) {
    SCOPED_TRACE(fc.name);
    CanBackendConfig cc;
    CanInjection inj;
    inj.kind = fc.kind;
    inj.t = 1.5;  // the injection acts on the reply to the command of tick 1499
    cc.inject.push_back(inj);
    Stack s(cc);
    for (int i = 0; i < 1500; ++i) {
      s.tick();
      ASSERT_EQ(s.ticker->device_faults(), 0u) << i;
    }
    ASSERT_EQ(s.mode(), SupervisorMode::kActive);
    const double tau_before = s.ticker->command().torque;
    s.tick();  // tick 1500, t = 1.5 s: the reply due 0.5 ms after the command of tick 1499
    EXPECT_TRUE(s.be->can_faults() & fc.can_bit) << can_fault_names(s.be->can_faults());
    const std::uint32_t dev = s.ticker->device_faults();
    EXPECT_TRUE(dev & kFaultActuator);
    EXPECT_EQ((dev & kFaultStaleInput) != 0, fc.stale);
    EXPECT_TRUE(s.ticker->command().faults & kFaultActuator) << "the log shows the device fault";
    EXPECT_EQ(s.mode(), SupervisorMode::kFaulted) << "latched within the period";
    EXPECT_TRUE(s.ticker->command().faults & kFaultSafeState) << "the command of this very tick is the safe state's";
    EXPECT_TRUE(s.ctl->supervised.supervisor().latched_cause & kFaultActuator);
    EXPECT_EQ(std::isnan(s.ticker->sample().motor_angle), fc.nan_sample);
    // the transition is rate limited (2000 N m/s), bumpless
    EXPECT_LE(std::fabs(s.ticker->command().torque - tau_before), 2000.0 / kRate + 1e-9);
    EXPECT_EQ(s.be->stats().first_fault_t, 1.5);
    for (int i = 0; i < 40; ++i) s.tick();
    EXPECT_EQ(s.mode(), SupervisorMode::kFaulted) << "stays latched";
    const double tau = s.ticker->command().torque;
    if (fc.kind == CanInjection::kBusOff) {
      EXPECT_EQ(tau, 0.0) << "no feedback: the safe state is zero torque (ramped down by now)";
      EXPECT_EQ(s.be->stats().bus, BusState::kBusOff);
    } else {
      // the damping safe state: |tau| <= safe_torque_limit + the soft-limit restoring torque
      const SupervisorParams<double>& sp = s.ctl->supervisor_params;
      EXPECT_LE(std::fabs(tau), sp.safe_torque_limit + sp.soft_stiffness * sp.soft_zone + 1e-9);
    }
  }
}

TEST(CanBackend, ToleratedMissesReadNaNAndLateRepliesStillFault) {
  CanBackendConfig cc;
  cc.max_missed_replies = 2;
  CanInjection lost;
  lost.kind = CanInjection::kLostReply;
  lost.t = 1.5;
  cc.inject.push_back(lost);
  CanInjection late;
  late.kind = CanInjection::kLateReply;
  late.t = 2.0;
  cc.inject.push_back(late);
  Stack s(cc);
  for (int i = 0; i < 1500; ++i) s.tick();
  s.tick();  // 1500: the lost reply
  EXPECT_EQ(s.ticker->device_faults(), 0u) << "tolerated";
  EXPECT_TRUE(std::isnan(s.ticker->sample().motor_angle)) << "never a stale position";
  s.tick();  // 1501: the next reply arrives
  EXPECT_EQ(s.ticker->device_faults(), 0u);
  EXPECT_TRUE(std::isfinite(s.ticker->sample().motor_angle));
  EXPECT_EQ(s.be->stats().missed, 1u);
  while (s.k < 2000) s.tick();
  EXPECT_EQ(s.mode(), SupervisorMode::kActive) << "one NaN sample does not latch";
  s.tick();  // 2000: the reply of tick 1999 is 2 ms late: tolerated for now
  EXPECT_EQ(s.ticker->device_faults(), 0u);
  s.tick();  // 2001: the reply of tick 2000 (taken as fresh: no sequence numbers)
  EXPECT_EQ(s.ticker->device_faults(), 0u);
  s.tick();  // 2002: the late reply arrives with the one of tick 2001: one more than commands sent
  EXPECT_TRUE(s.be->can_faults() & kCanReplyLate) << can_fault_names(s.be->can_faults());
  EXPECT_EQ(s.mode(), SupervisorMode::kFaulted);
  EXPECT_EQ(s.be->stats().late, 1u);
}

TEST(CanBackend, ImpedanceModeSendsTheMotorsPdOnlyWhileActive) {
  CanBackendConfig cc;
  cc.motor_kp = 50;  // N m/rad at the joint
  cc.motor_kd = 1;   // N m s/rad
  CanInjection err;
  err.kind = CanInjection::kMotorError;
  err.t = 1.6;
  cc.inject.push_back(err);
  Stack s(cc);
  const double r2 = s.ratio() * s.ratio();
  EXPECT_DOUBLE_EQ(s.be->module_kp(), 50 / r2);
  EXPECT_DOUBLE_EQ(s.be->module_kd(), 1 / r2);
  const tmotor::MitRanges& r = s.be->model().mit;
  auto last_command = [&](tmotor::MitCommand& c) {
    const std::vector<CanFrame> fr = s.motor().recent_frames();
    ASSERT_FALSE(fr.empty());
    ASSERT_TRUE(tmotor::unpack_command(r, fr.back(), c));
  };
  for (int i = 0; i < 500; ++i) s.tick();
  s.be->virtual_bus()->advance_to(s.be->virtual_bus()->now_ns() + 500000);  // the motor takes the last command
  tmotor::MitCommand c;
  last_command(c);
  const double scale = actuator_gain_scale(s.ctl->supervised.supervisor());
  EXPECT_GT(scale, 0.3);
  EXPECT_LT(scale, 0.7) << "soft start";
  EXPECT_NEAR(c.kp, 50 / r2 * scale, 500.0 / 4096);
  for (int i = 0; i < 1000; ++i) s.tick();  // t = 1.5 s: active
  ASSERT_EQ(s.mode(), SupervisorMode::kActive);
  // the command was built from the reply of this tick: the sample holds it (joint offset 0, direction
  // +1: the unwrapped module position and the module velocity)
  const Sample<double>& in = s.ticker->sample();
  s.be->virtual_bus()->advance_to(s.be->virtual_bus()->now_ns() + 500000);
  last_command(c);
  EXPECT_NEAR(c.kp, 50 / r2, 500.0 / 4096);
  EXPECT_NEAR(c.kd, 1 / r2, 5.0 / 4096);
  // p_des, v_des = the state of the last reply (the position modulo the 25 rad range): the motor's PD
  // adds nothing at the measured state, the supervised torque is the feed-forward
  const double wrapped = in.motor_angle - 25.0 * std::floor((in.motor_angle + 12.5) / 25.0);
  EXPECT_NEAR(c.p_des, wrapped, 1e-9);
  EXPECT_NEAR(c.v_des, in.motor_velocity, 1e-9);
  EXPECT_NEAR(c.t_ff, s.ticker->command().torque / s.ratio(), 36.0 / 4096);
  while (s.k < 1601) s.tick();  // the motor error at 1.6 s
  ASSERT_EQ(s.mode(), SupervisorMode::kFaulted);
  s.tick();
  s.be->virtual_bus()->advance_to(s.be->virtual_bus()->now_ns() + 500000);
  last_command(c);
  EXPECT_EQ(c.kp, 0.0) << "no motor PD in the safe state";
  EXPECT_EQ(c.kd, 0.0);
}

TEST(CanBackend, RejectsImpossibleConfigurations) {
  auto build = [](CanBackendConfig cc) {
    cc.trial_csv = trial();
    CanBackend b(cc);
  };
  CanBackendConfig cc;
  cc.transmission_ratio = 83.0 / 18.0;
  auto expect_error = [&](CanBackendConfig c, const std::string& part) {
    try {
      build(c);
      ADD_FAILURE() << "accepted, expected an error with '" << part << "'";
    } catch (const std::exception& e) {
      EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
    }
  };
  CanBackendConfig c = cc;
  c.motor = "AK99-1";
  expect_error(c, "known: AK10-9");
  c = cc;
  c.id = 0;
  expect_error(c, "motor id");
  c = cc;
  c.motor_kp = 0.01;  // 0.0005 N m/rad at the motor: below one step of 500/4096
  expect_error(c, "would be sent as 0");
  c = cc;
  c.motor_kp = 1e5;
  expect_error(c, "beyond its ranges");
  c = cc;
  c.direction = 0;
  expect_error(c, "direction");
  c = cc;
  c.iface = "can0";
  c.inject.push_back(CanInjection{});
  expect_error(c, "--iface virtual");
  // the supervisor's velocity limit must be reportable through the transmission
  SupervisorParams<double> sp;
  sp.velocity_limit = 10;
  CanBackendConfig big = cc;
  big.transmission_ratio = 91;
  EXPECT_THROW(check_can_config(big, sp), std::invalid_argument);
  sp.torque_limit = 110;
  const std::vector<std::string> w = check_can_config(cc, sp);  // 18 * 4.61 = 83 N m < 110
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("83"), std::string::npos) << w[0];
  EXPECT_EQ(parse_injection("late-reply@2.5").kind, CanInjection::kLateReply);
  EXPECT_EQ(parse_injection("bus-off@0").t, 0.0);
  EXPECT_THROW(parse_injection("bus-off"), std::invalid_argument);
  EXPECT_THROW(parse_injection("smoke@1"), std::invalid_argument);
  EXPECT_THROW(parse_injection("bus-off@-1"), std::invalid_argument);
  EXPECT_THROW(parse_injection("bus-off@1x"), std::invalid_argument);
}

TEST(CanBackend, ShutdownSendsZeroTorqueThenExitAlsoFromTheDestructor) {
  VirtualCanBus bus;
  SimMotorConfig mc;
  mc.transmission_ratio = 83.0 / 18.0;
  mc.plant.trial_csv = trial();
  SimulatedAkMotor motor(mc, bus);
  VirtualCanPort& port = bus.add_port("tandem");
  CanBackendConfig cc;
  cc.transmission_ratio = mc.transmission_ratio;
  {
    CanBackend be(cc, port, &motor.inputs(), false, &bus);
    EXPECT_TRUE(motor.motor_mode()) << "started";
    for (int k = 0; k < 100; ++k) {
      ASSERT_TRUE(be.begin_tick(k / kRate));
      be.actuator().command(5.0);
    }
    EXPECT_GT(motor.applied_torque(), 1.0);
  }  // destroyed without shutdown()
  EXPECT_FALSE(motor.motor_mode());
  EXPECT_EQ(motor.exits(), 1u);
  EXPECT_EQ(motor.applied_torque(), 0.0);
  const std::vector<CanFrame> fr = motor.recent_frames();
  ASSERT_GE(fr.size(), 2u);
  tmotor::MitCommand last;
  ASSERT_TRUE(tmotor::unpack_command(motor.model().mit, fr[fr.size() - 2], last));
  EXPECT_EQ(last.kp, 0.0);
  EXPECT_EQ(last.kd, 0.0);
  EXPECT_NEAR(last.t_ff, 0.0, 36.0 / 4095) << "zero torque (code 2048)";
  tmotor::Special sp;
  EXPECT_TRUE(tmotor::is_special(fr.back(), &sp) && sp == tmotor::Special::kExitMotorMode);
}

TEST(CanBackend, AFirstTickLongAfterTheStartReadsTheStateAgain) {
  // a loop that starts 0.3 s after the motor answered (a long set-up): an AK80-9 could have turned
  // half its range (0.25 s at 50 rad/s), so the first tick asks again instead of unwrapping
  VirtualCanBus bus;
  SimMotorConfig mc;
  mc.transmission_ratio = 20;
  mc.plant.trial_csv = trial();
  SimulatedAkMotor motor(mc, bus);
  VirtualCanPort& port = bus.add_port("tandem");
  CanBackendConfig cc;
  cc.transmission_ratio = mc.transmission_ratio;
  CanBackend be(cc, port, &motor.inputs(), false, &bus);
  bus.advance_to(bus.now_ns() + 300000000);
  const std::uint64_t before = motor.frames_received();
  ASSERT_TRUE(be.begin_tick(0.0));
  EXPECT_EQ(motor.frames_received(), before + 1) << "one more enter-motor-mode (a state read)";
  EXPECT_EQ(be.can_faults(), 0u) << can_fault_names(be.can_faults());
  double a = 0, v = 0;
  ASSERT_TRUE(be.encoder().read(a, v));
  EXPECT_NEAR(a / 20.0, motor.plant().theta, 0.01);
}

TEST(CanBackend, SixByteRepliesGivePositionButAreCounted) {
  // a motor with the original 6-byte reply (no temperature, no error code)
  VirtualCanBus bus;
  VirtualCanPort& motor_port = bus.add_port("motor");
  struct Short final : VirtualNode {
    VirtualCanPort* p = nullptr;
    void advance_to(std::int64_t t) override {
      CanFrame f;
      while (p->receive_by(f, t) == CanStatus::kOk) {
        CanFrame r = tmotor::reply_frame(tmotor::find_model("AK80-9")->mit, 0, 1, 2.0, 0.0, 0.0, 200, 3);
        r.dlc = 6;  // temperature 200 and error 3 are not sent
        p->send_at(r, f.t_ns);
      }
    }
  } node;
  node.p = &motor_port;
  bus.add_node(&node);
  VirtualCanPort& port = bus.add_port("tandem");
  CanBackendConfig cc;
  CanBackend be(cc, port, nullptr, false, &bus);
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(be.begin_tick(k / kRate));
    EXPECT_EQ(be.can_faults(), 0u) << k;
    double a = 0, v = 0;
    ASSERT_TRUE(be.encoder().read(a, v));
    EXPECT_NEAR(a, 2.0, 25.0 / 65535);
    be.actuator().command(0.0);
  }
  EXPECT_EQ(be.stats().short_replies, 10u) << "the start's and nine commands' (the last is on the wire)";
  double a = 0;
  EXPECT_FALSE(be.imu().read(a)) << "no inputs: the other channels read as failed";
}

TEST(CanBackend, NoMotorAnswerIsAClearErrorAtStart) {
  VirtualCanBus bus;
  VirtualCanPort& port = bus.add_port("tandem");  // nobody on the bus
  CanBackendConfig cc;
  cc.start_timeout_s = 0.05;
  try {
    CanBackend be(cc, port, nullptr, false, &bus);
    FAIL() << "started without a motor";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("did not answer enter-motor-mode"), std::string::npos) << e.what();
  }
}

TEST(CanBackend, ControlTickDoesNotAllocate) {
  Stack s;
  for (int i = 0; i < 200; ++i) s.tick();
  std::size_t n = 0;
  {
    test::AllocationCounter count;
    for (int i = 0; i < 2000; ++i) s.ticker->tick(s.k / kRate, s.k), ++s.k;
    n = count.count();
  }
  EXPECT_EQ(n, 0u) << "allocations in 2000 ticks of backend + simulated motor + supervised CLME";
  EXPECT_EQ(s.be->stats().faults_seen, 0u);
}

TEST(CanBackend, LoopTicksWithLoggingDoNotAllocate) {
  // the control thread as run() drives it: the loop (virtual clock), the tick, a log record pushed
  Stack s;
  LogWriter w(test::temp_path("alloc.tlog"), make_header(kRate, true, "clme", "can", "x", "p"), 1 << 14);
  LoopConfig lc;
  lc.rate_hz = kRate;
  lc.duration_s = 2.0;
  lc.virtual_clock = true;
  Loop loop(lc);
  test::AllocationCounter count;  // this thread only (the writer thread's allocations are not counted)
  std::size_t at_100 = 0, at_end = 0;
  loop.add_task("control", 1, [&](const Tick& tk) {
    if (tk.index == 100) at_100 = count.count();
    s.ticker->tick(tk.t, static_cast<std::uint32_t>(tk.index));
    LogRecord r;
    r.tick = tk.index;
    fill_sample(r, s.ticker->sample());
    fill_command(r, s.ticker->command());
    w.push(r);
    at_end = count.count();
    return true;
  });
  loop.run();
  w.close();
  EXPECT_EQ(at_end - at_100, 0u) << "allocations in ticks 100..1999 of the loop";
  EXPECT_EQ(s.be->stats().faults_seen, 0u);
}

TEST(CanPreset, IsTheLevelPresetWithTheAk809TransmissionAndSupervisor) {
  auto load = [](const char* rel) {
    std::ifstream f(test::repo_path(rel));
    return nlohmann::json::parse(f);
  };
  nlohmann::json ak = load(kParams), level = load("params/clme/vallery2009_level.json");
  EXPECT_DOUBLE_EQ(ak["controller"]["transmission_ratio"].get<double>(), 83.0 / 18.0);
  EXPECT_DOUBLE_EQ(ak["supervisor"]["gear_ratio"].get<double>(), 83.0 / 18.0);
  // the supervisor's velocity limit fits the AK80-9's velocity field through 83/18 (621 deg/s)
  EXPECT_LT(ak["supervisor"]["velocity_limit_deg_s"].get<double>(), 50.0 / (83.0 / 18.0) * 180 / 3.14159265358979323846);
  // peak current = the MIT torque range / the torque constant (18 N m / 1.035 N m/A)
  EXPECT_NEAR(ak["supervisor"]["current_peak_a"].get<double>(), 18.0 / 1.035, 0.01);
  for (const char* k : {"name", "source", "supervisor"}) ak.erase(k), level.erase(k);
  ak["controller"].erase("transmission_ratio");
  level["controller"].erase("transmission_ratio");
  EXPECT_EQ(ak, level) << "everything else is the level preset's";
}

// ---- run() -------------------------------------------------------------------------------------

RunConfig can_run(double duration) {
  RunConfig c;
  c.params = test::repo_path(kParams);
  c.trial_csv = trial();
  c.backend = "can";
  c.rate_hz = kRate;
  c.duration_s = duration;
  c.virtual_clock = true;
  return c;
}

std::string bytes_of(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), {});
}

TEST(RunCan, RunsTheWholeStackFadesOutAndExitsMotorMode) {
  RunConfig c = can_run(2.0);
  c.log_path = test::temp_path("can.tlog");
  const RunSummary s = run(c);
  EXPECT_EQ(s.backend, "can");
  EXPECT_EQ(s.can.faults_seen, 0u) << can_fault_names(s.can.faults_seen);
  EXPECT_EQ(s.device_fault_ticks, 0u);
  EXPECT_GE(s.ticks, 2000u);
  EXPECT_LE(s.ticks, 2000u + 500u + 20u + 10u) << "the fade-out (0.5 s) and the ramp to zero, no more";
  EXPECT_EQ(s.final_mode, SupervisorMode::kDisabled) << "faded out";
  EXPECT_TRUE(s.can.shutdown_sent);
  EXPECT_TRUE(s.can.shutdown_acknowledged);
  EXPECT_EQ(s.can.commands, s.ticks);
  EXPECT_LE(s.max_abs_torque, 40.0);
  EXPECT_GT(s.max_abs_torque, 1.0);
  const Log log = read_log(c.log_path);
  EXPECT_STREQ(log.header.backend, "can");
  const LogRecord* last = nullptr;
  for (const LogRecord& r : log.records)
    if (r.kind == 0) last = &r;
  ASSERT_NE(last, nullptr);
  EXPECT_EQ(last->torque, 0.0) << "the last command of the run is zero torque";
  // deterministic with the virtual clock, as the simulator
  RunConfig d = c;
  d.log_path = test::temp_path("can2.tlog");
  run(d);
  EXPECT_TRUE(bytes_of(c.log_path) == bytes_of(d.log_path));
}

TEST(RunCan, AStopRequestFadesOutAndStillExitsMotorMode) {
  std::atomic<bool> stop{true};  // as if SIGINT came before the first tick
  RunConfig c = can_run(5.0);
  c.stop = &stop;
  const RunSummary s = run(c);
  EXPECT_LT(s.ticks, 100u) << "stopped at once (the soft start had just begun)";
  EXPECT_EQ(s.final_mode, SupervisorMode::kDisabled);
  EXPECT_TRUE(s.can.shutdown_sent);
  EXPECT_TRUE(s.can.shutdown_acknowledged);
}

TEST(RunCan, AnInjectedBusOffLatchesTheSafeStateAndIsReported) {
  RunConfig c = can_run(2.0);
  c.can.inject.push_back(parse_injection("bus-off@1.2"));
  const RunSummary s = run(c);
  EXPECT_TRUE(s.can.faults_seen & kCanBusOff);
  EXPECT_EQ(s.can.first_fault_t, 1.2);
  EXPECT_EQ(s.final_mode, SupervisorMode::kFaulted);
  EXPECT_FALSE(s.can.shutdown_sent) << "nothing can be sent on a dead bus (reported, not hidden)";
  EXPECT_EQ(s.ticks, 2001u) << "the safe state to the end of the duration, then no fade-out: latched";
}

}  // namespace
}  // namespace tandem::runtime
