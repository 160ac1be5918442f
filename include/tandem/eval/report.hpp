// `tandem report` (docs/replay.md, "Reports"): an HTML page with figures made by gnuplot from one or
// more run directories (io::RunRecord, written by `tandem replay` or `tandem sim`):
//   - the runs; a controller comparison per shared recording (the recorded knee and every controller's
//     knee and torque, over time and over the gait cycle); a summary per controller across the runs;
//     the metrics grouped (tracking, gait, torque and joint, faults) with names, units and formats; a
//     fault table by the core's fault names; a Table III style speed table when an MLCM run is present;
//   - per run: time series with one panel per quantity the controller has (named legends with units,
//     identical curves merged, injected fault windows shaded, the fault-free run overlaid, the fault
//     bits over time); gait-cycle mean +- sd of knee angle, velocity and torque (CLME Fig. 2 for CLME);
//     estimate vs recorded knee with the identity line and the angle-torque loop; MLCM Fig. 4 (lag
//     curve, thigh-knee diagrams, the fitted quadratic) for MLCM runs only.
// Each figure's gnuplot script and data are kept in data/ and redraw the figure from any directory.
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
