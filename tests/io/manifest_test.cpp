// Trial manifests: relative paths are relative to the manifest file (never the current directory),
// "base" and the caller's override move the trial files' folder, and the shared data set's manifest
// reads all 20 of its windows from wherever the data set is.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "io/temp_files.hpp"
#include "tandem/io/manifest.hpp"
#include "test_util.hpp"

namespace tandem::io {
namespace {

namespace fs = std::filesystem;
using test::expect_error;

const char* kMap = R"({"time": {"column": "t"}, "columns": {
    "knee_r": {"joint": "knee", "side": "right", "unit": "deg", "sign": 1}}})";
const char* kCsv = "t,knee_r\n0,10\n0.01,11\n0.02,12\n";

// Changes the current directory for the scope of one test (ctest runs each test in its own process).
struct ChangeDir {
  fs::path old = fs::current_path();
  explicit ChangeDir(const fs::path& p) { fs::current_path(p); }
  ~ChangeDir() { fs::current_path(old); }
};

TEST(TrialManifest, RelativePathsAreRelativeToTheManifestNotTheCurrentDirectory) {
  test::TempDir d;
  fs::create_directories(d.path("m/trials"));
  fs::create_directories(d.path("elsewhere"));
  d.write("m/trials/a.csv", kCsv);
  d.write("m/map.json", kMap);
  d.write("m/manifest.json", R"({"tandem_manifest": 1, "map": "map.json",
      "trials": [{"subject": "S1", "file": "trials/a.csv"}]})");
  // from a folder with no trials/ or map.json of its own, naming the manifest by a relative path
  ChangeDir cd(d.path("elsewhere"));
  const TrialManifest m = read_trial_manifest("../m/manifest.json");
  ASSERT_EQ(m.trials.size(), 1u);
  EXPECT_TRUE(fs::equivalent(m.trials[0].file, d.path("m/trials/a.csv"))) << m.trials[0].file;
  EXPECT_TRUE(fs::equivalent(m.trials[0].map, d.path("m/map.json"))) << m.trials[0].map;
  const Trial t = read_gait_trial(m.trials[0].file, resolve_column_map(m.trials[0].map));
  EXPECT_NEAR(t.get(Joint::kKnee, Side::kRight).values(2), 12.0 * 3.14159265358979323846 / 180.0, 1e-12);
  // a file of the same name in the current directory is not the one used
  d.write("elsewhere/map.json", "not json");
  EXPECT_TRUE(fs::equivalent(read_trial_manifest("../m/manifest.json").trials[0].map, d.path("m/map.json")));
}

TEST(TrialManifest, BaseMovesTheTrialFilesAndTheCallerCanOverrideIt) {
  test::TempDir d;
  fs::create_directories(d.path("m"));
  fs::create_directories(d.path("dataset/S1"));
  fs::create_directories(d.path("copy/S1"));
  d.write("dataset/S1/a.csv", kCsv);
  d.write("copy/S1/a.csv", kCsv);
  d.write("m/map.json", kMap);
  const std::string man = d.write("m/manifest.json", R"({"tandem_manifest": 1, "map": "map.json", "base": "../dataset",
      "trials": [{"subject": "S1", "file": "S1/a.csv"}]})");
  const TrialManifest m = read_trial_manifest(man);
  EXPECT_TRUE(fs::equivalent(m.trials[0].file, d.path("dataset/S1/a.csv"))) << m.trials[0].file;
  EXPECT_TRUE(fs::equivalent(m.trials[0].map, d.path("m/map.json")));  // maps stay with the manifest
  EXPECT_TRUE(fs::equivalent(m.base, d.path("dataset")));
  const TrialManifest o = read_trial_manifest(man, d.path("copy"));
  EXPECT_TRUE(fs::equivalent(o.trials[0].file, d.path("copy/S1/a.csv"))) << o.trials[0].file;
  // a base that is not there: the message says how to give it
  const std::string gone = d.write("m/gone.json", R"({"tandem_manifest": 1, "map": "map.json", "base": "../nowhere",
      "trials": [{"subject": "S1", "file": "S1/a.csv"}]})");
  expect_error<DataError>([&] { (void)read_trial_manifest(gone); }, {"gone.json", "field base", "nowhere", "--manifest-base"});
  expect_error<DataError>([&] { (void)read_trial_manifest(man, d.path("missing")); }, {"missing", "no such folder"});
  // an absolute file ignores base
  const std::string abs = d.write("m/abs.json", std::string(R"({"tandem_manifest": 1, "map": "map.json", "base": "../dataset",
      "trials": [{"subject": "S1", "file": ")") + d.path("copy/S1/a.csv") + "\"}]}");
  EXPECT_EQ(read_trial_manifest(abs).trials[0].file, d.path("copy/S1/a.csv"));
}

TEST(TrialManifestShared, TheSharedSchreiberManifestReadsAllTwentyWindowsFromTheDataSetFolder) {
  TANDEM_REQUIRE_SHARED(base, "schreiber2019_subset");
  const TrialManifest m = read_trial_manifest(test::repo_path("data/schreiber2019_subset/manifest_shared_all.json"), base);
  ASSERT_EQ(m.trials.size(), 20u);
  for (const auto& t : m.trials) {
    EXPECT_TRUE(fs::exists(t.file)) << t.file;
    EXPECT_NO_THROW((void)read_gait_trial(t.file, resolve_column_map(t.map))) << t.file;
  }
}

}  // namespace
}  // namespace tandem::io
