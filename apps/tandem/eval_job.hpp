// One leave-one-subject-out benchmark as `tandem eval` and `tandem demo` run it (docs/evaluation.md):
// read the trials, build the method list (the standard methods, then fixed parameter files), run
// the folds, and optionally write the HTML page. The engine is tandem::eval (benchmark.hpp); this
// file only resolves paths and options and turns the result into JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "tandem/eval/benchmark.hpp"
#include "tandem/eval/benchmark_report.hpp"

namespace tandem::app {

struct EvalJob {
  std::vector<std::string> manifests, c3d;
  std::vector<std::string> leg_markers, side_prefixes, pelvis_markers;  ///< empty: ISB defaults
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
  bool progress = false;                ///< progress bars on stderr (terminals only)
};

struct EvalJobResult {
  std::vector<eval::EvalTrial> trials;
  std::vector<eval::EvalMethod> methods;
  eval::BenchmarkResult result;
  std::vector<eval::ReportInput> inputs;  ///< files with their hashes
  std::string report_html;                ///< "" without --report
  std::vector<std::string> report_warnings;
  double seconds = 0;                     ///< wall time (reading, folds, page)
  nlohmann::json to_json() const;
};

/// Runs the benchmark. Throws (std::invalid_argument, io::DataError, io::ParamError) with a one-line
/// message on bad options or files.
EvalJobResult run_eval_job(const EvalJob& job);

}  // namespace tandem::app
