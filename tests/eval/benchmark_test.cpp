// The leave-one-subject-out benchmark (eval/benchmark.hpp, `tandem eval`): scores against hand
// calculations on synthetic strides (a known offset, a known shift, not-ready samples excluded and
// counted) and against a second implementation (eval::tracking_error); folds that never contain the
// held-out subject (a subject whose knee is offset by a constant); the mean-curve baselines against
// the analytic curve; the replay wiring against run_clme_offline; the MLCM training groups against
// fit::mlcm_groups_from_strides and the Eq. 9 fallback on the vendored Schreiber trials; the phase
// estimator's row against its own leave-one-subject-out (eval::loso_phase, a second scoring code).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iterator>
#include <fstream>
#include <map>
#include <set>

#include "tandem/eval/benchmark.hpp"
#include "tandem/eval/clme_training.hpp"
#include "tandem/eval/mlcm_training.hpp"
#include "tandem/eval/offline.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/eval/phase_training.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/fit/mlcm_strides.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/params_phase.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

using eval::EvalTrial;
using eval::GaitEvent;
using eval::KneeEstimate;
constexpr double kPiD = 3.14159265358979323846;
constexpr double kD2R = kPiD / 180.0;

// The knee over one stride, phase 0..1 (deg): stance bump, swing peak near 70 %.
double knee_deg(double ph) { return 30 + 25 * std::sin(2 * kPiD * (ph - 0.45)) + 8 * std::cos(4 * kPiD * ph); }
double knee_slope_deg(double ph) {  // d knee / d phase
  return 25 * 2 * kPiD * std::cos(2 * kPiD * (ph - 0.45)) - 8 * 4 * kPiD * std::sin(4 * kPiD * ph);
}

// A synthetic trial at 100 Hz: heel strikes of the prosthetic side at hs0 = 0.105 s (between samples,
// so that which samples a stride holds is unambiguous) and then after each period; toe offs at 60 %;
// the record ends 0.05 s after the last heel strike. knee = knee_deg(phase) + offset_deg.
eval::ReplayInputs synthetic(const std::vector<double>& periods, double offset_deg = 0, char pros = 'L') {
  std::vector<double> hs = {0.105};
  for (double T : periods) hs.push_back(hs.back() + T);
  const double t_end = hs.back() + 0.05;
  const int n = static_cast<int>(std::floor(t_end / 0.01)) + 1;
  eval::ReplayInputs in;
  in.source = "synthetic";
  in.prosthetic_side = pros;
  in.t.resize(n);
  for (int i = 0; i < n; ++i) in.t(i) = 0.01 * i;
  auto phase_at = [&](double t, double* T) {
    std::size_t k = 0;
    while (k + 2 < hs.size() && t >= hs[k + 1]) ++k;
    *T = hs[k + 1] - hs[k];
    return (t - hs[k]) / *T;  // < 0 before hs0, > 1 after the last heel strike: knee_deg is periodic
  };
  in.knee.resize(n);
  in.knee_velocity.resize(n);
  for (int i = 0; i < n; ++i) {
    double T = 1;
    const double ph = phase_at(in.t(i), &T);
    in.knee(i) = (knee_deg(ph) + offset_deg) * kD2R;
    in.knee_velocity(i) = knee_slope_deg(ph) / T * kD2R;
  }
  in.sound_hip = 0.3 * in.t.array().sin();
  in.sound_knee = 0.5 * in.t.array().cos();
  in.sound_hip_velocity = 0.3 * in.t.array().cos();
  in.sound_knee_velocity = -0.5 * in.t.array().sin();
  in.thigh = 0.2 * in.t.array().sin();
  in.load = Eigen::VectorXd::Zero(n);
  in.progression = 1.2 * in.t;
  for (std::size_t k = 0; k < hs.size(); ++k) {
    in.events.push_back({hs[k], pros, GaitEvent::kHeelStrike});
    if (k + 1 < hs.size()) in.events.push_back({hs[k] + 0.6 * (hs[k + 1] - hs[k]), pros, GaitEvent::kToeOff});
  }
  return in;
}

KneeEstimate offset_estimate(const EvalTrial& t, double deg, double degps) {
  KneeEstimate e;
  e.angle = t.inputs.knee.array() + deg * kD2R;
  e.velocity = t.inputs.knee_velocity.array() + degps * kD2R;
  e.faults.assign(static_cast<std::size_t>(t.inputs.t.size()), 0u);
  return e;
}

// ---- scoring -----------------------------------------------------------------------------------

TEST(EvalScoring, KnownOffsetGivesItsRmsePeakErrorAndPerfectCorrelation) {
  const EvalTrial t = eval::make_eval_trial("s", "synthetic L", synthetic({1.0, 1.1}));
  ASSERT_EQ(t.strides.size(), 2u);
  eval::ScoreAccumulator acc;
  acc.add(t, offset_estimate(t, 2.0, 10.0));
  const eval::Scores s = acc.scores();
  // samples with 0.105 <= t < 2.205 s: indices 11 .. 220
  EXPECT_EQ(s.samples, 210u);
  EXPECT_EQ(s.not_ready, 0u);
  EXPECT_EQ(s.strides, 2u);
  EXPECT_EQ(s.peak_strides, 2u);
  EXPECT_NEAR(s.rmse_deg, 2.0, 1e-9);
  EXPECT_NEAR(s.velocity_rmse_degps, 10.0, 1e-9);
  EXPECT_NEAR(s.r, 1.0, 1e-12);
  EXPECT_NEAR(s.peak_error_deg, 2.0, 1e-9);
  EXPECT_NEAR(s.peak_abs_error_deg, 2.0, 1e-9);
  EXPECT_NEAR(s.timing_error_pct, 0.0, 1e-12);
  EXPECT_NEAR(s.coverage(), 1.0, 1e-15);
  // an inverted estimate: r = -1
  KneeEstimate inv = offset_estimate(t, 0, 0);
  inv.angle = -inv.angle;
  eval::ScoreAccumulator a2;
  a2.add(t, inv);
  EXPECT_NEAR(a2.scores().r, -1.0, 1e-12);
}

