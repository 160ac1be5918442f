#include "tandem/io/csv_reader.hpp"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>

#include "io/temp_files.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using test::expect_error;
using test::repo_path;
using test::TempDir;

constexpr double kD2R = 3.14159265358979323846 / 180.0;

const char* kPigMap = R"({
  "time": {"column": "time_s", "unit": "s"},
  "columns": {
    "hip_flexion_l_deg":  {"joint": "hip",  "side": "left",  "quantity": "angle", "unit": "deg", "sign": 1},
    "knee_flexion_l_deg": {"joint": "knee", "side": "left",  "quantity": "angle", "unit": "deg", "sign": 1},
    "hip_flexion_r_deg":  {"joint": "hip",  "side": "right", "quantity": "angle", "unit": "deg", "sign": 1},
    "knee_flexion_r_deg": {"joint": "knee", "side": "right", "quantity": "angle", "unit": "deg", "sign": -1}
  }
})";

TEST(CsvReader, ConvertsMappedColumnsToRadiansWithTheirSign) {
  const ColumnMap m = parse_column_map(kPigMap, "pig_map");
  const Trial t = read_csv(repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv"), m);
  ASSERT_EQ(t.time.size(), 293);  // 294 lines minus the header
  EXPECT_DOUBLE_EQ(t.time(0), 7.24);
  EXPECT_NEAR(t.rate(), 100.0, 1e-9);
  // First data row: 7.2400,-20.0966,-4.0647,17.9372,-2.6050
  EXPECT_DOUBLE_EQ(t.get(Joint::kHip, Side::kLeft).values(0), -20.0966 * kD2R);
  EXPECT_DOUBLE_EQ(t.get(Joint::kKnee, Side::kLeft).values(0), -4.0647 * kD2R);
  EXPECT_DOUBLE_EQ(t.get(Joint::kHip, Side::kRight).values(0), 17.9372 * kD2R);
  EXPECT_DOUBLE_EQ(t.get(Joint::kKnee, Side::kRight).values(0), 2.6050 * kD2R);  // sign -1
  EXPECT_EQ(t.get(Joint::kKnee, Side::kRight).source, "knee_flexion_r_deg");
  EXPECT_FALSE(t.has(Joint::kAnkle, Side::kLeft));
  expect_error<DataError>([&] { (void)t.get(Joint::kAnkle, Side::kLeft); }, {"PiG_Motion3_FF_angles.csv", "ankle", "left"});
}

TEST(CsvReader, VendoredMapFileReadsBothPlugInGaitExports) {
  const ColumnMap m = load_column_map(repo_path("data/btk_plugingait/angles_map.json"));
  EXPECT_EQ(m.columns.size(), 4u);
  for (const char* f : {"PiG_Motion3_FF_angles.csv", "PiG_Motion-FlatFoot-Full_angles.csv"}) {
    const Trial t = read_csv(repo_path(std::string("data/btk_plugingait/") + f), m);
    EXPECT_NEAR(t.rate(), 100.0, 1e-6) << f;
    // knee flexion peaks of walking: 50-75 deg
    EXPECT_GT(t.get(Joint::kKnee, Side::kLeft).values.maxCoeff(), 50 * kD2R) << f;
    EXPECT_LT(t.get(Joint::kKnee, Side::kLeft).values.maxCoeff(), 75 * kD2R) << f;
  }
}

TEST(CsvReader, FrameTimeUnitUsesRateAndFirstFrame) {
  TempDir d;
  const std::string p = d.write("f.csv", "Frame,Fz\n1,10\n2,20\n3,30\n");
  const ColumnMap m = parse_column_map(R"({"time": {"column": "Frame", "unit": "frame", "rate": 300},
      "columns": {"Fz": {"joint": "grf", "side": "left", "unit": "N", "sign": 1}}})", "m");
  const Trial t = read_csv(p, m);
  EXPECT_DOUBLE_EQ(t.time(0), 0.0);
  EXPECT_DOUBLE_EQ(t.time(2), 2.0 / 300.0);
  EXPECT_EQ(t.get(Joint::kGrf, Side::kLeft, Quantity::kForce).values(2), 30.0);
}

