// `tandem fit clme` end to end: a CSV with a column map generated from the paper's level mapping ->
// parameter file -> load_clme recovers K and k; the vendored Schreiber manifest with --json (leave-
// one-subject-out); every error path exits non-zero with exactly one line on stderr and leaves no
// output file (and an existing one untouched, even with --force).
#ifdef TANDEM_CLI
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "apps/cli_run.hpp"
#include "io/temp_files.hpp"
#include "tandem/io/params.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

namespace fs = std::filesystem;

using test::CliRun;
using test::count_lines;
using test::run_cli;

// time, left hip/knee angles and velocities, right knee angle and velocity (deg, deg/s), 100 Hz;
// the right knee = Eq. 1 with the paper's level K, k (Appendix) + 0.3 deg / 3 deg/s noise.
std::string generated_csv(unsigned seed, double w) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> nd(0.0, 1.0);
  const double K[2][4] = {{-0.05, 0.105, -0.125, 0.012}, {18.481, 7.911, -1.78, 0.67}};
  const double k[2] = {21.73, -573.82};
  std::string s = "t,hip_l,knee_l,hip_vel_l,knee_vel_l,knee_r,knee_vel_r\n";
  char buf[256];
  for (int i = 0; i < 2000; ++i) {
    const double x = 0.01 * i;
    const double h[4] = {10 + 25 * std::cos(w * x), 25 + 30 * std::sin(w * x + 0.8) + 8 * std::sin(2 * w * x),
                         -25 * w * std::sin(w * x), 30 * w * std::cos(w * x + 0.8) + 16 * w * std::cos(2 * w * x)};
    double p[2];
    for (int r = 0; r < 2; ++r) p[r] = k[r] + K[r][0] * h[0] + K[r][1] * h[1] + K[r][2] * h[2] + K[r][3] * h[3];
    p[0] += 0.3 * nd(rng);
    p[1] += 3.0 * nd(rng);
    std::snprintf(buf, sizeof buf, "%.2f,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g\n", x, h[0], h[1], h[2], h[3], p[0], p[1]);
    s += buf;
  }
  return s;
}

const char* kMap = R"({"time": {"column": "t", "unit": "s"}, "columns": {
  "hip_l": {"joint": "hip", "side": "left", "unit": "deg", "sign": 1},
  "knee_l": {"joint": "knee", "side": "left", "unit": "deg", "sign": 1},
  "hip_vel_l": {"joint": "hip", "side": "left", "quantity": "velocity", "unit": "deg/s", "sign": 1},
  "knee_vel_l": {"joint": "knee", "side": "left", "quantity": "velocity", "unit": "deg/s", "sign": 1},
  "knee_r": {"joint": "knee", "side": "right", "unit": "deg", "sign": 1},
  "knee_vel_r": {"joint": "knee", "side": "right", "quantity": "velocity", "unit": "deg/s", "sign": 1}}})";

TEST(FitClmeCli, CsvWithColumnMapToParameterFileRecoversThePaperMapping) {
  test::TempDir dir;
  const std::string a = dir.write("a.csv", generated_csv(1, 2 * 3.14159265358979 / 1.1));
  const std::string b = dir.write("b.csv", generated_csv(2, 2 * 3.14159265358979 / 1.0));
  const std::string map = dir.write("map.json", kMap);
  const std::string out = (fs::path(a).parent_path() / "fit.json").string();
  EXPECT_EQ(run_cli(dir, "fit clme --help").status, 0);
  const CliRun r = run_cli(dir, "fit clme --trial " + a + " --subject s1 --trial " + b + " --subject s2 --map " + map +
                                 " --prosthetic-side right --activity stair_descent --name gen --output " + out);
  ASSERT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("leave-one-subject-out, raw"), std::string::npos) << r.out;
  const io::LoadedClme<double> got = io::load_clme<double>(out);
  const Eigen::MatrixXd K = got.params.mapping.K;
  Eigen::MatrixXd Kp(2, 4);
  Kp << -0.05, 0.105, -0.125, 0.012, 18.481, 7.911, -1.78, 0.67;
  EXPECT_LT((K.row(0) - Kp.row(0)).cwiseAbs().maxCoeff(), 2e-3);
  EXPECT_LT((K.row(1) - Kp.row(1)).cwiseAbs().maxCoeff(), 2e-2);
  EXPECT_NEAR(rad2deg(got.params.mapping.k(0)), 21.73, 0.05);
  EXPECT_NEAR(rad2deg(got.params.mapping.k(1)), -573.82, 0.5);
  // R = the noise: 0.3^2 deg^2 and 3^2 (deg/s)^2
  EXPECT_NEAR(got.params.kalman[0].R(0, 0) / (deg2rad(1.0) * deg2rad(1.0)), 0.09, 0.01);
  EXPECT_NEAR(got.params.kalman[0].R(1, 1) / (deg2rad(1.0) * deg2rad(1.0)), 9.0, 1.0);
  EXPECT_EQ(got.info.activity, "stair_descent");
  EXPECT_EQ(got.info.name, "gen");
  EXPECT_EQ(got.info.prosthetic_side, io::Side::kRight);  // the regression is side-specific: recorded
  EXPECT_NE(test::slurp(out).find("\"prosthetic_side\": \"right\""), std::string::npos);
  EXPECT_NE(io::load_controller<float>(out), nullptr);
}

