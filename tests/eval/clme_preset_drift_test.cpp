// The CLME paper presets (params/clme/vallery2009_*.json: Vallery et al. Appendix) on wearers they
// were never fitted to, through the real-time step (eval::run_clme_offline), both directions of every
// trial (left knee from the right leg and the other way round):
//   - bundled (every run): the two BTK Plug-in-Gait trials (CSV export and the C3D's angle points),
//     the vendored Schreiber 2019 OpenSim IK windows and its C3D trials (angles from the markers);
//   - shared (optional, skips without ../shared/data): the 20 Schreiber IK windows and the 20 C3D
//     trials of the 10 subjects, the BTK C3D files, the lauflabor 400 Hz treadmill walk and the
//     OpenSim subject01 walk.
// A preset's regressed velocity is biased on other wearers (its offset k2 presumes its own subject's
// mean angles); the level presets therefore filter with the velocity-offset state, and blend their
// output angle from the raw regression to the filtered one over the first second after a start
// (start_blend_s 1.0: the offset is identifiable after about a stride). Checked:
//   - every preset, every run: the filtered knee angle stays inside the preset's joint range
//     (limits.output_angle_min/max) and its velocity inside limits.output_velocity_abs_max;
//   - the level presets, every run (bundled and shared): the filtered knee's RMSE against the
//     measured knee is at most the raw regression's + 1 deg (without the start blend 3 of the 88
//     shared runs exceed it, half-stride OpenSim IK windows starting mid-swing: docs/clme.md).
//   - the stair presets are run on level walking only (no stair data here): their raw regression is
//     50-70 deg off and only the bounds are checked.
// The per-run figures are printed: ./build/tests/tandem_tests --gtest_filter='ClmePresetDrift*'
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "tandem/eval/clme_training.hpp"
#include "tandem/eval/offline.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/fit/signal.hpp"
#include "tandem/io/csv_reader.hpp"
#include "tandem/io/manifest.hpp"
#include "tandem/io/opensim.hpp"
#include "tandem/io/params.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

namespace fs = std::filesystem;

struct DriftFigures {
  double raw_deg = 0, kf_deg = 0;  // knee angle RMSE against the measured knee
  double kf_min_deg = 0, kf_max_deg = 0, kf_vel_abs_max_degps = 0;
};

DriftFigures run_preset(const ClmeParams<double>& p, const fit::ClmeTrialData& t) {
  const eval::ClmeOfflineResult r = eval::run_clme_offline(p, t.t, t.H);
  DriftFigures f;
  f.raw_deg = rad2deg(fit::rmse(r.raw.col(0), t.P.col(0)));
  f.kf_deg = rad2deg(fit::rmse(r.filtered.col(0), t.P.col(0)));
  f.kf_min_deg = rad2deg(r.filtered.col(0).minCoeff());
  f.kf_max_deg = rad2deg(r.filtered.col(0).maxCoeff());
  f.kf_vel_abs_max_degps = rad2deg(r.filtered.col(1).cwiseAbs().maxCoeff());
  return f;
}

void append(std::vector<fit::ClmeTrialData>& out, std::vector<fit::ClmeTrialData> more) {
  for (auto& d : more) out.push_back(std::move(d));
}

// Every trial of a manifest, both directions; `root` (if not empty) replaces the manifest's path up
// to "schreiber2019_subset/" (the shared manifest names the sibling folder ../shared/data).
void add_manifest(std::vector<fit::ClmeTrialData>& out, const std::string& manifest, const std::string& root = "") {
  const io::TrialManifest man = io::read_trial_manifest(manifest);
  const std::string key = "schreiber2019_subset/";
  for (const io::TrialSpec& s : man.trials) {
    const std::string file = root.empty() ? s.file : root + "/" + s.file.substr(s.file.find(key) + key.size());
    const io::Trial tr = io::read_gait_trial(file, io::resolve_column_map(s.map));
    append(out, eval::clme_trial_data(tr, s.subject, s.name, eval::ProstheticSide::kBoth));
  }
}

void add_trial(std::vector<fit::ClmeTrialData>& out, const std::string& file, const io::ColumnMap& map) {
  const io::Trial tr = io::read_gait_trial(file, map);
  const std::string name = fs::path(file).filename().string();
  append(out, eval::clme_trial_data(tr, name, name, eval::ProstheticSide::kBoth));
}

