#include "tandem/io/run_record.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "tandem/io/errors.hpp"
#include "temp_files.hpp"

namespace tandem {
namespace {

io::RunRecord sample_record() {
  io::RunRecord r;
  r.kind = "replay";
  r.controller = "clme";
  r.params_path = "params/clme/vallery2009_level.json";
  r.params_name = "level";
  r.params_hash = "0123456789abcdef";
  r.input = "data/x.csv";
  r.command = "tandem replay --x 'a b'";
  r.notes = {"healthy subject, not an amputee"};
  r.metrics = {{"knee_rmse_deg", 12.5}, {"undefined_metric", std::nan("")}};
  r.events = {{0.5, 'L', "heel_strike"}, {1.1, 'R', "toe_off"}};
  r.columns = {"t_s", "knee_measured_deg", "faults"};
  r.series.resize(3, 3);
  r.series << 0.0, 1.0 / 3.0, 0, 0.01, -2.5e-7, 4, 0.02, std::nan(""), 0;
  return r;
}

TEST(RunRecord, RoundTripKeepsEveryFieldToNineSignificantDigits) {
  test::TempDir tmp;
  const std::string dir = tmp.write("marker", "") + "_run";
  const io::RunRecord w = sample_record();
  io::write_run(dir, w);
  const io::RunRecord r = io::read_run(dir);
  EXPECT_EQ(r.kind, w.kind);
  EXPECT_EQ(r.controller, w.controller);
  EXPECT_EQ(r.params_path, w.params_path);
  EXPECT_EQ(r.params_hash, w.params_hash);
  EXPECT_EQ(r.command, w.command);
  EXPECT_EQ(r.notes, w.notes);
  ASSERT_EQ(r.metrics.size(), 2u);
  EXPECT_EQ(r.metrics.at("knee_rmse_deg"), 12.5);
  EXPECT_TRUE(std::isnan(r.metrics.at("undefined_metric")));  // written as null, not as a number
  ASSERT_EQ(r.events.size(), 2u);
  EXPECT_EQ(r.events[1].side, 'R');
  EXPECT_EQ(r.events[1].kind, "toe_off");
  EXPECT_EQ(r.columns, w.columns);
  ASSERT_EQ(r.series.rows(), 3);
  EXPECT_NEAR(r.series(0, 1), 1.0 / 3.0, 1e-9);   // %.9g
  EXPECT_EQ(r.series(1, 1), -2.5e-7);
  EXPECT_EQ(r.series(1, 2), 4);
  EXPECT_TRUE(std::isnan(r.series(2, 1)));
  EXPECT_EQ(r.column("faults")(1), 4);
  EXPECT_EQ(r.column_index("absent"), -1);
  EXPECT_THROW(r.column("absent"), io::DataError);
  std::filesystem::remove_all(dir);
}

TEST(RunRecord, InconsistentRecordsAreRefusedAndLeaveNoRunJson) {
  test::TempDir tmp;
  const std::string dir = tmp.write("marker", "") + "_bad";
  io::RunRecord r = sample_record();
  r.series(2, 0) = 0.01;  // time does not increase
  test::expect_error<io::DataError>([&] { io::write_run(dir, r); }, {"row 2", "t_s does not increase"});
  EXPECT_FALSE(std::filesystem::exists(std::filesystem::path(dir) / "run.json"));
  r = sample_record();
  r.columns.pop_back();
  test::expect_error<io::DataError>([&] { io::write_run(dir, r); }, {"2 column names but 3 columns"});
  r = sample_record();
  r.events[0].side = 'X';
  test::expect_error<io::DataError>([&] { io::write_run(dir, r); }, {"bad event"});
  std::filesystem::remove_all(dir);
}

TEST(RunRecord, DamagedRunDirectoriesNameTheFileAndProblem) {
  test::TempDir tmp;
  const std::string dir = tmp.write("marker", "") + "_damaged";
  io::write_run(dir, sample_record());
  const std::string csv = (std::filesystem::path(dir) / "timeseries.csv").string();
  const std::string good = test::slurp(csv);
  // a truncated time series (one row lost)
  tmp.write("x", "");
  { std::ofstream(csv, std::ios::trunc) << good.substr(0, good.rfind('\n', good.size() - 2) + 1); }
  test::expect_error<io::DataError>([&] { io::read_run(dir); }, {"timeseries.csv", "2 rows", "says 3"});
  // a header that does not match run.json
  { std::ofstream(csv, std::ios::trunc) << "t_s,knee,faults\n0,1,0\n0.01,2,0\n0.02,3,0\n"; }
  test::expect_error<io::DataError>([&] { io::read_run(dir); }, {"header does not match"});
  // a run.json of another format
  const std::string js = (std::filesystem::path(dir) / "run.json").string();
  { std::ofstream(js, std::ios::trunc) << "{\"format\": \"other\"}"; }
  test::expect_error<io::ParamError>([&] { io::read_run(dir); }, {"run.json", "field format"});
  std::filesystem::remove_all(dir);
}

TEST(RunRecord, LateTimesAtOneKilohertzStillIncreaseAfterTheRoundTrip) {
  test::TempDir tmp;
  const std::string dir = tmp.write("marker", "") + "_late";
  io::RunRecord r = sample_record();
  r.series.resize(3, 3);
  // 1 kHz after a day and a half: %.9g would print 130000.001 for all three
  r.series << 130000.0012, 1, 0, 130000.0013, 2, 0, 130000.0014, 3, 0;
  io::write_run(dir, r);
  const io::RunRecord back = io::read_run(dir);
  for (Eigen::Index i = 0; i < 3; ++i) EXPECT_EQ(back.series(i, 0), r.series(i, 0));
  std::filesystem::remove_all(dir);
}

TEST(RunRecord, CommandLineQuotesOnlyWhatTheShellWouldSplit) {
  const char* argv[] = {"tandem", "replay", "--trial", "data/a b.csv", "--x=it's"};
  EXPECT_EQ(io::command_line(5, argv), "tandem replay --trial 'data/a b.csv' '--x=it'\\''s'");
}

}  // namespace
}  // namespace tandem
