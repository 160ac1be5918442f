#include "tandem/fit/cross_validation.hpp"

#include <algorithm>
#include <map>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tandem::fit {

namespace {
[[noreturn]] void fail(const std::string& msg) { throw std::invalid_argument(msg); }

std::vector<std::size_t> all_indices(std::size_t n) {
  std::vector<std::size_t> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = i;
  return v;
}
}  // namespace

void stack_clme_trials(const std::vector<ClmeTrialData>& trials, const std::vector<std::size_t>& which,
                       Eigen::MatrixXd& H, Eigen::MatrixXd& P) {
  const std::vector<std::size_t> idx = which.empty() ? all_indices(trials.size()) : which;
  if (idx.empty()) fail("stack_clme_trials: no trials");
  Eigen::Index n = 0;
  for (std::size_t i : idx) {
    if (i >= trials.size()) fail("stack_clme_trials: trial index " + std::to_string(i) + " out of range");
    const ClmeTrialData& t = trials[i];
    if (t.H.rows() != t.P.rows() || t.H.rows() != t.t.size())
      fail("trial '" + t.name + "': time, human and prosthetic data have different lengths");
    if (t.H.cols() != trials[idx[0]].H.cols() || t.P.cols() != trials[idx[0]].P.cols())
      fail("trial '" + t.name + "': column count differs from trial '" + trials[idx[0]].name + "'");
    n += t.H.rows();
  }
  H.resize(n, trials[idx[0]].H.cols());
  P.resize(n, trials[idx[0]].P.cols());
  n = 0;
  for (std::size_t i : idx) {
    H.middleRows(n, trials[i].H.rows()) = trials[i].H;
    P.middleRows(n, trials[i].P.rows()) = trials[i].P;
    n += trials[i].H.rows();
  }
}

ClmeFitResult fit_clme_trials(const std::vector<ClmeTrialData>& trials, const ClmeLayout& layout,
                              const std::vector<std::size_t>& which) {
  Eigen::MatrixXd H, P;
  stack_clme_trials(trials, which, H, P);
  return fit_clme(H, P, layout.n_human, layout.input_order, layout.n_prosthetic, layout.output_order);
}

std::vector<std::string> subjects_of(const std::vector<ClmeTrialData>& trials) {
  std::vector<std::string> s;
  for (const ClmeTrialData& t : trials)
    if (std::find(s.begin(), s.end(), t.subject) == s.end()) s.push_back(t.subject);
  return s;
}

PredictionScores score_prediction(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& truth) {
  if (pred.rows() != truth.rows() || pred.cols() != truth.cols())
    fail("score_prediction: prediction and truth differ in shape");
  if (pred.rows() < 2) fail("score_prediction: fewer than 2 samples");
  PredictionScores s;
  s.samples = static_cast<std::size_t>(pred.rows());
  const double n = static_cast<double>(pred.rows());
  s.rmse = ((pred - truth).colwise().squaredNorm() / n).cwiseSqrt().transpose();
  s.correlation.resize(pred.cols());
  for (Eigen::Index c = 0; c < pred.cols(); ++c) {
    const Eigen::VectorXd a = pred.col(c).array() - pred.col(c).mean();
    const Eigen::VectorXd b = truth.col(c).array() - truth.col(c).mean();
    const double d = std::sqrt(a.squaredNorm() * b.squaredNorm());
    s.correlation(c) = d > 0 ? a.dot(b) / d : 0.0;  // a constant prediction correlates with nothing
  }
  return s;
}

