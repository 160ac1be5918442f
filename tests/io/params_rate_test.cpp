// The design control rate every parameter file declares (control_rate, optional
// control_rate_range), read into ParamInfo for every method, and io::check_control_rate().
#include <fstream>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "tandem/io/params.hpp"
#include "tandem/io/params_fsm.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using nlohmann::json;

// A modified copy of a preset.
std::string edited(const std::string& preset, const std::function<void(json&)>& edit, const std::string& name) {
  std::ifstream f(test::repo_path(preset));
  json j = json::parse(f);
  edit(j);
  const std::string path = test::temp_path(name);
  std::ofstream(path) << j.dump(2);
  return path;
}

std::string error_of(const std::function<void()>& fn) {
  try {
    fn();
  } catch (const std::exception& e) {
    return e.what();
  }
  return "";
}

TEST(ControlRate, EveryPresetDeclaresItsPapersRate) {
  struct Case {
    const char* file;
    double rate;
  };
  // paper 1: 1 kHz (CLME); paper 2: 100 Hz (MLCM, and the FSM benchmark on the same hardware)
  const Case cases[] = {{"params/clme/vallery2009_level.json", 1000},     {"params/clme/vallery2009_stair_ascent.json", 1000},
                        {"params/clme/vallery2009_stair_descent.json", 1000}, {"params/mlcm/lv2024_subject1.json", 100},
                        {"params/mlcm/lv2024_subject2.json", 100},        {"params/mlcm/lv2024_subject3.json", 100},
                        {"params/mlcm/lv2024_subject4.json", 100},        {"params/fsm/default_knee.json", 100}};
  for (const Case& c : cases) {
    const ParamInfo info = read_param_info(test::repo_path(c.file));
    EXPECT_EQ(info.control_rate, c.rate) << c.file;
    EXPECT_EQ(info.control_rate_min, c.rate) << c.file;  // no range declared: the rate alone
    EXPECT_EQ(info.control_rate_max, c.rate) << c.file;
  }
  // CLME's Kalman filter is designed at the same rate (nominal_dt = 1 / control_rate)
  EXPECT_EQ(load_clme<double>(test::repo_path("params/clme/vallery2009_level.json")).params.kalman[0].nominal_dt, 0.001);
  EXPECT_EQ(load_mlcm<double>(test::repo_path("params/mlcm/lv2024_subject1.json")).params.control_rate, 100.0);
}

TEST(ControlRate, ARangeIsReadAndChecked) {
  const std::string p = edited("params/fsm/default_knee.json", [](json& j) { j["control_rate_range"] = {50, 500}; },
                               "fsm_range.json");
  const ParamInfo info = read_param_info(p);
  EXPECT_EQ(info.control_rate, 100.0);
  EXPECT_EQ(info.control_rate_min, 50.0);
  EXPECT_EQ(info.control_rate_max, 500.0);
  EXPECT_NO_THROW((void)load_fsm<double>(p));  // the FSM loader, strict about unknown fields, knows them
  EXPECT_NO_THROW(check_control_rate(info, 50));
  EXPECT_NO_THROW(check_control_rate(info, 500));
  EXPECT_NO_THROW(check_control_rate(info, 333.3));
  const std::string m = error_of([&] { check_control_rate(info, 1000, "--rate"); });
  EXPECT_NE(m.find(p + ": --rate 1000 Hz is outside the rates this file was designed for: 50..500 Hz"),
            std::string::npos) << m;
}

TEST(ControlRate, BadDeclarationsNameTheField) {
  struct Case {
    const char* preset;
    std::function<void(json&)> edit;
    const char* expect;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Case cases[] = {
      {"params/clme/vallery2009_level.json", [](json& j) { j.erase("control_rate"); }, "field control_rate: missing"},
      {"params/fsm/default_knee.json", [](json& j) { j.erase("control_rate"); }, "field control_rate: missing"},
      {"params/mlcm/lv2024_subject1.json", [](json& j) { j["control_rate"] = 0; },
       "field control_rate: expected a rate in 10..10000 Hz, got 0"},
      {"params/fsm/default_knee.json", [](json& j) { j["control_rate"] = 1e300; },
       "field control_rate: expected a rate in 10..10000 Hz, got 1e+300"},
      {"params/fsm/default_knee.json", [nan](json& j) { j["control_rate"] = nan; },
       "field control_rate: expected a number, got null"},
      {"params/fsm/default_knee.json", [](json& j) { j["control_rate"] = "100"; },
       "field control_rate: expected a number"},
      {"params/fsm/default_knee.json", [](json& j) { j["control_rate_range"] = {200, 500}; },
       "field control_rate_range: expected [min, max] with min <= control_rate (100 Hz) <= max, got [200, 500]"},
      {"params/fsm/default_knee.json", [](json& j) { j["control_rate_range"] = {100, 1e6}; },
       "field control_rate_range: expected [min, max] with both in 10..10000 Hz"},
      {"params/fsm/default_knee.json", [](json& j) { j["control_rate_range"] = 100; },
       "field control_rate_range: expected an array of 2 numbers"},
      // CLME: the Kalman filter's nominal period must be the design rate's
      {"params/clme/vallery2009_level.json", [](json& j) { j["control_rate"] = 100; },
       "field kalman.nominal_dt: expected 1 / control_rate = 0.01 s (the design rate 100 Hz), got 0.001"},
  };
  int i = 0;
  for (const Case& c : cases) {
    const std::string path = edited(c.preset, c.edit, "bad_rate_" + std::to_string(i++) + ".json");
    // the header reader and the method's loader both refuse the file
    const std::string m = error_of([&] { (void)load_controller<double>(path); });
    EXPECT_NE(m.find(c.expect), std::string::npos) << c.preset << "\n  got: " << m;
    EXPECT_NE(m.find(path), std::string::npos) << m;
  }
}

TEST(ControlRate, AbsurdRatesAreRefusedBeforeTheFileIsAsked) {
  const ParamInfo info = read_param_info(test::repo_path("params/clme/vallery2009_level.json"));
  for (const double r : {0.0, -1000.0, 0.1, 1e-300, 1e300, 9.99, 10000.5, std::numeric_limits<double>::quiet_NaN(),
                         std::numeric_limits<double>::infinity()}) {
    const std::string m = error_of([&] { check_control_rate(info, r, "rate_hz"); });
    EXPECT_NE(m.find("rate_hz: expected a finite rate in 10..10000 Hz, got "), std::string::npos) << r << ": " << m;
  }
  // within the global bounds but not the file's: the file, the rate and how to declare a range
  const std::string m = error_of([&] { check_control_rate(info, 500); });
  EXPECT_NE(m.find("rate 500 Hz is outside the rates this file was designed for: 1000 Hz (field control_rate); a "
                   "file may declare the rates it accepts as control_rate_range"),
            std::string::npos)
      << m;
  EXPECT_NO_THROW(check_control_rate(info, 1000));
  EXPECT_NO_THROW(check_control_rate(info, 1.0 / 0.001));
}

TEST(ControlRate, SavedClmeFilesDeclareTheirKalmanRate) {
  LoadedClme<double> l = load_clme<double>(test::repo_path("params/clme/vallery2009_level.json"));
  ClmeFileMeta meta;
  meta.name = "saved";
  meta.inputs = l.inputs;
  meta.outputs = l.outputs;
  const std::string path = test::temp_path("saved_clme.json");
  save_clme(path, l.params, meta);
  EXPECT_EQ(read_param_info(path).control_rate, 1000.0);
  EXPECT_NO_THROW((void)load_clme<double>(path));
}

}  // namespace
}  // namespace tandem::io
