// Golden replay tests (docs/replay.md, "Golden files"): bundled recordings replayed through every
// controller preset (and a CLME mapping fitted on the other bundled trial) must reproduce the small
// result files in tests/golden/replay/: summary metrics and a decimated time series. A change in the
// numbers fails with the case, the quantity and both values, so behaviour changes are deliberate.
//
// Tolerance: |got - want| <= 1e-6 + 1e-6 |want| for every number (the replay is deterministic; the
// margin covers compiler and optimisation-level differences such as Release vs the ASan build).
// Regenerate deliberately:  TANDEM_UPDATE_GOLDEN=1 ./build/tests/tandem_tests --gtest_filter='GoldenReplay*'
// then review `git diff tests/golden` and commit it with the change that explains it.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "io/temp_files.hpp"
#include "tandem/eval/clme_training.hpp"
#include "tandem/eval/offline.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/fit/clme_fit.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

constexpr double kAbsTol = 1e-6, kRelTol = 1e-6;
constexpr int kEvery = 10;  // decimation of the stored series

struct GoldenCase {
  std::string name, params, trial;
  char sound = 'R';
};

const char* kSeriesColumns[] = {"t_s",       "knee_measured_deg", "ref_angle_deg", "ref_velocity_degps", "raw_angle_deg",
                                "torque_nm", "speed_kmh",         "lag_s",         "phase",              "faults",
                                "gait_phase"};
const char* kMetrics[] = {"knee_rmse_deg",          "knee_correlation",           "knee_velocity_rmse_degps",
                          "knee_velocity_correlation", "raw_knee_rmse_deg",       "raw_knee_velocity_rmse_degps",
                          "peak_flexion_error_deg", "peak_timing_error_pct",      "knee_cycle_rmse_mean_deg",
                          "cycles",                 "stance_percent_L",           "stance_percent_R",
                          "faulty_steps",           "max_abs_torque_nm",          "speed_error_mean_abs_ms",
                          "reference_speed_ms",     "samples"};

/// A CLME parameter file fitted on PiG_Motion-FlatFoot-Full (both legs pooled), for replays on the
/// other trial: the preset's gains and Kalman settings, the fitted K, k and residual covariance.
std::string fitted_clme(const test::TempDir& dir) {
  std::vector<eval::SagittalTrial> tr;
  const std::string f = test::repo_path("data/btk_plugingait/PiG_Motion-FlatFoot-Full_angles.csv");
  tr.push_back(eval::sagittal_trial_from_csv(f, "l"));
  tr.push_back(eval::sagittal_trial_from_csv(f, "r"));
  Eigen::MatrixXd H, P;
  eval::stack_trials(tr, H, P);
  const fit::ClmeFitResult fr = fit::fit_clme(H, P, 2, 2, 1, 2);
  io::LoadedClme<double> l = io::load_clme<double>(test::repo_path("params/clme/vallery2009_level.json"));
  ClmeParams<double> p = eval::clme_params_from_fit(l.params, fr);  // as tandem fit clme writes it
  p.kalman[0].nominal_dt = 0.01;
  EXPECT_TRUE(p.configure().ok());
  io::ClmeFileMeta meta;
  meta.name = "clme_fitted_btk_flatfoot";
  meta.source = "golden test: fit_clme on PiG_Motion-FlatFoot-Full, both legs";
  meta.inputs = l.inputs;
  meta.outputs = l.outputs;
  const std::string path = dir.path("clme_fitted.json");
  io::save_clme(path, p, meta);
  return path;
}

nlohmann::json summarise(const io::RunRecord& r) {
  nlohmann::json j;
  j["tolerance"] = {{"abs", kAbsTol}, {"rel", kRelTol}};
  nlohmann::json m = nlohmann::json::object();
  for (const char* k : kMetrics)
    if (auto it = r.metrics.find(k); it != r.metrics.end() && std::isfinite(it->second)) m[k] = it->second;
  j["metrics"] = m;
  nlohmann::json cols = nlohmann::json::array();
  std::vector<Eigen::Index> idx;
  for (const char* c : kSeriesColumns)
    if (r.column_index(c) >= 0) {
      cols.push_back(c);
      idx.push_back(r.column_index(c));
    }
  j["series"]["every"] = kEvery;
  j["series"]["columns"] = cols;
  nlohmann::json rows = nlohmann::json::array();
  for (Eigen::Index i = 0; i < r.series.rows(); i += kEvery) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c : idx) {
      // 9 significant digits: enough for the tolerance, small files
      char b[32];
      std::snprintf(b, sizeof b, "%.9g", r.series(i, c));
      row.push_back(std::stod(b));
    }
    rows.push_back(row);
  }
  j["series"]["rows"] = rows;
  return j;
}

bool close(double got, double want) { return std::abs(got - want) <= kAbsTol + kRelTol * std::abs(want); }

class GoldenReplay : public ::testing::TestWithParam<GoldenCase> {};

