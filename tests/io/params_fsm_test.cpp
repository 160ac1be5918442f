#include "tandem/io/params_fsm.hpp"

#include <atomic>
#include <cctype>
#include <ostream>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <unistd.h>
#include <string>

#include "tandem/io/params.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using nlohmann::json;

const std::string kDefaultFile = test::repo_path("params/fsm/default_knee.json");

json default_json() {
  std::ifstream f(kDefaultFile);
  return json::parse(f);
}

std::string write_temp(const std::string& text) {
  static std::atomic<int> n{0};
  const std::string p = test::temp_path("fsm_" + std::to_string(n++) + ".json");
  std::ofstream(p) << text;
  return p;
}

template <typename S>
class ParamsFsmTyped : public ::testing::Test {};
TYPED_TEST_SUITE(ParamsFsmTyped, test::Scalars);

// The shipped file is the in-class defaults written in paper units (deg, N m/deg): loading it gives
// the defaults back, to the file's 8 significant digits.
TYPED_TEST(ParamsFsmTyped, DefaultFileEqualsTheInClassDefaults) {
  using S = TypeParam;
  const LoadedFsm<S> l = load_fsm<S>(kDefaultFile);
  FsmParams<S> d;
  ASSERT_TRUE(d.configure().ok());
  const FsmParams<S>& p = l.params;
  const double rel = test::tol<S>(2e-7, 1e-6);
  auto near = [&](S a, S b, const char* what) {
    EXPECT_NEAR(double(a), double(b), rel * (1.0 + std::fabs(double(b)))) << what;
  };
  for (int i = 0; i < kFsmPhaseCount; ++i) {
    near(p.phase[i].stiffness, d.phase[i].stiffness, "stiffness");
    near(p.phase[i].damping, d.phase[i].damping, "damping");
    near(p.phase[i].equilibrium, d.phase[i].equilibrium, "equilibrium");
    near(p.min_time[i], d.min_time[i], "min_time");
    near(p.phase_joint[i].kp, d.phase[i].stiffness, "derived kp");
    near(p.phase_joint[i].kd, d.phase[i].damping, "derived kd");
  }
  // Spot checks against the sources by hand: OSL early stance 99.372 N m/rad = 1.7343686 N m/deg;
  // swing flexion equilibrium 60 deg (paper 2, Sec. IV-B.2); heel strike Fz0 + 50 N (Sec. III-A.2).
  EXPECT_NEAR(double(p.phase[kFsmEarlyStance].stiffness), 99.372, 1e-4);
  EXPECT_NEAR(double(p.phase[kFsmSwingFlexion].equilibrium), 60.0 * M_PI / 180.0, 1e-6);
  EXPECT_EQ(double(p.heel_strike_load), 50.0);
  near(p.es_ls_load, d.es_ls_load, "es_ls_load");
  near(p.es_ls_velocity, d.es_ls_velocity, "es_ls_velocity");
  near(p.toe_off_load, d.toe_off_load, "toe_off_load");
  near(p.sf_se_angle, d.sf_se_angle, "sf_se_angle");
  near(p.sf_se_velocity, d.sf_se_velocity, "sf_se_velocity");
  near(p.se_es_angle, d.se_es_angle, "se_es_angle");
  near(p.swing_timeout, d.swing_timeout, "swing_timeout");
  near(p.load_offset, d.load_offset, "load_offset");
  near(p.load_min, d.load_min, "load_min");
  near(p.load_max, d.load_max, "load_max");
  near(p.load_rate_max, d.load_rate_max, "load_rate_max");
  near(p.load_stuck_band, d.load_stuck_band, "load_stuck_band");
  near(p.load_stuck_time, d.load_stuck_time, "load_stuck_time");
  near(p.load_recover_time, d.load_recover_time, "load_recover_time");
  near(p.angle_min, d.angle_min, "angle_min");
  near(p.angle_max, d.angle_max, "angle_max");
  near(p.velocity_abs_max, d.velocity_abs_max, "velocity_abs_max");
  near(p.max_dt, d.max_dt, "max_dt");
  near(p.joint.torque_limit, d.joint.torque_limit, "torque_limit");
  near(p.joint.transmission_ratio, d.joint.transmission_ratio, "transmission_ratio");
  EXPECT_EQ(l.info.method, "fsm");
  EXPECT_EQ(l.info.name, "default_knee");
}

