// Cross-validation of the trained mappings (docs/training.md), reusable by the CLI and the tests.
//
// CLME: leave-one-subject-out (LOSO). For every subject s (in order of first appearance), the
// mapping is fitted by fit_clme() (BLUE, Eq. 2-6) on the trials of all other subjects and applied
// (Eq. 1) to the trials of s. The figures are pooled over every held-out sample.
// MLCM: leave-one-group-out (a speed group, or speed x stride mode). For every group g, fit_mlcm()
// (lag search, Phi, Eq. 9) runs on the other groups; g's knee is predicted from its hip as the
// controller would: hip shifted by the Eq. 9 lag of the training fit at g's (v, T), mapped by the
// training Phi (Eq. 1). The group's own knee is never used for its prediction.
// Not real-time code: allocates, throws std::invalid_argument naming the problem.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "tandem/fit/clme_fit.hpp"
#include "tandem/fit/mlcm_fit.hpp"

namespace tandem::fit {

/// Sizes of a CLME regression (clme.hpp layout). Default: the paper's Eq. 7 (sound hip and knee
/// angles and velocities in, prosthetic knee angle and velocity out).
struct ClmeLayout {
  int n_human = 2;
  int input_order = 2;
  int n_prosthetic = 1;
  int output_order = 2;
};

/// One trial prepared for CLME: rows are samples, SI, clme.hpp column layout.
struct ClmeTrialData {
  std::string name;     ///< for reports (file and direction)
  std::string subject;  ///< the unit of leave-one-subject-out
  Eigen::VectorXd t;    ///< s, strictly increasing
  Eigen::MatrixXd H;    ///< N x (input_order * n_human)
  Eigen::MatrixXd P;    ///< N x (output_order * n_prosthetic)
};

/// Stacks the rows of the trials listed in `which` (all trials when `which` is empty).
void stack_clme_trials(const std::vector<ClmeTrialData>& trials, const std::vector<std::size_t>& which,
                       Eigen::MatrixXd& H, Eigen::MatrixXd& P);

/// fit_clme() on the stacked rows of the listed trials (all when `which` is empty).
ClmeFitResult fit_clme_trials(const std::vector<ClmeTrialData>& trials, const ClmeLayout& layout,
                              const std::vector<std::size_t>& which = {});

/// Distinct subjects in order of first appearance.
std::vector<std::string> subjects_of(const std::vector<ClmeTrialData>& trials);

/// Pooled fit figures of a prediction against the truth, per output column (SI).
struct PredictionScores {
  Eigen::VectorXd rmse;         ///< root mean square of prediction - truth
  Eigen::VectorXd correlation;  ///< Pearson r of prediction and truth
  std::size_t samples = 0;
};
/// Scores of `pred` against `truth` (same shape; columns scored separately).
PredictionScores score_prediction(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& truth);

struct ClmeLosoFold {
  std::string subject;              ///< held out
  std::vector<std::size_t> train;   ///< trial indices of the other subjects
  std::vector<std::size_t> test;    ///< trial indices of `subject`
  ClmeFitResult fit;                ///< fitted on `train` only
  std::vector<Eigen::MatrixXd> predicted;  ///< Eq. 1 on each test trial (same order as `test`)
  PredictionScores scores;          ///< of the held-out subject's samples
};

struct ClmeLosoResult {
  std::vector<ClmeLosoFold> folds;  ///< one per subject, in subjects_of() order
  PredictionScores scores;          ///< pooled over every held-out sample of every fold
};

/// Leave-one-subject-out. At least 2 subjects. `progress(done, total)` after each fold (may be empty).
ClmeLosoResult loso_clme(const std::vector<ClmeTrialData>& trials, const ClmeLayout& layout,
                         const std::function<void(std::size_t, std::size_t)>& progress = {});

// ---- MLCM ----------------------------------------------------------------------------------

/// The knee of `g` predicted by a mapping and a lag: knee(t_i) = Eq. 1 at g's speed applied to the
/// hip at t_i - tau (cyclic, linear interpolation), tau = Eq. 9 at g's (v, T). rad.
Eigen::VectorXd mlcm_predict_knee(const MlcmMapping<double>& mapping, const MlcmLagParams<double>& lag,
                                  const MlcmGroup& g);

struct MlcmHeldOutGroup {
  std::string label;
  double speed_ms = 0, period_s = 0;
  double lag_s = 0;                 ///< Eq. 9 of the training fit at (v, T): the lag used
  double rmse_deg = 0;              ///< held-out knee RMSE
  double correlation = 0;           ///< r(predicted, measured knee)
  Eigen::Matrix<double, 6, 1> phi;  ///< Phi of the training fit (SI, B1m per m/s)
  MlcmLagParams<double> lag;        ///< A0..A2 of the training fit (or the template's)
  Eigen::VectorXd predicted_knee_rad;
};

struct MlcmCvResult {
  std::vector<MlcmHeldOutGroup> groups;  ///< in input order
  double rmse_deg = 0;                   ///< pooled over all held-out samples
  double rmse_deg_interior = 0;          ///< pooled over the groups whose speed is neither the lowest nor the highest
};

/// Leave-one-group-out. At least 4 groups (each training set needs 3, with 2 speeds, and, to fit
/// Eq. 9, 2 periods); `options` as for fit_mlcm. With `fold_keys` (one per group), all groups
/// sharing a key are held out together, e.g. the subject, for leave-one-subject-out; each distinct
/// key is one fit. Each group's lag is searched once and every fold that trains on the group reuses
/// the search (MlcmFitOptions::lag_searches), so a fold re-solves Phi and Eq. 9 only; only one
/// fold's fit is held at a time. The progress callback is called after each group's lag search and
/// after each fold: (done, groups + folds).
MlcmCvResult cross_validate_mlcm(const std::vector<MlcmGroup>& groups, const MlcmRanges& ranges,
                                 const MlcmFitOptions& options = {}, const std::vector<std::string>* fold_keys = nullptr);

}  // namespace tandem::fit
