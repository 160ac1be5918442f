// `tandem report` on bundled data: a CLME, an MLCM and an FSM replay of a Plug-in-Gait trial, and a
// run with only a sim-style column set; the HTML names every run, its hash and command, and every
// figure is a non-empty valid image (PNG magic or an SVG root element).
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

#include <filesystem>
#include <fstream>

#include "io/temp_files.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/eval/report.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

bool valid_image(const std::string& path) {
  const std::string b = test::slurp(path);
  if (b.size() < 100) return false;
  if (b.compare(0, 8, "\x89PNG\r\n\x1a\n") == 0) return true;
  return b.find("<svg") != std::string::npos && b.find("</svg>") != std::string::npos;
}

io::RunRecord replay_btk(const std::string& params, char sound) {
  eval::ReplayController<double> rc = eval::load_replay_controller<double>(test::repo_path(params));
  eval::ReplayTrialOptions o;
  o.trial = test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv");
  o.sound_side = sound;
  o.hip_angle_def = rc.info.hip_angle_def;
  eval::ReplayMeta m;
  m.params_path = params;
  m.params_name = rc.info.name;
  m.params_hash = rc.info.hash;
  m.command = "test replay " + params;
  m.transmission_ratio = rc.transmission_ratio;
  return eval::replay(*rc.controller, eval::load_replay_trial(o), m);
}

TEST(Report, RendersHtmlAndValidFiguresFromBundledReplays) {
  if (eval::gnuplot_terminal().empty()) GTEST_SKIP() << "gnuplot is not installed (apt-get install gnuplot-nox): no figures to check";
  test::TempDir dir;
  std::vector<std::pair<std::string, io::RunRecord>> runs;
  runs.emplace_back("clme_motion3", replay_btk("params/clme/vallery2009_level.json", 'R'));
  runs.emplace_back("mlcm_motion3", replay_btk("params/mlcm/lv2024_subject1.json", 'R'));
  runs.emplace_back("fsm_motion3", replay_btk("params/fsm/default_knee.json", 'R'));
  // A sim-style run (the columns `tandem sim` writes), written and read back through the run format.
  {
    io::RunRecord s;
    s.kind = "sim";
    s.controller = "clme";
    s.params_name = "x";
    s.params_hash = "0123456789abcdef";
    s.input = "scenario level";
    s.command = "tandem sim ...";
    s.columns = {"t_s", "knee_measured_deg", "knee_recorded_deg", "ref_angle_deg", "torque_nm"};
    const int n = 300;
    s.series.resize(n, 5);
    for (int i = 0; i < n; ++i) {
      const double t = 0.01 * i, a = 30 + 30 * std::sin(2 * M_PI * t);
      s.series.row(i) << t, a + 1, a, a + 2, 0.1 * std::cos(t);
    }
    s.events = {{0.25, 'R', "heel_strike"}, {0.85, 'R', "toe_off"}, {1.25, 'R', "heel_strike"}, {1.85, 'R', "toe_off"},
                {2.25, 'R', "heel_strike"}};
    io::write_run(dir.path("simrun"), s);
    runs.emplace_back("simrun", io::read_run(dir.path("simrun")));
  }
  eval::ReportOptions o;
  o.out_dir = dir.path("report");
  o.command = "tandem report (test)";
  const eval::ReportResult r = eval::write_report(runs, o);
  for (const auto& w : r.warnings) ADD_FAILURE() << "warning: " << w;
  const std::string html = test::slurp(r.html);
  for (const auto& [label, run] : runs) {
    EXPECT_NE(html.find(label), std::string::npos) << label;
    EXPECT_NE(html.find(run.params_hash), std::string::npos) << label;
  }
  EXPECT_NE(html.find("CLME Fig. 2"), std::string::npos);
  EXPECT_NE(html.find("MLCM Fig. 4"), std::string::npos);
  EXPECT_NE(html.find("knee_rmse_deg"), std::string::npos);
  EXPECT_NE(html.find("test replay params/clme/vallery2009_level.json"), std::string::npos) << "the run's command";
  EXPECT_NE(html.find("SYNTHESISED"), std::string::npos) << "the notes";
  // per run: time series + cycles; MLCM also Fig. 4
  EXPECT_EQ(r.figures.size(), 4u * 2u + 1u);
  int fig4 = 0;
  for (const std::string& f : r.figures) {
    EXPECT_TRUE(valid_image(f)) << f;
    EXPECT_NE(html.find("fig/" + std::filesystem::path(f).filename().string()), std::string::npos) << f;
    fig4 += f.find("_fig4") != std::string::npos;
  }
  EXPECT_EQ(fig4, 1);
  EXPECT_TRUE(std::filesystem::exists(dir.path("report/metrics.csv")));
}

TEST(Report, WithoutGnuplotStillWritesTheTablesAndSaysSo) {
  test::TempDir dir;
  std::vector<std::pair<std::string, io::RunRecord>> runs;
  runs.emplace_back("fsm", replay_btk("params/fsm/default_knee.json", 'L'));
  eval::ReportOptions o;
  o.out_dir = dir.path("report");
  o.gnuplot = "/nonexistent/gnuplot";
  const eval::ReportResult r = eval::write_report(runs, o);
  EXPECT_TRUE(r.figures.empty());
  EXPECT_FALSE(r.warnings.empty());
  const std::string html = test::slurp(r.html);
  EXPECT_NE(html.find("gnuplot was not found"), std::string::npos);
  EXPECT_NE(html.find("knee_rmse_deg"), std::string::npos);
}

TEST(Report, MetricsCsvQuotesLabelsAndKeepsFullPrecision) {
  test::TempDir dir;
  std::vector<std::pair<std::string, io::RunRecord>> runs;
  runs.emplace_back("fsm, left \"A\"", replay_btk("params/fsm/default_knee.json", 'L'));
  eval::ReportOptions o;
  o.out_dir = dir.path("report");
  o.gnuplot = "/nonexistent/gnuplot";  // tables only
  (void)eval::write_report(runs, o);
  std::istringstream csv(test::slurp(dir.path("report/metrics.csv")));
  std::string line;
  std::getline(csv, line);
  EXPECT_EQ(line, "metric,\"fsm, left \"\"A\"\"\"");  // RFC 4180: quoted, inner quotes doubled
  std::size_t rows = 0;
  while (std::getline(csv, line)) {
    const auto comma = line.find(',');
    ASSERT_NE(comma, std::string::npos) << line;
    const std::string key = line.substr(0, comma);
    const auto& m = runs[0].second.metrics;
    ASSERT_TRUE(m.count(key)) << key;
    EXPECT_EQ(std::strtod(line.c_str() + comma + 1, nullptr), m.at(key)) << key;  // bit-exact round trip
    ++rows;
  }
  EXPECT_EQ(rows, runs[0].second.metrics.size());
}

}  // namespace
}  // namespace tandem