TEST(EvalScoring, ShiftedCurveGivesItsTimingErrorAndNoPeakError) {
  // Periods of 1.0 and 1.2 s; the estimate is the knee 6 samples (0.06 s) late in the second stride:
  // its peak comes 0.06 / 1.2 = 5 % of the cycle late, with the same height.
  const EvalTrial t = eval::make_eval_trial("s", "synthetic L", synthetic({1.0, 1.2}));
  KneeEstimate e = offset_estimate(t, 0, 0);
  const Eigen::VectorXd& time = t.inputs.t;
  for (Eigen::Index i = 0; i < time.size(); ++i)
    if (time(i) >= t.strides[1].start) e.angle(i) = t.inputs.knee(i - 6);
  eval::ScoreAccumulator acc;
  acc.add(t, e);
  const eval::Scores s = acc.scores();
  ASSERT_EQ(s.peak_strides, 2u);
  EXPECT_NEAR(s.timing_error_pct, 2.5, 1e-9);      // mean of 0 and 5 %
  EXPECT_NEAR(s.timing_abs_error_pct, 2.5, 1e-9);
  EXPECT_NEAR(s.peak_error_deg, 0.0, 1e-12);
}

TEST(EvalScoring, NotReadySamplesAreExcludedAndCountedAndTheirStrideHasNoPeak) {
  const EvalTrial t = eval::make_eval_trial("s", "synthetic L", synthetic({1.0, 1.1}));
  KneeEstimate e = offset_estimate(t, 2.0, 0);
  const Eigen::VectorXd& time = t.inputs.t;
  int flagged = 0;
  for (Eigen::Index i = 0; i < time.size(); ++i) {
    const bool before = time(i) < t.strides[0].start;             // outside the strides: not counted
    const bool early2 = time(i) >= t.strides[1].start && flagged < 15;  // the first 15 samples of stride 2
    if (before || early2) {
      e.faults[static_cast<std::size_t>(i)] = kFaultNotReady;
      e.angle(i) = 1000 * kD2R;  // a start-up value that must not count
      if (early2) ++flagged;
    }
  }
  e.faults[50] |= kFaultInnovationGated;  // another fault bit: scored, counted
  eval::ScoreAccumulator acc;
  acc.add(t, e);
  const eval::Scores s = acc.scores();
  EXPECT_EQ(s.not_ready, 15u);
  EXPECT_EQ(s.samples, 195u);
  EXPECT_EQ(s.with_faults, 1u);
  EXPECT_NEAR(s.rmse_deg, 2.0, 1e-9);
  EXPECT_EQ(s.peak_strides, 1u);
  EXPECT_NEAR(s.coverage(), 195.0 / 210.0, 1e-15);
}

TEST(EvalScoring, PooledScoresEqualTrackingErrorOnTheScoredSamples) {
  // A second implementation: eval::tracking_error (metrics.hpp) on the concatenated scored samples.
  const EvalTrial a = eval::make_eval_trial("a", "a L", synthetic({1.0, 1.1})),
                  b = eval::make_eval_trial("b", "b L", synthetic({0.9}, 3.0));
  Eigen::VectorXd est_all(0), meas_all(0);
  eval::ScoreAccumulator pooled;
  for (const EvalTrial* t : {&a, &b}) {
    KneeEstimate e = offset_estimate(*t, 0, 0);
    for (Eigen::Index i = 0; i < e.angle.size(); ++i) e.angle(i) += 0.1 * std::sin(7.0 * i) + 0.05 * i * kD2R;
    eval::ScoreAccumulator acc;
    acc.add(*t, e);
    pooled.add(acc);
    for (Eigen::Index i = 0; i < t->inputs.t.size(); ++i) {
      bool in = false;
      for (const auto& c : t->strides) in = in || (t->inputs.t(i) >= c.start && t->inputs.t(i) < c.end);
      if (!in) continue;
      est_all.conservativeResize(est_all.size() + 1);
      meas_all.conservativeResize(meas_all.size() + 1);
      est_all(est_all.size() - 1) = e.angle(i);
      meas_all(meas_all.size() - 1) = t->inputs.knee(i);
    }
  }
  const eval::TrackingError te = eval::tracking_error(est_all, meas_all);
  const eval::Scores s = pooled.scores();
  EXPECT_EQ(s.samples, static_cast<std::size_t>(est_all.size()));
  EXPECT_NEAR(s.rmse_deg, te.rmse / kD2R, 1e-9);
  EXPECT_NEAR(s.r, te.correlation, 1e-10);
}

