// The supervisor's per-step guarantee over adversarial streams (tests/adversarial_stream.hpp) for
// every controller as the runtime builds it: the CLME, MLCM, FSM and phase presets and the chain
// MLCM -> FSM, at rates from 50 Hz to 2 kHz, with the default supervisor rule and the preset
// supervisor files (damping, hold and zero-torque safe states, both estop actions), and once
// through the C ABI. On every step: torque finite, |torque| <= torque_limit, and
// |torque - previous| <= torque_rate_limit / rate, the onset of an estop excepted (there
// |torque| <= torque_rate_limit / rate from zero). The long form is `tandem_adversarial`
// (docs/safety.md).
#include <gtest/gtest.h>

#include <cstring>
#include <string>

#include "adversarial_stream.hpp"
#include "tandem/capi/tandem.h"
#include "tandem/io/params.hpp"
#include "tandem/runtime/runner.hpp"
#include "test_util.hpp"

namespace tandem::runtime {
namespace {

std::string describe(const adversarial::Violation& v) {
  return "step " + std::to_string(v.step) + ": torque " + std::to_string(v.prev) + " -> " + std::to_string(v.torque) +
         " (allowance " + std::to_string(v.allowance) + "), t " + std::to_string(v.t) + " after " +
         std::to_string(v.t_prev) + ", faults " + std::to_string(v.faults) + ", mode " + std::to_string(v.mode_before) +
         " -> " + std::to_string(v.mode_after) + (v.estop_onset ? " (estop onset)" : "");
}

// A supervisor file of the preset with another safe state / estop action.
std::string variant(const std::string& base, const char* safe, const char* estop, const std::string& name) {
  std::ifstream f(base);
  nlohmann::json j = nlohmann::json::parse(f);
  j["supervisor"]["safe_state"] = safe;
  j["supervisor"]["estop_action"] = estop;
  const std::string out = test::temp_path(name);
  std::ofstream(out) << j.dump(2);
  return out;
}

TEST(Adversarial, EveryControllerAtEveryRateKeepsThePerStepBound) {
  const auto dir = test::test_temp_dir();
  const std::string clme = adversarial::with_rate_range(test::repo_path("params/clme/vallery2009_level.json"), dir, 50, 2000);
  const std::string mlcm = adversarial::with_rate_range(test::repo_path("params/mlcm/lv2024_subject1.json"), dir, 50, 2000);
  const std::string fsm = adversarial::with_rate_range(test::repo_path("params/fsm/default_knee.json"), dir, 50, 2000);
  const std::string phase = adversarial::with_rate_range(test::repo_path("params/phase/schreiber2019.json"), dir, 50, 2000);
  const std::string clme_sup = test::repo_path("params/supervisor/vallery2009_knee.json");
  const std::string lv_sup = test::repo_path("params/supervisor/lv2024_knee.json");
  const std::string sups[2][4] = {
      {"", clme_sup, variant(clme_sup, "hold", "safe_state", "c_hold.json"), variant(clme_sup, "zero_torque", "zero_torque", "c_zero.json")},
      {"", lv_sup, variant(lv_sup, "hold", "safe_state", "l_hold.json"), variant(lv_sup, "damping", "safe_state", "l_damp.json")}};
  const double rates[] = {50, 100, 250, 500, 1000, 2000};
  adversarial::Counts total;
  std::uint64_t seed = 11;
  // 0 CLME, 1 MLCM, 2 FSM, 3 the phase estimator, 4 the chain MLCM -> FSM
  for (int ctl = 0; ctl < 5; ++ctl) {
    adversarial::Counts per;
    for (int ri = 0; ri < 6; ++ri) {
      const double rate = rates[ri];
      const std::string& sup = sups[ctl == 0 ? 0 : 1][(ri + ctl) % 4];
      const std::string& params = ctl == 0 ? clme : ctl == 2 ? fsm : ctl == 3 ? phase : mlcm;
      SCOPED_TRACE("controller " + std::to_string(ctl) + " at " + std::to_string(rate) + " Hz, supervisor '" + sup + "'");
      auto stack = make_controller_stack(params, rate, sup);
      adversarial::Stream g(seed++, rate, stack->transmission_ratio);
      adversarial::Violation v;
      if (ctl < 4) {
        adversarial::run(stack->supervised, g, 12000, 1.0 / rate, per, &v);
      } else {  // the chain MLCM -> FSM behind one supervisor
        std::unique_ptr<Controller<double>> fb = io::load_controller<double>(fsm);
        Controller<double>* chain[2] = {stack->primary.get(), fb.get()};
        SupervisedController<double> sc;
        ASSERT_TRUE(sc.configure(stack->supervisor_params, FallbackParams<double>{}, chain, 2).ok());
        adversarial::run(sc, g, 12000, 1.0 / rate, per, &v);
      }
      ASSERT_FALSE(v.seen) << describe(v);
    }
    EXPECT_EQ(per.violations(), 0u);
    EXPECT_GT(per.latches_above_10nm, 5u) << "controller " << ctl << ": faults must latch while the knee is driven";
    EXPECT_GT(per.active_steps, per.samples / 4) << "controller " << ctl;
    if (ctl == 4) {
      EXPECT_GT(per.fallbacks, 0u) << "the chain must switch to its fallback";
    }
    total.add(per);
  }
  // the streams reach the cases the guarantee is about
  EXPECT_EQ(total.samples, 5u * 6u * 12000u);
  EXPECT_GT(total.estop_onsets, 100u);
  EXPECT_GT(total.late_samples, 1000u);
  EXPECT_GT(total.latches, 200u);
  EXPECT_GT(total.rate_limited, 2000u);
  EXPECT_GT(total.max_step, 1.0);  // the bound was reached, not only respected
}

// The same stream through the C ABI (tandem_create_with_supervisor), the mode of the last command
// standing for the mode before the step.
TEST(Adversarial, TheCAbiKeepsThePerStepBound) {
  const std::string params = test::repo_path("params/clme/vallery2009_level.json");
  const std::string sup = test::repo_path("params/supervisor/vallery2009_knee.json");
  for (const char* s : {static_cast<const char*>(nullptr), sup.c_str()}) {
    tandem_controller* c = tandem_create_with_supervisor(params.c_str(), s, 1000);
    ASSERT_NE(c, nullptr) << tandem_last_error();
    adversarial::Stream g(s ? 5 : 6, 1000, 91);
    adversarial::Checker ck;
    ck.torque_limit = 40;  // CLME's own limit, with and without the file
    ck.torque_rate_limit = 2000;
    ck.nominal_dt = 0.001;
    adversarial::Counts k;
    adversarial::Violation v;
    int mode = 0;
    tandem_enable(c);
    for (int i = 0; i < 30000; ++i) {
      const adversarial::StreamSample x = g.next();
      switch (x.action) {
        case adversarial::Action::kNone: break;
        case adversarial::Action::kEnable: tandem_enable(c); break;
        case adversarial::Action::kDisable: tandem_disable(c); break;
        case adversarial::Action::kClear: tandem_request_clear(c); break;
        case adversarial::Action::kReset: tandem_reset(c); break;
      }
      tandem_sample in;
      std::memset(&in, 0, sizeof(in));
      in.t = x.in.t;
      in.seq = x.in.seq;
      in.estop = x.in.estop ? 1u : 0u;
      for (int j = 0; j < TANDEM_MAX_HUMAN_JOINTS; ++j) {
        in.human_angle[j] = x.in.human_angle[j];
        in.human_velocity[j] = x.in.human_velocity[j];
        in.human_accel[j] = x.in.human_accel[j];
      }
      in.thigh_angle = x.in.thigh_angle;
      in.load_fz = x.in.load_fz;
      in.motor_angle = x.in.motor_angle;
      in.motor_velocity = x.in.motor_velocity;
      tandem_command out;
      ASSERT_EQ(tandem_step(c, &in, &out), 0);
      ck.check(k, &v, static_cast<SupervisorMode>(mode), x.in, out.torque, out.faults,
               static_cast<SupervisorMode>(out.supervisor_mode));
      mode = out.supervisor_mode;
    }
    tandem_destroy(c);
    ASSERT_FALSE(v.seen) << describe(v);
    EXPECT_EQ(k.violations(), 0u);
    EXPECT_GT(k.estop_onsets, 5u);
    EXPECT_GT(k.latches, 10u);
  }
}

}  // namespace
}  // namespace tandem::runtime
