// `tandem eval` end to end on bundled data: the ten vendored Schreiber C3D trials (5 subjects) with
// every standard method and a paper preset; the table on stdout, --json, the HTML page with its
// figures; a manifest trial (the Plug-in-Gait C3D) together with marker trials; every error path
// exits non-zero with one line on stderr. Optional: the 20 shared Schreiber trials (10 subjects).
#ifdef TANDEM_CLI
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "apps/cli_run.hpp"
#include "io/c3d_edits.hpp"
#include "io/temp_files.hpp"
#include "tandem/eval/report.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

namespace fs = std::filesystem;

using test::CliRun;
using test::count_lines;
using test::run_cli;

std::string vendored_c3d_args() {
  std::string a;
  for (const char* n : {"2014001_C4_05", "2014001_C5_01", "2014004_C4_02", "2014004_C5_01", "2014007_C4_04",
                        "2014007_C5_04", "2014014_C4_05", "2014014_C5_04", "2014015_C4_04", "2014015_C5_03"})
    a += " --c3d " + test::repo_path(std::string("data/schreiber2019_subset/") + n + ".c3d");
  return a;
}

TEST(EvalCli, BundledSubjectsGiveTableJsonAndPage) {
  test::TempDir dir;
  const std::string preset = test::repo_path("params/mlcm/lv2024_subject1.json");
  const std::string report = dir.path("page");
  const CliRun t = run_cli(dir, "eval" + vendored_c3d_args() + " --params " + preset + " --report " + report);
  ASSERT_EQ(t.status, 0) << t.err;
  for (const char* s : {"leave-one-subject-out over 5 subjects", "20 trial sides", "oracle", "causal", "clme_raw",
                        "clme_kalman", "mlcm", "phase", "lv2024_subject1", "mean", "pooled", "summary", "2014015"})
    EXPECT_NE(t.out.find(s), std::string::npos) << s << "\n" << t.out;
  // the page: every output, the command, the inputs and their hashes, figures when gnuplot is there
  const std::string html = test::slurp(report + "/index.html");
  for (const char* s : {"tandem eval", "clme_kalman", "lv2024_subject1", "2014007_C5_04.c3d", "FNV-1a", "Folds"})
    EXPECT_NE(html.find(s), std::string::npos) << s;
  if (!eval::gnuplot_terminal().empty()) {
    EXPECT_TRUE(fs::exists(report + "/fig/per_subject_rmse.png") || fs::exists(report + "/fig/per_subject_rmse.svg"));
    int figures = 0;
    for (const auto& e : fs::directory_iterator(report + "/fig")) figures += fs::file_size(e.path()) > 1000 ? 1 : 0;
    EXPECT_EQ(figures, 8);  // per subject + oracle, causal, clme_raw, clme_kalman, mlcm, phase, the preset
    EXPECT_EQ(html.find("figure not drawn"), std::string::npos);
  }

  const CliRun j = run_cli(dir, "eval" + vendored_c3d_args() + " --methods mean_curve,mlcm --json");
  ASSERT_EQ(j.status, 0) << j.err;
  const nlohmann::json js = nlohmann::json::parse(j.out);
  EXPECT_EQ(js["subjects"].size(), 5u);
  EXPECT_EQ(js["trial_sides"], 20);
  EXPECT_EQ(js["strides"], 20);
  EXPECT_EQ(js["per_subject"].size(), 5u);
  EXPECT_FALSE(js["summary"].contains("clme_raw"));  // not chosen
  for (const char* k : {"oracle", "causal", "mlcm"}) {
    ASSERT_TRUE(js["summary"].contains(k)) << k;
    const auto& s = js["summary"][k];
    EXPECT_EQ(s["subjects_scored"], 5) << k;
    EXPECT_EQ(s["pooled"]["strides"], 20) << k;
    EXPECT_GT(s["pooled"]["samples"].get<int>() + s["pooled"]["not_ready"].get<int>(), 1900) << k;
    EXPECT_TRUE(s["mean"]["rmse_deg"].is_number()) << k;
  }
  EXPECT_LT(js["summary"]["oracle"]["mean"]["rmse_deg"].get<double>(), js["summary"]["mlcm"]["mean"]["rmse_deg"].get<double>());
  EXPECT_EQ(js["folds"].size(), 5u);
  for (const auto& f : js["folds"]) {
    EXPECT_EQ(f["train_subjects"].size(), 4u);
    for (const auto& s : f["train_subjects"]) EXPECT_NE(s, f["held_out"]);
  }
  EXPECT_TRUE(js["report"].is_null());
}

