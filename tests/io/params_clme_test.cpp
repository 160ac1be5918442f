#include <Eigen/Core>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "tandem/io/params.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using nlohmann::json;

template <typename S>
class PresetTyped : public ::testing::Test {};
TYPED_TEST_SUITE(PresetTyped, test::Scalars);

struct Printed {
  const char* file;
  double K[2][4];
  double k[2];  // deg, deg/s
};
// Paper 1, Appendix, as printed (K entries in the printed units: -, -, s, s / 1/s, 1/s, -, -).
const Printed kAppendix[] = {
    {"params/clme/vallery2009_level.json", {{-0.050, 0.105, -0.125, 0.012}, {18.481, 7.911, -1.78, 0.67}}, {21.73, -573.82}},
    {"params/clme/vallery2009_stair_ascent.json",
     {{-1.242, -0.189, -0.048, -0.046}, {-1.05, 0.79, -0.73, -0.25}},
     {93.10, 17.08}},
    {"params/clme/vallery2009_stair_descent.json",
     {{-1.372, -0.024, -0.147, -0.022}, {29.49, -1.08, -1.32, 0.97}},
     {72.82, -705.69}},
};

TYPED_TEST(PresetTyped, AppendixMappingsLoadExactlyAndInSi) {
  using S = TypeParam;
  for (const Printed& pr : kAppendix) {
    const LoadedClme<S> l = load_clme<S>(test::repo_path(pr.file));
    const ClmeMapping<S>& m = l.params.mapping;
    ASSERT_EQ(m.n_human, 2);
    ASSERT_EQ(m.n_prosthetic, 1);
    ASSERT_EQ(l.inputs, (std::vector<std::string>{"sound_hip", "sound_knee"}));
    for (int r = 0; r < 2; ++r) {
      for (int c = 0; c < 4; ++c) EXPECT_EQ(m.K(r, c), S(pr.K[r][c])) << pr.file << " K(" << r << "," << c << ")";
      // k converted deg -> rad on load
      EXPECT_NEAR(double(m.k(r)), pr.k[r] * M_PI / 180.0, test::tol<S>(1e-13, 1e-5)) << pr.file;
    }
    EXPECT_EQ(l.info.hip_angle_def, HipAngleDef::kHipJoint);
    EXPECT_EQ(l.params.joint.transmission_ratio, S(91));  // paper 1: planetary gear i = 91
    EXPECT_EQ(l.info.hash.size(), 16u);
  }
}

// Writes a modified copy of the level preset and returns the load error message ("" if it loaded).
std::string load_error(const std::function<void(json&)>& edit, const std::string& name = "bad.json") {
  std::ifstream f(test::repo_path("params/clme/vallery2009_level.json"));
  json j = json::parse(f);
  edit(j);
  const std::string path = test::temp_path(name);
  std::ofstream(path) << j.dump(2);
  try {
    (void)load_clme<double>(path);
  } catch (const ParamError& e) {
    return e.what();
  }
  return "";
}

void expect_contains(const std::string& msg, const std::string& part) {
  EXPECT_NE(msg.find(part), std::string::npos) << "message: " << msg << "\nexpected to contain: " << part;
}