// The file records the side it was fitted for: left, right, "any" for both, right when neither the
// option nor the manifest names one (the default of every command); the spellings of every command.
TEST(FitClmeCli, TheFittedFileRecordsItsProstheticSide) {
  test::TempDir dir;
  // the bundled Plug-in-Gait trial has both legs
  const std::string base = "fit clme --trial " + test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d") +
                           " --subject a --map builtin:plugin_gait:V --force";
  for (const auto& [opt, want] : std::vector<std::pair<std::string, std::string>>{
           {" --prosthetic-side L", "left"}, {" --prosthetic-side LEFT", "left"}, {" --prosthetic-side r", "right"},
           {"", "right"}, {" --prosthetic-side Both", "any"}}) {
    const std::string out = dir.path("side.json");
    const CliRun r = run_cli(dir, base + opt + " --output " + out + " --json");
    ASSERT_EQ(r.status, 0) << opt << "\n" << r.err;
    EXPECT_NE(test::slurp(out).find("\"prosthetic_side\": \"" + want + "\""), std::string::npos) << opt;
    const io::ParamInfo info = io::read_param_info(out);
    EXPECT_EQ(info.prosthetic_side,
              want == "left" ? io::Side::kLeft : want == "right" ? io::Side::kRight : io::Side::kNone) << opt;
  }
}

TEST(FitClmeCli, VendoredSchreiberManifestJsonReportsLeaveOneSubjectOut) {
  test::TempDir dir;
  const CliRun r = run_cli(dir, "fit clme --manifest " + test::repo_path("data/schreiber2019_subset/manifest.json") +
                                 " --prosthetic-side right --json");
  ASSERT_EQ(r.status, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["subjects"].size(), 5u);
  EXPECT_EQ(j["trials"], 8);
  EXPECT_EQ(j["in_sample"]["raw"]["samples"], 437);
  ASSERT_TRUE(j["cross_validation"].is_object());
  EXPECT_EQ(j["cross_validation"]["trials"].size(), 8u);
  EXPECT_GE(j["cross_validation"]["raw"]["rmse_angle_deg"].get<double>(), j["in_sample"]["raw"]["rmse_angle_deg"].get<double>());
  EXPECT_NEAR(j["cross_validation"]["raw"]["rmse_angle_deg"].get<double>(), 19.60, 0.01);  // as the library test
  EXPECT_TRUE(r.err.empty()) << r.err;  // no progress bar without a terminal
}

// Two readers, one recording: the Plug-in-Gait C3D (built-in map, angle points) and the CSV exported
// from it (JSON column map) give the same mapping (the CSV holds 6 significant digits).
TEST(FitClmeCli, C3dAndItsExportedCsvGiveTheSameMapping) {
  test::TempDir dir;
  const CliRun a = run_cli(dir, "fit clme --trial " + test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d") +
                                    " --subject a --map builtin:plugin_gait:V --prosthetic-side right --json");
  const CliRun b = run_cli(dir, "fit clme --trial " + test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv") +
                                    " --subject a --map " + test::repo_path("data/btk_plugingait/angles_map.json") +
                                    " --prosthetic-side right --json");
  ASSERT_EQ(a.status, 0) << a.err;
  ASSERT_EQ(b.status, 0) << b.err;
  const nlohmann::json ja = nlohmann::json::parse(a.out), jb = nlohmann::json::parse(b.out);
  EXPECT_EQ(ja["in_sample"]["raw"]["samples"], 293);  // the C3D's 293 frames
  EXPECT_EQ(jb["in_sample"]["raw"]["samples"], 293);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 4; ++c)
      EXPECT_NEAR(ja["K"][r][c].get<double>(), jb["K"][r][c].get<double>(), 1e-4 * (1 + std::abs(ja["K"][r][c].get<double>())));
    EXPECT_NEAR(ja["k_deg"][r].get<double>(), jb["k_deg"][r].get<double>(), 1e-3);
  }
  EXPECT_TRUE(ja["cross_validation"].is_null());  // one subject
}

