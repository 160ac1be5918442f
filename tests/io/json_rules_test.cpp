// The rules every JSON file of tandem follows (docs/parameter_files.md, "Rules of every JSON file"):
// a key given twice is an error naming the key and the file; nesting and size are bounded (100 000
// nested brackets used to overflow the stack); a number outside double range is an error naming the
// file; and every numeric field of every bundled preset has a physical range: each one, set to
// +-1e300, gives an error naming the file, the field, the value and the range.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <functional>
#include <string>
#include <vector>

#include "io/temp_files.hpp"
#include "tandem/io/csv_reader.hpp"
#include "tandem/io/manifest.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/params_fsm.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/params_phase.hpp"
#include "tandem/io/params_supervisor.hpp"
#include "tandem/io/run_record.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using test::expect_error;
using test::TempDir;
using json = nlohmann::json;

// Every loader of a JSON file, by its file path.
const std::vector<std::pair<std::string, std::function<void(const std::string&)>>>& loaders() {
  static const std::vector<std::pair<std::string, std::function<void(const std::string&)>>> l = {
      {"load_clme", [](const std::string& p) { (void)load_clme<double>(p); }},
      {"load_mlcm", [](const std::string& p) { (void)load_mlcm<double>(p); }},
      {"load_fsm", [](const std::string& p) { (void)load_fsm<double>(p); }},
      {"load_controller", [](const std::string& p) { (void)load_controller<float>(p); }},
      {"read_param_info", [](const std::string& p) { (void)read_param_info(p); }},
      {"load_supervisor", [](const std::string& p) { (void)load_supervisor<double>(p); }},
      {"load_column_map", [](const std::string& p) { (void)load_column_map(p); }},
      {"read_trial_manifest", [](const std::string& p) { (void)read_trial_manifest(p); }},
  };
  return l;
}

TEST(JsonRules, DuplicatedSupervisorKeyIsAnErrorNotTheLastValue) {
  // 110 then 400 N m: the last value used to win silently
  const std::string text = R"({"supervisor": {"torque_limit_nm": 110, "torque_rate_limit_nm_s": 2000, "torque_limit_nm": 400}})";
  expect_error<ParamError>([&] { (void)parse_supervisor<double>(text, "sup.json"); },
                           {"sup.json", "field supervisor.torque_limit_nm", "duplicated key"});
  TempDir d;
  const std::string p = d.write("sup.json", text);
  expect_error<ParamError>([&] { (void)load_supervisor<float>(p); }, {p, "supervisor.torque_limit_nm", "duplicated"});
}

TEST(JsonRules, ColumnMappedTwiceIsAnErrorNotASignFlip) {
  // the second entry of the same column used to replace the first (here: the knee's sign)
  const std::string text = R"({"time": {"column": "t"}, "columns": {
      "knee_r": {"joint": "knee", "side": "right", "unit": "deg", "sign": 1},
      "knee_r": {"joint": "knee", "side": "right", "unit": "deg", "sign": -1}}})";
  expect_error<ParamError>([&] { (void)parse_column_map(text, "map.json"); }, {"map.json", "field columns.knee_r", "duplicated key"});
}

TEST(JsonRules, DuplicatedKeysAnywhereInEveryBundledFileKindAreNamed) {
  TempDir d;
  // a preset of each kind with its first top-level key repeated at the end
  const std::vector<std::string> files = {"params/clme/vallery2009_level.json", "params/mlcm/lv2024_subject1.json",
                                          "params/fsm/default_knee.json", "params/supervisor/lv2024_knee.json",
                                          "data/btk_plugingait/angles_map.json",
                                          "data/schreiber2019_subset/manifest.json"};
  for (const std::string& f : files) {
    std::string text = test::slurp(test::repo_path(f));
    const std::size_t close = text.rfind('}');
    const json j = json::parse(text);
    const std::string first = j.begin().key();
    text.insert(close, ", \"" + first + "\": " + j.begin().value().dump());
    const std::string p = d.write("dup.json", text);
    bool any = false;
    for (const auto& [name, load] : loaders()) {
      try {
        load(p);
      } catch (const ParamError& e) {
        const std::string m = e.what();
        if (m.find("duplicated key") != std::string::npos) {
          any = true;
          EXPECT_NE(m.find(p), std::string::npos) << name << ": " << m;
          EXPECT_NE(m.find("field " + first), std::string::npos) << name << ": " << m;
        }
      } catch (const std::exception&) {
      }
    }
    EXPECT_TRUE(any) << f << ": no loader reported the duplicated key \"" << first << "\"";
  }
}