TYPED_TEST(ParamsFsmTyped, LoadControllerGivesTheFsmBehindTheCommonInterface) {
  using S = TypeParam;
  const auto ctl = load_controller<S>(kDefaultFile);
  ASSERT_NE(ctl, nullptr);
  EXPECT_STREQ(ctl->name(), "fsm");
  Sample<S> in;
  in.motor_angle = S(50 * 12 * M_PI / 180);  // 12 deg at the knee, early stance (eq 5 deg)
  const Command<S> c = ctl->step(in);
  EXPECT_EQ(c.phase, kFsmEarlyStance);
  // -99.372 N m/rad * 7 deg = -12.14058 N m
  EXPECT_NEAR(double(c.torque), -12.140580, test::tol<S>(1e-4, 1e-3));
}

TEST(ParamsFsm, RadiansFileGivesTheSameParametersAsDegrees) {
  json j = default_json();
  const double r = M_PI / 180.0;
  j["units"]["angle"] = "rad";
  for (const char* ph : {"early_stance", "late_stance", "swing_flexion", "swing_extension"}) {
    j["phases"][ph]["stiffness"] = j["phases"][ph]["stiffness"].get<double>() / r;
    j["phases"][ph]["damping"] = j["phases"][ph]["damping"].get<double>() / r;
    j["phases"][ph]["equilibrium"] = j["phases"][ph]["equilibrium"].get<double>() * r;
  }
  auto& t = j["transitions"];
  t["early_stance_to_late_stance"]["velocity_max"] = t["early_stance_to_late_stance"]["velocity_max"].get<double>() * r;
  t["swing_flexion_to_swing_extension"]["angle_min"] = t["swing_flexion_to_swing_extension"]["angle_min"].get<double>() * r;
  t["swing_flexion_to_swing_extension"]["velocity_max"] =
      t["swing_flexion_to_swing_extension"]["velocity_max"].get<double>() * r;
  t["swing_extension_to_early_stance"]["angle_max"] = t["swing_extension_to_early_stance"]["angle_max"].get<double>() * r;
  for (const char* k : {"angle_min", "angle_max", "velocity_abs_max"})
    j["limits"][k] = j["limits"][k].get<double>() * r;
  const std::string path = write_temp(j.dump(2));
  const FsmParams<double> a = load_fsm<double>(kDefaultFile).params;
  const FsmParams<double> b = load_fsm<double>(path).params;
  std::filesystem::remove(path);
  for (int i = 0; i < kFsmPhaseCount; ++i) {
    EXPECT_NEAR(a.phase[i].stiffness, b.phase[i].stiffness, 1e-9);
    EXPECT_NEAR(a.phase[i].damping, b.phase[i].damping, 1e-12);
    EXPECT_NEAR(a.phase[i].equilibrium, b.phase[i].equilibrium, 1e-12);
  }
  EXPECT_NEAR(a.sf_se_velocity, b.sf_se_velocity, 1e-9);
  EXPECT_NEAR(a.se_es_angle, b.se_es_angle, 1e-12);
}

// Every malformed field gets a message naming the file and the field.
struct Bad {
  const char* pointer;  // JSON pointer of the field to change
  const char* value;    // JSON text of the new value, or nullptr to remove the field
  const char* message;  // expected in the error, after "<file>: "
};

void PrintTo(const Bad& b, std::ostream* os) { *os << b.pointer << " = " << (b.value ? b.value : "(removed)"); }

std::string bad_name(const ::testing::TestParamInfo<Bad>& info) {
  std::string n = std::to_string(info.index) + "_";
  for (const char* c = info.param.pointer; *c; ++c) n += std::isalnum(static_cast<unsigned char>(*c)) ? *c : '_';
  return n;
}

