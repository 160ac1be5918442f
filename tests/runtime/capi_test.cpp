// The C example (examples/capi/example.c, a C program against libtandem_capi.so) against the C++
// controller stack on the same samples: the outputs must be identical to the last bit.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

#include "tandem/capi/tandem.h"
#include "tandem/runtime/runner.hpp"
#include "test_util.hpp"

namespace tandem::runtime {
namespace {

// The same formula as make_sample() in examples/capi/example.c.
Sample<double> make_sample(unsigned k) {
  const double pi = 3.14159265358979323846;
  const double t = 0.001 * static_cast<double>(k);
  const double w = 2.0 * pi;
  Sample<double> s;
  s.t = t;
  s.seq = k;
  s.human_angle[0] = 0.35 * std::sin(w * t);
  s.human_angle[1] = 0.5 + 0.45 * std::sin(w * t - 1.0);
  s.human_velocity[0] = 0.35 * w * std::cos(w * t);
  s.human_velocity[1] = 0.45 * w * std::cos(w * t - 1.0);
  s.motor_angle = 91.0 * (0.5 + 0.3 * std::sin(0.5 * w * t));
  s.motor_velocity = 91.0 * 0.3 * 0.5 * w * std::cos(0.5 * w * t);
  return s;
}

#ifdef TANDEM_CAPI_EXAMPLE
// The example without a supervisor file (the controller's own limits) and with the CLME knee file.
class CApiExample : public ::testing::TestWithParam<const char*> {};

TEST_P(CApiExample, CExampleMatchesTheCppControllerExactly) {
  const std::string params = test::repo_path("params/clme/vallery2009_level.json");
  const std::string sup = *GetParam() ? test::repo_path(GetParam()) : std::string();
  const unsigned steps = 3000;
  const std::string cmd = std::string(TANDEM_CAPI_EXAMPLE) + " " + params + " " + std::to_string(steps) + " " + sup;
  std::FILE* p = popen(cmd.c_str(), "r");
  ASSERT_NE(p, nullptr);
  std::string out;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof(buf), p)) > 0) out.append(buf, n);
  ASSERT_EQ(pclose(p), 0) << cmd;

  auto stack = make_controller_stack(params, 1000.0, sup);
  stack->supervised.enable();
  std::istringstream in(out);
  unsigned k_read = 0, faults = 0;
  int mode = 0;
  std::string torque_s, ref_s;
  unsigned lines = 0, nonzero = 0;
  for (unsigned k = 0; k < steps; ++k) {
    ASSERT_TRUE(static_cast<bool>(in >> k_read >> torque_s >> ref_s >> faults >> mode)) << "line " << k;
    const Command<double> c = stack->supervised.step(make_sample(k));
    ASSERT_EQ(k_read, k);
    // %.17g round-trips a double exactly
    ASSERT_EQ(std::strtod(torque_s.c_str(), nullptr), c.torque) << "step " << k;
    ASSERT_EQ(std::strtod(ref_s.c_str(), nullptr), c.ref_angle) << "step " << k;
    ASSERT_EQ(faults, c.faults) << "step " << k;
    ASSERT_EQ(mode, static_cast<int>(stack->supervised.supervisor().mode));
    if (c.torque != 0) ++nonzero;
    ++lines;
  }
  EXPECT_EQ(lines, steps);
  EXPECT_GT(nonzero, steps / 2) << "the example must exercise a driven knee, not only zeros";
}
INSTANTIATE_TEST_SUITE_P(Supervisors, CApiExample, ::testing::Values("", "params/supervisor/vallery2009_knee.json"));
#endif

// The phase preset through the C ABI: the same outputs as the C++ stack, bit for bit, on a walking
// thigh with a load cell, and past start-up the estimator is ready (no kFaultNotReady).
TEST(CApi, PhasePresetStepsExactlyLikeTheCppStack) {
  const std::string params = test::repo_path("params/phase/schreiber2019.json");
  tandem_controller* c = tandem_create(params.c_str(), 100);
  ASSERT_NE(c, nullptr) << tandem_last_error();
  auto stack = make_controller_stack(params, 100.0);
  tandem_enable(c);
  stack->supervised.enable();
  const double pi = 3.14159265358979323846;
  int ready = 0;
  for (unsigned k = 0; k < 600; ++k) {
    const double t = 0.01 * k, ph = t / 1.05;
    Sample<double> s;
    s.t = t;
    s.seq = k;
    s.thigh_angle = (4.0 + 20.0 * std::cos(2 * pi * ph)) * pi / 180;
    s.load_fz = (ph - std::floor(ph) < 0.62 ? 700.0 : 0.0) + 1.5 * std::sin(0.7 * k);
    s.motor_angle = 50.0 * (0.35 + 0.3 * std::sin(2 * pi * ph));
    tandem_sample cs;
    std::memset(&cs, 0, sizeof(cs));
    cs.t = s.t;
    cs.seq = s.seq;
    cs.thigh_angle = s.thigh_angle;
    cs.load_fz = s.load_fz;
    cs.motor_angle = s.motor_angle;
    tandem_command out;
    ASSERT_EQ(tandem_step(c, &cs, &out), 0);
    const Command<double> want = stack->supervised.step(s);
    ASSERT_EQ(out.torque, want.torque) << k;
    ASSERT_EQ(out.ref_angle, want.ref_angle) << k;
    ASSERT_EQ(out.faults, want.faults) << k;
    if (k > 100 && !(out.faults & kFaultNotReady)) ++ready;
  }
  EXPECT_EQ(ready, 499);
  tandem_destroy(c);
}

TEST(CApi, InProcessCallsHandleErrorsWithoutCrashing) {
  EXPECT_EQ(tandem_abi_version(), TANDEM_ABI_VERSION);
  EXPECT_EQ(tandem_create(nullptr, 1000), nullptr);
  EXPECT_NE(std::string(tandem_last_error()).find("NULL"), std::string::npos);
  EXPECT_EQ(tandem_create("/nonexistent.json", 1000), nullptr);
  EXPECT_NE(std::string(tandem_last_error()).find("/nonexistent.json"), std::string::npos) << tandem_last_error();
  const std::string params = test::repo_path("params/clme/vallery2009_level.json");
  EXPECT_EQ(tandem_create(params.c_str(), -1), nullptr);
  EXPECT_NE(std::string(tandem_last_error()).find("rate"), std::string::npos) << tandem_last_error();

  tandem_controller* c = tandem_create(params.c_str(), 1000);
  ASSERT_NE(c, nullptr) << tandem_last_error();
  tandem_command out;
  EXPECT_EQ(tandem_step(c, nullptr, &out), -1);
  EXPECT_EQ(out.torque, 0.0);
  EXPECT_EQ(out.faults, static_cast<std::uint32_t>(kFaultSafeState));
  tandem_sample s;
  std::memset(&s, 0, sizeof(s));
  s.motor_angle = std::nan("");  // a bad sensor value is a fault, not an error
  tandem_enable(c);
  EXPECT_EQ(tandem_step(c, &s, &out), 0);
  EXPECT_TRUE(std::isfinite(out.torque));
  EXPECT_NE(out.faults & kFaultNonFiniteInput, 0u);
  tandem_reset(c);
  tandem_destroy(c);
  tandem_destroy(nullptr);
}

}  // namespace
}  // namespace tandem::runtime
