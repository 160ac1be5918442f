// Files in and out (tandem/io/files.hpp): inputs are regular files with a size limit and errors that
// name them; outputs never replace what exists unless asked, are written under a temporary name and
// renamed into place, never replace a directory tandem did not write, and a run directory is never
// half written.
#include <gtest/gtest.h>

#include <sys/stat.h>

#include <filesystem>
#include <fstream>

#include "io/temp_files.hpp"
#include "tandem/core/types.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/opensim.hpp"
#include "tandem/io/run_record.hpp"
#include "tandem/io/table.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

namespace fs = std::filesystem;
using test::expect_error;
using test::TempDir;

std::vector<std::string> names_in(const std::string& dir) {
  std::vector<std::string> n;
  for (const auto& e : fs::directory_iterator(dir)) n.push_back(e.path().filename().string());
  std::sort(n.begin(), n.end());
  return n;
}

TEST(Files, ReadersNameADirectoryOrAMissingFile) {
  TempDir d;
  fs::create_directories(d.path("x.c3d"));
  fs::create_directories(d.path("x.csv"));
  fs::create_directories(d.path("x.mot"));
  // the C3D reader used to fail with "basic_filebuf::underflow error reading the file"
  expect_error<DataError>([&] { (void)read_c3d(d.path("x.c3d")); }, {d.path("x.c3d"), "is a directory", "C3D"});
  expect_error<DataError>([&] { (void)read_table(d.path("x.csv")); }, {d.path("x.csv"), "is a directory"});
  expect_error<DataError>([&] { (void)read_storage(d.path("x.mot")); }, {d.path("x.mot"), "is a directory"});
  expect_error<DataError>([&] { (void)read_file(d.path("none"), 10, "a test file"); }, {d.path("none"), "cannot open", "No such file"});
  const std::string big = d.write("big.bin", std::string(100, 'x'));
  expect_error<DataError>([&] { (void)read_file(big, 99, "a test file"); }, {big, "100 bytes", "limit for a test file"});
  EXPECT_EQ(read_file(big, 100, "a test file").size(), 100u);
}

TEST(Files, RangesFormatAndContain) {
  const Range r = Range::positive(500, "N m");
  EXPECT_EQ(r.text(), "(0, 500] N m");
  EXPECT_FALSE(r.contains(0));
  EXPECT_TRUE(r.contains(500));
  EXPECT_FALSE(r.contains(std::nan("")));
  EXPECT_FALSE(Range::closed(-1, 1, "").contains(INFINITY));
  EXPECT_EQ(range_message(Range::closed(-360, 360, "deg"), 1e308), "expected a number in [-360, 360] deg, got 1e+308");
  // a range in deg for a value in rad: 360 deg = 6.283 rad
  EXPECT_NEAR(Range::closed(-360, 360, "deg").in_unit(180.0 / kPi<double>, "rad").hi, 2 * kPi<double>, 1e-12);
}

TEST(Files, WriteFileAtomicRefusesAnExistingFileAndLeavesNoTemporary) {
  TempDir d;
  const std::string p = d.write("out.json", "old");
  expect_error<DataError>([&] { write_file_atomic(p, "new", Overwrite::kRefuse); }, {p, "exists", "--force"});
  EXPECT_EQ(test::slurp(p), "old");
  write_file_atomic(p, "new", Overwrite::kReplace);
  EXPECT_EQ(test::slurp(p), "new");
  write_file_atomic(d.path("fresh.json"), "x", Overwrite::kRefuse);
  EXPECT_EQ(test::slurp(d.path("fresh.json")), "x");
  EXPECT_EQ(names_in(d.path("")), (std::vector<std::string>{"fresh.json", "out.json"}));  // no .tmp left
  // never a directory, never into a missing folder
  fs::create_directories(d.path("adir"));
  expect_error<DataError>([&] { write_file_atomic(d.path("adir"), "x", Overwrite::kReplace); }, {"is a directory"});
  expect_error<DataError>([&] { write_file_atomic(d.path("no/such/f.json"), "x", Overwrite::kReplace); }, {"does not exist"});
}