class ParamsFsmMalformed : public ::testing::TestWithParam<Bad> {};

TEST_P(ParamsFsmMalformed, MessageNamesTheField) {
  const Bad b = GetParam();
  json j = default_json();
  const json::json_pointer ptr(b.pointer);
  if (b.value == nullptr) {
    j[ptr.parent_pointer()].erase(ptr.back());
  } else {
    j[ptr] = json::parse(b.value);
  }
  const std::string path = write_temp(j.dump(2));
  try {
    (void)load_fsm<double>(path);
    ADD_FAILURE() << b.pointer << ": no error";
  } catch (const ParamError& e) {
    const std::string msg = e.what();
    EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;
    EXPECT_NE(msg.find(b.message), std::string::npos) << "got: " << msg;
  }
  // load_controller reports the same problem.
  EXPECT_THROW((void)load_controller<float>(path), ParamError);
  std::filesystem::remove(path);
}

INSTANTIATE_TEST_SUITE_P(
    Fields, ParamsFsmMalformed,
    ::testing::Values(
        Bad{"/tandem_params", "2", "field tandem_params: expected schema version 1"},
        Bad{"/method", "\"mlcm\"", "field method: expected \"fsm\""},
        Bad{"/method", "\"pid\"", "field method: unknown method"},
        Bad{"/hip_angle_def", nullptr, "field hip_angle_def: missing"},
        Bad{"/notes", "5", "field notes: expected a string"},
        Bad{"/phase", "{}", "field phase: unknown field"},
        Bad{"/units/angle", "\"grad\"", "field units.angle: unknown unit"},
        Bad{"/units/time", "\"ms\"", "field units.time: expected \"s\""},
        Bad{"/units/force", "\"kN\"", "field units.force: expected \"N\""},
        Bad{"/units/force", nullptr, "field units.force: missing"},
        Bad{"/phases", "[]", "field phases: expected an object"},
        Bad{"/phases/late_stance", nullptr, "field phases.late_stance: missing"},
        Bad{"/phases/early_stance/stiffness", "-1", "field phases.early_stance.stiffness: expected a number in [0, 100] N m/deg, got -1"},
        Bad{"/phases/late_stance/damping", "\"x\"", "field phases.late_stance.damping: expected a number, got \"x\""},
        Bad{"/phases/swing_flexion/equilibrium", nullptr, "field phases.swing_flexion.equilibrium: missing"},
        Bad{"/phases/swing_extension/equilibrium", "200",
            "field phases.swing_extension.equilibrium: expected an angle within limits.angle_min..limits.angle_max, got 200"},
        Bad{"/phases/swing_extension/equilibrium", "500",
            "field phases.swing_extension.equilibrium: expected a number in [-360, 360] deg, got 500"},
        Bad{"/phases/early_stance/stifness", "1", "field phases.early_stance.stifness: unknown field"},
        Bad{"/transitions/early_stance_to_late_stance/load_min", "0",
            "field transitions.early_stance_to_late_stance.load_min: expected a number in (0, 10000] N, got 0"},
        Bad{"/transitions/early_stance_to_late_stance/velocity_max", "null",
            "field transitions.early_stance_to_late_stance.velocity_max: expected a number, got null"},
        Bad{"/transitions/late_stance_to_swing_flexion/load_max", "500",
            "field transitions.late_stance_to_swing_flexion.load_max: expected a load below"},
        Bad{"/transitions/late_stance_to_swing_flexion/load_min", "5",
            "field transitions.late_stance_to_swing_flexion.load_min: unknown field"},
        Bad{"/transitions/swing_flexion_to_swing_extension/angle_min", "200",
            "field transitions.swing_flexion_to_swing_extension.angle_min: expected a finite angle within"},
        Bad{"/transitions/swing_flexion_to_swing_extension/velocity_max", "\"fast\"",
            "field transitions.swing_flexion_to_swing_extension.velocity_max: expected a number"},
        Bad{"/transitions/swing_extension_to_early_stance/angle_max", "55",
            "field transitions.swing_extension_to_early_stance.angle_max: expected an angle below"},
        Bad{"/transitions/swing_extension_to_early_stance", nullptr,
            "field transitions.swing_extension_to_early_stance: missing"},
        Bad{"/transitions/heel_strike_load", "-5", "field transitions.heel_strike_load: expected a number in (0, 10000] N, got -5"},
        Bad{"/transitions/min_time/late_stance", "-0.1", "field transitions.min_time.late_stance: expected a number in [0, 10] s"},
        Bad{"/transitions/min_time/swing_flexion", nullptr, "field transitions.min_time.swing_flexion: missing"},
        Bad{"/transitions/swing_timeout", "0", "field transitions.swing_timeout: expected a number in (0, 60] s, got 0"},
        Bad{"/transitions/swing_timeout", "0.05", "field transitions.swing_timeout: expected a finite time above"},
        Bad{"/load_cell/offset", "5000", "field load_cell.offset: expected a load inside"},
        Bad{"/load_cell/min", "4000", "field load_cell.min: expected a load below load_cell.max, got 4000"},
        Bad{"/load_cell/rate_max", "0", "field load_cell.rate_max: expected a number in (0, 100000000] N/s"},
        Bad{"/load_cell/stuck_band", "-1", "field load_cell.stuck_band: expected a number in [0, 10000] N"},
        Bad{"/load_cell/stuck_time", "\"long\"", "field load_cell.stuck_time: expected a number"},
        Bad{"/load_cell/recover_time", "-1", "field load_cell.recover_time: expected a number in [0, 60] s"},
        Bad{"/load_cell/gain", "1", "field load_cell.gain: unknown field"},
        Bad{"/limits/angle_min", "200", "field limits.angle_min: expected an angle below limits.angle_max, got 200"},
        Bad{"/limits/velocity_abs_max", "0", "field limits.velocity_abs_max: expected a number in (0, 10000] deg/s"},
        Bad{"/limits/max_dt", "-1", "field limits.max_dt: expected a number in (0, 1] s"},
        Bad{"/controller", nullptr, "field controller: missing"},
        Bad{"/controller/torque_limit", "0", "field controller.torque_limit: expected a number in (0, 500] N m, got 0"},
        Bad{"/controller/transmission_ratio", "0", "field controller.transmission_ratio: expected a non-zero number"},
        Bad{"/controller/kp", "1", "field controller.kp: unknown field"}),
    bad_name);

