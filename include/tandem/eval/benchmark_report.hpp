// The HTML page of `tandem eval --report DIR` (docs/evaluation.md): the summary table, the
// per-subject knee RMSE of every method (table and figure), one figure per method output (measured
// vs estimated knee and the error, mean +- sd over the gait cycle of every scored stride), the methods,
// the folds, the inputs with their FNV-1a hashes and the command. Figures by gnuplot (the machinery
// of `tandem report`); without gnuplot the page and its tables are still written.
// Not real-time code: writes files, runs gnuplot, throws io::DataError on a failed write.
#pragma once

#include <string>
#include <vector>

#include "tandem/eval/benchmark.hpp"
#include "tandem/eval/report.hpp"

namespace tandem::eval {

struct ReportInput {
  std::string role;  ///< "manifest", "trial", "c3d", "template", "params"
  std::string path;
  std::string hash;  ///< io::file_hash
};

struct BenchmarkReportOptions {
  std::string out_dir;
  std::string gnuplot = "gnuplot";
  std::string format = "auto";       ///< as ReportOptions::format
  std::string command;               ///< the command line, shown on the page
  double seconds = -1;               ///< wall time of the run (< 0: not shown)
  std::vector<ReportInput> inputs;
};

/// Writes index.html, fig/ and data/ (the curves and per-subject figures as text) into o.out_dir.
ReportResult write_benchmark_report(const BenchmarkResult& r, const std::vector<EvalMethod>& methods,
                                    const std::vector<EvalTrial>& trials, const BenchmarkReportOptions& o);

}  // namespace tandem::eval
