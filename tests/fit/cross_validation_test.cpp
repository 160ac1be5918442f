// Cross-validation (src/fit/cross_validation.cpp): CLME leave-one-subject-out and MLCM
// leave-one-group-out, checked against direct fits on the complementary data, hand-pooled figures,
// and noise-free data generated from known parameters (the papers' K, k and Phi, A).
#include "tandem/fit/cross_validation.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "io/temp_files.hpp"
#include "tandem/io/mlcm_groups.hpp"
#include "mlcm_paper_groups.hpp"
#include "test_util.hpp"

namespace tandem::fit {
namespace {

using ::testing::HasSubstr;
constexpr double kPiD = test::kPaperPi;

// Paper 1, Appendix (level): K in deg units (unit-free), k in deg -> rad.
Eigen::MatrixXd paper_K() {
  Eigen::MatrixXd K(2, 4);
  K << -0.05, 0.105, -0.125, 0.012, 18.481, 7.911, -1.78, 0.67;
  return K;
}
Eigen::VectorXd paper_k() { return Eigen::Vector2d(deg2rad(21.73), deg2rad(-573.82)); }

// A trial of `n` samples at 100 Hz: gait-like hip and knee angles with a subject-specific amplitude,
// their velocities, and the prosthetic knee from K, k (+ optional per-subject offset and noise).
ClmeTrialData make_trial(const std::string& subject, const std::string& name, int n, double amp, double offset_rad,
                         double noise_rad, std::mt19937& rng) {
  std::normal_distribution<double> nd(0.0, 1.0);
  ClmeTrialData t;
  t.subject = subject;
  t.name = name;
  t.t.resize(n);
  t.H.resize(n, 4);
  const double w = 2 * kPiD / 1.1;
  for (int i = 0; i < n; ++i) {
    const double s = 0.01 * i;
    t.t(i) = s;
    t.H(i, 0) = deg2rad(10 + amp * 25 * std::cos(w * s));
    t.H(i, 1) = deg2rad(25 + amp * 30 * std::sin(w * s + 0.8) + 8 * std::sin(2 * w * s));
    t.H(i, 2) = deg2rad(-amp * 25 * w * std::sin(w * s));
    t.H(i, 3) = deg2rad(amp * 30 * w * std::cos(w * s + 0.8) + 16 * w * std::cos(2 * w * s));
  }
  t.P = (t.H * paper_K().transpose()).rowwise() + paper_k().transpose();
  for (int i = 0; i < n; ++i) {
    t.P(i, 0) += offset_rad + noise_rad * nd(rng);
    t.P(i, 1) += 10 * noise_rad * nd(rng);
  }
  return t;
}

std::vector<ClmeTrialData> four_subjects(double offset_step_rad, double noise_rad) {
  std::mt19937 rng(11);
  std::vector<ClmeTrialData> v;
  const char* subj[] = {"A", "B", "C", "D"};
  for (int s = 0; s < 4; ++s)
    for (int k = 0; k < 2; ++k)
      v.push_back(make_trial(subj[s], std::string(subj[s]) + std::to_string(k), 150 + 20 * k, 0.8 + 0.1 * s + 0.05 * k,
                             offset_step_rad * s, noise_rad, rng));
  // subjects not contiguous in the list: LOSO must group by id, not by position
  std::swap(v[1], v[6]);
  return v;
}

TEST(ClmeLoso, NoiseFreeDataFromPaperMappingGivesZeroHeldOutError) {
  const auto trials = four_subjects(0.0, 0.0);
  const ClmeLosoResult r = loso_clme(trials, ClmeLayout{});
  ASSERT_EQ(r.folds.size(), 4u);
  for (const ClmeLosoFold& f : r.folds) {
    EXPECT_LT((Eigen::MatrixXd(f.fit.mapping.K) - paper_K()).cwiseAbs().maxCoeff(), 1e-8) << f.subject;
    EXPECT_LT((Eigen::VectorXd(f.fit.mapping.k) - paper_k()).cwiseAbs().maxCoeff(), 1e-8) << f.subject;
  }
  EXPECT_LT(r.scores.rmse.maxCoeff(), 1e-8);
  EXPECT_NEAR(r.scores.correlation(0), 1.0, 1e-12);
}

TEST(ClmeLoso, EachFoldEqualsADirectFitOnTheOtherSubjects) {
  const auto trials = four_subjects(deg2rad(3.0), deg2rad(2.0));
  const ClmeLosoResult r = loso_clme(trials, ClmeLayout{});
  EXPECT_THAT(subjects_of(trials), ::testing::ElementsAre("A", "D", "B", "C"));
  ASSERT_EQ(r.folds.size(), 4u);
  double se0 = 0, se1 = 0;
  std::size_t n = 0;
  for (const ClmeLosoFold& f : r.folds) {
    // The training set, built independently: every row of every trial of another subject.
    Eigen::Index rows = 0;
    for (const auto& t : trials)
      if (t.subject != f.subject) rows += t.H.rows();
    Eigen::MatrixXd H(rows, 4), P(rows, 2);
    rows = 0;
    for (const auto& t : trials) {
      if (t.subject == f.subject) continue;
      H.middleRows(rows, t.H.rows()) = t.H;
      P.middleRows(rows, t.H.rows()) = t.P;
      rows += t.H.rows();
    }
    const ClmeFitResult direct = fit_clme(H, P, 2, 2, 1, 2);
    EXPECT_LT((Eigen::MatrixXd(f.fit.mapping.K) - Eigen::MatrixXd(direct.mapping.K)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((Eigen::VectorXd(f.fit.mapping.k) - Eigen::VectorXd(direct.mapping.k)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_LT((f.fit.residual_cov[0] - direct.residual_cov[0]).cwiseAbs().maxCoeff(), 1e-12);
    // The held-out trials: exactly the subject's, each predicted by Eq. 1 with the fold's K, k.
    ASSERT_EQ(f.test.size(), 2u);
    for (std::size_t k = 0; k < f.test.size(); ++k) {
      const ClmeTrialData& t = trials[f.test[k]];
      EXPECT_EQ(t.subject, f.subject);
      const Eigen::MatrixXd pred = (t.H * Eigen::MatrixXd(direct.mapping.K).transpose()).rowwise() +
                                   Eigen::VectorXd(direct.mapping.k).transpose();
      EXPECT_LT((f.predicted[k] - pred).cwiseAbs().maxCoeff(), 1e-12);
      se0 += (pred.col(0) - t.P.col(0)).squaredNorm();
      se1 += (pred.col(1) - t.P.col(1)).squaredNorm();
      n += static_cast<std::size_t>(t.H.rows());
    }
    EXPECT_EQ(f.train.size() + f.test.size(), trials.size());
  }
  EXPECT_EQ(r.scores.samples, n);
  EXPECT_NEAR(r.scores.rmse(0), std::sqrt(se0 / static_cast<double>(n)), 1e-12);
  EXPECT_NEAR(r.scores.rmse(1), std::sqrt(se1 / static_cast<double>(n)), 1e-12);
  // Subject offsets (3 deg steps) are what LOSO cannot learn: held-out error exceeds in-sample error.
  const ClmeFitResult all = fit_clme_trials(trials, ClmeLayout{});
  EXPECT_GT(r.scores.rmse(0), all.rmse(0));
}

TEST(ClmeLoso, RejectsOneSubjectAndNamesTheFoldThatCannotBeFitted) {
  auto trials = four_subjects(0.0, deg2rad(1.0));
  std::vector<ClmeTrialData> one(trials.begin(), trials.begin() + 1);
  test::expect_error<std::invalid_argument>([&] { loso_clme(one, ClmeLayout{}); }, {"at least 2 subjects"});
  // Two subjects, one of them with 3 samples: the fold that trains on it alone has too few samples.
  std::vector<ClmeTrialData> two = {trials[0], trials[2]};
  two[1].t.conservativeResize(3);
  two[1].H.conservativeResize(3, 4);
  two[1].P.conservativeResize(3, 2);
  test::expect_error<std::invalid_argument>([&] { loso_clme(two, ClmeLayout{}); },
                                            {"fold without subject '" + two[0].subject + "'", "too few samples"});
}

TEST(ScorePrediction, HandComputedRmseAndCorrelation) {
  Eigen::MatrixXd pred(4, 1), truth(4, 1);
  pred << 1, 2, 3, 4;
  truth << 1, 2, 3, 6;  // errors 0 0 0 -2: RMSE 1
  const PredictionScores s = score_prediction(pred, truth);
  EXPECT_DOUBLE_EQ(s.rmse(0), 1.0);
  // r = cov / (sd sd): pred centred (-1.5 -.5 .5 1.5), truth centred (-2 -1 0 3): 8 / sqrt(5 * 14)
  EXPECT_NEAR(s.correlation(0), 8.0 / std::sqrt(70.0), 1e-15);
}

// ---- MLCM leave-one-group-out ---------------------------------------------------------------

constexpr const auto& kPhi = test::kPaperPhi;
constexpr double kA0 = test::kPaperA0, kA1 = test::kPaperA1, kA2 = test::kPaperA2;
using test::make_group;
using test::paper_mapping;

// 7 speeds x 2 periods; T chosen so that Eq. 9's lag is exactly k of n samples (as tests/fit/mlcm_fit_test.cpp).
std::vector<MlcmGroup> paper_groups(int n = 100) {
  std::vector<MlcmGroup> gs;
  for (int s = 0; s < 7; ++s) {
    const double v = 0.4 + 0.14 * s;
    for (double d : {0.20, 0.24})
      gs.push_back(make_group(v, static_cast<int>(std::lround(n * (kA2 + kA1 * v + d))), n, std::to_string(gs.size())));
  }
  return gs;
}

TEST(MlcmCrossValidation, NoiseFreePaperGroupsArePredictedExactlyFromTheOtherGroups) {
  const auto gs = paper_groups();
  const MlcmCvResult r = cross_validate_mlcm(gs, MlcmRanges{});
  ASSERT_EQ(r.groups.size(), gs.size());
  for (const auto& g : r.groups) {
    // each fold recovers the paper's Phi and A from 13 groups, so Eq. 9 gives the true lag
    for (int k = 0; k < 6; ++k) EXPECT_NEAR(g.phi(k), kPhi[k], 1e-6) << g.label;
    EXPECT_NEAR(g.lag.a0, kA0, 1e-6) << g.label;
    EXPECT_LT(g.rmse_deg, 1e-5) << g.label;
  }
  EXPECT_LT(r.rmse_deg, 1e-5);
}

TEST(MlcmCrossValidation, FoldEqualsDirectFitOnTheOtherGroupsAndHeldOutErrorExceedsInSample) {
  auto gs = paper_groups();
  std::mt19937 rng(5);
  std::normal_distribution<double> nd(0.0, deg2rad(1.0));
  for (auto& g : gs)
    for (Eigen::Index i = 0; i < g.knee_rad.size(); ++i) {
      g.knee_rad(i) += nd(rng);
      g.hip_rad(i) += nd(rng);
    }
  const MlcmCvResult r = cross_validate_mlcm(gs, MlcmRanges{});
  const std::size_t held = 5;
  std::vector<MlcmGroup> others;
  for (std::size_t j = 0; j < gs.size(); ++j)
    if (j != held) others.push_back(gs[j]);
  const MlcmFitResult direct = fit_mlcm(others, MlcmRanges{});
  EXPECT_LT((r.groups[held].phi - direct.phi).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_NEAR(r.groups[held].lag_s, mlcm_lag(direct.lag, gs[held].speed_ms, gs[held].period_s), 1e-12);
  // the prediction by hand: hip shifted by tau / dt samples (cyclic), mapped at the group's speed
  const double dt = gs[held].period_s / static_cast<double>(gs[held].hip_rad.size());
  const Eigen::VectorXd h = lagged_cyclic(gs[held].hip_rad, r.groups[held].lag_s / dt);
  for (Eigen::Index i = 0; i < h.size(); i += 17)
    EXPECT_NEAR(r.groups[held].predicted_knee_rad(i), mlcm_map(direct.mapping, h(i), gs[held].speed_ms), 1e-12);
  // In-sample by the same rule (all groups' Phi and Eq. 9, each group's knee from its hip): no better
  // than what the held-out fits achieve.
  const MlcmFitResult all = fit_mlcm(gs, MlcmRanges{});
  double se = 0;
  std::size_t n = 0;
  for (const auto& g : gs) {
    se += (mlcm_predict_knee(all.mapping, all.lag, g) - g.knee_rad).squaredNorm();
    n += static_cast<std::size_t>(g.knee_rad.size());
  }
  const double in_deg = rad2deg(std::sqrt(se / static_cast<double>(n)));
  std::printf("[ MLCM LOGO ] generated, 1 deg noise: cross-validated %.3f deg, in-sample (same rule) %.3f deg\n", r.rmse_deg, in_deg);
  EXPECT_GE(r.rmse_deg, in_deg);
  EXPECT_LT(r.rmse_deg, 1.25 * in_deg);
}

TEST(MlcmCrossValidation, FoldKeysHoldOutAllGroupsOfAKeyTogether) {
  // the 14 paper groups as 7 "subjects" of two groups each (the two lags at one speed)
  auto gs = paper_groups();
  std::mt19937 rng(9);
  std::normal_distribution<double> nd(0.0, deg2rad(1.0));
  for (auto& g : gs)
    for (Eigen::Index i = 0; i < g.knee_rad.size(); ++i) g.knee_rad(i) += nd(rng);
  std::vector<std::string> keys;
  for (std::size_t i = 0; i < gs.size(); ++i) keys.push_back("s" + std::to_string(i / 2));
  const MlcmCvResult r = cross_validate_mlcm(gs, MlcmRanges{}, {}, &keys);
  std::vector<MlcmGroup> others;  // subject s2 = groups 4 and 5 out
  for (std::size_t j = 0; j < gs.size(); ++j)
    if (keys[j] != "s2") others.push_back(gs[j]);
  const MlcmFitResult direct = fit_mlcm(others, MlcmRanges{});
  for (std::size_t held : {4u, 5u}) {
    EXPECT_LT((r.groups[held].phi - direct.phi).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(r.groups[held].lag_s, mlcm_lag(direct.lag, gs[held].speed_ms, gs[held].period_s), 1e-12);
  }
  // holding out a whole speed is harder than holding out one group: no smaller pooled error
  EXPECT_GE(r.rmse_deg, cross_validate_mlcm(gs, MlcmRanges{}).rmse_deg);
  keys.pop_back();
  test::expect_error<std::invalid_argument>([&] { cross_validate_mlcm(gs, MlcmRanges{}, {}, &keys); },
                                            {"13 fold keys for 14 groups"});
}

// Cross-validation searches each group's lag once and gives the searches to every fold's fit; each
// fold equals, bit for bit, the plain way: fit_mlcm from scratch on the training groups (its own lag
// searches), then the held-out prediction. Leave-one-group-out and by key, lag step dt/4.
TEST(MlcmCrossValidation, ReusedLagSearchesGiveTheFoldsOfFitsFromScratch) {
  auto gs = paper_groups(60);
  std::mt19937 rng(3);
  std::normal_distribution<double> nd(0.0, deg2rad(1.0));
  for (auto& g : gs)
    for (Eigen::Index i = 0; i < g.knee_rad.size(); ++i) g.knee_rad(i) += nd(rng);
  MlcmFitOptions o;
  o.lag_subdivisions = 4;
  std::vector<std::string> keys;
  for (std::size_t i = 0; i < gs.size(); ++i) keys.push_back("s" + std::to_string((i * 5) % 7));  // interleaved
  const std::vector<std::string>* none = nullptr;
  for (const std::vector<std::string>* k : {none, static_cast<const std::vector<std::string>*>(&keys)}) {
    std::vector<std::size_t> progress;
    o.progress = [&](std::size_t done, std::size_t total) { progress.push_back(total - done); };
    const MlcmCvResult r = cross_validate_mlcm(gs, MlcmRanges{}, o, k);
    const std::size_t folds = k ? 7 : gs.size();
    ASSERT_EQ(progress.size(), gs.size() + folds);
    EXPECT_EQ(progress.back(), 0u);
    double se = 0;
    std::size_t n = 0;
    for (std::size_t held = 0; held < gs.size(); ++held) {
      std::vector<MlcmGroup> train;
      for (std::size_t j = 0; j < gs.size(); ++j)
        if (k ? keys[j] != keys[held] : j != held) train.push_back(gs[j]);
      MlcmFitOptions plain = o;
      plain.progress = nullptr;
      const MlcmFitResult f = fit_mlcm(train, MlcmRanges{}, plain);
      const MlcmHeldOutGroup& h = r.groups[held];
      EXPECT_EQ(h.label, gs[held].label);
      EXPECT_EQ(h.phi, f.phi) << held;
      EXPECT_EQ(h.lag.a0, f.lag.a0) << held;
      EXPECT_EQ(h.lag.a1, f.lag.a1) << held;
      EXPECT_EQ(h.lag_s, mlcm_lag(f.lag, gs[held].speed_ms, gs[held].period_s)) << held;
      EXPECT_EQ(h.predicted_knee_rad, mlcm_predict_knee(f.mapping, f.lag, gs[held])) << held;
      se += (h.predicted_knee_rad - gs[held].knee_rad).squaredNorm();
      n += static_cast<std::size_t>(gs[held].knee_rad.size());
    }
    EXPECT_EQ(r.rmse_deg, rad2deg(std::sqrt(se / static_cast<double>(n))));
  }
}

TEST(MlcmCrossValidation, GivenLagSearchesMustMatchTheGroups) {
  const auto gs = paper_groups();
  std::vector<MlcmLagSearch> s;
  for (const auto& g : gs) s.push_back(search_lag(g, MlcmRanges{}));
  MlcmFitOptions o;
  o.lag_searches = &s;
  const MlcmFitResult given = fit_mlcm(gs, MlcmRanges{}, o);
  EXPECT_EQ(given.phi, fit_mlcm(gs, MlcmRanges{}).phi);
  s.pop_back();
  test::expect_error<std::invalid_argument>([&] { fit_mlcm(gs, MlcmRanges{}, o); }, {"13 lag searches for 14 groups"});
  s.push_back(search_lag(gs.back(), MlcmRanges{}, 2));
  test::expect_error<std::invalid_argument>([&] { fit_mlcm(gs, MlcmRanges{}, o); },
                                            {"group '13'", "lag search", "200 candidate lags", "100"});
}

TEST(MlcmCrossValidation, RejectsTooFewGroups) {
  auto gs = paper_groups();
  gs.resize(3);
  test::expect_error<std::invalid_argument>([&] { cross_validate_mlcm(gs, MlcmRanges{}); }, {"at least 4 groups"});
}

// Optional: the 15 Moissenet 2019 speeds (docs/training.md gives the command and the numbers).
TEST(MlcmCrossValidationSharedData, Moissenet15SpeedsLeaveOneSpeedOut) {
  TANDEM_REQUIRE_SHARED(csv, "moissenet2019_speed_patterns/speed_patterns.csv");
  const auto gs = io::read_mlcm_groups(csv, test::moissenet_columns());
  const MlcmCvResult r = cross_validate_mlcm(gs, MlcmRanges{});
  const MlcmFitResult all = fit_mlcm(gs, MlcmRanges{});
  std::printf("[ MLCM LOGO ] Moissenet 15 speeds, lag step dt: cross-validated knee RMSE %.2f deg (interior %.2f), "
              "in-sample %.2f deg\n",
              r.rmse_deg, r.rmse_deg_interior, all.rmse_deg);
  EXPECT_GT(r.rmse_deg, all.rmse_deg);
  EXPECT_LT(r.rmse_deg, 5.0);
  for (const auto& g : r.groups) EXPECT_GT(g.correlation, 0.9) << g.label;
}

}  // namespace
}  // namespace tandem::fit