TEST(ClmeParamFile, EveryMalformedFieldIsNamed) {
  expect_contains(load_error([](json& j) { j["mapping"].erase("K"); }), "field mapping.K: missing");
  expect_contains(load_error([](json& j) { j["mapping"]["K"][1] = json::array({1, 2, 3}); }),
                  "field mapping.K[1]: expected a row of 4 numbers");
  expect_contains(load_error([](json& j) { j["mapping"]["K"] = json::array({json::array({1, 2, 3, 4})}); }),
                  "field mapping.K: expected a 2 x 4 matrix");
  expect_contains(load_error([](json& j) { j["mapping"]["k"][0] = "x"; }), "field mapping.k[0]: expected a number");
  expect_contains(load_error([](json& j) { j["kalman"]["measurement_noise"][0][0][0] = -1.0; }),
                  "field kalman.measurement_noise[0]: negative or zero variance");
  expect_contains(load_error([](json& j) {
                    j["kalman"]["measurement_noise"][0] = json::array({json::array({1.0, 5.0}), json::array({5.0, 1.0})});
                  }),
                  "field kalman.measurement_noise[0]: covariance matrix is not positive definite");
  expect_contains(load_error([](json& j) { j["kalman"]["process_noise"][0] = -3; }),
                  "field kalman.process_noise[0]: expected a number in (0, 1e+12] deg^2/s^3, got -3");
  expect_contains(load_error([](json& j) { j["method"] = "magic"; }), "field method: unknown method \"magic\"");
  expect_contains(load_error([](json& j) { j["units"]["angle"] = "grad"; }), "field units.angle: unknown unit \"grad\"");
  expect_contains(load_error([](json& j) { j["hip_angle_def"] = "thigh"; }), "unknown hip angle definition \"thigh\"");
  expect_contains(load_error([](json& j) { j["controller"]["torque_limit"] = 0; }),
                  "field controller.torque_limit: expected a number in (0, 500] N m, got 0");
  expect_contains(load_error([](json& j) { j["kalman"]["mode"] = "fast"; }),
                  "field kalman.mode: expected \"time_varying\" or \"steady_state\"");
  expect_contains(load_error([](json& j) { j.erase("tandem_params"); }), "field tandem_params: missing");
  // non-finite: JSON has no NaN literal; nlohmann writes NaN as null
  expect_contains(load_error([](json& j) { j["mapping"]["k"][1] = std::nan(""); }),
                  "field mapping.k[1]: expected a number, got null");
  // a file that is not JSON at all
  const std::string path = test::temp_path("notjson.json");
  std::ofstream(path) << "{ \"method\": \"clme\", ";
  try {
    (void)load_clme<double>(path);
    FAIL();
  } catch (const ParamError& e) {
    expect_contains(e.what(), "notjson.json: not valid JSON");
  }
  EXPECT_THROW((void)load_clme<double>("/nonexistent/x.json"), ParamError);
  EXPECT_EQ(load_error([](json&) {}), "");  // the unmodified copy loads
}

// The joint range (limits.output_*) and the velocity-offset state (kalman.velocity_bias): read in
// the file's units to SI, defaults when absent, every malformed field named.
TEST(ClmeParamFile, OutputRangeAndVelocityBiasLoadAndAreValidated) {
  const LoadedClme<double> l = load_clme<double>(test::repo_path("params/clme/vallery2009_level.json"));
  EXPECT_NEAR(l.params.kalman[0].angle_min, -5 * M_PI / 180, 1e-12);
  EXPECT_NEAR(l.params.kalman[0].angle_max, 120 * M_PI / 180, 1e-12);
  EXPECT_NEAR(l.params.kalman[0].velocity_abs_max, 1000 * M_PI / 180, 1e-12);
  EXPECT_EQ(l.params.kalman[0].gate_chi2, 10.828);
  // absent: the knee defaults; present: read in deg
  std::ifstream f(test::repo_path("params/clme/vallery2009_level.json"));
  json doc = json::parse(f);
  doc["limits"].erase("output_angle_min");
  doc["limits"].erase("output_angle_max");
  doc["limits"].erase("output_velocity_abs_max");
  doc["kalman"]["velocity_bias"] = {{"enabled", true}, {"process_noise", 2500.0}, {"initial_sd", json::array({150.0})}};
  const std::string path = test::temp_path("defaults.json");
  std::ofstream(path) << doc.dump(2);
  const LoadedClme<float> d = load_clme<float>(path);
  EXPECT_EQ(d.params.kalman[0].angle_min, kKneeAngleMin<float>);
  EXPECT_EQ(d.params.kalman[0].angle_max, kKneeAngleMax<float>);
  EXPECT_EQ(d.params.kalman[0].velocity_abs_max, kKneeVelocityAbsMax<float>);
  EXPECT_TRUE(d.params.kalman[0].velocity_bias);
  EXPECT_NEAR(d.params.kalman[0].bias_process_noise, 2500 * std::pow(M_PI / 180, 2), 1e-6);
  EXPECT_NEAR(d.params.kalman[0].bias_initial_sd, 150 * M_PI / 180, 1e-6);
  EXPECT_EQ(d.params.kalman[0].states(), 3);

  expect_contains(load_error([](json& j) { j["limits"]["output_angle_max"] = json::array({-10}); }),
                  "field limits.output_angle_max: expected output_angle_max > output_angle_min");
  expect_contains(load_error([](json& j) { j["limits"].erase("output_angle_min"); }),
                  "field limits.output_angle_min: missing");
  expect_contains(load_error([](json& j) { j["limits"]["output_angle_min"] = json::array({-5, 0}); }),
                  "field limits.output_angle_min: expected an array of 1 numbers");
  expect_contains(load_error([](json& j) { j["limits"]["output_velocity_abs_max"] = json::array({0}); }),
                  "field limits.output_velocity_abs_max[0]: expected a number in (0, 10000] deg/s, got 0");
  expect_contains(load_error([](json& j) { j["safe"]["angle"] = json::array({-20}); }),
                  "safe.angle: expected a value inside limits.output_angle_min..max");
  expect_contains(load_error([](json& j) { j["kalman"]["velocity_bias"] = {{"enabled", 1}}; }),
                  "field kalman.velocity_bias.enabled: expected true or false, got 1");
  expect_contains(load_error([](json& j) { j["kalman"]["velocity_bias"] = {{"enabled", true}, {"initial_sd", 100}}; }),
                  "field kalman.velocity_bias.process_noise: missing");
  expect_contains(load_error([](json& j) {
                    j["kalman"]["velocity_bias"] = {{"enabled", true}, {"process_noise", 100}, {"initial_sd", -1}};
                  }),
                  "field kalman.velocity_bias.initial_sd: expected a number in (0, 10000] deg/s, got -1");
  EXPECT_EQ(load_error([](json& j) { j["kalman"]["velocity_bias"] = {{"enabled", false}}; }), "");
}

