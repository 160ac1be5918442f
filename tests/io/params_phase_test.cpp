// Phase parameter files ("method": "phase"): the bundled preset loads in float and double behind
// load_controller, save_phase round-trips every field, and every malformed field is a ParamError
// naming it; an invalid result never replaces a file.
#include "tandem/io/params_phase.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "io/temp_files.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

using nlohmann::json;
const std::string kPreset = "params/phase/schreiber2019.json";

template <typename S>
class PhaseParamsFile : public ::testing::Test {};
TYPED_TEST_SUITE(PhaseParamsFile, test::Scalars);

TYPED_TEST(PhaseParamsFile, PresetLoadsInSIBehindLoadController) {
  using S = TypeParam;
  const std::string path = test::repo_path(kPreset);
  const io::LoadedPhase<S> l = io::load_phase<S>(path);
  EXPECT_EQ(l.info.method, "phase");
  EXPECT_EQ(l.info.hip_angle_def, io::HipAngleDef::kThighInclination);
  EXPECT_EQ(l.info.prosthetic_side, io::Side::kNone);  // "any"
  EXPECT_NE(l.info.source.find("CC BY 4.0"), std::string::npos);
  // the file's degrees are radians inside: the thigh centre of a walking thigh is a few degrees
  const json j = json::parse(test::slurp(path));
  EXPECT_NEAR(double(l.params.portrait.thigh_center), j["portrait"]["thigh_center"].get<double>() * M_PI / 180,
              test::tol<S>(1e-15, 1e-8));
  EXPECT_NEAR(double(l.params.joint.kp), j["controller"]["kp"].get<double>() * 180 / M_PI, test::tol<S>(1e-9, 1e-3));
  EXPECT_NEAR(double(l.params.knee.term[0].coef[0]), j["knee"]["coef"][0][0].get<double>() * M_PI / 180,
              test::tol<S>(1e-15, 1e-7));
  EXPECT_EQ(double(l.params.knee.term[1].coef[3]), double(S(j["knee"]["coef"][1][3].get<double>())));  // unitless
  EXPECT_TRUE(l.params.load.use);
  EXPECT_NEAR(double(l.params.rate_prior), 1.0 / j["observer"]["period_prior"].get<double>(), 1e-6);
  const auto c = io::load_controller<S>(path);
  EXPECT_STREQ(c->name(), "phase");
  EXPECT_EQ(io::read_param_info(path).method, "phase");
}

TEST(PhaseParamsFile, SaveRoundTripsEveryField) {
  const io::LoadedPhase<double> a = io::load_phase<double>(test::repo_path(kPreset));
  io::PhaseFileMeta meta;
  meta.name = "roundtrip";
  meta.source = "test";
  meta.prosthetic_side = io::Side::kLeft;
  meta.hip_angle_def = io::HipAngleDef::kHipJoint;
  for (io::AngleUnit u : {io::AngleUnit::kDeg, io::AngleUnit::kRad}) {
    meta.unit = u;
    const std::string path = test::temp_path(u == io::AngleUnit::kDeg ? "deg.json" : "rad.json");
    io::save_phase(path, a.params, meta);
    const io::LoadedPhase<double> b = io::load_phase<double>(path);
    EXPECT_EQ(b.info.prosthetic_side, io::Side::kLeft);
    EXPECT_EQ(b.info.hip_angle_def, io::HipAngleDef::kHipJoint);
    const PhaseParams<double>&x = a.params, &y = b.params;
    auto same = [](double p, double q) { EXPECT_NEAR(p, q, 1e-12 * (1 + std::abs(p))); };
    same(x.portrait.thigh_center, y.portrait.thigh_center);
    same(x.portrait.velocity_scale, y.portrait.velocity_scale);
    same(x.portrait.amplitude, y.portrait.amplitude);
    same(x.portrait.velocity_cutoff, y.portrait.velocity_cutoff);
    same(x.observer.period_prior, y.observer.period_prior);
    same(x.observer.period_prior_sd, y.observer.period_prior_sd);
    same(x.observer.period_min, y.observer.period_min);
    same(x.observer.rate_noise, y.observer.rate_noise);
    same(x.observer.correlation_time, y.observer.correlation_time);
    same(x.observer.output_rate_max, y.observer.output_rate_max);
    same(x.observer.variance_floor, y.observer.variance_floor);
    ASSERT_EQ(x.observer.offset.harmonics, y.observer.offset.harmonics);
    for (int i = 0; i < 2 * x.observer.offset.harmonics + 1; ++i) {
      same(x.observer.offset.coef[i], y.observer.offset.coef[i]);
      same(x.observer.variance.coef[i], y.observer.variance.coef[i]);
    }
    same(x.load.heel_strike_phase, y.load.heel_strike_phase);
    same(x.load.toe_off_phase, y.load.toe_off_phase);
    same(x.load.detector.on_delta, y.load.detector.on_delta);
    EXPECT_EQ(x.load.detector.fz0_mode, y.load.detector.fz0_mode);
    for (int t = 0; t < kPhaseKneeTerms; ++t)
      for (int i = 0; i < 2 * x.knee.term[t].harmonics + 1; ++i) same(x.knee.term[t].coef[i], y.knee.term[t].coef[i]);
    same(x.knee.x_min, y.knee.x_min);
    same(x.knee.y_max, y.knee.y_max);
    same(x.walk_on, y.walk_on);
    same(x.ref_rate_max, y.ref_rate_max);
    same(x.safe_angle, y.safe_angle);
    same(x.blend_time, y.blend_time);
    same(x.joint.kp, y.joint.kp);
    same(x.joint.kd, y.joint.kd);
    same(x.joint.transmission_ratio, y.joint.transmission_ratio);
  }
}

