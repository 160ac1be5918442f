// The phase estimator's training pipeline (eval/phase_training.hpp) on real marker data: the fit's
// own report equals a replay of the file it writes (two code paths, bit for bit), the folds of
// leave-one-subject-out never see the held-out subject and equal fits made by hand, and the measured
// figures are change indicators. Vendored: the three marker C3D trials of data/schreiber2019_subset
// (subjects 2014001 and 2014004); optional: the 10 shared subjects (the figure of docs/phase.md).
#include "tandem/eval/phase_training.hpp"

#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "tandem/eval/replay_trial.hpp"
#include "tandem/io/params_phase.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

// Every marker C3D file as two trials (each leg once the prosthetic one), keyed by subject.
void marker_trials(const std::vector<std::string>& files, std::vector<eval::ReplayInputs>& trials,
                   std::vector<std::string>& keys) {
  for (const std::string& f : files) {
    const fit::SagittalKinematics k = io::sagittal_from_markers(io::read_c3d(f));
    const std::string stem = std::filesystem::path(f).stem().string();
    for (char sound : {'R', 'L'}) {
      eval::ReplayTrialOptions o;
      o.sound_side = sound;
      o.hip_angle_def = io::HipAngleDef::kThighInclination;
      trials.push_back(eval::replay_inputs_from_markers(k, o));
      keys.push_back(stem.substr(0, stem.find('_')));
    }
  }
}

struct Bundled {
  std::vector<eval::ReplayInputs> trials;
  std::vector<std::string> keys;
  PhaseParams<double> base;
  Bundled() {
    marker_trials({test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d"),
                   test::repo_path("data/schreiber2019_subset/2014001_C5_01.c3d"),
                   test::repo_path("data/schreiber2019_subset/2014004_C4_02.c3d")},
                  trials, keys);
    base = io::load_phase<double>(test::repo_path("params/phase/schreiber2019.json")).params;
  }
};

// Whole-stride knee RMSE (rad) of a replay's run record, not-ready samples excluded: the metric of
// score_phase_trial computed from the replay's columns instead.
double record_rmse(const io::RunRecord& r, char side, std::size_t& n) {
  const Eigen::VectorXd t = r.column("t_s"), ref = r.column("ref_angle_deg"), meas = r.column("knee_measured_deg"),
                        faults = r.column("faults");
  std::vector<double> hs;
  for (const auto& e : r.events)
    if (e.side == side && e.kind == "heel_strike") hs.push_back(e.t);
  double se = 0;
  n = 0;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    bool in_stride = false;
    for (std::size_t k = 1; k < hs.size(); ++k) in_stride = in_stride || (t(i) >= hs[k - 1] && t(i) < hs[k]);
    if (!in_stride || (static_cast<std::uint32_t>(faults(i)) & kFaultNotReady)) continue;
    const double e = (ref(i) - meas(i)) * M_PI / 180;
    se += e * e;
    ++n;
  }
  return std::sqrt(se / static_cast<double>(n));
}

TEST(PhaseTraining, ReportEqualsAReplayOfTheWrittenFile) {
  const Bundled b;
  const eval::PhaseFit fit = eval::fit_phase(b.trials, b.base);
  EXPECT_EQ(fit.report.trials, 6u);
  EXPECT_EQ(fit.report.strides, 6u);  // one whole stride per side in each recording
  EXPECT_EQ(fit.report.toe_offs, 6u);
  EXPECT_GT(fit.report.heel_strikes, 6u);
  const std::string path = test::temp_path("fit.json");
  io::PhaseFileMeta meta;
  meta.name = "bundled";
  io::save_phase(path, fit.params, meta);
  eval::ReplayController<double> rc = eval::load_replay_controller<double>(path);
  ASSERT_STREQ(rc.controller->name(), "phase");
  eval::PhaseScores pooled;
  for (const eval::ReplayInputs& in : b.trials) {
    const eval::PhaseTrialScores s = eval::score_phase_trial(fit.params, in);
    eval::ReplayMeta m;
    m.transmission_ratio = rc.transmission_ratio;
    const io::RunRecord r = eval::replay(*rc.controller, in, m);
    std::size_t n = 0;
    const double rmse = record_rmse(r, in.prosthetic_side, n);
    EXPECT_EQ(n, s.scores.samples);
    EXPECT_NEAR(rmse * 180 / M_PI, s.scores.rmse_angle_deg, 1e-4);  // the run record keeps 9 digits
    pooled.add(s.scores);
  }
  // pass 3's in-sample knee RMSE is the same estimator on the same samples
  EXPECT_NEAR(pooled.rmse_angle_deg, fit.report.knee_rmse_deg, 1e-9);
  EXPECT_EQ(pooled.samples, fit.report.knee_samples);
  EXPECT_LT(pooled.rmse_angle_deg, 5.0);
}