ClmeLosoResult loso_clme(const std::vector<ClmeTrialData>& trials, const ClmeLayout& layout,
                         const std::function<void(std::size_t, std::size_t)>& progress) {
  const std::vector<std::string> subjects = subjects_of(trials);
  if (subjects.size() < 2)
    fail("leave-one-subject-out: needs trials of at least 2 subjects, got " + std::to_string(subjects.size()));
  ClmeLosoResult r;
  std::vector<Eigen::MatrixXd> all_pred, all_truth;
  for (std::size_t s = 0; s < subjects.size(); ++s) {
    ClmeLosoFold f;
    f.subject = subjects[s];
    for (std::size_t i = 0; i < trials.size(); ++i) (trials[i].subject == f.subject ? f.test : f.train).push_back(i);
    try {
      f.fit = fit_clme_trials(trials, layout, f.train);
    } catch (const std::invalid_argument& e) {
      fail("leave-one-subject-out, fold without subject '" + f.subject + "': " + e.what());
    }
    Eigen::MatrixXd Ht, Pt;
    stack_clme_trials(trials, f.test, Ht, Pt);
    for (std::size_t i : f.test) f.predicted.push_back(apply_clme(f.fit.mapping, trials[i].H));
    const Eigen::MatrixXd pred = apply_clme(f.fit.mapping, Ht);
    f.scores = score_prediction(pred, Pt);
    all_pred.push_back(pred);
    all_truth.push_back(Pt);
    r.folds.push_back(std::move(f));
    if (progress) progress(s + 1, subjects.size());
  }
  Eigen::Index n = 0;
  for (const auto& p : all_pred) n += p.rows();
  Eigen::MatrixXd pred(n, all_pred[0].cols()), truth(n, all_pred[0].cols());
  n = 0;
  for (std::size_t i = 0; i < all_pred.size(); ++i) {
    pred.middleRows(n, all_pred[i].rows()) = all_pred[i];
    truth.middleRows(n, all_pred[i].rows()) = all_truth[i];
    n += all_pred[i].rows();
  }
  r.scores = score_prediction(pred, truth);
  return r;
}

// ---- MLCM ----------------------------------------------------------------------------------

Eigen::VectorXd mlcm_predict_knee(const MlcmMapping<double>& mapping, const MlcmLagParams<double>& lag,
                                  const MlcmGroup& g) {
  const Eigen::Index n = g.hip_rad.size();
  if (n < 2 || g.cycles < 1 || n % g.cycles != 0) fail("mlcm_predict_knee: group '" + g.label + "': bad record");
  const double dt = g.period_s / static_cast<double>(n / g.cycles);
  const double tau = mlcm_lag(lag, g.speed_ms, g.period_s);
  const Eigen::VectorXd h = lagged_cyclic(g.hip_rad, tau / dt);
  Eigen::VectorXd k(n);
  for (Eigen::Index i = 0; i < n; ++i) k(i) = mlcm_map(mapping, h(i), g.speed_ms);
  return k;
}