TEST(Files, SameFileSeesThroughSymlinksAndHardLinks) {
  TempDir d;
  const std::string a = d.write("a.tlog", "log");
  fs::create_symlink(a, d.path("link.tlog"));
  fs::create_hard_link(a, d.path("hard.tlog"));
  EXPECT_TRUE(same_file(a, d.path("link.tlog")));
  EXPECT_TRUE(same_file(d.path("hard.tlog"), d.path("link.tlog")));
  EXPECT_TRUE(same_file(a, d.path(".") + "/a.tlog"));
  EXPECT_FALSE(same_file(a, d.write("b.tlog", "log")));
  EXPECT_FALSE(same_file(a, d.path("missing")));
  expect_error<DataError>([&] { refuse_same_file(d.path("link.tlog"), {{"replay log", a}}); },
                          {"link.tlog", "is also the replay log input"});
}

RunRecord tiny_run(double v) {
  RunRecord r;
  r.kind = "replay";
  r.controller = "fsm";
  r.columns = {"t_s", "torque_nm"};
  r.series.resize(2, 2);
  r.series << 0, v, 0.01, v;
  return r;
}

TEST(Files, RunDirectoryIsNeverReplacedWithoutAskingAndOnlyIfTandemWroteIt) {
  TempDir d;
  const std::string dir = d.path("run");
  write_run(dir, tiny_run(1));
  // the second write used to replace the run silently
  expect_error<DataError>([&] { write_run(dir, tiny_run(2)); }, {dir, "exists", "--force"});
  EXPECT_EQ(read_run(dir).series(0, 1), 1.0);
  write_run(dir, tiny_run(2), Overwrite::kReplace);
  EXPECT_EQ(read_run(dir).series(0, 1), 2.0);
  // a folder that is not a run directory is not replaced, even when asked
  fs::create_directories(d.path("photos"));
  d.write("photos/holiday.jpg", "precious");
  expect_error<DataError>([&] { write_run(d.path("photos"), tiny_run(3), Overwrite::kReplace); },
                          {"photos", "holds no run.json", "not replaced even with --force"});
  EXPECT_EQ(test::slurp(d.path("photos/holiday.jpg")), "precious");
  // a failed write (inconsistent record) leaves the old run and no temporary directory
  RunRecord bad = tiny_run(4);
  bad.series(1, 0) = 0;  // time does not increase
  EXPECT_THROW(write_run(dir, bad, Overwrite::kReplace), DataError);
  EXPECT_EQ(read_run(dir).series(0, 1), 2.0);
  EXPECT_EQ(names_in(d.path("")), (std::vector<std::string>{"photos", "run"}));
}

TEST(Files, StagedDirectoryIsInvisibleUntilCommittedAndRemovedOnFailure) {
  TempDir d;
  const std::string target = d.path("report");
  {
    StagedDirectory s(target, Overwrite::kRefuse, "index.html");
    std::ofstream(s.path() + "/index.html") << "half";
    EXPECT_FALSE(fs::exists(target));
    // no commit: an exception on the way out
  }
  EXPECT_FALSE(fs::exists(target));
  EXPECT_TRUE(names_in(d.path("")).empty());
  {
    StagedDirectory s(target, Overwrite::kRefuse, "index.html");
    std::ofstream(s.path() + "/index.html") << "v1";
    s.commit();
  }
  EXPECT_EQ(test::slurp(target + "/index.html"), "v1");
  expect_error<DataError>([&] { StagedDirectory s(target, Overwrite::kRefuse, "index.html"); }, {"exists"});
  {
    StagedDirectory s(target + "/", Overwrite::kReplace, "index.html");  // a trailing slash names the same folder
    std::ofstream(s.path() + "/index.html") << "v2";
    s.commit();
  }
  EXPECT_EQ(test::slurp(target + "/index.html"), "v2");
  EXPECT_EQ(names_in(d.path("")), (std::vector<std::string>{"report"}));
  // a file where the directory should go is never replaced
  const std::string f = d.write("file", "x");
  expect_error<DataError>([&] { StagedDirectory s(f, Overwrite::kReplace, "index.html"); }, {"is not a directory"});
}

}  // namespace
}  // namespace tandem::io
