// MLCM parameter files: the presets reproduce Table II and Phi of paper 2 exactly after conversion
// to SI, and every malformed field gives a message naming the field.
#include "tandem/io/params_mlcm.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "test_util.hpp"

namespace tandem {
namespace {

using nlohmann::json;

struct TableII {
  double kp_st, kp_sw, kd_st, kd_sw, hip_max, hip_min, knee_max, knee_min, a0, leg;
  bool pair;
};
// Table II of paper 2 (Kp in N m/deg, Kd in N m s/deg, angles in deg, A0 in s, l_leg in m)
const TableII kTable[4] = {
    {4.5, 1.6, 0.3, 0.2, 35, -20, 65, -5, 0.2681, 1.0, true},
    {4.5, 1.6, 0.3, 0.2, 35, -20, 65, -5, 0.2681, 1.0, true},
    {2.2, 2.2, 0.25, 0.25, 35, -25, 65, -5, 0.25, 0.805, false},
    {2.2, 2.2, 0.25, 0.25, 35, -25, 70, -5, 0.24, 0.805, false},
};

std::string preset(int subject) { return test::repo_path("params/mlcm/lv2024_subject" + std::to_string(subject) + ".json"); }

template <typename S>
class MlcmParamsFile : public ::testing::Test {};
TYPED_TEST_SUITE(MlcmParamsFile, test::Scalars);

TYPED_TEST(MlcmParamsFile, PresetsReproduceTableTwoAndThePapersPhiInSI) {
  using S = TypeParam;
  const double d = M_PI / 180.0;
  auto near = [](S got, double want) {
    // exact up to the scalar's rounding of the converted value
    EXPECT_NEAR(double(got), want, std::abs(want) * test::tol<S>(1e-15, 1e-7) + 1e-300) << want;
  };
  for (int k = 1; k <= 4; ++k) {
    SCOPED_TRACE("subject " + std::to_string(k));
    const io::LoadedMlcm<S> L = io::load_mlcm<S>(preset(k));
    const MlcmParams<S>& p = L.params;
    const TableII& t = kTable[k - 1];
    EXPECT_EQ(L.info.method, "mlcm");
    EXPECT_EQ(L.info.hip_angle_def, io::HipAngleDef::kThighInclination);
    EXPECT_NE(L.info.source.find("Table II"), std::string::npos);
    EXPECT_EQ(L.stance_swing_gains, t.pair);
    near(p.stance.kp, t.kp_st / d);
    near(p.swing.kp, t.kp_sw / d);
    near(p.stance.kd, t.kd_st / d);
    near(p.swing.kd, t.kd_sw / d);
    near(p.mapping.hip_max, t.hip_max * d);
    near(p.mapping.hip_min, t.hip_min * d);
    near(p.mapping.knee_max, t.knee_max * d);
    near(p.mapping.knee_min, t.knee_min * d);
    near(p.lag.a0, t.a0);
    near(p.gait.leg_length, t.leg);
    // Phi = (B00 B10 B01 B11 B02 B12) with v in km/h -> B1m x 3.6 for v in m/s
    near(p.mapping.b0[0], -0.7104);
    near(p.mapping.b1[0], 0.0124 * 3.6);
    near(p.mapping.b0[1], -0.8533);
    near(p.mapping.b1[1], 0.0595 * 3.6);
    near(p.mapping.b0[2], 1.7419);
    near(p.mapping.b1[2], -0.0622 * 3.6);
    // A1 = -0.0310 per km/h = -0.1116 s/m (Eq. 14), A2 = 0.1077
    near(p.lag.a1, -0.1116);
    near(p.lag.a2, 0.1077);
    // estimator limits of Sec. III-A.2 and A.3, transmission of Sec. II-A, 100 Hz of Sec. II-B
    near(p.gait.period_min, 0.9);
    near(p.gait.period_max, 2.0);
    near(p.gait.period_fallback, 0.9);
    near(p.gait.hip_max_lo, 20 * d);
    near(p.gait.hip_max_hi, 35 * d);
    near(p.gait.hip_min_lo, -25 * d);
    near(p.gait.hip_min_hi, -10 * d);
    near(p.gait.speed_min, 1.5 / 3.6);
    near(p.gait.speed_max, 4.5 / 3.6);
    near(p.heel.on_delta, 50);
    near(p.stance.transmission_ratio, 50);
    near(p.control_rate, 100);
    // the defaults of the core are Subject 1's mapping: one source of the paper's numbers
    const MlcmMapping<S> def;
    near(def.b1[1], double(p.mapping.b1[1]));
  }
}

TYPED_TEST(MlcmParamsFile, LoadControllerBuildsAnMlcmController) {
  using S = TypeParam;
  for (int k = 1; k <= 4; ++k) {
    const auto c = io::load_controller<S>(preset(k));
    ASSERT_TRUE(c);
    EXPECT_STREQ(c->name(), "mlcm");
    Sample<S> in;
    in.t = S(0);
    const Command<S> cmd = c->step(in);
    EXPECT_TRUE(std::isfinite(double(cmd.torque)));
  }
}

// ---- malformed files ---------------------------------------------------------------------------

class MlcmParamsErrors : public ::testing::Test {
 protected:
  json base() {
    std::ifstream f(preset(1));
    return json::parse(f);
  }
  std::string write(const json& j) {
    const std::string path = test::temp_path("mlcm_bad_" + std::to_string(n_++) + ".json");
    std::ofstream(path) << j.dump(2);
    return path;
  }
  // Loads a file built from the preset by `edit`; expects a ParamError naming `field`.
  template <typename Edit>
  void expect_error(const std::string& field, Edit edit) {
    json j = base();
    edit(j);
    const std::string path = write(j);
    try {
      (void)io::load_mlcm<double>(path);
      ADD_FAILURE() << "no error for " << field;
    } catch (const io::ParamError& e) {
      const std::string msg = e.what();
      EXPECT_NE(msg.find(field), std::string::npos) << "message: " << msg << "\nexpected field: " << field;
      EXPECT_NE(msg.find(path), std::string::npos) << msg;
    }
  }
  int n_ = 0;
};

TEST_F(MlcmParamsErrors, EveryMalformedFieldIsNamed) {
  expect_error("method", [](json& j) { j["method"] = "clme"; });
  expect_error("units.speed", [](json& j) { j["units"]["speed"] = "mph"; });
  expect_error("units.angle", [](json& j) { j["units"]["angle"] = "grad"; });
  expect_error("units.length", [](json& j) { j["units"]["length"] = "mm"; });
  expect_error("units.torque", [](json& j) { j["units"].erase("torque"); });
  expect_error("control_rate", [](json& j) { j["control_rate"] = -100; });
  expect_error("mapping.phi", [](json& j) { j["mapping"]["phi"] = {1, 2, 3}; });
  expect_error("mapping.phi[2]", [](json& j) { j["mapping"]["phi"][2] = "x"; });
  expect_error("mapping.hip_range", [](json& j) { j["mapping"]["hip_range"] = {35, -20}; });
  expect_error("mapping.knee_range", [](json& j) { j["mapping"].erase("knee_range"); });
  expect_error("lag.A0", [](json& j) { j["lag"]["A0"] = 11.0; });
  expect_error("lag", [](json& j) { j["lag"]["A0"] = -0.1; });  // tau = -0.1 - 0.1116 v T + 0.1077 T < 0: configure()
  expect_error("lag.A1", [](json& j) { j["lag"]["A1"] = nullptr; });
  expect_error("lag.rate_max", [](json& j) { j["lag"]["rate_max"] = 1.5; });
  expect_error("lag", [](json& j) { j["lag"]["A2"] = -1.0; });  // Eq. 9 negative: configure()
  expect_error("gait.leg_length", [](json& j) { j["gait"]["leg_length"] = 0; });
  expect_error("gait.period_range", [](json& j) { j["gait"]["period_range"] = {2.0, 0.9}; });
  expect_error("gait.period_fallback", [](json& j) { j["gait"]["period_fallback"] = 3.0; });
  expect_error("gait.hip_max_range", [](json& j) { j["gait"]["hip_max_range"] = {20}; });
  expect_error("gait.hip_min_range", [](json& j) { j["gait"]["hip_min_range"] = {-10, 5}; });
  expect_error("gait.speed_range", [](json& j) { j["gait"]["speed_range"] = {0, 4.5}; });
  expect_error("heel_strike.off_delta", [](json& j) { j["heel_strike"]["off_delta"] = 60; });
  expect_error("heel_strike.fz0_mode", [](json& j) { j["heel_strike"]["fz0_mode"] = "auto"; });
  expect_error("heel_strike.min_interval", [](json& j) { j["heel_strike"]["min_interval"] = 0; });
  expect_error("heel_strike.fz_range", [](json& j) { j["heel_strike"]["fz_range"] = {100, 5000}; });
  expect_error("hip_filter.window", [](json& j) { j["hip_filter"]["window"] = 2.0; });
  expect_error("limits.knee_reference", [](json& j) { j["limits"]["knee_reference"] = {10, 5}; });
  expect_error("safe.angle", [](json& j) { j["safe"]["angle"] = 150; });
  expect_error("controller.kp", [](json& j) { j["controller"]["kp"] = {4.5, 1.6, 1.0}; });
  expect_error("controller.kp[1]", [](json& j) { j["controller"]["kp"] = {4.5, -1.6}; });
  expect_error("controller.kd", [](json& j) { j["controller"]["kd"] = 0.3; });  // pair vs single
  expect_error("controller.torque_limit", [](json& j) { j["controller"]["torque_limit"] = 0; });
  expect_error("controller.transmission_ratio", [](json& j) { j["controller"]["transmission_ratio"] = 0; });
  expect_error("hip_angle_def", [](json& j) { j["hip_angle_def"] = "thigh"; });
}

TEST_F(MlcmParamsErrors, ANegativeInterceptIsAcceptedWhenEq9StaysPositive) {
  // Eq. 9 is a regression: its intercept A0 may be negative as long as tau > 0 over the speed and
  // period ranges. A0 = -0.05 s, A1 = -0.0310 per km/h, A2 = 0.4 over 1.5..4.5 km/h and 0.9..2.0 s:
  // the smallest corner is v = 4.5 km/h, T = 0.9 s: -0.05 - 0.0310 * 4.5 * 0.9 + 0.4 * 0.9 = 0.18445 s.
  json j = base();
  j["lag"]["A0"] = -0.05;
  j["lag"]["A2"] = 0.4;
  const auto p = io::load_mlcm<double>(write(j)).params;
  EXPECT_DOUBLE_EQ(p.lag.a0, -0.05);
  EXPECT_NEAR(p.lag_min, -0.05 - 0.0310 * 4.5 * 0.9 + 0.4 * 0.9, 1e-12);
  EXPECT_NEAR(p.lag_max, -0.05 - 0.0310 * 1.5 * 2.0 + 0.4 * 2.0, 1e-12);
}

TEST_F(MlcmParamsErrors, SpeedInMetresPerSecondFilesGiveTheSameSIParameters) {
  // the same preset written with v in m/s: B1m and A1 divided by 3.6, speed limits in m/s
  json j = base();
  j["units"]["speed"] = "m/s";
  for (int i : {1, 3, 5}) j["mapping"]["phi"][i] = j["mapping"]["phi"][i].get<double>() * 3.6;
  j["lag"]["A1"] = j["lag"]["A1"].get<double>() * 3.6;
  j["gait"]["speed_range"] = {1.5 / 3.6, 4.5 / 3.6};
  j["speed_rate_max"] = 2.0 / 3.6;
  const auto a = io::load_mlcm<double>(preset(1)).params;
  const auto b = io::load_mlcm<double>(write(j)).params;
  for (int m = 0; m < 3; ++m) EXPECT_NEAR(a.mapping.b1[m], b.mapping.b1[m], 1e-15);
  EXPECT_NEAR(a.lag.a1, b.lag.a1, 1e-15);
  EXPECT_NEAR(a.gait.speed_max, b.gait.speed_max, 1e-15);
  EXPECT_NEAR(a.speed_rate_max, b.speed_rate_max, 1e-15);
}

}  // namespace
}  // namespace tandem
