// One fit of CLME as `tandem fit clme` runs it (docs/training.md): resolve the trials (a manifest, or
// trial files with a subject and a column map each), read them in the sound -> prosthetic
// direction(s) of the prosthetic side, train (clme_training.hpp: train_clme, the BLUE of Eq. 2-6 and
// the Kalman noise from the residuals), score in sample and leave-one-subject-out, and optionally
// write the parameter file. The job turns the result into JSON (what `tandem fit clme --json` prints).
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/eval/clme_training.hpp"

namespace tandem::eval {

struct ClmeFitJob {
  std::string manifest;       ///< JSON manifest of the trials (or trials)
  std::string manifest_base;  ///< folder of the manifest's trial files (overrides its "base")
  std::vector<std::string> trials;    ///< trial files (.csv/.txt, .mot/.sto, .c3d) (or manifest)
  std::vector<std::string> subjects;  ///< subject of each of `trials`, or one for all
  std::vector<std::string> maps;      ///< column map of each of `trials`, or one for all
  std::string prosthetic_side;  ///< left | right | both; "": the manifest's, else right
  std::string activity;         ///< label written to the file; "": the manifest's, else level
  std::string template_file = "preset:clme/vallery2009_level";  ///< gives every untrained field
  double process_noise_deg = 0;   ///< Kalman q, deg^2/s^3 (0: the template's)
  double velocity_cutoff_hz = 0;  ///< low-pass before differentiating the angles (0: none)
  bool no_cv = false;             ///< skip leave-one-subject-out
  std::string output;             ///< parameter file to write ("": none)
  bool force = false;             ///< replace an existing output
  std::string name = "clme_fit";  ///< "name" of the written file
  std::string data_root;  ///< folder of the bundled params/ and data/ (preset: and data: names)
  /// Progress of the two long stages, "reading trials" (per trial) and "leave-one-subject-out" (per
  /// fold): done of total. Empty: none.
  std::function<void(const std::string& stage, std::size_t done, std::size_t total)> progress;

  /// A file argument resolved under data_root (io::resolve_input); an unknown preset is an
  /// io::OptionError listing the presets. "" stays "".
  std::string resolve(const std::string& spec) const;
};

struct ClmeFitJobResult {
  // the job's options as given (the JSON and the report repeat them)
  std::string template_file, output;
  bool no_cv = false;
  double process_noise_deg = 0;

  std::size_t trials = 0;        ///< trial files read
  std::size_t directions = 0;    ///< sound -> prosthetic directions trained (trials x sides)
  std::string prosthetic_side;   ///< as used (the option, the manifest's, or right)
  std::string activity;          ///< as written (the option, the manifest's, or level)
  ClmeTrainingResult training;   ///< the fit, the parameters written, the scores
  std::string source;            ///< the written file's "source"
  double seconds = 0;            ///< wall time (reading, fitting, scoring, writing)
  nlohmann::json to_json() const;
};

/// Runs the fit. Throws io::OptionError (bad options, named as the command line spells them),
/// io::DataError or io::ParamError (bad files) with a one-line message; an existing output (without
/// force) or an output that names an input is refused before any trial is read.
ClmeFitJobResult run_clme_fit_job(const ClmeFitJob& job);

}  // namespace tandem::eval
