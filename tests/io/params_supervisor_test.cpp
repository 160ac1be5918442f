// The "supervisor" block of parameter files: paper units converted to SI, defaults, and a clear
// message naming the field for every malformed or impossible value.
#include "tandem/io/params_supervisor.hpp"
#include "tandem/io/params.hpp"

#include <cmath>
#include <cstdio>
#include <string>

#include "test_util.hpp"

namespace tandem::io {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// The ParamError message of parsing `text`, or "" when it loads.
std::string error_of(const std::string& text) {
  try {
    (void)parse_supervisor<double>(text, "t.json");
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

template <typename S>
class SupervisorFileTyped : public ::testing::Test {};
TYPED_TEST_SUITE(SupervisorFileTyped, test::Scalars);

TYPED_TEST(SupervisorFileTyped, VendoredKneeFileGivesThePaperHardwareInSi) {
  using S = TypeParam;
  const auto l = load_supervisor<S>(test::repo_path("params/supervisor/lv2024_knee.json"));
  EXPECT_NEAR(double(l.params.angle_min), -5 * kDeg, 1e-6);
  EXPECT_NEAR(double(l.params.angle_max), 120 * kDeg, 1e-6);
  EXPECT_NEAR(double(l.params.velocity_limit), 573 * kDeg, 1e-5);  // 10.0007 rad/s
  // 3.4907 N m/deg = 200 N m/rad; 0.034907 N m s/deg = 2 N m s/rad
  EXPECT_NEAR(double(l.params.soft_stiffness), 200.0, 1e-3);
  EXPECT_NEAR(double(l.params.soft_damping), 2.0, 1e-4);
  EXPECT_EQ(double(l.params.torque_limit), 110.0);
  EXPECT_EQ(l.params.safe_state, SafeState::kDamping);
  EXPECT_EQ(l.params.estop_action, EstopAction::kZeroTorque);
  EXPECT_TRUE(l.fallback.hot_standby);
  EXPECT_NEAR(double(l.fallback.fallback_time), 0.1, 1e-7);
  EXPECT_EQ(double(l.params.stale_periods), 2.5);  // a gap of more than 2.5 control periods is stale
  EXPECT_TRUE(l.params.validate().ok());
}

TYPED_TEST(SupervisorFileTyped, ClmeKneeFileMatchesTheClmeHardwareAndPreset) {
  using S = TypeParam;
  const auto l = load_supervisor<S>(test::repo_path("params/supervisor/vallery2009_knee.json"));
  const auto c = load_clme<double>(test::repo_path("params/clme/vallery2009_level.json"));
  EXPECT_EQ(double(l.params.gear_ratio), 91.0);                        // paper 1: planetary gear i = 91
  EXPECT_EQ(double(l.params.gear_ratio), double(c.params.joint.transmission_ratio));
  EXPECT_EQ(double(l.params.torque_limit), double(c.params.joint.torque_limit));  // 40 N m
  // the motor can deliver the limit: 0.0603 N m/A x 10 A x 91 = 54.9 N m peak at the knee;
  // continuous 0.0603 x 3.17 x 91 = 17.4 N m
  EXPECT_NEAR(double(l.params.torque_constant * l.params.current_peak * l.params.gear_ratio), 54.87, 0.01);
  EXPECT_GT(double(l.params.torque_constant * l.params.current_peak * l.params.gear_ratio), double(l.params.torque_limit));
  EXPECT_NEAR(double(l.params.torque_constant * l.params.current_continuous * l.params.gear_ratio), 17.39, 0.01);
  EXPECT_NEAR(double(l.params.nominal_dt), 0.001, 1e-9);                 // 1 kHz
  EXPECT_TRUE(l.params.validate().ok());
}

TEST(SupervisorFile, EmptyBlockGivesTheDefaults) {
  const auto l = parse_supervisor<double>(R"({"supervisor": {}})", "t.json");
  const SupervisorParams<double> d;
  EXPECT_EQ(l.params.torque_limit, d.torque_limit);
  EXPECT_EQ(l.params.angle_max, d.angle_max);
  EXPECT_EQ(l.fallback.input_fault_mask, kDefaultInputFaultMask);
}

TEST(SupervisorFile, EnumsAndFaultNames) {
  const auto l = parse_supervisor<double>(
      R"({"supervisor": {"safe_state": "hold", "estop_action": "safe_state", "hold_stiffness_nm_per_deg": 1,
          "fallback": {"input_faults": ["non_finite_input", "load_cell_stuck"], "hot_standby": false}}})",
      "t.json");
  EXPECT_EQ(l.params.safe_state, SafeState::kHold);
  EXPECT_EQ(l.params.estop_action, EstopAction::kSafeState);
  EXPECT_NEAR(l.params.hold_stiffness, 180 / 3.14159265358979323846, 1e-9);
  EXPECT_EQ(l.fallback.input_fault_mask, std::uint32_t(kFaultNonFiniteInput | kFaultLoadCellStuck));
  EXPECT_FALSE(l.fallback.hot_standby);
}