TEST(ParamsFsm, OverflowingNumberIsAParamErrorNotAStrayException) {
  std::ifstream f(kDefaultFile);
  std::string text((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  const std::string key = "\"stiffness\": 1.7343686";
  const std::size_t at = text.find(key);
  ASSERT_NE(at, std::string::npos);
  text.replace(at, key.size(), "\"stiffness\": 1e400");
  const std::string path = write_temp(text);
  try {
    (void)load_fsm<double>(path);
    ADD_FAILURE() << "no error";
  } catch (const ParamError& e) {
    const std::string msg = e.what();
    // nlohmann::json refuses the literal while parsing (out_of_range 406), before any field is read.
    EXPECT_NE(msg.find("not valid JSON"), std::string::npos) << msg;
    EXPECT_NE(msg.find("1e400"), std::string::npos) << msg;
  }
  std::filesystem::remove(path);
}

TEST(ParamsFsm, SyntaxErrorAndMissingFileAreClearErrors) {
  const std::string path = write_temp("{ \"tandem_params\": 1, ");
  try {
    (void)load_fsm<double>(path);
    ADD_FAILURE() << "no error";
  } catch (const ParamError& e) {
    EXPECT_NE(std::string(e.what()).find("not valid JSON"), std::string::npos) << e.what();
  }
  std::filesystem::remove(path);
  EXPECT_THROW((void)load_fsm<double>(path), ParamError);
}

}  // namespace
}  // namespace tandem::io
