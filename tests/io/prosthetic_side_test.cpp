// One spelling of the prosthetic side (docs/glossary.md, "Prosthetic side"): io::parse_side accepts
// left/l/right/r in any case and nothing else; parameter files may record the side ("left", "right",
// "any") and check_prosthetic_side refuses a file for the other leg; run.json and the run log header
// carry the side, and files written before the field existed read as unknown.
#include <gtest/gtest.h>

#include <cstring>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "io/temp_files.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/runtime/log.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

TEST(ProstheticSide, ParseAcceptsEverySpellingOfLeftAndRight) {
  for (const char* s : {"left", "LEFT", "Left", "lEfT", "l", "L"}) {
    ASSERT_TRUE(parse_side(s).has_value()) << s;
    EXPECT_EQ(*parse_side(s), Side::kLeft) << s;
  }
  for (const char* s : {"right", "RIGHT", "Right", "rIgHt", "r", "R"}) {
    ASSERT_TRUE(parse_side(s).has_value()) << s;
    EXPECT_EQ(*parse_side(s), Side::kRight) << s;
  }
}

TEST(ProstheticSide, ParseRefusesAnythingElse) {
  for (const char* s : {"", "both", "any", "none", "lef", "leftt", "rightt", " left", "left ", "lr", "sound", "1", "0",
                        "links", "rechts", "\xc3\xa9"})
    EXPECT_FALSE(parse_side(s).has_value()) << "'" << s << "'";
}

TEST(ProstheticSide, LettersAndTheOtherLegRoundTrip) {
  EXPECT_EQ(side_letter(Side::kLeft), 'L');
  EXPECT_EQ(side_letter(Side::kRight), 'R');
  EXPECT_EQ(side_of_letter('L'), Side::kLeft);
  EXPECT_EQ(side_of_letter('r'), Side::kRight);
  EXPECT_EQ(side_of_letter('x'), Side::kNone);
  EXPECT_EQ(other_side(Side::kLeft), Side::kRight);
  EXPECT_EQ(other_side(Side::kRight), Side::kLeft);
  EXPECT_EQ(other_side(Side::kNone), Side::kNone);
  for (Side s : {Side::kLeft, Side::kRight}) EXPECT_EQ(*parse_side(to_string(s)), s);
}

// The bundled CLME preset with its "prosthetic_side" set to `side` (absent when empty).
std::string clme_with_side(const test::TempDir& d, const std::string& name, const std::string& side) {
  nlohmann::json j = nlohmann::json::parse(test::slurp(test::repo_path("params/clme/vallery2009_level.json")));
  if (!side.empty()) j["prosthetic_side"] = side;
  return d.write(name, j.dump(2));
}

TEST(ProstheticSide, ParameterFilesRecordTheSideOrNone) {
  test::TempDir d;
  EXPECT_EQ(read_param_info(test::repo_path("params/clme/vallery2009_level.json")).prosthetic_side, Side::kNone);
  EXPECT_EQ(read_param_info(test::repo_path("params/phase/schreiber2019.json")).prosthetic_side, Side::kNone);  // "any"
  EXPECT_EQ(read_param_info(clme_with_side(d, "l.json", "left")).prosthetic_side, Side::kLeft);
  EXPECT_EQ(read_param_info(clme_with_side(d, "r.json", "right")).prosthetic_side, Side::kRight);
  EXPECT_EQ(read_param_info(clme_with_side(d, "a.json", "any")).prosthetic_side, Side::kNone);
  // a file is canonical: the command line's short or upper-case forms are refused there
  for (const char* bad : {"L", "Left", "r", "both", "", "middle"}) {
    const std::string p = clme_with_side(d, "bad.json", "x");
    nlohmann::json j = nlohmann::json::parse(test::slurp(p));
    j["prosthetic_side"] = bad;
    d.write("bad.json", j.dump());
    test::expect_error<ParamError>([&] { (void)read_param_info(p); },
                                   {"field prosthetic_side: expected \"left\", \"right\" or \"any\", got \"" + std::string(bad) + "\""});
  }
  // every loader takes the field (FSM checks its keys: it knows this one)
  nlohmann::json f = nlohmann::json::parse(test::slurp(test::repo_path("params/fsm/default_knee.json")));
  f["prosthetic_side"] = "left";
  const std::string fsm = d.write("fsm.json", f.dump(2));
  EXPECT_NE(load_controller<double>(fsm), nullptr);
  EXPECT_NE(load_controller<double>(clme_with_side(d, "lc.json", "left")), nullptr);
  nlohmann::json m = nlohmann::json::parse(test::slurp(test::repo_path("params/mlcm/lv2024_subject1.json")));
  m["prosthetic_side"] = "right";
  EXPECT_NE(load_controller<float>(d.write("mlcm.json", m.dump(2))), nullptr);
}

