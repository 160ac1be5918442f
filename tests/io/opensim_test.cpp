#include "tandem/io/opensim.hpp"

#include <cmath>

#include "io/temp_files.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

using test::expect_error;
using test::repo_path;
using test::TempDir;

constexpr double kD2R = 3.14159265358979323846 / 180.0;
const std::string kIk = "data/schreiber2019_subset/2014001_C4_05_ik.mot";
const std::string kGrf = "data/schreiber2019_subset/2014001_C4_05_grf.mot";

TEST(OpenSimReader, SchreiberIkInDegreesWithKneeFlexionPositive) {
  const StorageFile f = read_storage(repo_path(kIk));
  EXPECT_EQ(f.name, "Coordinates");
  EXPECT_TRUE(f.has_in_degrees);
  EXPECT_TRUE(f.in_degrees);
  EXPECT_EQ(f.header_lines, 10u);
  EXPECT_EQ(f.table.rows(), 53);
  EXPECT_EQ(f.table.names.size(), 40u);
  const Trial t = storage_to_trial(f, opensim_ik_map(+1));
  ASSERT_EQ(t.time.size(), 53);
  EXPECT_DOUBLE_EQ(t.time(0), 0.14);
  EXPECT_NEAR(t.rate(), 100.0, 1e-6);
  // first row: hip_flexion_r 29.07344442, knee_angle_r 24.75314783, pelvis_tilt -3.32031588 (deg)
  EXPECT_DOUBLE_EQ(t.get(Joint::kHip, Side::kRight).values(0), 29.07344442 * kD2R);
  EXPECT_DOUBLE_EQ(t.get(Joint::kKnee, Side::kRight).values(0), 24.75314783 * kD2R);
  EXPECT_DOUBLE_EQ(t.get(Joint::kPelvisTilt, Side::kNone).values(0), -3.32031588 * kD2R);
  // the knee map sign: with -1 the same file reads negated
  const Trial n = storage_to_trial(f, opensim_ik_map(-1));
  EXPECT_DOUBLE_EQ(n.get(Joint::kKnee, Side::kLeft).values(7), -t.get(Joint::kKnee, Side::kLeft).values(7));
  // in this model the knee is flexed (positive) throughout walking
  EXPECT_GT(t.get(Joint::kKnee, Side::kRight).values.minCoeff(), -5 * kD2R);
  EXPECT_GT(t.get(Joint::kKnee, Side::kLeft).values.maxCoeff(), 20 * kD2R);
}

TEST(OpenSimReader, SchreiberGrfThroughTheTrialsPlateMap) {
  for (const std::string trial : {"2014001_C4_05", "2014004_C4_02", "2014007_C4_04"}) {
    const std::string dir = repo_path("data/schreiber2019_subset/");
    const ColumnMap m = load_column_map(dir + trial + "_grf_map.json");
    const Trial t = read_opensim(dir + trial + "_grf.mot", m);
    EXPECT_NEAR(t.rate(), 1000.0, 1e-6) << trial;
    const auto& l = t.get(Joint::kGrf, Side::kLeft, Quantity::kForce).values;
    const auto& r = t.get(Joint::kGrf, Side::kRight, Quantity::kForce).values;
    // a body weight of 45-120 kg: peaks of vertical force between 400 and 1600 N, no large negatives
    EXPECT_GT(l.maxCoeff(), 400.0) << trial;
    EXPECT_LT(l.maxCoeff(), 1600.0) << trial;
    EXPECT_GT(r.maxCoeff(), 400.0) << trial;
    EXPECT_GT(l.minCoeff(), -20.0) << trial;
    EXPECT_GT(r.minCoeff(), -20.0) << trial;
  }
  const Trial t = read_opensim(repo_path(kGrf), load_column_map(repo_path("data/schreiber2019_subset/2014001_C4_05_grf_map.json")));
  EXPECT_EQ(t.time.size(), 1561);
}

TEST(OpenSimReader, MapUnitContradictingInDegreesIsAnError) {
  ColumnMap m;
  m.origin = "radian map";
  m.add("hip_flexion_r", Joint::kHip, Side::kRight, Quantity::kAngle, Unit::kRad, 1);
  expect_error<DataError>([&] { read_opensim(repo_path(kIk), m); },
                          {"2014001_C4_05_ik.mot", "hip_flexion_r", "radian map", "says rad", "inDegrees=yes"});
  ColumnMap d = m;
  d.columns[0].unit = Unit::kDeg;
  EXPECT_NO_THROW(read_opensim(repo_path(kIk), d));
}

