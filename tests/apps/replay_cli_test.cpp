// tandem replay from the command line: every trial of a manifest into one folder with a summary
// across the trials; warnings (ignored events) on stderr; fault bits named in text and JSON.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/cli_run.hpp"
#include "io/temp_files.hpp"
#include "tandem/io/run_record.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

namespace fs = std::filesystem;

using test::CliRun;
using test::run_cli;

TEST(ReplayCli, AManifestReplaysEveryTrialAndWritesOneSummary) {
  test::TempDir dir;
  const std::string out = dir.path("batch");
  const CliRun r = run_cli(dir, "replay --params preset:mlcm/lv2024_subject1 --manifest data:schreiber2019_subset/manifest.json "
                                "--out " + out + " --json");
  ASSERT_EQ(r.rc, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(test::slurp(out + "/summary.json"));
  EXPECT_EQ(j["kind"], "replay_summary");
  ASSERT_EQ(j["runs"].size(), 8u);  // the 8 bundled IK windows
  EXPECT_EQ(j["runs_ok"], 8);
  EXPECT_EQ(j["runs_failed"], 0);
  EXPECT_EQ(nlohmann::json::parse(r.out), j);  // --json prints the summary itself
  double rmse_sum = 0;
  int n = 0;
  for (const auto& run : j["runs"]) {
    const std::string d = out + "/" + run["run_dir"].get<std::string>();
    const io::RunRecord rec = io::read_run(d);  // every run directory is a complete run
    EXPECT_EQ(rec.controller, "mlcm");
    EXPECT_EQ(run["samples"].get<long>(), rec.series.rows());
    EXPECT_TRUE(run["faults"].contains("fired"));
    if (run["metrics"].contains("knee_rmse_deg") && run["metrics"]["knee_rmse_deg"].is_number()) {
      rmse_sum += run["metrics"]["knee_rmse_deg"].get<double>();
      ++n;
    }
  }
  // the across-trials mean is the mean of the runs' values
  if (n > 0) {
    ASSERT_TRUE(j["across_trials"].contains("knee_rmse_deg"));
    EXPECT_NEAR(j["across_trials"]["knee_rmse_deg"]["mean"].get<double>(), rmse_sum / n, 1e-9);
    EXPECT_EQ(j["across_trials"]["knee_rmse_deg"]["runs"].get<int>(), n);
  }
  const std::string csv = test::slurp(out + "/summary.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 9);  // header + 8 runs
  EXPECT_NE(csv.find("name,subject,prosthetic_side,run_dir,error,warnings"), std::string::npos);
  // the output exists now: refused without --force
  EXPECT_EQ(run_cli(dir, "replay --params preset:mlcm/lv2024_subject1 --manifest data:schreiber2019_subset/manifest.json "
                         "--out " + out).rc, 1);
  // --trial and --manifest exclude each other; one of them is needed
  EXPECT_EQ(run_cli(dir, "replay --params preset:mlcm/lv2024_subject1 --out x").rc, 2);
}

TEST(ReplayCli, IgnoredEventLabelsAreWarnedAndAVocabularyFileFixesThem) {
  test::TempDir dir;
  // the bundled angle CSV with its events relabelled as another lab would ("Contact"/"Lift")
  std::string ev = test::slurp(test::repo_path("data/btk_plugingait/PiG_Motion3_FF_events.csv"));
  for (const auto& [from, to] : {std::pair<std::string, std::string>{"Foot Strike", "Contact"}, {"Foot Off", "Lift"}})
    for (std::size_t p; (p = ev.find(from)) != std::string::npos;) ev.replace(p, from.size(), to);
  const std::string events = dir.write("events.csv", ev);
  const std::string trial = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv");
  const std::string base = "replay --params preset:fsm/default_knee --trial " + trial + " --events " + events + " --prosthetic-side left";
  const CliRun a = run_cli(dir, base + " --out " + dir.path("a") + " --json");
  ASSERT_EQ(a.rc, 0) << a.err;
  EXPECT_NE(a.err.find("warning: events of " + events + ": "), std::string::npos) << a.err;
  EXPECT_NE(a.err.find("'Contact' x"), std::string::npos) << a.err;
  EXPECT_NE(a.err.find("--event-labels"), std::string::npos) << a.err;
  const nlohmann::json ja = nlohmann::json::parse(a.out);
  EXPECT_EQ(ja["metrics"]["cycles"], 0);
  EXPECT_GE(ja["warnings"].size(), 2u);
  // fault bits by name, with the core's table
  EXPECT_EQ(ja["fault_bits"]["heel_strike_missing"], 64);
  EXPECT_TRUE(ja["faults"].contains("faulty_steps"));
  const std::string vocab = dir.write("labels.json", R"({"foot_strike": ["Contact"], "foot_off": ["Lift"]})");
  const CliRun b = run_cli(dir, base + " --event-labels " + vocab + " --out " + dir.path("b") + " --json");
  ASSERT_EQ(b.rc, 0) << b.err;
  EXPECT_EQ(b.err.find("warning: events"), std::string::npos) << b.err;
  EXPECT_GE(nlohmann::json::parse(b.out)["metrics"]["cycles"].get<int>(), 1);
  // the text summary names the bits that fired with their counts
  const CliRun c = run_cli(dir, base + " --event-labels " + vocab + " --out " + dir.path("c"));
  ASSERT_EQ(c.rc, 0) << c.err;
  EXPECT_NE(c.out.find("faults: "), std::string::npos) << c.out;
}

}  // namespace
}  // namespace tandem
