// The MLCM training pipeline as a library (docs/training.md, docs/evaluation.md), so that `tandem
// eval` trains exactly what `tandem fit mlcm` writes:
//   whole strides (marker trials: fit::mlcm_groups_from_strides; any replay inputs:
//   mlcm_groups_from_inputs) -> fit::fit_mlcm (lag search, Phi, Eq. 9) with the normalisation
//   ranges of a template -> the template's parameters with the fitted mapping and lag (configured).
// Not real-time code: allocates and throws (std::invalid_argument, io::DataError).
#pragma once

#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "tandem/core/mlcm.hpp"
#include "tandem/eval/replay.hpp"
#include "tandem/fit/gait.hpp"
#include "tandem/fit/mlcm_fit.hpp"
#include "tandem/io/markers.hpp"

namespace tandem::eval {

/// The marker set of `--leg-markers HIP,KNEE,ANKLE --side-prefixes L,R --pelvis-markers
/// LASIS,RASIS,LPSIS,RPSIS --max-marker-gap S` (each list empty: the ISB defaults of
/// io::SagittalMarkerSet). std::invalid_argument naming the option when a list has the wrong length
/// or an empty name, or the gap is negative or not finite.
io::SagittalMarkerSet sagittal_marker_set(const std::vector<std::string>& leg_markers,
                                          const std::vector<std::string>& side_prefixes,
                                          const std::vector<std::string>& pelvis_markers, double max_gap_s = 0.1);

/// The subject key of a marker trial: its file name up to the first '_' ("2014001_C4_05.c3d" ->
/// "2014001"), as `fit mlcm --cv-by subject`; the whole stem when there is no '_'.
std::string c3d_subject_key(const std::string& path);

/// The normalisation ranges (Eq. 2, 3) of a parameter set.
fit::MlcmRanges mlcm_ranges(const MlcmParams<double>& p);

/// The whole strides of the prosthetic side of `in` (heel strike to the next heel strike of that
/// side from in.events, both inside the record, accepted by `limits`), in time order. Strides that
/// are refused are described in `rejected` (if given) with `label` as prefix.
std::vector<fit::GaitCycle> whole_strides(const ReplayInputs& in, const fit::CycleLimits& limits = {},
                                          std::vector<std::string>* rejected = nullptr,
                                          const std::string& label = "");

/// One MLCM training group per stride of `strides` (whole_strides of `in`): hip = in.thigh (the MLCM
/// hip input of the inputs' hip_angle_def), knee = in.knee, both resampled to `samples_per_stride`
/// points from the heel strike up to (not including) the next; period = the stride's duration;
/// speed = the least-squares slope of in.progression over the stride's samples (as
/// fit::mlcm_groups_from_strides), else in.reference_speed. A stride without a speed is refused (in
/// `rejected`). Labels "<label>:<L|R><n>".
std::vector<fit::MlcmGroup> mlcm_groups_from_inputs(const ReplayInputs& in, const std::vector<fit::GaitCycle>& strides,
                                                    const std::string& label, int samples_per_stride = 100,
                                                    std::vector<std::string>* rejected = nullptr);

/// The template `base` with the fit's mapping (Phi and ranges), lag model (A0..A2) and speed range
/// (gait.speed_min/max: the training groups' slowest and fastest speeds inside the template's range, when they
/// differ), configured.
/// std::invalid_argument naming the field when the result is not a valid parameter set.
MlcmParams<double> mlcm_params_from_fit(const MlcmParams<double>& base, const fit::MlcmFitResult& r);

struct MlcmTrainingOptions {
  int lag_subdivisions = 1;        ///< fit::MlcmFitOptions::lag_subdivisions
  bool fit_lag_model = true;       ///< fit Eq. 9 (else the template's A0..A2)
  /// When the fitted Eq. 9 gives parameters that do not configure (e.g. a lag <= 0 somewhere in the
  /// speed and period ranges), use the template's A0..A2 and say so in MlcmTrainingResult::notes
  /// (false: std::invalid_argument).
  bool lag_fallback_to_template = false;
  /// The hip normalisation range of Eq. 2 (mapping.hip_range) from the training groups' smallest and
  /// largest hip angle, as the paper defines it (else the template's). The fitted knee mapping is the
  /// same either way (Eq. 2 is affine, the least squares fit is invariant to it); the range is where
  /// the controller holds the hip so that the quadratic is never extrapolated.
  bool hip_range_from_data = true;
  /// fit::MlcmFitOptions::progress (may be empty).
  std::function<void(std::size_t, std::size_t)> progress;
};

struct MlcmTrainingResult {
  fit::MlcmFitResult fit;
  MlcmParams<double> params;       ///< configured
  bool lag_from_template = false;  ///< Eq. 9 not fitted, or refused and replaced (see notes)
  std::vector<std::string> notes;
};

/// fit::fit_mlcm on `groups` with the knee range and lag template of `base` and the hip range of the
/// options, then mlcm_params_from_fit; the leg length of Eq. 11 is the mean of the groups' known leg
/// lengths (the template's when none is known).
MlcmTrainingResult train_mlcm(const std::vector<fit::MlcmGroup>& groups, const MlcmParams<double>& base,
                              const MlcmTrainingOptions& options = {});

}  // namespace tandem::eval
