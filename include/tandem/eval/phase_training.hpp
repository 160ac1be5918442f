// The training pipeline of the phase estimator behind `tandem fit phase` (docs/phase.md, "Training"),
// as a library so that tests and `tandem eval` run exactly what the command runs:
//   recorded trials (eval::ReplayInputs: prosthetic-side thigh, knee, load and heel strikes)
//   -> pass 1: the real-time estimator's own filtered thigh velocity -> thigh centre, velocity scale,
//      amplitude and the stride period prior, over the whole strides of the trials
//   -> pass 2: its portrait angle psi against the phase from the heel strikes -> the offset and
//      variance maps (Fourier least squares), and the mean phase at the load cell's heel strikes and
//      toe offs
//   -> pass 3: its output phase and portrait (x, y) against the measured knee -> the knee model
//      (Fourier least squares with thigh-dependent coefficients) and its clamp ranges
//   -> a configured parameter set; every untrained field comes from a template (`base`).
// Scoring replays a parameter set through the real step() (make_samples / replay_samples, the replay
// code path) and scores whole strides of the prosthetic side only; samples flagged kFaultNotReady
// are excluded and counted. Leave-one-subject-out fits on the other subjects and scores the held-out
// one. Not real-time code: allocates and throws (std::invalid_argument naming the problem).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "tandem/core/phase.hpp"
#include "tandem/eval/replay.hpp"

namespace tandem::eval {

struct PhaseTrainingOptions {
  int knee_harmonics = 4;     ///< harmonics of each term of the knee model
  int map_harmonics = 4;      ///< harmonics of the offset and variance maps
  double ridge = 1e-4;        ///< ridge penalty (x samples) on the non-constant coefficients
  double range_margin = 0.1;  ///< the knee model's x and y clamp ranges: training range +- this fraction
};

/// What a fit saw (for the report).
struct PhaseFitReport {
  std::size_t trials = 0, strides = 0;
  std::size_t map_samples = 0;    ///< pass 2: whole-stride samples with a portrait angle
  std::size_t knee_samples = 0;   ///< pass 3: whole-stride samples the knee model was fitted on
  std::size_t heel_strikes = 0;   ///< load-cell heel strikes matched to a recorded heel strike
  std::size_t toe_offs = 0;       ///< load-cell toe offs inside whole strides
  double period_mean_s = 0, period_sd_s = 0;
  double map_rmse_cycles = 0;     ///< RMS of phase - (psi + offset(psi)) over the map samples
  double knee_rmse_deg = 0;       ///< in-sample RMS of the knee model at the estimator's phase
};

struct PhaseFit {
  PhaseParams<double> params;  ///< configured
  PhaseFitReport report;
};

/// Trains on `trials` (each its own prosthetic side; at least one whole stride in all). `base` gives
/// every untrained field (and must configure). std::invalid_argument when there are no whole strides,
/// too few samples for the series, or the result does not configure (the message names the field).
PhaseFit fit_phase(const std::vector<const ReplayInputs*>& trials, const PhaseParams<double>& base,
                   const PhaseTrainingOptions& options = {});
PhaseFit fit_phase(const std::vector<ReplayInputs>& trials, const PhaseParams<double>& base,
                   const PhaseTrainingOptions& options = {});

/// Knee errors over whole strides of the prosthetic side, samples flagged not ready excluded.
struct PhaseScores {
  double rmse_angle_deg = 0, rmse_velocity_degps = 0, r_angle = 0;
  std::size_t samples = 0;            ///< scored samples
  std::size_t samples_not_ready = 0;  ///< whole-stride samples flagged kFaultNotReady (not scored)
  std::size_t samples_faulty = 0;     ///< scored samples with any other fault bit
  std::size_t strides = 0;
  // sums for pooling
  double se_angle = 0, se_velocity = 0, sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
  void add(const PhaseScores& o);     ///< pools o into this (recomputes the figures)
};

struct PhaseTrialScores {
  std::string source, subject;
  char prosthetic_side = 'L';
  PhaseScores scores;
  double gait_phase_rmse = 0;  ///< cycles, output phase against the phase from the heel strikes
};

/// Replays `p` over the trial through PhaseController<double>::step() and scores it.
PhaseTrialScores score_phase_trial(const PhaseParams<double>& p, const ReplayInputs& in, const std::string& subject = "");

struct PhaseSubjectScores {
  std::string subject;
  PhaseScores scores;  ///< pooled over the subject's trials
  PhaseFitReport fit;  ///< the fold's fit (on the other subjects)
};

struct PhaseLosoResult {
  std::vector<PhaseTrialScores> trials;      ///< each scored by the fold that held its subject out
  std::vector<PhaseSubjectScores> subjects;  ///< in the order of first appearance
  double mean_rmse_angle_deg = 0;            ///< mean over subjects of the per-subject RMSE
  double mean_rmse_velocity_degps = 0;
  PhaseScores pooled;                        ///< over every held-out sample
};

/// Leave-one-key-out (keys: one per trial, e.g. the subject): for every key, fit_phase on the trials
/// of the other keys and score the key's trials. std::invalid_argument if keys and trials differ in
/// number or there are fewer than 2 keys. `progress(done, total)` after each fold (may be empty).
PhaseLosoResult loso_phase(const std::vector<ReplayInputs>& trials, const std::vector<std::string>& keys,
                           const PhaseParams<double>& base, const PhaseTrainingOptions& options = {},
                           const std::function<void(std::size_t, std::size_t)>& progress = {});

}  // namespace tandem::eval