TEST_P(GoldenReplay, MatchesTheStoredResult) {
  const GoldenCase& gc = GetParam();
  test::TempDir dir;
  const std::string params = gc.params == "fitted" ? fitted_clme(dir) : test::repo_path(gc.params);
  eval::ReplayController<double> rc = eval::load_replay_controller<double>(params);
  eval::ReplayTrialOptions o;
  o.trial = test::repo_path(gc.trial);
  o.sound_side = gc.sound;
  o.hip_angle_def = rc.info.hip_angle_def;
  eval::ReplayMeta meta;
  meta.transmission_ratio = rc.transmission_ratio;
  const io::RunRecord r = eval::replay(*rc.controller, eval::load_replay_trial(o), meta);
  nlohmann::json got = summarise(r);
  got["case"] = {{"params", gc.params}, {"trial", gc.trial}, {"sound_side", std::string(1, gc.sound)},
                 {"controller", r.controller}};

  const std::string file = test::repo_path("tests/golden/replay/" + gc.name + ".json");
  const char* update = std::getenv("TANDEM_UPDATE_GOLDEN");
  if (update && std::string(update) == "1") {
    std::filesystem::create_directories(std::filesystem::path(file).parent_path());
    std::ofstream(file) << got.dump(1) << "\n";
    std::printf("[ golden ] wrote %s\n", file.c_str());
    return;
  }
  ASSERT_TRUE(std::filesystem::exists(file)) << file << " missing: run with TANDEM_UPDATE_GOLDEN=1 to create it";
  const nlohmann::json want = nlohmann::json::parse(test::slurp(file));
  const std::string hint = " (" + gc.name + "; if the change is intended: TANDEM_UPDATE_GOLDEN=1, review, commit)";
  for (const auto& [k, v] : want["metrics"].items()) {
    ASSERT_TRUE(got["metrics"].contains(k)) << "metric " << k << " no longer computed" << hint;
    EXPECT_PRED2(close, got["metrics"][k].get<double>(), v.get<double>()) << "metric " << k << hint;
  }
  for (const auto& [k, v] : got["metrics"].items())
    EXPECT_TRUE(want["metrics"].contains(k)) << "new metric " << k << " not in the golden file" << hint;
  ASSERT_EQ(got["series"]["columns"], want["series"]["columns"]) << hint;
  const auto& gr = got["series"]["rows"];
  const auto& wr = want["series"]["rows"];
  ASSERT_EQ(gr.size(), wr.size()) << "series length" << hint;
  int reported = 0;
  for (std::size_t i = 0; i < wr.size(); ++i)
    for (std::size_t c = 0; c < wr[i].size(); ++c) {
      const double g = gr[i][c].get<double>(), w = wr[i][c].get<double>();
      if (!close(g, w) && reported++ < 5)
        ADD_FAILURE() << "series " << want["series"]["columns"][c].get<std::string>() << " row " << i * kEvery << ": got "
                      << g << ", want " << w << hint;
    }
  EXPECT_EQ(reported, 0) << "series values differ" << hint;
}

const std::string kM3 = "data/btk_plugingait/PiG_Motion3_FF_angles.csv";
const std::string kM3c3d = "data/btk_plugingait/PiG_Motion3_FF.c3d";
const std::string kFF = "data/btk_plugingait/PiG_Motion-FlatFoot-Full_angles.csv";
const std::string kSch = "data/schreiber2019_subset/2014001_C4_05_ik.mot";
const std::string kSchC3d = "data/schreiber2019_subset/2014001_C4_05.c3d";  // markers only: marker angles

INSTANTIATE_TEST_SUITE_P(
    Presets, GoldenReplay,
    ::testing::Values(GoldenCase{"clme_vallery2009_level_motion3_r", "params/clme/vallery2009_level.json", kM3, 'R'},
                      GoldenCase{"clme_vallery2009_level_flatfoot_l", "params/clme/vallery2009_level.json", kFF, 'L'},
                      GoldenCase{"clme_fitted_flatfoot_on_motion3_r", "fitted", kM3, 'R'},
                      GoldenCase{"mlcm_lv2024_subject1_motion3c3d_r", "params/mlcm/lv2024_subject1.json", kM3c3d, 'R'},
                      GoldenCase{"mlcm_lv2024_subject2_motion3c3d_r", "params/mlcm/lv2024_subject2.json", kM3c3d, 'R'},
                      GoldenCase{"mlcm_lv2024_subject3_motion3c3d_r", "params/mlcm/lv2024_subject3.json", kM3c3d, 'R'},
                      GoldenCase{"mlcm_lv2024_subject4_motion3c3d_r", "params/mlcm/lv2024_subject4.json", kM3c3d, 'R'},
                      GoldenCase{"mlcm_lv2024_subject1_schreiber2014001_r", "params/mlcm/lv2024_subject1.json", kSch, 'R'},
                      GoldenCase{"fsm_default_knee_motion3_r", "params/fsm/default_knee.json", kM3, 'R'},
                      GoldenCase{"fsm_default_knee_schreiber2014001_r", "params/fsm/default_knee.json", kSch, 'R'},
                      GoldenCase{"phase_schreiber2019_schreiber2014001c3d_r", "params/phase/schreiber2019.json", kSchC3d, 'R'},
                      GoldenCase{"phase_schreiber2019_motion3c3d_r", "params/phase/schreiber2019.json", kM3c3d, 'R'}),
    [](const ::testing::TestParamInfo<GoldenCase>& i) { return i.param.name; });

}  // namespace
}  // namespace tandem
