// One leave-one-subject-out benchmark as `tandem eval` and `tandem demo` run it (docs/evaluation.md):
// read the trials, build the method list (the standard methods, then fixed parameter files), run
// the folds, and optionally write the HTML page. The engine is benchmark.hpp; the job resolves
// paths and options and turns the result into JSON (what `tandem eval --json` prints).
#pragma once

#include <cstddef>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/eval/benchmark.hpp"
#include "tandem/eval/benchmark_report.hpp"

namespace tandem::eval {

struct EvalJob {
  std::vector<std::string> manifests, c3d;
  std::string manifest_base;  ///< folder of the manifests' trial files (--manifest-base)
  std::vector<std::string> leg_markers, side_prefixes, pelvis_markers;  ///< empty: ISB defaults
  double max_marker_gap_s = 0.1;  ///< C3D marker gaps inside the record up to this long are filled (io::SagittalMarkerSet)
  std::string prosthetic_side;          ///< left | right | both | "" (manifest's, else both)
  std::string hip_angle_def = "thigh_inclination";  ///< MLCM hip input (and the fitted MLCM's)
  double velocity_cutoff_hz = 0;
  std::vector<std::string> methods;     ///< standard method ids; empty: all
  std::vector<std::string> params;      ///< fixed parameter files, scored without fitting
  std::string clme_template = "preset:clme/vallery2009_level";
  std::string mlcm_template = "preset:mlcm/lv2024_subject1";
  std::string phase_template = "preset:phase/schreiber2019";
  std::string report;                   ///< HTML page folder ("": none)
  bool force = false;                   ///< replace an existing page folder
  std::string command;                  ///< shown in the page and the JSON
  std::string data_root;                ///< folder of the bundled params/ and data/ (preset: and data: names)
  /// Progress of the two long stages, "reading trials" (per trial file) and "leave-one-subject-out"
  /// (per fold): done of total. Empty: none.
  std::function<void(const std::string& stage, std::size_t done, std::size_t total)> progress;

  /// A file argument resolved under data_root (io::resolve_input); an unknown preset is an
  /// io::OptionError listing the presets. "" stays "".
  std::string resolve(const std::string& spec) const;
};

struct EvalJobResult {
  std::vector<EvalTrial> trials;
  std::vector<EvalMethod> methods;
  BenchmarkResult result;
  std::vector<ReportInput> inputs;  ///< files with their hashes
  std::string report_html;                ///< "" without --report
  std::vector<std::string> report_warnings;
  double seconds = 0;                     ///< wall time (reading, folds, page)
  nlohmann::json to_json() const;
};

/// Runs the benchmark. Throws io::OptionError (bad options, named as the command line spells them),
/// io::DataError or io::ParamError (bad files) with a one-line message.
EvalJobResult run_eval_job(const EvalJob& job);

}  // namespace tandem::eval