// ---- folds and the mean-curve baselines ---------------------------------------------------------

std::vector<EvalTrial> four_subjects(double offset_d) {
  std::vector<EvalTrial> t;
  t.push_back(eval::make_eval_trial("A", "A L", synthetic({1.0, 1.05})));
  t.push_back(eval::make_eval_trial("B", "B R", synthetic({1.1, 1.1}, 0, 'R')));
  t.push_back(eval::make_eval_trial("C", "C L", synthetic({0.95, 1.0})));
  t.push_back(eval::make_eval_trial("D", "D L", synthetic({1.0, 1.0}, offset_d)));
  return t;
}

TEST(EvalFolds, HeldOutSubjectNeverTrainsItsOwnFold) {
  // D's knee is the others' + 5 deg. If D's fold trained on D, its oracle error would be below 5 deg;
  // the other folds train on D (one subject of three, two strides each of six): their mean is 5/3 deg high.
  const std::vector<EvalTrial> trials = four_subjects(5.0);
  eval::MethodTemplates tp;
  std::vector<eval::EvalMethod> methods = {eval::standard_methods(tp)[0]};
  ASSERT_EQ(methods[0].id, "mean_curve");
  // a spy method: records what each fold trained on
  std::map<std::string, std::set<std::string>> seen;
  eval::EvalMethod spy = methods[0];
  spy.id = "spy";
  spy.outputs = {{"spy_oracle", "spy"}, {"spy_causal", "spy"}};
  spy.train = [&seen, inner = methods[0].train](const eval::TrainingFold& f, std::vector<std::string>& notes) {
    for (const EvalTrial* t : f.train) seen[f.held_out].insert(t->subject);
    return inner(f, notes);
  };
  methods.push_back(spy);
  const eval::BenchmarkResult r = eval::run_benchmark(trials, methods);
  ASSERT_EQ(r.subjects.size(), 4u);
  for (const auto& [held_out, subjects] : seen) {
    EXPECT_EQ(subjects.count(held_out), 0u) << held_out;
    EXPECT_EQ(subjects.size(), 3u) << held_out;
  }
  const int k = r.output_index("oracle");
  ASSERT_GE(k, 0);
  for (const eval::SubjectScores& ss : r.per_subject) {
    const double expect = ss.subject == "D" ? 5.0 : 5.0 / 3.0;
    EXPECT_NEAR(ss.outputs[static_cast<std::size_t>(k)].rmse_deg, expect, 0.05) << ss.subject;
    EXPECT_EQ(ss.outputs[static_cast<std::size_t>(k)].samples, ss.outputs[static_cast<std::size_t>(k) + 2].samples);
  }
  for (const eval::FoldInfo& f : r.folds) {
    EXPECT_EQ(f.train_subjects.size(), 3u);
    EXPECT_EQ(std::count(f.train_subjects.begin(), f.train_subjects.end(), f.held_out), 0);
  }
  // pooled over subjects: every scored sample once
  std::size_t n = 0;
  for (const auto& ss : r.per_subject) n += ss.outputs[static_cast<std::size_t>(k)].samples;
  EXPECT_EQ(r.outputs[static_cast<std::size_t>(k)].pooled.samples, n);
  EXPECT_NEAR(r.outputs[static_cast<std::size_t>(k)].mean.rmse_deg, (5.0 + 3 * 5.0 / 3.0) / 4, 0.05);
}

TEST(EvalBaselines, MeanCurveOracleAndCausalMatchTheAnalyticCurve) {
  // Training: two subjects, the knee_deg curve + 0 and + 4 deg (one and two strides): the pooled mean
  // over three strides is knee_deg + 8/3 deg; mean period (1.0 + 1.2 + 1.1) / 3 = 1.1 s.
  const EvalTrial a = eval::make_eval_trial("a", "a", synthetic({1.0}));
  const EvalTrial b = eval::make_eval_trial("b", "b", synthetic({1.2, 1.1}, 4.0));
  const eval::MeanKneeCycle m = eval::mean_knee_cycle({&a, &b}, 100);
  EXPECT_EQ(m.strides, 3);
  EXPECT_NEAR(m.period_s, 1.1, 1e-12);
  for (double ph : {0.0, 0.013, 0.25, 0.5, 0.7, 0.999})
    EXPECT_NEAR(m.angle(ph) / kD2R, knee_deg(ph) + 8.0 / 3.0, 0.08) << ph;
  // held out: three strides of 1.0, 1.3, 0.9 s
  const EvalTrial h = eval::make_eval_trial("h", "h", synthetic({1.0, 1.3, 0.9}));
  const std::vector<double> hs = {0.105, 1.105, 2.405, 3.305};
  const KneeEstimate o = eval::oracle_phase_estimate(m, h);
  const KneeEstimate c = eval::causal_phase_estimate(m, h);
  const Eigen::VectorXd& t = h.inputs.t;
  int checked = 0;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (t(i) < hs[0]) {
      EXPECT_TRUE(c.faults[static_cast<std::size_t>(i)] & kFaultNotReady);
      EXPECT_TRUE(o.faults[static_cast<std::size_t>(i)] & kFaultNotReady);
      continue;
    }
    std::size_t k = 0;
    while (k + 1 < hs.size() && t(i) >= hs[k + 1]) ++k;
    if (k + 1 >= hs.size()) continue;  // after the last heel strike
    const double T = hs[k + 1] - hs[k];
    const double ph_oracle = (t(i) - hs[k]) / T;
    EXPECT_EQ(o.faults[static_cast<std::size_t>(i)], 0u);
    // tolerances: linear interpolation of 100 Hz samples and of the 100-point curve (<= 0.03 deg each),
    // central differences on the curve for its slope (a few deg per unit phase)
    EXPECT_NEAR(o.angle(i) / kD2R, knee_deg(ph_oracle) + 8.0 / 3.0, 0.08);
    EXPECT_NEAR(o.velocity(i) / kD2R, knee_slope_deg(ph_oracle) / T, 3.0 / T);
    // causal: the previous stride's period (the first stride: the training mean 1.1 s), held at 1
    const double Tc = k == 0 ? 1.1 : hs[k] - hs[k - 1];
    const double ph_causal = std::min((t(i) - hs[k]) / Tc, 1.0);
    EXPECT_EQ(c.faults[static_cast<std::size_t>(i)], 0u);
    EXPECT_NEAR(c.angle(i) / kD2R, knee_deg(ph_causal) + 8.0 / 3.0, 0.08) << t(i);
    if (ph_causal < 1) {
      EXPECT_NEAR(c.velocity(i) / kD2R, knee_slope_deg(ph_causal) / Tc, 3.0 / Tc);
    } else {
      EXPECT_EQ(c.velocity(i), 0.0);
    }
    ++checked;
  }
  EXPECT_EQ(checked, 320);  // 0.105 <= t < 3.305 s
}