MlcmCvResult cross_validate_mlcm(const std::vector<MlcmGroup>& groups, const MlcmRanges& ranges,
                                 const MlcmFitOptions& options, const std::vector<std::string>* fold_keys) {
  if (groups.size() < 4)
    fail("leave-one-group-out: needs at least 4 groups (3 to train on), got " + std::to_string(groups.size()));
  if (fold_keys && fold_keys->size() != groups.size())
    fail("cross-validation: " + std::to_string(fold_keys->size()) + " fold keys for " + std::to_string(groups.size()) +
         " groups");
  auto key = [&](std::size_t i) { return fold_keys ? (*fold_keys)[i] : std::to_string(i); };
  // The folds in order of first appearance, each with its groups.
  std::vector<std::vector<std::size_t>> folds;
  {
    std::map<std::string, std::size_t> fold_of;
    for (std::size_t i = 0; i < groups.size(); ++i) {
      const auto [it, added] = fold_of.try_emplace(key(i), folds.size());
      if (added) folds.emplace_back();
      folds[it->second].push_back(i);
    }
  }
  const std::size_t total = groups.size() + folds.size();
  std::size_t done = 0;
  // Step 1 of every training fit, the lag search, depends on one group (and the ranges and the lag
  // step) only: it runs once per group here and every fold that trains on the group reuses it, so
  // the folds only re-solve Phi and Eq. 9 (identical results: the same searches, the same fits).
  std::vector<MlcmLagSearch> searches(groups.size());
  for (std::size_t i = 0; i < groups.size(); ++i) {
    try {
      searches[i] = search_lag(groups[i], ranges, options.lag_subdivisions);
    } catch (const std::invalid_argument& e) {
      fail("cross-validation, lag search of group '" + (groups[i].label.empty() ? std::to_string(i) : groups[i].label) +
           "': " + e.what());
    }
    if (options.progress) options.progress(++done, total);
  }
  double vmin = groups[0].speed_ms, vmax = groups[0].speed_ms;
  for (const MlcmGroup& g : groups) {
    vmin = std::min(vmin, g.speed_ms);
    vmax = std::max(vmax, g.speed_ms);
  }
  MlcmCvResult r;
  r.groups.resize(groups.size());
  std::vector<double> se_of(groups.size());
  for (const std::vector<std::size_t>& held : folds) {
    std::vector<MlcmGroup> train;
    std::vector<MlcmLagSearch> train_searches;
    std::size_t next = 0;  // held is ascending
    for (std::size_t j = 0; j < groups.size(); ++j) {
      if (next < held.size() && held[next] == j) {
        ++next;
        continue;
      }
      train.push_back(groups[j]);
      train_searches.push_back(searches[j]);
    }
    MlcmFitOptions fo = options;
    fo.progress = nullptr;
    fo.lag_searches = &train_searches;
    MlcmFitResult f;  // only this fold's fit is held (its residuals are not kept)
    try {
      f = fit_mlcm(train, ranges, fo);
    } catch (const std::invalid_argument& e) {
      const MlcmGroup& g = groups[held.front()];
      fail(std::string(fold_keys ? "leave-one-fold-out, fold without '" + key(held.front()) + "'"
                                 : "leave-one-group-out, fold without group '" + g.label + "'") +
           ": " + e.what());
    }
    for (std::size_t gi : held) {
      const MlcmGroup& g = groups[gi];
      MlcmHeldOutGroup& h = r.groups[gi];
      h.label = g.label;
      h.speed_ms = g.speed_ms;
      h.period_s = g.period_s;
      h.phi = f.phi;
      h.lag = f.lag;
      h.lag_s = mlcm_lag(f.lag, g.speed_ms, g.period_s);
      h.predicted_knee_rad = mlcm_predict_knee(f.mapping, f.lag, g);
      const Eigen::VectorXd e = h.predicted_knee_rad - g.knee_rad;
      h.rmse_deg = rad2deg(std::sqrt(e.squaredNorm() / static_cast<double>(e.size())));
      const Eigen::VectorXd a = h.predicted_knee_rad.array() - h.predicted_knee_rad.mean();
      const Eigen::VectorXd b = g.knee_rad.array() - g.knee_rad.mean();
      const double d = std::sqrt(a.squaredNorm() * b.squaredNorm());
      h.correlation = d > 0 ? a.dot(b) / d : 0.0;
      se_of[gi] = e.squaredNorm();
    }
    if (options.progress) options.progress(++done, total);
  }
  // Pooled in input order (the sums of the per-group loop this replaces, bit for bit).
  double se = 0, se_in = 0;
  std::size_t n = 0, n_in = 0;
  for (std::size_t gi = 0; gi < groups.size(); ++gi) {
    const MlcmGroup& g = groups[gi];
    se += se_of[gi];
    n += static_cast<std::size_t>(g.knee_rad.size());
    if (g.speed_ms > vmin && g.speed_ms < vmax) {
      se_in += se_of[gi];
      n_in += static_cast<std::size_t>(g.knee_rad.size());
    }
  }
  r.rmse_deg = rad2deg(std::sqrt(se / static_cast<double>(n)));
  r.rmse_deg_interior = n_in > 0 ? rad2deg(std::sqrt(se_in / static_cast<double>(n_in))) : 0.0;
  return r;
}

}  // namespace tandem::fit