TEST(CsvReader, ColumnMapErrorsNameTheField) {
  auto bad = [](const std::string& cols, std::initializer_list<std::string> frag) {
    expect_error<ParamError>([&] { parse_column_map(R"({"time": {"column": "t"}, "columns": {)" + cols + "}}", "mymap.json"); },
                             frag);
  };
  bad(R"("a": {"joint": "hip", "side": "left", "unit": "deg"})", {"mymap.json", "columns.a.sign", "missing"});
  bad(R"("a": {"joint": "hip", "side": "left", "unit": "deg", "sign": 2})", {"columns.a.sign", "+1 or -1"});
  bad(R"("a": {"joint": "hip", "side": "left", "unit": "N", "sign": 1})", {"columns.a.unit", "does not fit"});
  bad(R"("a": {"joint": "elbow", "side": "left", "unit": "deg", "sign": 1})", {"columns.a.joint", "elbow"});
  bad(R"("a": {"joint": "hip", "unit": "deg", "sign": 1})", {"columns.a.side", "left or right"});
  bad(R"("a": {"joint": "hip", "side": "left", "unit": "deg", "sign": 1, "scale": 3})", {"columns.a.scale", "unknown key"});
  bad(R"("a": {"joint": "hip", "side": "left", "unit": "deg", "sign": 1},
         "b": {"joint": "hip", "side": "left", "unit": "rad", "sign": 1})", {"hip angle left", "already comes from column"});
  bad(R"("a": {"joint": "hip", "side": "left", "unit": "deg/s", "sign": 1})", {"deg/s", "does not fit quantity angle"});
  expect_error<ParamError>([] { parse_column_map("{not json", "x.json"); }, {"x.json", "not valid JSON"});
  expect_error<ParamError>([] { load_column_map("/nonexistent/map.json"); }, {"/nonexistent/map.json", "cannot open"});
}