TEST(EvalBenchmark, AMethodThatFailsOnAFoldIsReportedNotScored) {
  const std::vector<EvalTrial> trials = four_subjects(0);
  eval::EvalMethod bad;
  bad.id = "bad";
  bad.outputs = {{"bad", "fails on B"}};
  bad.train = [](const eval::TrainingFold& f, std::vector<std::string>&) -> std::unique_ptr<eval::FoldEstimator> {
    if (f.held_out == "B") throw std::invalid_argument("cannot train without B");
    eval::MethodTemplates tp;
    std::vector<std::string> ignored;
    return eval::standard_methods(tp)[0].train(f, ignored);
  };
  // the mean-curve estimator gives two estimates for one output: also an error, reported per fold
  const eval::BenchmarkResult r = eval::run_benchmark(trials, {bad});
  ASSERT_EQ(r.folds.size(), 4u);
  for (const auto& f : r.folds) {
    ASSERT_EQ(f.notes.size(), 1u) << f.held_out;
    EXPECT_NE(f.notes[0].find(f.held_out == "B" ? "cannot train without B" : "2 estimates for 1 outputs"), std::string::npos)
        << f.notes[0];
  }
  EXPECT_EQ(r.outputs[0].subjects_scored, 0);
  EXPECT_FALSE(std::isfinite(r.outputs[0].mean.rmse_deg));
}

// An estimator that is not ready over the first `n` samples of each trial (like a lag or a period
// still unknown), exact afterwards.
class LateStarter final : public eval::FoldEstimator {
 public:
  explicit LateStarter(int n) : n_(n) {}
  std::vector<KneeEstimate> estimate(const EvalTrial& t) override {
    KneeEstimate e = offset_estimate(t, 1.0, 0);
    for (int i = 0; i < n_; ++i) e.faults[static_cast<std::size_t>(i)] = kFaultNotReady;
    return {e};
  }

 private:
  int n_;
};

TEST(EvalBenchmark, NotReadySamplesAreCountedPerSubjectAndInTheTable) {
  // Every synthetic trial's first stride starts at sample 11: 30 not-ready samples hide 19 of them.
  const std::vector<EvalTrial> trials = four_subjects(0);
  eval::EvalMethod late;
  late.id = "late";
  late.outputs = {{"late", "ready after 0.3 s"}};
  late.train = [](const eval::TrainingFold&, std::vector<std::string>&) -> std::unique_ptr<eval::FoldEstimator> {
    return std::make_unique<LateStarter>(30);
  };
  const eval::BenchmarkResult r = eval::run_benchmark(trials, {late});
  for (const auto& ss : r.per_subject) {
    EXPECT_EQ(ss.outputs[0].not_ready, 19u) << ss.subject;
    EXPECT_EQ(ss.outputs[0].peak_strides, 1u) << ss.subject;  // the first stride has no peak figures
    EXPECT_NEAR(ss.outputs[0].rmse_deg, 1.0, 1e-9) << ss.subject;
  }
  EXPECT_EQ(r.outputs[0].pooled.not_ready, 4 * 19u);
  const std::string table = eval::benchmark_table(r);
  EXPECT_NE(table.find("excluded because the estimator was not ready"), std::string::npos) << table;
  EXPECT_NE(table.find("19/"), std::string::npos) << table;
}

// ---- the replay wiring and the fitted methods on real data ---------------------------------------

std::vector<std::string> vendored_c3d() {
  std::vector<std::string> f;
  for (const char* n : {"2014001_C4_05", "2014001_C5_01", "2014004_C4_02", "2014004_C5_01", "2014007_C4_04",
                        "2014007_C5_04", "2014014_C4_05", "2014014_C5_04", "2014015_C4_04", "2014015_C5_03"})
    f.push_back(test::repo_path(std::string("data/schreiber2019_subset/") + n + ".c3d"));
  return f;
}

