// The CLME training pipeline behind `tandem fit clme` (docs/training.md), as a library so that the
// tests run exactly what the command runs:
//   recorded trials (any reader, through a column map) -> ClmeTrialData (sound hip and knee angles
//   and velocities in, the prosthetic-side knee angle and velocity out, SI) -> fit_clme (BLUE,
//   Eq. 2-6) on all trials -> parameter set (K, k, statistics; Kalman measurement noise R = the
//   residual covariance; every other field from a template) -> in-sample report (raw Eq. 1 and the
//   Kalman-filtered output of the real-time core, run_clme_offline) -> leave-one-subject-out
//   report (fit on the other subjects, the same two outputs on the held-out one) -> the file,
//   written only after it has been validated and re-read by load_clme.
// Not real-time code: allocates and throws (std::invalid_argument, io::DataError, io::ParamError).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "tandem/core/clme.hpp"
#include "tandem/eval/replay.hpp"
#include "tandem/fit/cross_validation.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/trial.hpp"

namespace tandem::eval {

/// The legs a training or benchmark run uses as the prosthetic one: left, right, or both (each
/// trial is used twice: left knee from the right leg, and the right knee from the left leg; for
/// able-bodied training data).
enum class ProstheticSide { kLeft, kRight, kBoth };
/// io::parse_side's spellings (left, l, right, r, any case) or "both" (any case);
/// std::invalid_argument naming the accepted values otherwise.
ProstheticSide parse_prosthetic_side(const std::string& s);
/// The legs of a selection, in the order left, right.
std::vector<io::Side> sides_of(ProstheticSide s);
/// kNone for kBoth (a file fitted on both legs records "any").
io::Side single_side(ProstheticSide s);

/// The CLME rows of one trial: inputs (sound hip angle, sound knee angle, their velocities), outputs
/// (prosthetic knee angle, velocity). Velocities: the trial's own velocity channels where the map
/// provides them, else fit::angular_velocity(t, angle, velocity_cutoff_hz) (0: plain central
/// difference). One ClmeTrialData per direction (two for kBoth). io::DataError naming the file if a
/// channel is missing.
std::vector<fit::ClmeTrialData> clme_trial_data(const io::Trial& trial, const std::string& subject,
                                                const std::string& name, ProstheticSide side,
                                                double velocity_cutoff_hz = 0);

/// The CLME rows of replay inputs (the same signals a replay feeds the controller): inputs sound hip,
/// sound knee and their velocities, outputs the prosthetic knee angle and velocity.
fit::ClmeTrialData clme_trial_data(const ReplayInputs& in, const std::string& subject, const std::string& name);

/// Error figures of the prosthetic knee (prosthetic joint 0), pooled over samples.
struct ClmeScores {
  double rmse_angle_deg = 0, rmse_velocity_degps = 0;
  double r_angle = 0, r_velocity = 0;
  std::size_t samples = 0;
  std::size_t samples_with_faults = 0;  ///< Kalman runs only: samples whose estimate carried fault bits
};

struct ClmeTrialScores {
  std::string name, subject;
  ClmeScores raw, kalman;
};

/// The template with the fit's K, k, statistics and R (residual covariance per prosthetic joint),
/// and, where the template filters with the velocity offset, the velocity prior's sd from the
/// training knee velocity's sd (std_p) and no start blend (start_blend_s 0: a fitted mapping's offset
/// is its training subjects'; leave one subject out the template's blend costs its Kalman output 0.14
/// deg); configured. std::invalid_argument naming the problem if the result is not a valid parameter set
/// (e.g. a layout that differs from the template's, or an R that is not positive definite).
ClmeParams<double> clme_params_from_fit(const ClmeParams<double>& base, const fit::ClmeFitResult& f);

/// Raw (Eq. 1) and Kalman-filtered (run_clme_offline, the real-time step) scores of `p` on trials.
ClmeTrialScores score_clme_trial(const ClmeParams<double>& p, const fit::ClmeTrialData& t);
void score_clme_trials(const ClmeParams<double>& p, const std::vector<fit::ClmeTrialData>& trials,
                       const std::vector<std::size_t>& which, ClmeScores& raw, ClmeScores& kalman,
                       std::vector<ClmeTrialScores>* per_trial = nullptr);

struct ClmeTrainingOptions {
  double process_noise = 0;          ///< Kalman q, SI (rad^2/s^3); 0: keep the template's
  bool cross_validate = true;        ///< leave-one-subject-out when there are >= 2 subjects
  std::function<void(std::size_t, std::size_t)> progress;  ///< per cross-validation fold
};

struct ClmeTrainingResult {
  fit::ClmeFitResult fit;            ///< on all trials
  ClmeParams<double> params;         ///< the parameter set to write
  std::vector<std::string> subjects;
  ClmeScores in_sample_raw, in_sample_kalman;
  std::vector<ClmeTrialScores> in_sample_trials;
  bool cross_validated = false;
  fit::ClmeLosoResult loso;          ///< folds: fits on the other subjects
  ClmeScores cv_raw, cv_kalman;      ///< pooled over every held-out sample
  std::vector<ClmeTrialScores> cv_trials;  ///< each trial scored by the fold that held it out
};

/// The layout of `base` must be the trials' (clme_trial_data: 2 human joints, 1 prosthetic, orders 2).
ClmeTrainingResult train_clme(const std::vector<fit::ClmeTrialData>& trials, const ClmeParams<double>& base,
                              const ClmeTrainingOptions& options = {});

/// Writes `p` with save_clme, but safely: validated (configure) first, written to a temporary file in
/// the target's folder, re-read by load_clme<double> and load_clme<float>, then renamed over `path`.
/// On any error the temporary file is removed and `path` is untouched.
void write_clme_params(const std::string& path, const ClmeParams<double>& p, const io::ClmeFileMeta& meta);

}  // namespace tandem::eval