TEST(ProstheticSide, CheckRefusesAFileForTheOtherLegOnly) {
  test::TempDir d;
  const ParamInfo left = read_param_info(clme_with_side(d, "l.json", "left"));
  const ParamInfo none = read_param_info(test::repo_path("params/clme/vallery2009_level.json"));
  EXPECT_NO_THROW(check_prosthetic_side(left, Side::kLeft, "test"));
  EXPECT_NO_THROW(check_prosthetic_side(left, Side::kNone, "test"));
  EXPECT_NO_THROW(check_prosthetic_side(none, Side::kLeft, "test"));
  EXPECT_NO_THROW(check_prosthetic_side(none, Side::kRight, "test"));
  test::expect_error<ParamError>([&] { check_prosthetic_side(left, Side::kRight, "--prosthetic-side right"); },
                                 {d.path("l.json") + ": field prosthetic_side: the file is for the left prosthetic side, "
                                                     "not the right one (--prosthetic-side right)"});
}

TEST(ProstheticSide, SaveClmeWritesTheSideAndReadsItBack) {
  test::TempDir d;
  const LoadedClme<double> base = load_clme<double>(test::repo_path("params/clme/vallery2009_level.json"));
  ClmeFileMeta meta;
  meta.name = "t";
  meta.inputs = base.inputs;
  meta.outputs = base.outputs;
  for (Side s : {Side::kLeft, Side::kRight, Side::kNone}) {
    meta.prosthetic_side = s;
    meta.write_prosthetic_side = true;
    const std::string p = d.path("s.json");
    save_clme(p, base.params, meta);
    EXPECT_EQ(read_param_info(p).prosthetic_side, s);
    EXPECT_NE(test::slurp(p).find(std::string("\"prosthetic_side\": \"") + (s == Side::kNone ? "any" : to_string(s))),
              std::string::npos);
  }
  meta.write_prosthetic_side = false;  // a preset's layout: no field
  save_clme(d.path("n.json"), base.params, meta);
  EXPECT_EQ(test::slurp(d.path("n.json")).find("prosthetic_side"), std::string::npos);
}

RunRecord small_run() {
  RunRecord r;
  r.kind = "replay";
  r.controller = "fsm";
  r.input = "x";
  r.columns = {"t_s", "torque_nm"};
  r.series.resize(2, 2);
  r.series << 0, 1, 0.01, 2;
  return r;
}

TEST(ProstheticSide, RunJsonRecordsTheSideAndOldRunsReadAsUnknown) {
  test::TempDir d;
  for (Side s : {Side::kLeft, Side::kRight}) {
    RunRecord r = small_run();
    r.prosthetic_side = s;
    const std::string dir = d.path(std::string("run_") + to_string(s));
    write_run(dir, r);
    EXPECT_NE(test::slurp(dir + "/run.json").find(std::string("\"prosthetic_side\": \"") + to_string(s) + "\""),
              std::string::npos);
    EXPECT_EQ(read_run(dir).prosthetic_side, s);
  }
  // a run directory written before the field existed: no key, side unknown
  const std::string old = d.path("old");
  write_run(old, small_run());
  EXPECT_EQ(test::slurp(old + "/run.json").find("prosthetic_side\":"), std::string::npos);
  EXPECT_EQ(read_run(old).prosthetic_side, Side::kNone);
  // a bad value is an error naming the field
  nlohmann::json j = nlohmann::json::parse(test::slurp(old + "/run.json"));
  j["prosthetic_side"] = "L";
  d.write("old/run.json", j.dump(2));
  test::expect_error<ParamError>([&] { (void)read_run(old); }, {"field prosthetic_side: expected \"left\" or \"right\""});
}

TEST(ProstheticSide, LogHeaderRecordsTheSideAndOldHeadersReadAsUnknown) {
  using runtime::LogHeader;
  const LogHeader l = runtime::make_header(1000, true, "clme", "sim", "h", "p", Side::kLeft);
  const LogHeader r = runtime::make_header(1000, false, "clme", "sim", "h", "p", Side::kRight);
  const LogHeader n = runtime::make_header(1000, true, "clme", "sim", "h", "p");
  EXPECT_EQ(runtime::log_prosthetic_side(l), Side::kLeft);
  EXPECT_EQ(runtime::log_prosthetic_side(r), Side::kRight);
  EXPECT_EQ(runtime::log_prosthetic_side(n), Side::kNone);
  // the virtual-clock bit is untouched; a header of an older writer (flags 0 or 1) has no side
  EXPECT_EQ(l.flags & runtime::kLogFlagVirtualClock, runtime::kLogFlagVirtualClock);
  EXPECT_EQ(r.flags & runtime::kLogFlagVirtualClock, 0u);
  LogHeader old = n;
  for (std::uint32_t f : {0u, 1u}) {
    old.flags = f;
    EXPECT_EQ(runtime::log_prosthetic_side(old), Side::kNone) << f;
  }
  old.flags = runtime::kLogFlagProstheticLeft | runtime::kLogFlagProstheticRight;  // no writer sets both
  EXPECT_EQ(runtime::log_prosthetic_side(old), Side::kNone);
  // written and read back through a file
  test::TempDir d;
  runtime::write_log(d.path("l.tlog"), l, {});
  EXPECT_EQ(runtime::log_prosthetic_side(runtime::read_log(d.path("l.tlog")).header), Side::kLeft);
}

}  // namespace
}  // namespace tandem::io