TEST(FitClmeCli, ErrorsExitNonZeroWithOneLineAndWriteNothing) {
  test::TempDir dir;
  const std::string csv = dir.write("a.csv", generated_csv(1, 5.7));
  const std::string map = dir.write("map.json", kMap);
  std::string bad_map = kMap;
  bad_map.replace(bad_map.find("\"sign\": 1"), 9, "\"sign\": 2");
  const std::string badmap = dir.write("badmap.json", bad_map);
  std::string miss = kMap;
  miss.replace(miss.find("\"knee_r\""), 8, "\"knee_rr\"");
  const std::string missmap = dir.write("missmap.json", miss);
  const std::string manifest = dir.write("m.json", R"({"trials": [{"subject": "a", "file": "a.csv", "mapp": "map.json"}]})");
  const std::string out = (fs::path(csv).parent_path() / "out.json").string();
  const std::string keep = dir.write("keep.json", "previous\n");
  const std::string ok = " --subject s --map " + map + " --prosthetic-side right";
  struct Case {
    std::string args, fragment;
  };
  const Case cases[] = {
      {"--trial " + csv + ".missing" + ok, "no such file"},
      {"--trial " + csv + " --subject s --map " + badmap + " --prosthetic-side right", "sign"},
      {"--trial " + csv + " --subject s --map " + missmap + " --prosthetic-side right", "knee_rr"},
      {"--trial " + csv + " --subject s --map " + map + " --prosthetic-side middle",
       "--prosthetic-side: expected left or right (also l, r; any case), or both, got 'middle'"},
      {"--trial " + csv + " --map " + map + " --prosthetic-side right", "--subject"},
      {"--trial " + csv + ok + " --activity 'Stair Up'", "activity"},
      {"--trial " + csv + ok + " --template " + csv, "a.csv"},
      {"--trial " + csv + " --subject s --map builtin:nope --prosthetic-side right", "unknown built-in map"},
      {"--manifest " + manifest + " --prosthetic-side right", "unknown key"},
      {"--trial " + csv + ok + " --velocity-cutoff -1", "velocity-cutoff"},
  };
  {
    const CliRun r = run_cli(dir, "fit clme --trial " + csv + ok + " --output " + csv + ".nodir/out.json");
    EXPECT_NE(r.status, 0);
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("does not exist"), std::string::npos) << r.err;
  }
  for (const Case& c : cases) {
    for (const std::string& target : {out, keep}) {
      // an existing output is replaced only with --force, and even then not when the fit fails
      const CliRun r = run_cli(dir, "fit clme " + c.args + " --output " + target + (target == keep ? " --force" : ""));
      EXPECT_NE(r.status, 0) << c.args;
      EXPECT_EQ(count_lines(r.err), 1) << c.args << "\n" << r.err;
      EXPECT_TRUE(r.err.rfind("tandem: error: ", 0) == 0 || r.err.rfind("tandem: usage error: ", 0) == 0) << r.err;
      EXPECT_NE(r.err.find(c.fragment), std::string::npos) << c.args << "\n" << r.err;
      EXPECT_TRUE(r.out.empty()) << r.out;
    }
    EXPECT_FALSE(fs::exists(out)) << c.args;
    EXPECT_EQ(test::slurp(keep), "previous\n") << c.args;
  }
  // One subject: no cross-validation, said so, still a valid file.
  const CliRun r = run_cli(dir, "fit clme --trial " + csv + ok + " --output " + out);
  EXPECT_EQ(r.status, 0) << r.err;
  EXPECT_NE(r.out.find("no cross-validation: one subject only"), std::string::npos) << r.out;
  EXPECT_TRUE(fs::exists(out));
}

}  // namespace
}  // namespace tandem
#endif