TEST(EvalCli, ManifestTrialsJoinMarkerTrials) {
  // The Plug-in-Gait C3D through a manifest (angle points, its own events; no pelvis progression, so
  // MLCM cannot train on it and says so) as a sixth subject beside the vendored marker trials.
  test::TempDir dir;
  const std::string man = dir.write(
      "manifest.json", std::string("{\"tandem_manifest\": 1, \"map\": \"builtin:plugin_gait:V\", \"trials\": [{\"subject\": "
                                   "\"btk\", \"file\": \"") +
                           test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d") + "\"}]}");
  const CliRun j = run_cli(dir, "eval --manifest " + man + vendored_c3d_args() + " --json");
  ASSERT_EQ(j.status, 0) << j.err;
  const nlohmann::json js = nlohmann::json::parse(j.out);
  ASSERT_EQ(js["subjects"].size(), 6u);
  EXPECT_EQ(js["subjects"][0], "btk");
  EXPECT_EQ(js["per_subject"][0]["trials"].size(), 2u);  // both sides
  EXPECT_GE(js["per_subject"][0]["strides"].get<int>(), 2);
  EXPECT_EQ(js["summary"]["oracle"]["subjects_scored"], 6);
  bool note = false;
  for (const auto& f : js["folds"])
    for (const auto& n : f["notes"]) note = note || n.get<std::string>().find("without a speed") != std::string::npos;
  EXPECT_TRUE(note) << js["folds"].dump(1);
}

TEST(EvalCli, ErrorsExitNonZeroWithOneLine) {
  test::TempDir dir;
  const std::string one = " --c3d " + test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d");
  for (const std::string& args :
       {std::string("eval"), "eval" + one,                                  // no trials; one subject only
        "eval" + vendored_c3d_args() + " --methods mean_curve,phasor",      // unknown method
        "eval --manifest " + test::repo_path("data/schreiber2019_subset/manifest.json") + " --leg-markers A,B,C",
        "eval" + vendored_c3d_args() + " --clme-template " + test::repo_path("params/mlcm/lv2024_subject1.json")}) {
    const CliRun r = run_cli(dir, args);
    EXPECT_NE(r.status, 0) << args;
    EXPECT_EQ(count_lines(r.err), 1) << args << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << args << "\n" << r.out;
  }
}