TEST(JsonRules, DeepNestingIsABoundedErrorInEveryLoader) {
  // 100 000 nested arrays: parsing, destroying and printing such a value used to overflow the stack
  TempDir d;
  const std::string deep = std::string(100000, '[') + std::string(100000, ']');
  const std::string p = d.write("deep.json", deep);
  for (const auto& [name, load] : loaders())
    expect_error<ParamError>([&] { load(p); }, {p, "nested deeper than 32 levels"});
  // inside an object: the message names the place
  const std::string q = d.write("deep2.json", "{\"supervisor\": {\"torque_limit_nm\": " + std::string(50, '[') +
                                                  "1" + std::string(50, ']') + "}}");
  expect_error<ParamError>([&] { (void)load_supervisor<double>(q); }, {q, "field supervisor.torque_limit_nm", "nested deeper"});
  expect_error<ParamError>([&] { (void)parse_column_map(deep, "deep map"); }, {"deep map", "nested deeper"});
}

TEST(JsonRules, MessagesNeverSerialiseALargeValue) {
  // a wrong type with a big value: the message names the field and the value's size, on one short line
  std::string big = "[";
  for (int i = 0; i < 100000; ++i) big += (i ? ",1" : "1");
  big += "]";
  try {
    (void)parse_supervisor<double>("{\"supervisor\": {\"torque_limit_nm\": " + big + "}}", "big.json");
    ADD_FAILURE() << "accepted";
  } catch (const ParamError& e) {
    const std::string m = e.what();
    EXPECT_LT(m.size(), 200u) << m.substr(0, 300);
    EXPECT_NE(m.find("an array of 100000 elements"), std::string::npos) << m;
  }
}

TEST(JsonRules, FileSizeIsBounded) {
  TempDir d;
  const std::string p = d.write("huge.json", "{\"notes\": \"" + std::string(kMaxJsonBytes, 'x') + "\"}");
  for (const auto& [name, load] : loaders()) expect_error<ParamError>([&] { load(p); }, {p, "limit for a JSON file"});
}

TEST(JsonRules, NumberOverflowAndDirectoriesNameTheFile) {
  TempDir d;
  // 1e400 used to escape parse_column_map as nlohmann's out_of_range exception
  const std::string map = R"({"time": {"column": "t", "unit": "frame", "rate": 1e400}, "columns": {
      "k": {"joint": "knee", "side": "right", "unit": "deg", "sign": 1}}})";
  expect_error<ParamError>([&] { (void)parse_column_map(map, "over.json"); }, {"over.json", "not valid JSON", "number overflow"});
  const std::string p = d.write("over.json", map);
  expect_error<ParamError>([&] { (void)load_column_map(p); }, {p, "not valid JSON"});
  std::filesystem::create_directories(d.path("dir.json"));
  for (const auto& [name, load] : loaders()) expect_error<ParamError>([&] { load(d.path("dir.json")); }, {"dir.json", "is a directory"});
}

// ---- every numeric field has a range --------------------------------------------------------

// The dotted paths (Field's format: a.b[2][0]) of every number in `j`, skipping "_comment" fields.
void numeric_leaves(const json& j, const std::string& path, std::vector<std::string>& out) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (it.key()[0] != '_') numeric_leaves(it.value(), path.empty() ? it.key() : path + "." + it.key(), out);
  } else if (j.is_array()) {
    for (std::size_t i = 0; i < j.size(); ++i) numeric_leaves(j[i], path + "[" + std::to_string(i) + "]", out);
  } else if (j.is_number()) {
    out.push_back(path);
  }
}