TEST(PhaseParamsFile, AnInvalidResultNeverReplacesAFile) {
  io::LoadedPhase<double> a = io::load_phase<double>(test::repo_path(kPreset));
  const std::string path = test::temp_path("keep.json");
  { std::ofstream(path) << "old"; }
  a.params.safe_angle = 5.0;  // outside the knee reference range
  io::PhaseFileMeta meta;
  EXPECT_THROW(io::save_phase(path, a.params, meta), io::ParamError);
  EXPECT_EQ(test::slurp(path), "old");
  for (const auto& e : std::filesystem::directory_iterator(test::test_temp_dir()))
    EXPECT_EQ(e.path().filename().string().find("partial~"), std::string::npos) << e.path();
}

struct Bad {
  const char* pointer;
  const char* value;  // nullptr: remove the field
  const char* message;
};

class PhaseParamsMalformed : public ::testing::TestWithParam<Bad> {};

TEST_P(PhaseParamsMalformed, ErrorNamesTheField) {
  const Bad& b = GetParam();
  json j = json::parse(test::slurp(test::repo_path(kPreset)));
  const json::json_pointer ptr(b.pointer);
  if (b.value == nullptr)
    j[ptr.parent_pointer()].erase(ptr.back());
  else
    j[ptr] = json::parse(b.value);
  const std::string path = test::temp_path("bad.json");
  { std::ofstream(path) << j.dump(2); }
  try {
    (void)io::load_phase<double>(path);
    ADD_FAILURE() << b.pointer << ": no error";
  } catch (const io::ParamError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(b.message), std::string::npos) << "got: " << msg;
  }
  EXPECT_THROW((void)io::load_controller<float>(path), io::ParamError);
}

INSTANTIATE_TEST_SUITE_P(
    Fields, PhaseParamsMalformed,
    ::testing::Values(
        Bad{"/method", "\"pid\"", "field method: unknown method"},
        Bad{"/prosthetic_side", "\"middle\"", "field prosthetic_side: expected \"left\", \"right\" or \"any\""},
        Bad{"/units/angle", "\"grad\"", "field units.angle: unknown unit"},
        Bad{"/units/time", "\"ms\"", "field units.time: unknown unit \"ms\""},
        Bad{"/units/speed", "\"m/s\"", "field units.speed: unknown field"},
        Bad{"/control_rate", nullptr, "field control_rate: missing"},
        Bad{"/portrait/velocity_scale", "-2", "field portrait.velocity_scale: expected a number in (0, 100] 1/s, got -2"},
        Bad{"/portrait/tigh_center", "1", "field portrait.tigh_center: unknown field"},
        Bad{"/portrait/thigh_center", "100", "field portrait.thigh_center: expected a number in [-90, 90] deg, got 100"},
        Bad{"/observer/period_range", "[2, 1]", "field observer.period_range: expected [min, max] with min < max"},
        Bad{"/observer/period_prior", "3", "observer.period_prior: expected a value inside observer.period_range"},
        Bad{"/observer/offset/coef", "[1, 2]", "field observer.offset.coef: expected an array of 9 numbers"},
        Bad{"/observer/offset/harmonics", "9", "field observer.offset.harmonics: expected an integer in 0..8"},
        Bad{"/observer/variance/floor", "0", "field observer.variance.floor: expected a number in (0, 1] cycles^2, got 0"},
        Bad{"/observer/rate_noise", "\"x\"", "field observer.rate_noise: expected a number"},
        Bad{"/load_cell/use", "\"yes\"", "field load_cell.use: expected true or false"},
        Bad{"/load_cell/toe_off_phase", "1.5", "field load_cell.toe_off_phase: expected a number in [-1, 1] cycles, got 1.5"},
        Bad{"/load_cell/toe_off_phase", "-0.5", "load_cell.toe_off_phase: expected a value in (0, 1) cycles"},
        Bad{"/load_cell/detector/fz0_mode", "\"auto\"", "field load_cell.detector.fz0_mode: expected \"fixed\" or \"startup\""},
        Bad{"/load_cell/detector/off_delta", "80", "field load_cell.detector.off_delta: expected a number < on_delta"},
        Bad{"/knee/coef", "[[1], [2]]", "field knee.coef: expected 3 rows"},
        Bad{"/knee/coef/1", "[1, 2, 3]", "field knee.coef[1]: expected an array of 9 numbers"},
        Bad{"/knee/harmonics", "-1", "field knee.harmonics: expected an integer in 0..8"},
        Bad{"/knee/thigh_range", "[10, -10]", "field knee.thigh_range: expected [min, max] with min < max"},
        Bad{"/walking/radius", "[0.5, 0.25]", "field walking.radius: expected [min, max] with min < max"},
        Bad{"/limits/knee_reference_rate_max", "-1", "field limits.knee_reference_rate_max: expected a number in (0, 100000] deg/s, got -1"},
        Bad{"/limits/max_dt", nullptr, "field limits.max_dt: missing"},
        Bad{"/safe/angle", "200", "field safe.angle: expected a number in [-180, 180] deg, got 200"},
        Bad{"/safe/angle", "120", "safe.angle: expected a value inside limits.knee_reference"},
        Bad{"/controller/transmission_ratio", "0", "field controller.transmission_ratio: expected a non-zero number"},
        Bad{"/controller/torque_limit", "0", "field controller.torque_limit: expected a number in (0, 500] N m, got 0"}));

}  // namespace
}  // namespace tandem