TEST(SupervisorFile, MalformedFieldsNameTheFieldAndWhatWasExpected) {
  struct Case {
    const char* text;
    const char* expect;
  };
  const Case cases[] = {
      {R"({})", "t.json: field supervisor: missing"},
      {R"([1, 2])", "expected a JSON object at the top level"},
      {R"({"supervisor": 3})", "field supervisor: expected an object, got 3"},
      {R"({"supervisor": {"torque_limit_nm": "110"}})", "field supervisor.torque_limit_nm: expected a number, got \"110\""},
      {R"({"supervisor": {"torque_limit_nm": -1}})", "field supervisor.torque_limit_nm: expected a number in (0, 500] N m, got -1"},
      {R"({"supervisor": {"torque_limit_nm": null}})", "field supervisor.torque_limit_nm: expected a number, got null"},
      {R"({"supervisor": {"soft_zone_deg": 0}})", "field supervisor.soft_zone_deg: expected a number in (0, 90] deg"},
      {R"({"supervisor": {"torque_limit": 110}})", "field supervisor.torque_limit: unknown field"},
      {R"({"supervisor": {"safe_state": "brake"}})",
       "field supervisor.safe_state: expected \"damping\", \"zero_torque\" or \"hold\", got \"brake\""},
      {R"({"supervisor": {"estop_action": 1}})", "field supervisor.estop_action: expected a string, got 1"},
      {R"({"supervisor": {"angle_min_deg": 120, "angle_max_deg": -5}})", "angle_min, angle_max: expected finite values"},
      {R"({"supervisor": {"current_peak_a": 10}})", "current_peak: expected a finite value >= current_continuous"},
      {R"({"supervisor": {"safe_torque_limit_nm": 500}})", "safe_torque_limit: expected a finite value in [0, torque_limit]"},
      {R"({"supervisor": {"fallback": {"hot_standby": "yes"}}})",
       "field supervisor.fallback.hot_standby: expected true or false, got \"yes\""},
      {R"({"supervisor": {"fallback": {"input_faults": ["nan_input"]}}})",
       "field supervisor.fallback.input_faults[0]: expected a fault name"},
      {R"({"supervisor": {"fallback": {"input_faults": []}}})", "field supervisor.fallback.input_faults: expected at least one"},
      {R"({"supervisor": {"fallback": {"transition_rate_nm_s": 0}}})",
       "field supervisor.fallback.transition_rate_nm_s: expected a number in (0, 1000000] N m/s"},
      {R"({"supervisor": {"fallback": {"fallback_time": 1}}})", "field supervisor.fallback.fallback_time: unknown field"},
      {R"({"supervisor": {"stale_periods": 1}})", "field supervisor.stale_periods: expected a number in [1.5, 100], got 1"},
      {R"({"supervisor": {"stale_periods": -3}})", "field supervisor.stale_periods: expected a number in [1.5, 100], got -3"},
      {R"({"supervisor": {"max_dt_s": 0.05}})", "field supervisor.max_dt_s: unknown field"},
      {R"({"supervisor": {"nominal_dt_s": 1}})", "field supervisor.nominal_dt_s: expected a number in [5e-05, 0.1] s, got 1"},
      {R"({"supervisor": {"torque_limit_nm": 1e999}})", "not valid JSON"},
      {R"({"supervisor": )", "t.json: not valid JSON"},
  };
  for (const Case& c : cases) {
    const std::string msg = error_of(c.text);
    EXPECT_NE(msg.find(c.expect), std::string::npos) << c.text << "\n  got: " << msg;
  }
}

TEST(SupervisorFile, MissingFileIsAClearError) {
  try {
    (void)load_supervisor<double>(test::repo_path("params/supervisor/none.json"));
    FAIL() << "no error";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("cannot open file"), std::string::npos);
  }
}

}  // namespace
}  // namespace tandem::io

namespace tandem::io {
namespace {

TEST(SupervisorFile, OverflowingNumberInAFileIsAParamError) {
  const std::string path = test::temp_path("supervisor_overflow_test.json");
  {
    std::FILE* f = std::fopen(path.c_str(), "w");
    ASSERT_NE(f, nullptr);
    std::fputs(R"({"supervisor": {"torque_limit_nm": 1e999}})", f);
    std::fclose(f);
  }
  try {
    (void)load_supervisor<float>(path);
    FAIL() << "no error";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace tandem::io