json& at_path(json& j, const std::string& path) {
  json* cur = &j;
  std::size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '.') ++i;
    if (path[i] == '[') {
      const std::size_t e = path.find(']', i);
      cur = &(*cur)[std::stoul(path.substr(i + 1, e - i - 1))];
      i = e + 1;
    } else {
      const std::size_t e = path.find_first_of(".[", i);
      cur = &(*cur)[path.substr(i, e == std::string::npos ? std::string::npos : e - i)];
      i = e == std::string::npos ? path.size() : e;
    }
  }
  return *cur;
}

TEST(JsonRules, EveryNumericFieldOfEveryPresetHasAPhysicalRange) {
  TempDir d;
  struct Kind {
    std::string dir;
    std::function<void(const std::string&)> load;
  };
  const std::vector<std::pair<std::string, std::function<void(const std::string&)>>> files = {
      {"params/clme/vallery2009_level.json", [](const std::string& p) { (void)load_clme<double>(p); }},
      {"params/clme/vallery2009_stair_ascent.json", [](const std::string& p) { (void)load_clme<double>(p); }},
      {"params/mlcm/lv2024_subject1.json", [](const std::string& p) { (void)load_mlcm<double>(p); }},
      {"params/fsm/default_knee.json", [](const std::string& p) { (void)load_fsm<double>(p); }},
      {"params/phase/schreiber2019.json", [](const std::string& p) { (void)load_phase<double>(p); }},
      {"params/supervisor/lv2024_knee.json", [](const std::string& p) { (void)load_supervisor<double>(p); }},
      {"data/schreiber2019_subset/2014001_C4_05_grf_map.json", [](const std::string& p) { (void)load_column_map(p); }},
  };
  int checked = 0;
  for (const auto& [file, load] : files) {
    const json base = json::parse(test::slurp(test::repo_path(file)));
    std::vector<std::string> leaves;
    numeric_leaves(base, "", leaves);
    ASSERT_FALSE(leaves.empty()) << file;
    for (const std::string& leaf : leaves) {
      for (double bad : {1e300, -1e300}) {
        json j = base;
        at_path(j, leaf) = bad;
        const std::string p = d.write("field.json", j.dump(2));
        try {
          load(p);
          ADD_FAILURE() << file << ": field " << leaf << " = " << bad << " was accepted";
        } catch (const ParamError& e) {
          const std::string m = e.what();
          EXPECT_NE(m.find(p), std::string::npos) << m;
          EXPECT_NE(m.find("field " + leaf), std::string::npos) << file << " " << leaf << ": " << m;
          EXPECT_NE(m.find("e+300"), std::string::npos) << file << " " << leaf << ": the message lacks the value: " << m;
        }
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 250);
}

TEST(JsonRules, ImplausibleSupervisorValuesNameFieldValueAndRange) {
  expect_error<ParamError>([] { (void)parse_supervisor<double>(R"({"supervisor": {"torque_limit_nm": 1e300}})", "s.json"); },
                           {"s.json", "field supervisor.torque_limit_nm", "expected a number in (0, 500] N m", "got 1e+300"});
  expect_error<ParamError>([] { (void)parse_supervisor<double>(R"({"supervisor": {"fault_latch_time_s": 1e9}})", "s.json"); },
                           {"field supervisor.fault_latch_time_s", "[0, 10] s", "got 1000000000"});
  // in a rad file the angle ranges are converted: 1500 deg/s is 26.2 rad/s
  TempDir d;
  json j = json::parse(test::slurp(test::repo_path("params/fsm/default_knee.json")));
  j["units"]["angle"] = "rad";
  j["limits"] = {{"angle_min", -0.2}, {"angle_max", 2.2}, {"velocity_abs_max", 1e5}, {"max_dt", 0.05}};
  for (auto& ph : j["phases"]) ph["equilibrium"] = 0.5;
  j["transitions"]["swing_flexion_to_swing_extension"]["angle_min"] = 0.8;
  j["transitions"]["swing_extension_to_early_stance"]["angle_max"] = 0.5;
  const std::string p = d.write("rad.json", j.dump());
  expect_error<ParamError>([&] { (void)load_fsm<double>(p); }, {"field limits.velocity_abs_max", "rad/s", "got 100000"});
}

}  // namespace
}  // namespace tandem::io
