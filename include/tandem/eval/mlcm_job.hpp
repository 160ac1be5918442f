// One fit of MLCM as `tandem fit mlcm` runs it (docs/training.md): resolve the files, read the
// training groups (a long-format CSV, or one group per whole stride and side of C3D marker trials),
// train (mlcm_training.hpp: train_mlcm, the template's Eq. 9 when the fitted one is refused),
// optionally cross-validate (fit::cross_validate_mlcm: leave one group, file or subject out), and
// optionally write the parameter file. The job turns the result into JSON (what `tandem fit mlcm
// --json` prints).
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/eval/mlcm_training.hpp"
#include "tandem/fit/cross_validation.hpp"

namespace tandem::eval {

struct MlcmFitJob {
  std::string input;                ///< long-format CSV, one row per sample (or c3d)
  std::vector<std::string> c3d;     ///< C3D marker trials: one group per whole stride and side (or input)
  std::vector<std::string> leg_markers, side_prefixes, pelvis_markers;  ///< the C3D marker set; empty: ISB defaults
  double max_marker_gap_s = 0.1;  ///< C3D marker gaps inside the record up to this long are filled (io::SagittalMarkerSet)
  int samples_per_stride = 100;     ///< with c3d: uniform samples per stride, 10..10000
  // the columns of `input` (io::MlcmGroupColumns); every one named, nothing guessed
  std::string group_column, speed_column, froude_column, period_column, phase_column, hip_column, knee_column;
  std::string speed_unit = "m/s";   ///< of speed_column: m/s | km/h
  double leg_length = 0;            ///< m, for froude_column
  std::vector<double> period_table; ///< s, one per group in ascending order of the group value
  double period = 0;                ///< s, one period for every group (0: period_column or period_table)
  bool negate_hip = false, negate_knee = false;
  std::vector<double> hip_range_deg;   ///< Eq. 2 range MIN,MAX; empty: the training hip angles'
  std::vector<double> knee_range_deg;  ///< Eq. 3 range MIN,MAX; empty: the template's
  std::string template_file = "preset:mlcm/lv2024_subject1";  ///< gives every untrained field
  std::string hip_angle_def;        ///< hip_joint | thigh_inclination; needed with c3d and with output
  int lag_subdivisions = 1;         ///< candidate lags per sample interval, 1..100
  bool no_lag_model = false;        ///< keep the template's A0..A2
  bool cv = false;                  ///< also cross-validate
  std::string cv_by = "group";      ///< folds of cv: group | file | subject (file and subject: c3d only)
  std::string output;               ///< parameter file to write ("": none)
  bool force = false;               ///< replace an existing output
  std::string name = "mlcm_fit";    ///< "name" of the written file
  std::string data_root;  ///< folder of the bundled params/ and data/ (preset: and data: names)
  /// Progress of the two long stages, "lag search" (per group) and "leave-one-group-out" (per fold):
  /// done of total. Empty: none.
  std::function<void(const std::string& stage, std::size_t done, std::size_t total)> progress;

  /// A file argument resolved under data_root (io::resolve_input); an unknown preset is an
  /// io::OptionError listing the presets. "" stays "".
  std::string resolve(const std::string& spec) const;
};

struct MlcmFitJobResult {
  // the job's options as given (the JSON and the report repeat them)
  std::vector<std::string> c3d;
  std::string template_file, output, cv_by, hip_angle_def;
  int lag_subdivisions = 1;
  bool no_lag_model = false;
  bool hip_range_given = false;    ///< hip_range_deg given (else the training hip angles')

  std::string input;               ///< what was read: the CSV as given, or "<n> C3D file(s) (marker strides, <def>)"
  std::size_t groups = 0;          ///< training groups
  std::vector<std::string> notes;  ///< strides refused, marker frames trimmed, Eq. 9 replaced by the template's
  MlcmParams<double> template_params;  ///< the template with hip_range_deg / knee_range_deg applied
  MlcmTrainingResult trained;      ///< the fit and the parameters written
  fit::MlcmRanges ranges;          ///< the normalisation ranges of the trained parameters
  bool cross_validated = false;    ///< cv given
  fit::MlcmCvResult cross_validation;
  std::string source;              ///< the written file's "source"
  double seconds = 0;              ///< wall time (reading, fitting, cross-validating; not writing)
  nlohmann::json to_json() const;
};

/// Runs the fit. Throws io::OptionError (bad options, named as the command line spells them),
/// io::DataError or io::ParamError (bad files) with a one-line message; an existing output (without
/// force) or an output that names an input is refused before anything is read.
MlcmFitJobResult run_mlcm_fit_job(const MlcmFitJob& job);

}  // namespace tandem::eval