// A marker gap inside a held-out trial (5 frames of the left lateral epicondyle written as zero
// coordinates): filled and named in the trial notes by default, refused with --max-marker-gap 0 (exit
// 1, one line naming the file, the marker and the frames); without the gap no trial note.
TEST(EvalCli, AShortMarkerGapIsFilledAndNamedALongerOneRefused) {
  test::TempDir dir;
  const std::string src = test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d");
  const std::string gapped = dir.write("2014001_C4_05.c3d", test::c3d_with_zero_marker(src, "L_FLE", 80, 84));
  std::string others;
  for (const char* n : {"2014004_C4_02", "2014007_C4_04", "2014014_C4_05"})
    others += " --c3d " + test::repo_path(std::string("data/schreiber2019_subset/") + n + ".c3d");
  const std::string args = " --methods mean_curve --c3d " + gapped + others;
  const CliRun ok = run_cli(dir, "eval" + args);
  ASSERT_EQ(ok.rc, 0) << ok.err;
  EXPECT_NE(ok.out.find("trial notes:"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("2014001_C4_05.c3d: marker \"L_FLE\" missing in frame"), std::string::npos) << ok.out;
  EXPECT_NE(ok.out.find("(5 frames, t = 0.800..0.840 s), filled by cubic interpolation"), std::string::npos) << ok.out;
  const CliRun strict = run_cli(dir, "eval" + args + " --max-marker-gap 0");
  EXPECT_EQ(strict.rc, 1) << strict.out;
  EXPECT_EQ(count_lines(strict.err), 1) << strict.err;
  for (const char* part : {"2014001_C4_05.c3d", "marker \"L_FLE\" is missing in frame", "(5 frames",
                           "gaps of more than 0.000 s are not filled"})
    EXPECT_NE(strict.err.find(part), std::string::npos) << part << "\n" << strict.err;
  const CliRun bad = run_cli(dir, "eval" + args + " --max-marker-gap -1");
  EXPECT_EQ(bad.rc, 2) << bad.err;  // a usage error
  const CliRun clean = run_cli(dir, "eval --methods mean_curve --c3d " + src + others);
  ASSERT_EQ(clean.rc, 0) << clean.err;
  EXPECT_EQ(clean.out.find("filled by cubic"), std::string::npos) << clean.out;
}

// What tandem replay warns about a trial is in eval's trial notes too: a C3D whose force plates never
// see a foot (its analog data zeroed) gets its load synthesised from the events, for both sides.
TEST(EvalCli, ReplayWarningsOfATrialAreTrialNotes) {
  test::TempDir dir;
  const std::string src = test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d");
  const std::string flat = dir.write("2014001_C4_05.c3d", test::c3d_with_zero_analog(src));
  std::string args = " --methods mean_curve --c3d " + flat;
  for (const char* n : {"2014004_C4_02", "2014007_C4_04"})
    args += " --c3d " + test::repo_path(std::string("data/schreiber2019_subset/") + n + ".c3d");
  const CliRun r = run_cli(dir, "eval" + args);
  ASSERT_EQ(r.rc, 0) << r.err;
  for (const char* side : {"L", "R"})
    EXPECT_NE(r.out.find(std::string("2014001_C4_05.c3d ") + side + ": warning: " + flat +
                         ": 2 force plate(s), no foot contact on them (50/20 N): the load is synthesised from the events"),
              std::string::npos)
        << r.out;
  const CliRun clean = run_cli(dir, "eval --methods mean_curve --c3d " + src + args.substr(args.find(flat) + flat.size()));
  ASSERT_EQ(clean.rc, 0) << clean.err;
  EXPECT_EQ(clean.out.find("warning:"), std::string::npos) << clean.out;
}

TEST(EvalCliShared, TenSchreiberSubjectsAllMethods) {
  TANDEM_REQUIRE_SHARED(root, "schreiber2019_subset/2014048/dynamic/2014048_C5_02.c3d");
  test::TempDir dir;
  std::string args;
  for (const auto& s : fs::directory_iterator(fs::path(root).parent_path().parent_path().parent_path()))
    if (s.is_directory() && fs::is_directory(s.path() / "dynamic"))
      for (const auto& f : fs::directory_iterator(s.path() / "dynamic"))
        if (f.path().extension() == ".c3d") args += " --c3d " + f.path().string();
  const CliRun j = run_cli(dir, "eval" + args + " --json");
  ASSERT_EQ(j.status, 0) << j.err;
  const nlohmann::json js = nlohmann::json::parse(j.out);
  ASSERT_EQ(js["subjects"].size(), 10u);
  EXPECT_EQ(js["strides"], 40);
  // measured (docs/evaluation.md): oracle 5.84, causal 16.47, CLME raw 16.17, Kalman 14.75, MLCM 11.62,
  // phase 4.34 deg
  const auto rmse = [&](const char* k) { return js["summary"][k]["mean"]["rmse_deg"].get<double>(); };
  EXPECT_LT(rmse("oracle"), 7.0);
  for (const char* k : {"causal", "clme_raw", "clme_kalman", "mlcm"}) EXPECT_GT(rmse(k), rmse("oracle") + 3) << k;
  // the goal: the phase estimator <= 5 deg and below CLME, MLCM and the causal baseline
  EXPECT_LE(rmse("phase"), 5.0);
  for (const char* k : {"causal", "clme_raw", "clme_kalman", "mlcm"}) EXPECT_LT(rmse("phase"), rmse(k)) << k;
  EXPECT_NEAR(rmse("phase"), 4.34, 0.02);  // change indicator
}

}  // namespace
}  // namespace tandem
#endif