// A C3D trial as `tandem replay` reads it (Plug-in-Gait angle points, else the markers), both sides.
void add_c3d(std::vector<fit::ClmeTrialData>& out, const std::string& file) {
  const std::string name = fs::path(file).filename().string();
  for (const char sound : {'L', 'R'}) {
    eval::ReplayTrialOptions o;
    o.trial = file;
    o.sound_side = sound;
    o.hip_angle_def = io::HipAngleDef::kHipJoint;  // the presets' input
    const eval::ReplayInputs in = eval::load_replay_trial(o);
    out.push_back(eval::clme_trial_data(in, name, name + (sound == 'L' ? " (knee r from l)" : " (knee l from r)")));
  }
}

std::vector<fit::ClmeTrialData> bundled_runs() {
  std::vector<fit::ClmeTrialData> runs;
  const io::ColumnMap btk = io::resolve_column_map(test::repo_path("data/btk_plugingait/angles_map.json"));
  for (const char* f : {"data/btk_plugingait/PiG_Motion3_FF_angles.csv", "data/btk_plugingait/PiG_Motion-FlatFoot-Full_angles.csv"})
    add_trial(runs, test::repo_path(f), btk);
  add_c3d(runs, test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d"));
  add_manifest(runs, test::repo_path("data/schreiber2019_subset/manifest.json"));
  std::vector<std::string> c3d;
  for (const auto& e : fs::directory_iterator(test::repo_path("data/schreiber2019_subset")))
    if (e.path().extension() == ".c3d") c3d.push_back(e.path().string());
  std::sort(c3d.begin(), c3d.end());
  for (const std::string& f : c3d) add_c3d(runs, f);
  return runs;
}

std::vector<fit::ClmeTrialData> shared_runs(const std::string& shared) {
  std::vector<fit::ClmeTrialData> runs;
  const std::string sch = shared + "/schreiber2019_subset";
  add_manifest(runs, test::repo_path("data/schreiber2019_subset/manifest_shared_all.json"), sch);
  std::vector<std::string> c3d;
  for (const auto& subj : fs::directory_iterator(sch))
    if (fs::is_directory(subj.path() / "dynamic"))
      for (const auto& e : fs::directory_iterator(subj.path() / "dynamic"))
        if (e.path().extension() == ".c3d") c3d.push_back(e.path().string());
  for (const char* f : {"btk_plugingait_c3d/PiG_Motion3_FF.c3d", "btk_plugingait_c3d/PiG_Motion-FlatFoot-Full.c3d"})
    if (fs::exists(shared + "/" + f)) c3d.push_back(shared + "/" + f);
  std::sort(c3d.begin(), c3d.end());
  for (const std::string& f : c3d) add_c3d(runs, f);
  const std::string lauf = shared + "/lauflabor_walk_1p5ms/walk_1p5ms_400hz.csv";
  if (fs::exists(lauf)) {
    // the recorded velocities are the trial's velocity channels
    std::string cols;
    for (const char* s : {"l", "r"})
      for (const char* j : {"hip", "knee"}) {
        const std::string side = *s == 'l' ? "left" : "right";
        cols += std::string(cols.empty() ? "" : ",") + "\"" + j + "_flexion_" + s + "_deg\": {\"joint\": \"" + j +
                "\", \"side\": \"" + side + "\", \"unit\": \"deg\", \"sign\": 1}, \"" + j + "_flexion_vel_" + s +
                "_degps\": {\"joint\": \"" + j + "\", \"side\": \"" + side +
                "\", \"quantity\": \"velocity\", \"unit\": \"deg/s\", \"sign\": 1}";
      }
    add_trial(runs, lauf, io::parse_column_map("{\"time\": {\"column\": \"time_s\"}, \"columns\": {" + cols + "}}", "lauflabor map"));
  }
  const std::string os = shared + "/opensim_subject01_walk/Gait2354_Simbody__subject01_walk1_ik.mot";
  if (fs::exists(os)) add_trial(runs, os, io::opensim_ik_map(-1));  // knee flexion negative in Gait2354
  return runs;
}

// The checks of the file comment over `runs`; prints one line per run. With `max_over` >= 0 the
// number of runs whose Kalman RMSE exceeds the raw RMSE + 1 deg must be at most max_over.
void expect_no_drift(const std::string& preset, const std::vector<fit::ClmeTrialData>& runs, int max_over) {
  const io::LoadedClme<double> L = io::load_clme<double>(preset);
  const ClmeParams<double>& p = L.params;
  const double lo = rad2deg(p.kalman[0].angle_min), hi = rad2deg(p.kalman[0].angle_max);
  const double vmax = rad2deg(p.kalman[0].velocity_abs_max);
  EXPECT_TRUE(std::isfinite(lo) && std::isfinite(hi) && std::isfinite(vmax)) << preset << ": the preset bounds its knee";
  EXPECT_FALSE(runs.empty());
  double worst_excess = -1e9;
  int over = 0;
  const std::string pname = fs::path(preset).stem().string();
  for (const fit::ClmeTrialData& t : runs) {
    const DriftFigures f = run_preset(p, t);
    std::printf("[ preset drift ] %-26s %-46s raw %6.2f, Kalman %6.2f deg (%+.2f), range %6.1f..%5.1f deg, |v| <= %5.0f deg/s\n",
                pname.c_str(), t.name.c_str(), f.raw_deg, f.kf_deg, f.kf_deg - f.raw_deg, f.kf_min_deg, f.kf_max_deg,
                f.kf_vel_abs_max_degps);
    EXPECT_GE(f.kf_min_deg, lo - 1e-9) << pname << " " << t.name;
    EXPECT_LE(f.kf_max_deg, hi + 1e-9) << pname << " " << t.name;
    EXPECT_LE(f.kf_vel_abs_max_degps, vmax + 1e-9) << pname << " " << t.name;
    if (f.kf_deg > f.raw_deg + 1.0) {
      ++over;
      if (max_over == 0) ADD_FAILURE() << pname << " " << t.name << ": the Kalman output is worse than its own raw regression + 1 deg";
    }
    worst_excess = std::max(worst_excess, f.kf_deg - f.raw_deg);
  }
  std::printf("[ preset drift ] %s, %zu runs: Kalman RMSE - raw RMSE at most %+.2f deg, %d runs above +1 deg\n", pname.c_str(),
              runs.size(), worst_excess, over);
  if (max_over >= 0) {
    EXPECT_LE(over, max_over) << pname << ": runs whose Kalman RMSE exceeds the raw RMSE + 1 deg";
  }
}

const char* const kLevelPresets[] = {"params/clme/vallery2009_level.json", "params/clme/vallery2009_level_ak80-9.json"};
const char* const kStairPresets[] = {"params/clme/vallery2009_stair_ascent.json", "params/clme/vallery2009_stair_descent.json"};

TEST(ClmePresetDrift, PaperPresetsStayInRangeAndLevelPresetsWithinOneDegreeOfRawOnEveryBundledTrial) {
  const std::vector<fit::ClmeTrialData> runs = bundled_runs();
  // 2 BTK CSV + 1 BTK C3D + 8 IK windows + 10 C3D trials, both directions
  ASSERT_EQ(runs.size(), 42u);
  for (const char* preset : kLevelPresets) expect_no_drift(test::repo_path(preset), runs, 0);
  for (const char* preset : kStairPresets) expect_no_drift(test::repo_path(preset), runs, -1);
}

TEST(ClmePresetDriftOptional, PaperPresetsStayInRangeAndLevelPresetsWithinOneDegreeOfRawOnEverySharedTrial) {
  TANDEM_REQUIRE_SHARED(root, "schreiber2019_subset");
  const std::vector<fit::ClmeTrialData> runs = shared_runs(fs::path(root).parent_path().string());
  // 20 IK windows + 20 C3D trials of the 10 subjects + 2 BTK C3D + lauflabor + OpenSim, both directions
  ASSERT_EQ(runs.size(), 88u);
  for (const char* preset : kLevelPresets) expect_no_drift(test::repo_path(preset), runs, 0);
  for (const char* preset : kStairPresets) expect_no_drift(test::repo_path(preset), runs, -1);
}

}  // namespace
}  // namespace tandem