TEST(EvalReplay, ParameterFileEstimatesAreTheEstimatorsOwnOutputs) {
  // fixed_params_method replays through make_samples / replay_samples; the CLME outputs must be
  // run_clme_offline's raw regression and Kalman estimate on the same inputs.
  eval::EvalInputOptions o;
  o.c3d = {vendored_c3d()[0]};
  const std::vector<EvalTrial> trials = eval::load_eval_trials(o);
  ASSERT_EQ(trials.size(), 2u);  // both sides
  EXPECT_EQ(trials[0].subject, "2014001");
  EXPECT_EQ(trials[0].inputs.prosthetic_side, 'L');
  EXPECT_EQ(trials[1].inputs.prosthetic_side, 'R');
  EXPECT_EQ(trials[0].strides.size(), 1u);
  const std::string path = test::repo_path("params/clme/vallery2009_level.json");
  const eval::EvalMethod m = eval::fixed_params_method(path);
  ASSERT_EQ(m.outputs.size(), 2u);
  EXPECT_EQ(m.outputs[0].key, "vallery2009_level_raw");
  std::vector<std::string> notes;
  auto est = m.train(eval::TrainingFold{}, notes);
  const std::vector<KneeEstimate> e = est->estimate(trials[1]);
  const io::LoadedClme<double> l = io::load_clme<double>(path);
  const fit::ClmeTrialData d = eval::clme_trial_data(trials[1].inputs, "2014001", "x");
  const eval::ClmeOfflineResult off = eval::run_clme_offline(l.params, d.t, d.H);
  ASSERT_EQ(e[0].angle.size(), off.raw.rows());
  EXPECT_LT((e[0].angle - off.raw.col(0)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((e[0].velocity - off.raw.col(1)).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((e[1].angle - off.filtered.col(0)).cwiseAbs().maxCoeff(), 1e-12);
  // the estimator's fault bits; the replay adds the joint controller's (torque limited)
  for (Eigen::Index i = 0; i < off.faults.size(); ++i)
    EXPECT_EQ(e[1].faults[static_cast<std::size_t>(i)] & ~static_cast<std::uint32_t>(kFaultTorqueLimited),
              static_cast<std::uint32_t>(off.faults(i)));
}

TEST(EvalMlcmTraining, GroupsFromReplayInputsEqualTheMarkerStrideGroups) {
  // mlcm_groups_from_inputs (any trial) against fit::mlcm_groups_from_strides (fit mlcm --c3d).
  for (const std::string& file : {vendored_c3d()[0], vendored_c3d()[5]}) {
    const fit::SagittalKinematics k = io::sagittal_from_markers(io::read_c3d(file));
    const std::vector<fit::MlcmGroup> ref = fit::mlcm_groups_from_strides(k, {});
    for (char pros : {'L', 'R'}) {
      eval::ReplayTrialOptions o;
      o.sound_side = pros == 'L' ? 'R' : 'L';
      o.hip_angle_def = io::HipAngleDef::kThighInclination;
      const eval::ReplayInputs in = eval::replay_inputs_from_markers(k, o);
      const std::vector<fit::MlcmGroup> g =
          eval::mlcm_groups_from_inputs(in, eval::whole_strides(in), std::filesystem::path(file).stem().string());
      ASSERT_EQ(g.size(), 1u);
      const fit::MlcmGroup* r = nullptr;
      for (const auto& x : ref)
        if (x.label == g[0].label) r = &x;
      ASSERT_NE(r, nullptr) << g[0].label;
      EXPECT_EQ(g[0].period_s, r->period_s);
      EXPECT_EQ(g[0].speed_ms, r->speed_ms);  // one definition: fit::slope_within
      EXPECT_EQ(g[0].hip_rad, r->hip_rad);
      EXPECT_EQ(g[0].knee_rad, r->knee_rad);
    }
  }
}

TEST(EvalMlcmTraining, Eq9WithANegativeInterceptIsUsedWhileItsLagStaysPositiveElseTheTemplates) {
  // On these five subjects Eq. 9 fits with A0 < 0 (the lags are nearly proportional to T).
  eval::EvalInputOptions o;
  o.c3d = vendored_c3d();
  const std::vector<EvalTrial> trials = eval::load_eval_trials(o);
  ASSERT_EQ(trials.size(), 20u);
  std::vector<fit::MlcmGroup> groups;
  for (const EvalTrial& t : trials) {
    auto g = eval::mlcm_groups_from_inputs(t.inputs, t.strides, t.name);
    groups.insert(groups.end(), g.begin(), g.end());
  }
  ASSERT_EQ(groups.size(), 20u);
  const io::LoadedMlcm<double> base = io::load_mlcm<double>(test::repo_path("params/mlcm/lv2024_subject1.json"));
  const eval::MlcmTrainingResult r = eval::train_mlcm(groups, base.params);
  EXPECT_LT(r.fit.lag.a0, 0);
  ASSERT_TRUE(r.fit.lag_fitted);
  EXPECT_FALSE(r.lag_from_template);
  EXPECT_TRUE(r.notes.empty());
  EXPECT_EQ(r.params.lag.a0, r.fit.lag.a0);
  // the written ranges: the training speeds inside the template's 1.5..4.5 km/h, the training hips
  double v_lo = 1e9, v_hi = -1e9, h_lo = 1e9, h_hi = -1e9;
  for (const auto& g : groups) {
    v_lo = std::min(v_lo, g.speed_ms);
    v_hi = std::max(v_hi, g.speed_ms);
    h_lo = std::min(h_lo, g.hip_rad.minCoeff());
    h_hi = std::max(h_hi, g.hip_rad.maxCoeff());
  }
  EXPECT_EQ(r.params.gait.speed_min, std::max(v_lo, base.params.gait.speed_min));
  EXPECT_EQ(r.params.gait.speed_max, std::min(v_hi, base.params.gait.speed_max));
  EXPECT_EQ(r.params.mapping.hip_min, h_lo);
  EXPECT_EQ(r.params.mapping.hip_max, h_hi);
  // Eq. 9 at the four corners of the speed and period ranges, by hand: all > 0
  double lo = 1e9;
  for (double v : {r.params.gait.speed_min, r.params.gait.speed_max})
    for (double T : {r.params.gait.period_min, r.params.gait.period_max})
      lo = std::min(lo, r.fit.lag.a0 + r.fit.lag.a1 * v * T + r.fit.lag.a2 * T);
  EXPECT_GT(lo, 0);
  EXPECT_NEAR(r.params.lag_min, lo, 1e-12);
  // With a template that accepts periods below T0 = -A0 / (A1 v + A2) (where the fitted Eq. 9 crosses
  // 0) the same Eq. 9 gives a lag < 0 there: refused, and replaced by the template's A0..A2 only when
  // asked.
  const double slope = std::max(r.fit.lag.a1 * r.params.gait.speed_min, r.fit.lag.a1 * r.params.gait.speed_max) + r.fit.lag.a2;
  ASSERT_GT(slope, 0);
  MlcmParams<double> wide = base.params;
  wide.gait.period_min = 0.5 * (-r.fit.lag.a0 / slope);
  ASSERT_TRUE(wide.configure().ok()) << wide.gait.period_min;
  EXPECT_THROW(eval::train_mlcm(groups, wide), std::invalid_argument);
  eval::MlcmTrainingOptions mo;
  mo.lag_fallback_to_template = true;
  const eval::MlcmTrainingResult f = eval::train_mlcm(groups, wide, mo);
  EXPECT_TRUE(f.lag_from_template);
  ASSERT_EQ(f.notes.size(), 1u);
  EXPECT_NE(f.notes[0].find("lag <= 0"), std::string::npos) << f.notes[0];
  EXPECT_EQ(f.params.lag.a0, base.params.lag.a0);
  EXPECT_EQ(f.params.mapping.b0[2], f.fit.mapping.b0[2]);  // the fitted Phi is kept
  // the same as fit mlcm --no-lag-model
  mo.fit_lag_model = false;
  const eval::MlcmTrainingResult t2 = eval::train_mlcm(groups, wide, mo);
  EXPECT_TRUE(t2.notes.empty());
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(t2.params.mapping.b0[k], f.params.mapping.b0[k], 1e-12);
  // the leg length of Eq. 11: these files do not give one (the template's); where groups know
  // theirs, the mean of the known ones
  EXPECT_EQ(r.params.gait.leg_length, base.params.gait.leg_length);
  std::vector<fit::MlcmGroup> legs = groups;
  for (std::size_t i = 0; i < legs.size(); ++i) legs[i].leg_length_m = i < 5 ? 0.80 : i < 10 ? 0.90 : std::nan("");
  EXPECT_NEAR(eval::train_mlcm(legs, base.params).params.gait.leg_length, 0.85, 1e-12);
}

TEST(EvalBenchmark, AFileForOneLegIsRefusedOnTheOtherLegsTrialSides) {
  // the MLCM preset with "prosthetic_side": "right" added
  std::ifstream in(test::repo_path("params/mlcm/lv2024_subject1.json"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::size_t brace = text.find('{');
  text.insert(brace + 1, "\n  \"prosthetic_side\": \"right\",");
  const std::string path = test::temp_path("mlcm_right.json");
  std::ofstream(path) << text;
  eval::EvalInputOptions o;
  o.c3d = {vendored_c3d()[0], vendored_c3d()[2]};  // two subjects
  o.prosthetic_side = "both";
  const std::vector<eval::EvalMethod> m{eval::fixed_params_method(path, "")};
  try {
    (void)eval::run_benchmark(eval::load_eval_trials(o), m);
    ADD_FAILURE() << "a right-leg file scored on left trial sides";
  } catch (const io::ParamError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("prosthetic_side"), std::string::npos) << msg;
    EXPECT_NE(msg.find("left"), std::string::npos) << msg;
  }
  o.prosthetic_side = "right";
  const eval::BenchmarkResult r = eval::run_benchmark(eval::load_eval_trials(o), m);
  EXPECT_EQ(r.strides, 2u);
}

TEST(EvalMlcmTraining, MarkerSetOptionsAndSubjectKeys) {
  const io::SagittalMarkerSet d = eval::sagittal_marker_set({}, {}, {});
  EXPECT_EQ(d.hip, "FTC");
  const io::SagittalMarkerSet p = eval::sagittal_marker_set({"THI", "KNE", "ANK"}, {"L", "R"}, {"LASI", "RASI", "LPSI", "RPSI"});
  EXPECT_EQ(p.knee, "KNE");
  EXPECT_EQ(p.right_prefix, "R");
  EXPECT_EQ(p.pelvis_posterior[1], "RPSI");
  EXPECT_THROW(eval::sagittal_marker_set({"THI", "KNE"}, {}, {}), std::invalid_argument);
  EXPECT_THROW(eval::sagittal_marker_set({}, {"L"}, {}), std::invalid_argument);
  EXPECT_THROW(eval::sagittal_marker_set({}, {}, {"A", "B", "", "D"}), std::invalid_argument);
  EXPECT_EQ(eval::c3d_subject_key("/x/y/2014001_C4_05.c3d"), "2014001");
  EXPECT_EQ(eval::c3d_subject_key("walk.c3d"), "walk");
}

// One C3D file, one load: tandem eval --c3d (and fit phase --c3d) take the load from the file's
// force plates exactly as tandem replay does, not a load synthesised from the events.
TEST(EvalBenchmark, ATrialSideWithoutTwoHeelStrikesSaysSoInItsNotes) {
  // the vendored trial holds one whole stride per side (two heel strikes each); without the right
  // side's second heel strike the right trial side has none and its notes say why, the left keeps its
  // stride and has no such note
  io::C3dFile f = io::read_c3d(vendored_c3d()[0]);
  auto right_strikes = [](const std::vector<io::Event>& ev) {
    std::vector<io::Event> hs;
    for (const io::Event& e : ev) {
      std::vector<io::Event> one{e};  // "Foot Strike1" -> "Foot Strike"
      io::canonical_event_labels(one);
      if (one[0].side == io::Side::kRight && one[0].label == io::kFootStrike) hs.push_back(e);
    }
    return hs;
  };
  const std::vector<io::Event> hs = right_strikes(f.events);
  ASSERT_EQ(hs.size(), 2u);
  f.events.erase(std::find_if(f.events.begin(), f.events.end(),
                              [&](const io::Event& e) { return e.time == hs[1].time && e.side == io::Side::kRight; }));
  const fit::SagittalKinematics k = io::sagittal_from_markers(f);
  auto side = [&](char pros) {
    eval::ReplayTrialOptions o;
    o.sound_side = pros == 'L' ? 'R' : 'L';
    return eval::make_eval_trial("2014001", std::string("2014001_C4_05.c3d ") + pros, eval::replay_inputs_from_c3d_markers(f, k, o));
  };
  const EvalTrial r = side('R'), l = side('L');
  EXPECT_TRUE(r.strides.empty());
  ASSERT_EQ(r.notes.size(), 1u);
  EXPECT_EQ(r.notes[0], "2014001_C4_05.c3d R: no whole stride: 1 heel strike of the right side in the file's events (a stride needs two)");
  EXPECT_EQ(l.strides.size(), 1u);
  EXPECT_TRUE(l.notes.empty());
  f.events.clear();  // none at all
  const fit::SagittalKinematics k0 = io::sagittal_from_markers(f);
  eval::ReplayTrialOptions o;
  o.sound_side = 'L';
  const EvalTrial none = eval::make_eval_trial("2014001", "x R", eval::replay_inputs_from_c3d_markers(f, k0, o));
  ASSERT_EQ(none.notes.size(), 1u);
  EXPECT_NE(none.notes[0].find("0 heel strikes of the right side"), std::string::npos) << none.notes[0];
}

TEST(EvalBenchmark, AC3dTrialsLoadIsItsForcePlatesAsInReplay) {
  const std::string file = test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d");
  eval::EvalInputOptions o;
  o.c3d = {file};
  o.prosthetic_side = "right";
  const std::vector<eval::EvalTrial> ev = eval::load_eval_trials(o);
  ASSERT_EQ(ev.size(), 1u);
  eval::ReplayTrialOptions ro;
  ro.trial = file;
  ro.sound_side = 'L';
  const eval::ReplayInputs rp = eval::load_replay_trial(ro);
  ASSERT_EQ(ev[0].inputs.load.size(), rp.load.size());
  EXPECT_EQ((ev[0].inputs.load - rp.load).cwiseAbs().maxCoeff(), 0.0);
  bool plates = false;
  for (const std::string& n : ev[0].inputs.notes) plates = plates || n.find("force plate") != std::string::npos;
  EXPECT_TRUE(plates) << "the load comes from the force plates";
  // and it is not the synthesised one: zero where the foot is off the plates, not a 700 N plateau
  ro.use_force_plates = false;
  const eval::ReplayInputs syn = eval::load_replay_trial(ro);
  EXPECT_GT((ev[0].inputs.load - syn.load).cwiseAbs().maxCoeff(), 50.0);
}

TEST(EvalBenchmark, StandardMethodsOnTheVendoredSubjectsScoreEveryStride) {
  // 5 subjects x 2 trials x 2 sides; every method scores every stride of every subject; the oracle
  // bound is below every other method but the phase estimator (measured: oracle 5.9 deg, CLME, MLCM
  // and causal 11-16 deg, phase 4.9 deg: its knee model depends on the wearer's thigh, the mean
  // curve does not).
  eval::EvalInputOptions o;
  o.c3d = vendored_c3d();
  const std::vector<EvalTrial> trials = eval::load_eval_trials(o);
  eval::MethodTemplates tp;
  tp.clme = io::load_clme<double>(test::repo_path("params/clme/vallery2009_level.json")).params;
  tp.mlcm = io::load_mlcm<double>(test::repo_path("params/mlcm/lv2024_subject1.json")).params;
  tp.phase = io::load_phase<double>(test::repo_path("params/phase/schreiber2019.json")).params;
  const eval::BenchmarkResult r = eval::run_benchmark(trials, eval::standard_methods(tp));
  ASSERT_EQ(r.subjects.size(), 5u);
  EXPECT_EQ(r.strides, 20u);
  ASSERT_EQ(r.outputs.size(), 6u);
  ASSERT_EQ(r.outputs[5].output.key, "phase");
  const double oracle = r.outputs[0].mean.rmse_deg;
  for (const auto& os : r.outputs) {
    EXPECT_EQ(os.subjects_scored, 5) << os.output.key;
    EXPECT_EQ(os.pooled.strides, 20u) << os.output.key;
    EXPECT_GT(os.pooled.samples + os.pooled.not_ready, 1900u) << os.output.key;
    if (os.output.key == "mlcm") {  // the first lag of each trial side, where it falls inside a stride
      EXPECT_GT(os.pooled.not_ready, 0u);
      EXPECT_LT(os.pooled.not_ready, 20u * 30u) << "at most one lag (< 0.3 s at 100 Hz) per trial side";
    }
    EXPECT_EQ(os.curves.measured.rows(), static_cast<Eigen::Index>(os.pooled.peak_strides));
    if (os.output.key != "oracle" && os.output.key != "phase") {
      EXPECT_GT(os.mean.rmse_deg, oracle + 2) << os.output.key;
    }
  }
  const eval::OutputSummary& ph = r.outputs[5];
  EXPECT_LE(ph.mean.rmse_deg, 5.0);  // the goal, also met on these 5 subjects
  EXPECT_NEAR(ph.mean.rmse_deg, 4.94, 0.02);  // change indicator (measured)
  EXPECT_LT(ph.mean.rmse_deg, oracle);
  // the start-up blend (0.1 s per trial side) is not ready, counted and excluded where it falls inside
  // a whole stride (measured: 56 of 2028 samples)
  EXPECT_GE(ph.pooled.not_ready, 40u);
  EXPECT_LE(ph.pooled.not_ready, 80u);
  EXPECT_GT(oracle, 3.0);
  EXPECT_LT(oracle, 8.0);
  // Eq. 9 comes out with A0 < 0 in 3 of the 5 folds, but its lag stays > 0 over the speed and period
  // ranges, so every fold uses its own fit and no fold has a note
  for (const auto& f : r.folds) EXPECT_TRUE(f.notes.empty()) << f.notes.front();
}

TEST(EvalBenchmark, PhaseRowEqualsTheTrainersOwnLeaveOneSubjectOut) {
  // The same folds, fits and replays scored by two codes: the benchmark (ScoreAccumulator over the
  // file's whole strides) and eval::loso_phase (PhaseScores over the phase from the heel strikes).
  eval::EvalInputOptions o;
  o.c3d = vendored_c3d();
  const std::vector<EvalTrial> trials = eval::load_eval_trials(o);
  eval::MethodTemplates tp;
  tp.clme = io::load_clme<double>(test::repo_path("params/clme/vallery2009_level.json")).params;
  tp.mlcm = io::load_mlcm<double>(test::repo_path("params/mlcm/lv2024_subject1.json")).params;
  tp.phase = io::load_phase<double>(test::repo_path("params/phase/schreiber2019.json")).params;
  std::vector<eval::EvalMethod> methods;
  for (const eval::EvalMethod& m : eval::standard_methods(tp))
    if (m.id == "phase") methods.push_back(m);
  ASSERT_EQ(methods.size(), 1u);
  const eval::BenchmarkResult r = eval::run_benchmark(trials, methods);
  std::vector<eval::ReplayInputs> in;
  std::vector<std::string> keys;
  for (const EvalTrial& t : trials) {
    in.push_back(t.inputs_for(io::HipAngleDef::kThighInclination));
    keys.push_back(t.subject);
  }
  const eval::PhaseLosoResult l = eval::loso_phase(in, keys, tp.phase);
  ASSERT_EQ(l.subjects.size(), r.per_subject.size());
  for (std::size_t k = 0; k < l.subjects.size(); ++k) {
    EXPECT_EQ(l.subjects[k].subject, r.per_subject[k].subject);
    const eval::Scores& s = r.per_subject[k].outputs[0];
    EXPECT_EQ(s.samples, l.subjects[k].scores.samples) << l.subjects[k].subject;
    EXPECT_EQ(s.not_ready, l.subjects[k].scores.samples_not_ready) << l.subjects[k].subject;
    EXPECT_NEAR(s.rmse_deg, l.subjects[k].scores.rmse_angle_deg, 1e-9) << l.subjects[k].subject;
    EXPECT_NEAR(s.velocity_rmse_degps, l.subjects[k].scores.rmse_velocity_degps, 1e-9) << l.subjects[k].subject;
  }
  EXPECT_NEAR(r.outputs[0].mean.rmse_deg, l.mean_rmse_angle_deg, 1e-9);
}

}  // namespace
}  // namespace tandem
