// `tandem report RUN_DIR... --out REPORT_DIR`: an HTML report with gnuplot figures from run
// directories written by `tandem replay` or `tandem sim` (docs/replay.md). Engine: eval/report.hpp.
#include <cstdio>
#include <filesystem>
#include <memory>

#include "command.hpp"
#include "tandem/io/files.hpp"
#include "tandem/eval/report.hpp"

namespace tandem::app {
namespace {

struct ReportCmdOptions {
  std::vector<std::string> runs;
  std::string out;
  std::string format = "auto";
  std::string gnuplot = "gnuplot";
  bool force = false;
};

int report_cmd(const ReportCmdOptions& o) {
  std::vector<std::pair<std::string, std::string>> inputs;
  for (const std::string& d : o.runs) inputs.emplace_back("run directory", d);
  refuse_output_is_input("--out", o.out, inputs);
  const io::Overwrite ow = o.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
  io::check_output_free(o.out, ow);
  std::vector<std::pair<std::string, io::RunRecord>> runs;
  for (const std::string& d : o.runs) {
    std::string label = std::filesystem::path(d).filename().string();
    if (label.empty()) label = std::filesystem::path(d).parent_path().filename().string();
    runs.emplace_back(label, io::read_run(d));
  }
  // written beside the target under a temporary name, renamed into place when complete
  io::StagedDirectory staged(o.out, ow, "index.html");
  eval::ReportOptions ro;
  ro.out_dir = staged.path();
  ro.format = o.format;
  ro.gnuplot = o.gnuplot;
  ro.command = invocation();
  eval::ReportResult r = eval::write_report(runs, ro);
  staged.commit();
  r.html = (std::filesystem::path(staged.target()) / "index.html").string();
  std::printf("tandem report: %zu runs -> %s (%zu figures, gnuplot terminal %s)\n", runs.size(), r.html.c_str(),
              r.figures.size(), r.terminal.empty() ? "none" : r.terminal.c_str());
  for (const auto& w : r.warnings) std::fprintf(stderr, "tandem report: warning: %s\n", w.c_str());
  return 0;
}

const RegisterCommand reg("report", [](CLI::App& app) -> std::function<int()> {
  auto o = std::make_shared<ReportCmdOptions>();
  CLI::App* s = app.add_subcommand("report", "HTML report with figures (gnuplot) from replay / sim run directories");
  s->add_option("runs", o->runs, "Run directories (each with run.json and timeseries.csv)")->required();
  s->add_option("--out", o->out, "Report directory to write (index.html, fig/, data/); refused if it exists, unless --force")
      ->required();
  s->add_flag("--force", o->force, kForceHelp);
  s->add_option("--format", o->format, "Figure format: auto (PNG via pngcairo, else png, else SVG), png or svg")
      ->check(CLI::IsMember({"auto", "png", "svg"}))
      ->capture_default_str();
  s->add_option("--gnuplot", o->gnuplot, "gnuplot executable")->capture_default_str();
  return [o] { return report_cmd(*o); };
});

}  // namespace
}  // namespace tandem::app
