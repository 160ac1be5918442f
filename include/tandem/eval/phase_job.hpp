// One fit of the phase estimator as `tandem fit phase` runs it (docs/phase.md): resolve the files,
// read the C3D marker trials and the other trials once per prosthetic side, fit (phase_training.hpp:
// fit_phase), score the fit in sample and optionally leave-one-subject-out (or -file-out) through
// the real-time step, and optionally write the parameter file. The job turns the result into JSON
// (what `tandem fit phase --json` prints).
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/eval/phase_training.hpp"

namespace tandem::eval {

struct PhaseFitJob {
  std::vector<std::string> c3d;       ///< C3D marker trials (angles from the lateral leg and pelvis markers)
  std::vector<std::string> trials;    ///< other trials (angle CSV, .mot, Plug-in-Gait C3D), read as tandem replay does
  std::vector<std::string> subjects;  ///< subject of each of `trials`, or one for all; empty: file name up to its first '_'
  std::vector<std::string> leg_markers, side_prefixes, pelvis_markers;  ///< the C3D marker set; empty: ISB defaults
  double max_marker_gap_s = 0.1;  ///< C3D marker gaps inside the record up to this long are filled (io::SagittalMarkerSet)
  std::string prosthetic_side = "both";             ///< left | right | both (each trial once per side)
  std::string hip_angle_def = "thigh_inclination";  ///< thigh_inclination | hip_joint; written to the file
  std::string template_file = "preset:phase/schreiber2019";  ///< gives every untrained field
  int harmonics = 4;                                ///< of the knee model, 1..kPhaseMaxHarmonics
  bool no_load_cell = false;                        ///< train for a device without a load cell
  bool no_toe_off = false;                          ///< align the phase at heel strikes only
  bool cv = false;                                  ///< also cross-validate
  std::string cv_by = "subject";                    ///< folds of cv: subject | file
  std::string output;                               ///< parameter file to write ("": none)
  bool force = false;                               ///< replace an existing output
  std::string name = "phase_fit";                   ///< "name" of the written file
  std::string data_source;                          ///< appended to the file's "source"
  std::string data_root;  ///< folder of the bundled params/ and data/ (preset: and data: names)
  /// Progress of the two long stages, "reading trials" (per file) and "leave-one-<cv_by>-out" (per
  /// fold): done of total. Empty: none.
  std::function<void(const std::string& stage, std::size_t done, std::size_t total)> progress;

  /// A file argument resolved under data_root (io::resolve_input); an unknown preset is an
  /// io::OptionError listing the presets. "" stays "".
  std::string resolve(const std::string& spec) const;
};

struct PhaseFitJobResult {
  // the job's options as given (the JSON repeats them)
  std::vector<std::string> c3d, trials;
  std::string prosthetic_side, hip_angle_def, template_file, output, cv_by;

  std::size_t trial_sides = 0;     ///< prosthetic-side trials fitted (files x sides)
  std::vector<std::string> notes;  ///< trimmed marker frames, a --cv without two folds
  std::string load_cell;           ///< how the phase is aligned ("load cell heel strikes and toe offs", ...)
  std::string source;              ///< the written file's "source"
  PhaseFit fit;
  std::vector<PhaseTrialScores> in_sample_trials;  ///< the fitted parameters replayed over each training trial
  PhaseScores in_sample;                           ///< pooled over them
  bool cross_validated = false;    ///< cv given and at least two folds
  PhaseLosoResult cross_validation;
  double seconds = 0;              ///< wall time (reading, fitting, scoring, writing)
  nlohmann::json to_json() const;
};

/// Runs the fit. Throws io::OptionError (bad options, named as the command line spells them),
/// io::DataError or io::ParamError (bad files) with a one-line message; an existing output (without
/// force) or an output that names an input is refused before anything is read.
PhaseFitJobResult run_phase_fit_job(const PhaseFitJob& job);

}  // namespace tandem::eval