TEST(PhaseTraining, LeaveOneSubjectOutNeverSeesTheHeldOutSubject) {
  const Bundled b;
  const eval::PhaseLosoResult r = eval::loso_phase(b.trials, b.keys, b.base);
  ASSERT_EQ(r.subjects.size(), 2u);
  EXPECT_EQ(r.subjects[0].subject, "2014001");
  EXPECT_EQ(r.subjects[0].fit.trials, 2u);  // trained on 2014004's two sides only
  EXPECT_EQ(r.subjects[1].fit.trials, 4u);
  // fold 2014004 by hand: fit on 2014001's trials, score 2014004's
  std::vector<const eval::ReplayInputs*> train;
  for (std::size_t i = 0; i < b.trials.size(); ++i)
    if (b.keys[i] == "2014001") train.push_back(&b.trials[i]);
  const eval::PhaseFit f = eval::fit_phase(train, b.base);
  eval::PhaseScores s;
  for (std::size_t i = 0; i < b.trials.size(); ++i)
    if (b.keys[i] == "2014004") s.add(eval::score_phase_trial(f.params, b.trials[i]).scores);
  EXPECT_EQ(s.samples, r.subjects[1].scores.samples);
  EXPECT_NEAR(s.rmse_angle_deg, r.subjects[1].scores.rmse_angle_deg, 1e-12);
  EXPECT_NEAR(r.mean_rmse_angle_deg, 0.5 * (r.subjects[0].scores.rmse_angle_deg + r.subjects[1].scores.rmse_angle_deg), 1e-12);
  // held out is worse than in-sample (the fit on both subjects)
  const eval::PhaseFit all = eval::fit_phase(b.trials, b.base);
  EXPECT_GT(r.pooled.rmse_angle_deg, all.report.knee_rmse_deg);
  // change indicator (measured): one training subject per fold (2 or 4 strides for 39 knee
  // coefficients), so far above the 10-subject figure
  std::printf("[ bundled LOSO ] mean %.4f deg, pooled %.4f deg, not ready %zu of %zu\n", r.mean_rmse_angle_deg,
              r.pooled.rmse_angle_deg, r.pooled.samples_not_ready, r.pooled.samples + r.pooled.samples_not_ready);
  EXPECT_NEAR(r.mean_rmse_angle_deg, 10.80, 0.02);
}

TEST(PhaseTraining, NoWholeStrideIsAnError) {
  Bundled b;
  std::vector<eval::ReplayInputs> one = {b.trials[0]};
  one[0].events.clear();
  try {
    (void)eval::fit_phase(one, b.base);
    ADD_FAILURE() << "no error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("no whole stride"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)eval::loso_phase(b.trials, {"a"}, b.base), std::invalid_argument);
}

// The figure of docs/phase.md and the README: 10 subjects, both legs, leave-one-subject-out.
TEST(PhaseTrainingShared, TenSchreiberSubjectsLeaveOneSubjectOut) {
  TANDEM_REQUIRE_SHARED(dir, "schreiber2019_subset");
  std::vector<std::string> files;
  for (const auto& d : std::filesystem::directory_iterator(dir))
    if (d.is_directory() && std::filesystem::exists(d.path() / "dynamic"))
      for (const auto& f : std::filesystem::directory_iterator(d.path() / "dynamic"))
        if (f.path().extension() == ".c3d") files.push_back(f.path().string());
  std::sort(files.begin(), files.end());
  ASSERT_EQ(files.size(), 20u);
  std::vector<eval::ReplayInputs> trials;
  std::vector<std::string> keys;
  marker_trials(files, trials, keys);
  const PhaseParams<double> base = io::load_phase<double>(test::repo_path("params/phase/schreiber2019.json")).params;
  const eval::PhaseLosoResult r = eval::loso_phase(trials, keys, base);
  ASSERT_EQ(r.subjects.size(), 10u);
  for (const auto& s : r.subjects) std::printf("  %s %.2f deg\n", s.subject.c_str(), s.scores.rmse_angle_deg);
  std::printf("[ 10 subjects ] mean %.4f deg, pooled %.4f deg\n", r.mean_rmse_angle_deg, r.pooled.rmse_angle_deg);
  EXPECT_LE(r.mean_rmse_angle_deg, 5.0);  // the goal
  EXPECT_NEAR(r.mean_rmse_angle_deg, 4.26, 0.02);  // change indicator
  EXPECT_LT(r.pooled.samples_not_ready, r.pooled.samples / 20);
}

}  // namespace
}  // namespace tandem
