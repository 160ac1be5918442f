// Fault injection in closed loop: for CLME, MLCM, FSM and the phase estimator (each behind its supervisor, as on the
// device), every fault kind keeps the torque within the supervisor's limit, the knee within its
// range and every value finite; faults on channels a controller does not read change nothing;
// a persistent NaN encoder latches the safe state; runs repeat bit-exactly.
#include <cmath>

#include "tandem/runtime/runner.hpp"
#include "tandem/sim/faults.hpp"
#include "tandem/sim/scenarios.hpp"
#include "tandem/sim/sim_run.hpp"
#include "test_util.hpp"

namespace tandem::sim {
namespace {

const Scenario& scenario() {
  static const Scenario s = [] {
    const GaitCycle c = mean_cycle_from_csv(test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv"),
                                            test::repo_path("data/btk_plugingait/PiG_Motion3_FF_events.csv"), 'R');
    return scenario_steady(c, 4, ScenarioOptions{});  // 2 s pre-roll, 1 s start, 4 strides: ~7.3 s
  }();
  return s;
}

struct Rig {
  std::unique_ptr<runtime::ControllerStack> stack;
  SimConfig cfg;
  SimLimits lim;
};

Rig make(const std::string& params, double rate, std::uint64_t seed = 1) {
  Rig s;
  s.stack = runtime::make_controller_stack(test::repo_path(params), rate);
  s.cfg.actuator = actuator_preset(s.stack->transmission_ratio);
  s.cfg.control_dt = 1.0 / rate;
  s.cfg.substeps = std::max(1, static_cast<int>(std::lround(s.cfg.control_dt / 0.001)));
  s.cfg.sensors.seed = seed;
  s.cfg.stops.stiffness = 5e4;
  s.cfg.stops.damping = 300;
  s.cfg.initial_knee = scenario().knee_recorded(0);
  s.lim.torque_limit = s.stack->supervisor_params.torque_limit;
  s.lim.angle_min = s.stack->supervisor_params.angle_min;
  s.lim.angle_max = s.stack->supervisor_params.angle_max;
  return s;
}

SimTrace run(Rig& s, const std::vector<std::string>& faults) {
  RunOptions o;
  for (const auto& f : faults) o.faults.push_back(parse_fault(f));
  return run_closed_loop(s.stack->supervised, &s.stack->supervised, scenario(), s.cfg, o);
}

struct Case {
  const char* name;
  const char* params;
  double rate;
};
const Case kControllers[] = {{"clme", "params/clme/vallery2009_level.json", 1000},
                             {"mlcm", "params/mlcm/lv2024_subject1.json", 100},
                             {"fsm", "params/fsm/default_knee.json", 100},
                             {"phase", "params/phase/schreiber2019.json", 100}};

const char* const kFaults[] = {
    "dropout:knee@4.5-4.8",  "dropout:thigh@4.5-5",      "dropout:human@4.5-5",   "missing@4.5-4.6",
    "nan:knee@4.5-4.7",      "nan:thigh@4.5-4.7",        "nan:load@4.5-4.7",      "nan:human@4.5-4.7",
    "stuck:knee@4.5-5=20",   "stuck:load@4-6",           "bias:thigh@4-6=10",     "bias:knee@4-6=5",
    "bias:load@4-6=200",     "delay:thigh@4-6=0.1",      "delay:knee@4-6=0.02",   "delay:all@4-6=0.05",
    "missed_heel_strike@4-5.5", "saturation@3-6=300"};

class FaultBounds : public ::testing::TestWithParam<Case> {};

TEST_P(FaultBounds, EveryFaultKeepsTorqueAngleAndValuesBounded) {
  const Case& c = GetParam();
  Rig s = make(c.params, c.rate);
  const SimTrace base = run(s, {});
  const SimMetrics mb = sim_metrics(base, scenario(), s.lim);
  ASSERT_TRUE(mb.finite && mb.torque_within_limit && mb.angle_within_limits) << c.name << " fault-free";
  for (const char* f : kFaults) {
    const SimTrace r = run(s, {f});
    const SimMetrics m = sim_metrics(r, scenario(), s.lim);
    EXPECT_TRUE(m.finite) << c.name << " " << f;
    EXPECT_TRUE(r.ref_angle.allFinite() && r.ref_velocity.allFinite()) << c.name << " " << f;
    EXPECT_LE(r.torque.cwiseAbs().maxCoeff(), s.lim.torque_limit) << c.name << " " << f;
    EXPECT_GE(r.theta.minCoeff(), s.lim.angle_min - s.lim.angle_tolerance) << c.name << " " << f;
    EXPECT_LE(r.theta.maxCoeff(), s.lim.angle_max + s.lim.angle_tolerance) << c.name << " " << f;
    const auto out = fault_outcomes(r, base, {parse_fault(f)});
    ASSERT_EQ(out.size(), 1u);
    EXPECT_LE(out[0].max_abs_torque, s.lim.torque_limit);
    if (out[0].recovered) {
      EXPECT_GE(out[0].recovery_time, 0.0);
    }
    std::printf("[ fault ] %-5s %-26s max|M| %6.1f N m knee %6.1f..%6.1f deg %s %s %.3f s\n", c.name, f,
                out[0].max_abs_torque, out[0].knee_min * 180 / M_PI, out[0].knee_max * 180 / M_PI,
                out[0].latched ? "latched" : "-", out[0].recovered ? "recovered" : "not recovered",
                out[0].recovery_time);
  }
}

TEST_P(FaultBounds, PersistentNanEncoderLatchesTheSafeState) {
  const Case& c = GetParam();
  Rig s = make(c.params, c.rate);
  const SimTrace base = run(s, {});
  const SimTrace r = run(s, {"nan:knee@4.5-4.7"});
  const auto out = fault_outcomes(r, base, {parse_fault("nan:knee@4.5-4.7")});
  EXPECT_TRUE(out[0].latched) << c.name;  // 0.2 s > fault_latch_time 0.03 s
  EXPECT_TRUE(out[0].faults_raised & kFaultNonFiniteInput);
  EXPECT_FALSE(out[0].recovered);  // a latch is cleared only on request
}

TEST_P(FaultBounds, RepeatRunsAreBitIdenticalAndTheSeedMatters) {
  const Case& c = GetParam();
  Rig a = make(c.params, c.rate), b = make(c.params, c.rate), d = make(c.params, c.rate, 7);
  const SimTrace ra = run(a, {"delay:thigh@4-6=0.1"}), rb = run(b, {"delay:thigh@4-6=0.1"});
  EXPECT_EQ(ra.theta, rb.theta);
  EXPECT_EQ(ra.torque, rb.torque);
  EXPECT_EQ(ra.faults, rb.faults);
  const SimTrace ra2 = run(a, {"delay:thigh@4-6=0.1"});  // the same stack again (reset works)
  EXPECT_EQ(ra.torque, ra2.torque);
  const SimTrace rd = run(d, {"delay:thigh@4-6=0.1"});
  EXPECT_NE(ra.load_measured, rd.load_measured);
}

INSTANTIATE_TEST_SUITE_P(Controllers, FaultBounds, ::testing::ValuesIn(kControllers),
                         [](const auto& i) { return std::string(i.param.name); });

TEST(FaultInjection, FaultsOnUnreadChannelsChangeNothing) {
  // CLME reads only the observed human joints and the encoder; FSM only the load and the encoder.
  Rig clme = make("params/clme/vallery2009_level.json", 1000);
  const SimTrace base = run(clme, {});
  for (const char* f : {"nan:thigh@4-5", "missed_heel_strike@4-5.5", "saturation@3-6=300", "bias:load@4-6=200"}) {
    const SimTrace r = run(clme, {f});
    EXPECT_EQ(r.torque, base.torque) << f;
    const auto out = fault_outcomes(r, base, {parse_fault(f)});
    EXPECT_TRUE(out[0].recovered);
    EXPECT_EQ(out[0].recovery_time, 0.0);
  }
  Rig fsm = make("params/fsm/default_knee.json", 100);
  const SimTrace fb = run(fsm, {});
  for (const char* f : {"nan:thigh@4-5", "nan:human@4-5", "bias:thigh@4-6=10"}) EXPECT_EQ(run(fsm, {f}).torque, fb.torque) << f;
  // ... and on a channel it reads, it does change something
  EXPECT_NE(run(fsm, {"missed_heel_strike@4-5.5"}).torque, fb.torque);
}

TEST(FaultInjection, PhaseEstimatorTracksTheRecordedKneeAndRidesThroughAMissedHeelStrike) {
  // A subject outside the preset's training data (the BTK Plug-in-Gait trial), in closed loop.
  Rig s = make("params/phase/schreiber2019.json", 100);
  const SimTrace base = run(s, {});
  const SimMetrics m = sim_metrics(base, scenario(), s.lim);
  std::printf("[ phase ] closed loop: knee RMSE %.2f deg vs recorded, knee vs reference %.2f deg\n",
              m.values.at("knee_rmse_deg"), m.values.at("ref_rmse_deg"));
  EXPECT_LT(m.values.at("knee_rmse_deg"), 8.0);
  // without the load cell's heel strikes it continues on the thigh: no latch, back within 5 deg
  const SimTrace r = run(s, {"missed_heel_strike@4-5.5"});
  const auto out = fault_outcomes(r, base, {parse_fault("missed_heel_strike@4-5.5")});
  EXPECT_FALSE(out[0].latched);
  EXPECT_TRUE(out[0].recovered);
}

TEST(FaultInjection, InjectorModifiesOnlyItsChannelInItsWindow) {
  FaultInjector inj({parse_fault("bias:thigh@1-2=10"), parse_fault("stuck:load@1-2"), parse_fault("delay:knee@0-3=0.002")},
                    0.001, 50);
  for (int k = 0; k < 3000; ++k) {
    Sample<double> in;
    in.t = k * 0.001;
    in.thigh_angle = 0.1;
    in.load_fz = 100.0 + k;
    in.motor_angle = 50.0 * k * 1e-3;
    in.human_angle[0] = 0.2;
    ASSERT_TRUE(inj.apply(in, 0.0));
    const bool win = in.t >= 1 && in.t < 2;
    EXPECT_NEAR(in.thigh_angle, win ? 0.1 + 10 * M_PI / 180 : 0.1, 1e-12);
    EXPECT_EQ(in.load_fz, win ? 1100.0 : 100.0 + k);                 // frozen at its reading at t = 1 s
    EXPECT_NEAR(in.motor_angle, 50.0 * std::max(0, k - 2) * 1e-3, 1e-12);  // 2 samples late
    EXPECT_EQ(in.human_angle[0], 0.2);
  }
  FaultInjector miss({parse_fault("missing@0.5-0.6")}, 0.01, 1);
  Sample<double> s;
  s.t = 0.55;
  EXPECT_FALSE(miss.apply(s, 0));
  s.t = 0.6;
  EXPECT_TRUE(miss.apply(s, 0));
}

TEST(FaultInjection, SpecsParseAndBadSpecsAreRejectedWithTheReason) {
  const FaultSpec f = parse_fault("bias:knee@4-8=5");
  EXPECT_EQ(f.kind, FaultKind::kBias);
  EXPECT_EQ(f.channel, FaultChannel::kKnee);
  EXPECT_DOUBLE_EQ(f.t0, 4);
  EXPECT_DOUBLE_EQ(f.t1, 8);
  EXPECT_NEAR(f.value, 5 * M_PI / 180, 1e-15);
  EXPECT_EQ(parse_fault("saturation@1-2").value, 400);
  EXPECT_EQ(parse_fault("missed_heel_strike@1-2").channel, FaultChannel::kLoad);
  for (const char* bad : {"nan@1-2", "nan:hip@1-2", "glitch:knee@1-2", "nan:knee@2-1", "nan:knee 1-2", "bias:knee@1-2",
                          "delay:knee@1-2=5", "nan:knee@1-2=3", "missed_heel_strike:knee@1-2", "nan:knee@1-x",
                          "bias:all@1-2=3", "missing:knee@1-2"}) {
    EXPECT_THROW(parse_fault(bad), std::invalid_argument) << bad;
  }
  try {
    parse_fault("glitch:knee@1-2");
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown kind 'glitch'"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tandem::sim
