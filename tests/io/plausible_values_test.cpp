// Readers refuse finite but impossible values where they read them, naming the file and the line
// (a 1e308 deg cell used to pass the reader and fail later, far away, as "replay inputs:
// sound_hip_accel"): |angle| <= 360 deg, |velocity| <= 200 rad/s, |force| <= 1e5 N, |t| <= 1e7 s.
#include <gtest/gtest.h>

#include "io/temp_files.hpp"
#include "tandem/io/csv_reader.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using test::expect_error;

const char* kMap = R"({"time": {"column": "t"}, "columns": {
    "knee": {"joint": "knee", "side": "right", "unit": "deg", "sign": 1},
    "knee_vel": {"joint": "knee", "side": "right", "quantity": "velocity", "unit": "deg/s", "sign": -1},
    "fz": {"joint": "grf", "side": "right", "unit": "N", "sign": 1}}})";

std::string csv(const std::string& row3) { return "t,knee,knee_vel,fz\n0,10,100,500\n0.01,11,90,510\n" + row3 + "\n0.03,12,80,520\n"; }

TEST(PlausibleValues, CsvCellsOutsideThePhysicalRangeNameFileLineAndColumn) {
  test::TempDir d;
  const ColumnMap m = parse_column_map(kMap, "map");
  EXPECT_NO_THROW((void)read_csv(d.write("ok.csv", csv("0.02,359,-11000,-99999")), m));
  expect_error<DataError>([&] { (void)read_csv(d.write("a.csv", csv("0.02,-1e308,80,500")), m); },
                          {"a.csv:4", "column \"knee\"", "-1e+308 deg", "plausible angle range [-360, 360] deg"});
  expect_error<DataError>([&] { (void)read_csv(d.write("v.csv", csv("0.02,11,12000,500")), m); },
                          {"v.csv:4", "column \"knee_vel\"", "12000 deg/s", "velocity range"});
  expect_error<DataError>([&] { (void)read_csv(d.write("f.csv", csv("0.02,11,80,2e5")), m); },
                          {"f.csv:4", "column \"fz\"", "force range [-100000, 100000] N"});
  expect_error<DataError>([&] { (void)read_csv(d.write("t.csv", "t,knee,knee_vel,fz\n0,1,1,1\n1e300,1,1,1\n"), m); },
                          {"t.csv:3", "time column \"t\"", "1e+300", "[-10000000, 10000000] s"});
  // in rad the bound is the same physical range: 6.3 rad is more than 360 deg
  const ColumnMap rad = parse_column_map(R"({"time": {"column": "t"}, "columns": {
      "knee": {"joint": "knee", "side": "right", "unit": "rad", "sign": 1}}})", "rad map");
  expect_error<DataError>([&] { (void)read_csv(d.write("r.csv", "t,knee\n0,1\n0.01,6.3\n"), rad); }, {"r.csv:3", "6.3 rad"});
}

TEST(PlausibleValues, TrialValidationAppliesTheSameBoundsToEveryReader) {
  Trial t;
  t.source = "built.c3d";
  t.time = Eigen::VectorXd::LinSpaced(3, 0, 0.02);
  Channel c;
  c.joint = Joint::kHip;
  c.side = Side::kLeft;
  c.source = "LHipAngles.X";
  c.values = Eigen::Vector3d(0.1, 7.0, 0.1);  // 7 rad > 2 pi
  t.channels.push_back(c);
  expect_error<DataError>([&] { validate(t); }, {"built.c3d", "LHipAngles.X", "7 rad at sample 1", "plausible range"});
}

TEST(PlausibleValues, EventTimesAreBounded) {
  test::TempDir d;
  expect_error<DataError>([&] { (void)read_events_csv(d.write("e.csv", "time_s,side,event\n1e300,Left,Foot Strike\n")); },
                          {"e.csv:2", "time", "1e300"});
}

}  // namespace
}  // namespace tandem::io