TEST(ClmeParamFile, SaveThenLoadRoundTrips) {
  const LoadedClme<double> a = load_clme<double>(test::repo_path("params/clme/vallery2009_stair_descent.json"));
  ClmeFileMeta meta;
  meta.name = "roundtrip";
  meta.inputs = a.inputs;
  meta.outputs = a.outputs;
  for (AngleUnit u : {AngleUnit::kDeg, AngleUnit::kRad}) {
    meta.unit = u;
    const std::string path = test::temp_path("roundtrip.json");
    save_clme(path, a.params, meta);
    EXPECT_FALSE(std::filesystem::exists(path + ".tmp~"));
    const LoadedClme<double> b = load_clme<double>(path);
    EXPECT_LT((Eigen::MatrixXd(a.params.mapping.K) - Eigen::MatrixXd(b.params.mapping.K)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((Eigen::VectorXd(a.params.mapping.k) - Eigen::VectorXd(b.params.mapping.k)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(a.params.kalman[0].process_noise, b.params.kalman[0].process_noise, 1e-9);
    EXPECT_LT((Eigen::MatrixXd(a.params.kalman[0].R) - Eigen::MatrixXd(b.params.kalman[0].R)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(a.params.joint.kp, b.params.joint.kp, 1e-9);
    EXPECT_NEAR(a.params.angle_max[1], b.params.angle_max[1], 1e-12);
    EXPECT_NEAR(a.params.kalman[0].angle_min, b.params.kalman[0].angle_min, 1e-12);
    EXPECT_NEAR(a.params.kalman[0].angle_max, b.params.kalman[0].angle_max, 1e-12);
    EXPECT_NEAR(a.params.kalman[0].velocity_abs_max, b.params.kalman[0].velocity_abs_max, 1e-12);
    EXPECT_EQ(a.params.kalman[0].velocity_bias, b.params.kalman[0].velocity_bias);
  }
  // with the velocity offset and a non-default range
  ClmeParams<double> p = a.params;
  p.kalman[0].velocity_bias = true;
  p.kalman[0].bias_process_noise = 0.3;
  p.kalman[0].bias_initial_sd = 4.0;
  p.kalman[0].angle_min = -0.05;
  p.kalman[0].angle_max = 1.9;
  p.kalman[0].velocity_abs_max = 12.0;
  ASSERT_TRUE(p.configure().ok());
  meta.unit = AngleUnit::kDeg;
  const std::string path = test::temp_path("roundtrip_bias.json");
  save_clme(path, p, meta);
  const LoadedClme<double> b = load_clme<double>(path);
  EXPECT_TRUE(b.params.kalman[0].velocity_bias);
  EXPECT_NEAR(b.params.kalman[0].bias_process_noise, 0.3, 1e-12);
  EXPECT_NEAR(b.params.kalman[0].bias_initial_sd, 4.0, 1e-12);
  EXPECT_NEAR(b.params.kalman[0].angle_min, -0.05, 1e-12);
  EXPECT_NEAR(b.params.kalman[0].angle_max, 1.9, 1e-12);
  EXPECT_NEAR(b.params.kalman[0].velocity_abs_max, 12.0, 1e-12);
}

TEST(ClmeParamFile, LoadControllerDispatchesOnMethod) {
  auto c = load_controller<float>(test::repo_path("params/clme/vallery2009_level.json"));
  ASSERT_NE(c, nullptr);
  EXPECT_STREQ(c->name(), "clme");
}

}  // namespace
}  // namespace tandem::io
