// `tandem report` (docs/replay.md, "Reports"): an HTML page with figures made by gnuplot from one or
// more run directories (io::RunRecord, written by `tandem replay` or `tandem sim`). Generic over the
// columns a run has; per run:
//   - time series: one panel per quantity group present (knee angles, knee velocities, inputs, torque,
//     load, speed, times, FSM phase), heel strikes of the prosthetic side as dashed lines;
//   - gait-cycle-normalised mean +- sd of the knee angles and velocities (CLME Fig. 2 for a CLME run:
//     measured knee vs raw regression vs Kalman estimate);
//   - for a run with thigh_deg and knee_measured_deg (MLCM), MLCM Fig. 4 computed by the report from
//     the series: correlation of the best quadratic knee(hip) as a function of the candidate motion
//     lag (fit::search_lag on the cycle-normalised cycles) and the hip-knee diagrams without and with
//     the lag;
//   - the metrics table (all runs side by side), a Table III style speed-error table, the parameter
//     file's name and hash, the command, and the run's notes; each figure says which data it used and
//     how they differ from the paper's setting.
// Not real-time code: writes files, runs gnuplot, throws io::DataError on a failed write.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "tandem/io/run_record.hpp"

namespace tandem::eval {

struct ReportOptions {
  std::string out_dir;
  std::string gnuplot = "gnuplot";  ///< the gnuplot executable
  std::string format = "auto";      ///< "auto" (pngcairo, else png, else svg), "png" or "svg"
  std::string command;              ///< the command line of the report, shown in the page
};

struct ReportResult {
  std::string html;                   ///< path of index.html
  std::vector<std::string> figures;   ///< image files written
  std::vector<std::string> warnings;  ///< figures that could not be made, and why
  std::string terminal;               ///< gnuplot terminal used ("" without gnuplot)
};

/// The gnuplot terminal the report would use ("pngcairo", "png", "svg"), or "" when `gnuplot` cannot
/// be run.
std::string gnuplot_terminal(const std::string& gnuplot = "gnuplot", const std::string& format = "auto");

/// Renders the report of `runs` (label, record) into o.out_dir (index.html, fig/, data/).
/// Without gnuplot the HTML and the tables are still written and every figure is a warning.
ReportResult write_report(const std::vector<std::pair<std::string, io::RunRecord>>& runs, const ReportOptions& o);

}  // namespace tandem::eval