TEST(OpenSimReader, CorruptedCopiesGiveFileLineAndProblem) {
  TempDir d;
  const std::string good = test::slurp(repo_path(kIk));
  const ColumnMap m = opensim_ik_map(+1);
  auto copy = [&](const std::string& name, const std::string& from, const std::string& to) {
    std::string s = good;
    const auto at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    s.replace(at, from.size(), to);
    return d.write(name, s);
  };
  // truncated in the middle of the table: nRows disagrees (and the last row is ragged or unterminated)
  {
    const std::string p = d.write("cut.mot", good.substr(0, good.size() / 2));
    expect_error<DataError>([&] { read_opensim(p, m); }, {"cut.mot:"});
    std::string whole_rows = good.substr(0, good.rfind('\n', good.size() / 2) + 1);
    const std::string q = d.write("cut_rows.mot", whole_rows);
    expect_error<DataError>([&] { read_opensim(q, m); }, {"cut_rows.mot", "nRows=53", "truncated"});
  }
  // no endheader
  expect_error<DataError>([&] { read_opensim(copy("noend.mot", "endheader", "endhead"), m); },
                          {"noend.mot", "no `endheader`"});
  // bad inDegrees
  expect_error<DataError>([&] { read_opensim(copy("deg.mot", "inDegrees=yes", "inDegrees=maybe"), m); },
                          {"deg.mot", "inDegrees", "maybe"});
  // missing mapped column
  expect_error<DataError>([&] { read_opensim(copy("col.mot", "\tknee_angle_l\t", "\tknee_l\t"), m); },
                          {"col.mot", "knee_angle_l", "not in the file"});
  // duplicated time (second row's time set to the first's)
  expect_error<DataError>([&] { read_opensim(copy("dup.mot", "      0.15000000\t", "      0.14000000\t"), m); },
                          {"dup.mot:13", "duplicates"});
  // non-monotonic time
  expect_error<DataError>([&] { read_opensim(copy("back.mot", "      0.16000000\t", "      0.13000000\t"), m); },
                          {"back.mot:14", "goes backwards"});
  // NaN in a mapped cell (hip_flexion_r of the first row)
  expect_error<DataError>([&] { read_opensim(copy("nan.mot", "29.07344442", "nan"), m); },
                          {"nan.mot:12", "hip_flexion_r", "non-finite"});
  // nColumns inconsistent
  expect_error<DataError>([&] { read_opensim(copy("ncol.mot", "nColumns=40", "nColumns=41"), m); },
                          {"ncol.mot", "nColumns=41", "40 columns"});
  // first column is not time
  expect_error<DataError>([&] { read_opensim(copy("time.mot", "time\tpelvis_tilt", "t\tpelvis_tilt"), m); },
                          {"time.mot:11", "first column must be \"time\""});
  // not a storage file at all, absent file
  expect_error<DataError>([&] { read_opensim(d.write("csv.mot", "time,a\n0,1\n"), m); }, {"csv.mot", "no `endheader`"});
  expect_error<DataError>([&] { read_opensim("/nonexistent/a.mot", m); }, {"/nonexistent/a.mot", "cannot open"});
}

TEST(OpenSimReaderShared, Gait2354KneeIsNegatedByTheMap) {
  TANDEM_REQUIRE_SHARED(p, "opensim_subject01_walk/Gait2354_Simbody__subject01_walk1_ik.mot");
  const Trial t = read_opensim(p, opensim_ik_map(-1));
  ASSERT_EQ(t.time.size(), 73);
  EXPECT_NEAR(t.rate(), 60.0, 1e-3);
  // first row: knee_angle_r -55.24623342 deg (flexed); after the map: +55.2 deg
  EXPECT_NEAR(t.get(Joint::kKnee, Side::kRight).values(0), 55.24623342 * kD2R, 1e-12);
  EXPECT_GT(t.get(Joint::kKnee, Side::kLeft).values.maxCoeff(), 40 * kD2R);
  EXPECT_GT(t.get(Joint::kKnee, Side::kLeft).values.minCoeff(), -10 * kD2R);
}

TEST(OpenSimReaderShared, Subject01GrfWithTrailingTabPadding) {
  TANDEM_REQUIRE_SHARED(p, "opensim_subject01_walk/Gait2354_Simbody__subject01_walk1_grf.mot");
  ColumnMap m;
  m.origin = "subject01 grf";
  m.add("ground_force_vy", Joint::kGrf, Side::kRight, Quantity::kForce, Unit::kNewton, 1)
      .add("1_ground_force_vy", Joint::kGrf, Side::kLeft, Quantity::kForce, Unit::kNewton, 1);
  const Trial t = read_opensim(p, m);
  EXPECT_EQ(t.time.size(), 1501);
  EXPECT_DOUBLE_EQ(t.get(Joint::kGrf, Side::kRight, Quantity::kForce).values(0), 745.4661142);
}

TEST(OpenSimReaderShared, EverySchreiberIkFileReads) {
  TANDEM_REQUIRE_SHARED(root, "schreiber2019_subset");
  int n = 0;
  for (const auto& e : std::filesystem::recursive_directory_iterator(root)) {
    if (e.path().extension() != ".mot" || e.path().string().find("_ik.mot") == std::string::npos) continue;
    const Trial t = read_opensim(e.path().string(), opensim_ik_map(+1));
    EXPECT_NEAR(t.rate(), 100.0, 1e-6) << e.path();
    ++n;
  }
  EXPECT_EQ(n, 20);
}

}  // namespace
}  // namespace tandem::io