TEST(CsvReader, MalformedFilesGiveFileLineAndProblem) {
  TempDir d;
  const ColumnMap m = parse_column_map(kPigMap, "pig_map");
  const std::string good = test::slurp(repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv"));
  const std::string head = "time_s,hip_flexion_l_deg,knee_flexion_l_deg,hip_flexion_r_deg,knee_flexion_r_deg\n";
  // missing column
  {
    std::string s = good;
    s.replace(s.find("knee_flexion_r_deg"), 18, "knee_r");
    const std::string p = d.write("missing.csv", s);
    expect_error<DataError>([&] { read_csv(p, m); }, {"missing.csv", "column \"knee_flexion_r_deg\"", "not in the file"});
  }
  // NaN in a mapped cell, empty cell; NaN in an unmapped column is fine
  {
    const std::string p = d.write("nan.csv", head + "0.00,1,2,3,4\n0.01,1,nan,3,4\n");
    expect_error<DataError>([&] { read_csv(p, m); }, {"nan.csv:3", "knee_flexion_l_deg", "non-finite"});
    const std::string q = d.write("empty.csv", head + "0.00,1,2,3,4\n0.01,1,2,,4\n0.02,1,2,3,4\n");
    expect_error<DataError>([&] { read_csv(q, m); }, {"empty.csv:3", "hip_flexion_r_deg"});
    const std::string r = d.write("unmapped_nan.csv", "time_s,hip_flexion_l_deg,x,knee_flexion_l_deg,hip_flexion_r_deg,knee_flexion_r_deg\n"
                                                      "0,1,nan,2,3,4\n0.01,1,nan,2,3,4\n");
    EXPECT_EQ(read_csv(r, m).time.size(), 2);
  }
  // duplicated and backwards time
  {
    const std::string p = d.write("dup.csv", head + "0.00,1,2,3,4\n0.01,1,2,3,4\n0.01,1,2,3,4\n");
    expect_error<DataError>([&] { read_csv(p, m); }, {"dup.csv:4", "duplicates"});
    const std::string q = d.write("back.csv", head + "0.00,1,2,3,4\n0.02,1,2,3,4\n0.01,1,2,3,4\n");
    expect_error<DataError>([&] { read_csv(q, m); }, {"back.csv:4", "goes backwards"});
  }
  // truncated copies: cut inside the last number (5 cells that would parse), and before its last cells
  {
    const std::string p = d.write("truncated.csv", good.substr(0, good.size() - 5));
    expect_error<DataError>([&] { read_csv(p, m); }, {"truncated.csv:294", "no line end", "truncated"});
    const std::string q = d.write("truncated2.csv", good.substr(0, good.size() - 25));
    expect_error<DataError>([&] { read_csv(q, m); }, {"truncated2.csv:294", "expected 5 cells, got 2"});
  }
  // text cell, header only, absent file
  {
    const std::string p = d.write("text.csv", head + "0.00,1,2,abc,4\n");
    expect_error<DataError>([&] { read_csv(p, m); }, {"text.csv:2", "hip_flexion_r_deg", "not a number"});
    const std::string q = d.write("header_only.csv", head);
    expect_error<DataError>([&] { read_csv(q, m); }, {"header_only.csv", "no data rows"});
    expect_error<DataError>([&] { read_csv(d.write("one.csv", head + "0,1,2,3,4\n"), m); }, {"one.csv", "need at least 2"});
    expect_error<DataError>([&] { read_csv("/nonexistent/x.csv", m); }, {"/nonexistent/x.csv", "cannot open"});
  }
}

// The table reader parses cells in place (std::from_chars, strtod for the rest); a cell must read as
// strtod reads the whole (trimmed) cell, with ERANGE refused. Checked cell by cell against strtod
// itself, bit for bit, on edge cases and 5,000 random cells (decimal, fixed, hex, and random text).
TEST(Table, CellsReadAsStrtodReadsTheWholeTrimmedCell) {
  auto expected = [](const std::string& raw, double& v) {  // the cell rule, from strtod
    std::size_t b = 0, e = raw.size();
    auto pad = [](char c) { return c == ' ' || c == '\t' || c == '\r' || c == '"'; };
    while (b < e && pad(raw[b])) ++b;
    while (e > b && pad(raw[e - 1])) --e;
    const std::string s = raw.substr(b, e - b);
    if (s.empty() || s == "nan" || s == "NaN" || s == "NAN" || s == "-nan") {
      v = std::nan("");
      return true;
    }
    char* end = nullptr;
    errno = 0;
    v = std::strtod(s.c_str(), &end);
    return end != s.c_str() && *end == '\0' && errno != ERANGE;
  };
  std::vector<std::string> cells = {"+1.5", "0x10", " 2.5 ", "\"3\"", "1e5", "-0", ".5", "5.", "1e-310", "1e400", "-1e-400",
                                    "inf", "-Infinity", "nan(12)", "Nan", "1e", "--1", "+-1", "\f1", "1\v", "1_0", "00012",
                                    "2.2250738585072014e-308", "2.2250738585072011e-308", "4.9e-324", "0x1p-1074",
                                    "0e999", "1.7976931348623157e308", "1.7976931348623159e308", "12345678901234567890123"};
  std::mt19937 rng(7);
  const std::string alpha = "0123456789.-+eE xnaifNIp\"\t\r;";
  char buf[64];
  for (int k = 0; k < 5000; ++k) {
    const double x = std::ldexp(static_cast<double>(rng()) / 4294967296.0 - 0.5, static_cast<int>(rng() % 2200) - 1100);
    switch (k % 4) {
      case 0: std::snprintf(buf, sizeof buf, "%.17g", x); break;
      case 1: std::snprintf(buf, sizeof buf, "%.*f", static_cast<int>(rng() % 8), x * 1e-300); break;
      case 2: std::snprintf(buf, sizeof buf, "%a", x); break;
      default: {
        const int len = static_cast<int>(rng() % 8);
        for (int i = 0; i < len; ++i) buf[i] = alpha[rng() % alpha.size()];
        buf[len] = '\0';
      }
    }
    cells.emplace_back(buf);
  }
  TableOptions o;
  o.allow_non_finite = true;
  int numbers = 0;
  for (const std::string& c : cells) {
    double want = 0;
    const bool ok = expected(c, want);
    try {
      const Table t = parse_table("x,a\n0," + c + "\n", "cells.csv", o);
      ASSERT_TRUE(ok) << "\"" << c << "\" read as " << t.data(0, 1);
      const double got = t.data(0, 1);
      EXPECT_EQ(std::memcmp(&got, &want, sizeof got), 0) << "\"" << c << "\": " << got << " vs strtod " << want;
      ++numbers;
    } catch (const DataError& e) {
      EXPECT_FALSE(ok) << "\"" << c << "\": " << e.what();
      EXPECT_NE(std::string(e.what()).find("cells.csv:2: column \"a\": not a number: \""), std::string::npos) << e.what();
    }
  }
  EXPECT_GT(numbers, 3000);
}

TEST(Table, EveryProblemNamesTheFileTheLineAndTheColumn) {
  auto message = [](const std::string& text, TableOptions o = {}) -> std::string {
    try {
      (void)parse_table(text, "t.csv", o);
    } catch (const DataError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(message(""), "t.csv: empty file (no header line)");
  EXPECT_EQ(message("\n \r\n"), "t.csv: empty file (no header line)");
  TableOptions skip;
  skip.skip_lines = 3;
  EXPECT_EQ(message("a\nb\n", skip), "t.csv: file ends before its header (line 3)");
  EXPECT_EQ(message("a,,b\n1,2,3\n"), "t.csv:1: empty column name in header (column 2)");
  EXPECT_EQ(message("a,b\n"), "t.csv: header but no data rows");
  EXPECT_EQ(message("a,b\n1,2\n\n1,2,3\n"), "t.csv:4: expected 2 cells, got 3");
  EXPECT_EQ(message("a,b\n1,2\n 3 ,x y\n"), "t.csv:3: column \"b\": not a number: \"x y\"");
  EXPECT_EQ(message("a;b\n1;inf\n"), "t.csv:2: column \"b\": non-finite value \"inf\"");
  EXPECT_EQ(message("a\tb\n1\t\n"), "t.csv:2: column \"b\": non-finite value \"\"");
  TableOptions nl;
  nl.require_final_newline = true;
  EXPECT_EQ(message("a,b\n1,2\n3,4", nl),
            "t.csv:3: last line has no line end: the file may be truncated (cut in the middle of a row)");
  // what reads: blank lines skipped (line numbers kept), CRLF, quotes and padding trimmed
  const Table t = parse_table("\n\"a\" , b\r\n\r\n 1 ,\"2\"\r\n\n-3.5,4e1\r\n", "t.csv");
  ASSERT_EQ(t.names, (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(t.lines, (std::vector<std::size_t>{4, 6}));
  EXPECT_EQ(t.data(1, 0), -3.5);
  EXPECT_EQ(t.data(1, 1), 40.0);
}

TEST(CsvReader, EventsCsvOfPlugInGaitTrial) {
  const auto ev = read_events_csv(repo_path("data/btk_plugingait/PiG_Motion3_FF_events.csv"));
  ASSERT_EQ(ev.size(), 12u);
  EXPECT_DOUBLE_EQ(ev[0].time, 7.31);
  EXPECT_EQ(ev[0].side, Side::kRight);
  EXPECT_EQ(ev[0].label, kFootStrike);
  EXPECT_EQ(ev[1].side, Side::kLeft);
  EXPECT_EQ(ev[1].label, kFootOff);
  TempDir d;
  expect_error<DataError>([&] { read_events_csv(d.write("e.csv", "time_s,side,event\n1.0,Up,Foot Strike\n")); },
                          {"e.csv:2", "side", "Up"});
  expect_error<DataError>([&] { read_events_csv(d.write("f.csv", "time_s,side,event\n2.0,Left,Foot Strike\n1.0,Left,Foot Off\n")); },
                          {"f.csv:3", "not sorted"});
}

TEST(CsvReaderShared, FukuchiTreadmillGrfWithFrameTime) {
  TANDEM_REQUIRE_SHARED(p, "fukuchi2018_wbds04_treadmill_grf/WBDS04walkT05grf.txt");
  const ColumnMap m = parse_column_map(R"({"time": {"column": "Time", "unit": "frame", "rate": 300, "first_frame": 1},
      "columns": {"Fy1": {"joint": "grf", "side": "left", "unit": "N", "sign": 1},
                  "Fy2": {"joint": "grf", "side": "right", "unit": "N", "sign": 1}}})", "fukuchi map");
  const Trial t = read_csv(p, m);
  ASSERT_EQ(t.time.size(), 9000);
  EXPECT_DOUBLE_EQ(t.time(0), 0.0);
  EXPECT_NEAR(t.time(8999), 8999.0 / 300.0, 1e-12);
  EXPECT_DOUBLE_EQ(t.get(Joint::kGrf, Side::kLeft, Quantity::kForce).values(0), 325.47);
}

TEST(CsvReaderShared, LauflaborVelocitiesInDegPerSecond) {
  TANDEM_REQUIRE_SHARED(p, "lauflabor_walk_1p5ms/walk_1p5ms_400hz.csv");
  const ColumnMap m = parse_column_map(R"({"time": {"column": "time_s"},
      "columns": {"knee_flexion_r_deg": {"joint": "knee", "side": "right", "unit": "deg", "sign": 1},
                  "knee_flexion_vel_r_degps": {"joint": "knee", "side": "right", "quantity": "velocity", "unit": "deg/s", "sign": 1}}})",
                                       "lauflabor map");
  const Trial t = read_csv(p, m);
  ASSERT_EQ(t.time.size(), 7877);
  EXPECT_NEAR(t.get(Joint::kKnee, Side::kRight, Quantity::kVelocity).values(0), 169.77919 * kD2R, 1e-12);
  EXPECT_NEAR(t.rate(), 400.0, 1.0);
}

}  // namespace
}  // namespace tandem::io
