// `tandem report` on bundled data: a CLME, an MLCM and an FSM replay of a Plug-in-Gait trial, and a
// run with only a sim-style column set; the HTML names every run, its hash and command, and every
// figure is a non-empty valid image (PNG magic or an SVG root element).
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>

#include <filesystem>
#include <fstream>

#include "io/temp_files.hpp"
#include "tandem/core/types.hpp"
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
  EXPECT_NE(html.find("knee angle RMSE (deg)"), std::string::npos) << "metrics by name";
  EXPECT_NE(html.find("test replay params/clme/vallery2009_level.json"), std::string::npos) << "the run's command";
  EXPECT_NE(html.find("SYNTHESISED"), std::string::npos) << "the notes";
  // per run: time series, cycles, scatter + loop; MLCM also Fig. 4; clme, fsm and mlcm of Motion3 share
  // a recording: one comparison figure
  EXPECT_EQ(r.figures.size(), 4u * 3u + 1u + 1u);
  int fig4 = 0, comparison = 0;
  for (const std::string& f : r.figures) {
    EXPECT_TRUE(valid_image(f)) << f;
    EXPECT_NE(html.find("fig/" + std::filesystem::path(f).filename().string()), std::string::npos) << f;
    fig4 += f.find("_fig4") != std::string::npos;
    comparison += f.find("comparison_") != std::string::npos;
  }
  EXPECT_EQ(fig4, 1);
  EXPECT_EQ(comparison, 1);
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

// ---- which panels, legends, faults: runs with the columns `tandem sim` writes --------------------------

/// A `tandem sim`-style run (its full column set) of `controller`: 3 s at 100 Hz, heel strikes of the
/// right (prosthetic) side at 0.25, 1.25, 2.25 s. Fault bits: innovation_gated | torque_limited in
/// steps 100..149 (50 steps), safe_state in 200..209 (10 steps); with `inject`, fault_injected = 1 in
/// steps 100..149 (t = 1.00 .. 1.49 s) and a "fault 1: ..." note.
io::RunRecord sim_run(const std::string& controller, bool inject) {
  io::RunRecord s;
  s.kind = "sim";
  s.controller = controller;
  s.params_name = controller + "_preset";
  s.params_hash = "00000000000000" + std::to_string(controller.size());
  s.input = "scenario level";
  s.command = "tandem sim --controller " + controller;
  s.columns = {"t_s",        "knee_measured_deg", "knee_velocity_degps", "knee_recorded_deg", "ref_angle_deg",
               "ref_velocity_degps", "torque_nm", "faults", "supervisor_mode", "fault_injected",
               "thigh_deg",  "thigh_measured_deg", "load_n", "load_measured_n", "scenario_speed_kmh",
               "speed_kmh",  "period_s", "lag_s", "phase", "heel_strike"};
  const int n = 300;
  s.series.resize(n, static_cast<Eigen::Index>(s.columns.size()));
  const bool mlcm = controller == "mlcm", fsm = controller == "fsm";
  for (int i = 0; i < n; ++i) {
    const double t = 0.01 * i, w = 2 * M_PI * (t - 0.25), rec = 30 - 28 * std::cos(w);
    const double knee = rec + (inject && i >= 100 && i < 150 ? 8.0 : 1.0);
    std::uint32_t f = 0;
    if (i >= 100 && i < 150) f = kFaultInnovationGated | kFaultTorqueLimited;
    if (i >= 200 && i < 210) f = kFaultSafeState;
    const double thigh = 10 + 22 * std::cos(w + 0.3);
    s.series.row(i) << t, knee, 2 * M_PI * 28 * std::sin(w), rec, rec + 0.5, 2 * M_PI * 28 * std::sin(w), 5 * std::sin(w),
        static_cast<double>(f), 0, inject && i >= 100 && i < 150 ? 1 : 0, thigh, thigh, 350 + 350 * std::cos(w), 350 + 350 * std::cos(w),
        3.0, mlcm ? 3.1 : 0.0, mlcm ? 1.0 : 0.0, mlcm ? 0.25 : 0.0, fsm ? (i % 100 < 60 ? 0.0 : 2.0) : -1.0, 0;
  }
  s.events = {{0.25, 'R', "heel_strike"}, {0.85, 'R', "toe_off"}, {1.25, 'R', "heel_strike"}, {1.85, 'R', "toe_off"},
              {2.25, 'R', "heel_strike"}};
  s.metrics = {{"knee_rmse_deg", 1.23456789}, {"cycles", 2}, {"max_abs_torque_nm", 5.0}, {"faulty_steps", 60},
               {"prosthetic_side_left", 0}, {"rate_hz", 100}};
  if (inject) {
    s.notes.push_back("fault 1: sensor_offset:knee:10@1.0-1.5");
    s.metrics["fault1_faults_raised"] = static_cast<double>(kFaultInnovationGated | kFaultTorqueLimited);
  }
  return s;
}

std::string script(const test::TempDir& dir, const std::string& name) { return test::slurp(dir.path("report/data/" + name + ".gp")); }
bool has(const std::string& s, const std::string& x) { return s.find(x) != std::string::npos; }

TEST(Report, PanelsAndFig4FollowTheControllerAndLegendsAreNamed) {
  if (eval::gnuplot_terminal().empty()) GTEST_SKIP() << "gnuplot is not installed";
  test::TempDir dir;
  std::vector<std::pair<std::string, io::RunRecord>> runs;
  runs.emplace_back("clme", sim_run("clme", false));
  runs.emplace_back("mlcm", sim_run("mlcm", false));
  runs.emplace_back("fsm", sim_run("fsm", false));
  // the CLME estimate identical to the recorded knee: one curve, both names in its legend
  runs[0].second.series.col(4) = runs[0].second.series.col(3);
  eval::ReportOptions o;
  o.out_dir = dir.path("report");
  const eval::ReportResult r = eval::write_report(runs, o);
  for (const auto& w : r.warnings) ADD_FAILURE() << "warning: " << w;
  const std::string clme = script(dir, "0_clme_timeseries"), mlcm = script(dir, "1_mlcm_timeseries"),
                    fsm = script(dir, "2_fsm_timeseries");
  // speed, period and lag only for MLCM, the phase only for FSM, the thigh only for MLCM, the load for MLCM and FSM
  EXPECT_FALSE(has(clme, "speed (km/h)") || has(clme, "period") || has(clme, "FSM phase") || has(clme, "thigh") ||
               has(clme, "load cell"))
      << clme;
  EXPECT_TRUE(has(mlcm, "'speed (km/h)'") && has(mlcm, "MLCM period, lag (s)") && has(mlcm, "thigh inclination") &&
              has(mlcm, "load cell"))
      << mlcm;
  EXPECT_FALSE(has(mlcm, "FSM phase")) << mlcm;
  EXPECT_TRUE(has(fsm, "FSM phase (index)") && has(fsm, "load cell")) << fsm;
  EXPECT_FALSE(has(fsm, "speed (km/h)") || has(fsm, "period") || has(fsm, "thigh")) << fsm;
  // identical curves merged into one legend; the others named with units
  EXPECT_TRUE(has(clme, "t 'recorded knee = CLME Kalman estimate (deg)'")) << clme;
  EXPECT_TRUE(has(mlcm, "t 'recorded knee (deg)'") && has(mlcm, "t 'MLCM reference (deg)'") &&
              has(mlcm, "t 'simulated knee (deg)'") && has(mlcm, "t 'knee torque (N m)'"))
      << mlcm;
  // no raw column name as a legend, in any script
  for (const auto& e : std::filesystem::directory_iterator(dir.path("report/data"))) {
    if (e.path().extension() != ".gp") continue;
    const std::string gp = test::slurp(e.path().string());
    for (const std::string& c : runs[0].second.columns) EXPECT_FALSE(has(gp, "t '" + c + "'")) << e.path() << ": " << c;
  }
  // MLCM Fig. 4 for the MLCM run only, with the fitted quadratic and the thigh named
  EXPECT_TRUE(std::filesystem::exists(dir.path("report/data/1_mlcm_fig4.gp")));
  EXPECT_FALSE(std::filesystem::exists(dir.path("report/data/0_clme_fig4.gp")));
  EXPECT_FALSE(std::filesystem::exists(dir.path("report/data/2_fsm_fig4.gp")));
  const std::string fig4 = script(dir, "1_mlcm_fig4");
  EXPECT_TRUE(has(fig4, "q(x) w l") && has(fig4, "fitted quadratic") && has(fig4, "prosthetic-side thigh inclination (deg)"))
      << fig4;
  EXPECT_FALSE(has(fig4, "hip angle")) << fig4;
  // the comparison figure: all three controllers of the scenario against the recorded knee
  const std::string cmp = script(dir, "comparison_0");
  for (const char* l : {"clme: simulated knee (deg)", "mlcm: simulated knee (deg)", "fsm: simulated knee (deg)", "recorded knee (deg)"})
    EXPECT_TRUE(has(cmp, l)) << l;
  // scatter with the identity line, torque over the gait cycle, the angle-torque loop
  const std::string sc = script(dir, "1_mlcm_scatter_loop");
  EXPECT_TRUE(has(sc, "plot x w l dt 2") && has(sc, "identity (y = x)") && has(sc, "mean cycle (2 cycles)")) << sc;
  EXPECT_TRUE(has(script(dir, "1_mlcm_cycles"), "knee torque (N m)"));
  // the CLME estimate equals the recorded knee: RMSE 0, r 1 in the scatter's legend
  EXPECT_TRUE(has(script(dir, "0_clme_scatter_loop"), "t 'simulated knee (deg):', keyentry w l lc rgb '#ffffff' t 'RMSE 1.0 deg, r = 1.000'")) << script(dir, "0_clme_scatter_loop");
}

TEST(Report, FaultsAreNamedShadedAndTheFaultFreeRunOverlaid) {
  if (eval::gnuplot_terminal().empty()) GTEST_SKIP() << "gnuplot is not installed";
  test::TempDir dir;
  std::vector<std::pair<std::string, io::RunRecord>> runs;
  runs.emplace_back("sim_clme", sim_run("clme", false));
  runs.emplace_back("sim_clme_fault", sim_run("clme", true));
  eval::ReportOptions o;
  o.out_dir = dir.path("report");
  const eval::ReportResult r = eval::write_report(runs, o);
  for (const auto& w : r.warnings) ADD_FAILURE() << "warning: " << w;
  const std::string html = test::slurp(r.html);
  // the fault table: named bits with the counts of the series (50 and 10 of 300 steps)
  EXPECT_TRUE(has(html, "<code>innovation_gated</code> <small>(bit 4)</small></td><td class=\"n\">50 <small>(16.7 %)</small>"))
      << html;
  EXPECT_TRUE(has(html, "<code>torque_limited</code>") && has(html, "<code>safe_state</code>"));
  EXPECT_TRUE(has(html, "<td>any fault bit</td><td class=\"n\">60 <small>(20.0 %)</small>"));
  EXPECT_FALSE(has(html, "<code>estop</code>")) << "only the bits that fired";
  // a mask metric as names, not as a number
  EXPECT_TRUE(has(html, "innovation_gated, torque_limited"));
  EXPECT_FALSE(has(html, ">2064<"));
  // grouped metrics in order, numbers formatted
  const auto tr = html.find("Tracking ("), ga = html.find(">Gait<"), tj = html.find(">Torque and joint<"), fa = html.find(">Faults<");
  ASSERT_NE(tr, std::string::npos);
  EXPECT_TRUE(tr < ga && ga < tj && tj < fa) << tr << " " << ga << " " << tj << " " << fa;
  EXPECT_TRUE(has(html, "<td class=\"n\">1.23</td>")) << "knee RMSE to 2 decimals";
  EXPECT_FALSE(has(html, "1.23456789"));
  EXPECT_TRUE(has(html, "<td class=\"n\">right</td>")) << "the prosthetic side by name";
  // the fault run: its window shaded, the fault-free run underneath, the fault bits by name over time
  const std::string gp = script(dir, "1_sim_clme_fault_timeseries");
  EXPECT_TRUE(has(gp, "rect from 1, graph 0 to 1.49, graph 1")) << gp;
  EXPECT_TRUE(has(gp, "fault-free run sim_clme: simulated knee (deg)") && has(gp, "fault-free run sim_clme: knee torque (N m)"))
      << gp;
  EXPECT_TRUE(has(gp, "'innovation_gated' 1") && has(gp, "'torque_limited' 2") && has(gp, "'safe_state' 3")) << gp;
  EXPECT_FALSE(has(script(dir, "0_sim_clme_timeseries"), "fault-free run")) << "the fault-free run itself has no overlay";
  // fault runs are not in the controller comparison: one run of the scenario remains, no figure
  EXPECT_FALSE(std::filesystem::exists(dir.path("report/data/comparison_0.gp")));
}

TEST(Report, WalkerPelvisSupportHasItsOwnPanel) {
  if (eval::gnuplot_terminal().empty()) GTEST_SKIP() << "gnuplot is not installed";
  test::TempDir dir;
  io::RunRecord w = sim_run("fsm", false);
  w.columns = {"t_s", "knee_measured_deg", "knee_recorded_deg", "torque_nm", "faults", "support_fz_n", "support_my_nm"};
  Eigen::MatrixXd m(w.series.rows(), 7);
  m << w.series.col(0), w.series.col(1), w.series.col(3), w.series.col(6), Eigen::VectorXd::Zero(w.series.rows()),
      Eigen::VectorXd::Constant(w.series.rows(), 600.0), Eigen::VectorXd::Constant(w.series.rows(), 550.0);
  w.series = m;
  std::vector<std::pair<std::string, io::RunRecord>> runs = {{"walker_fsm", w}};
  eval::ReportOptions o;
  o.out_dir = dir.path("report");
  (void)eval::write_report(runs, o);
  std::istringstream gp(script(dir, "0_walker_fsm_timeseries"));
  std::string line;
  int torque_lines = 0, support_lines = 0;
  while (std::getline(gp, line)) {
    if (line.rfind("plot ", 0) != 0) continue;
    if (has(line, "knee torque (N m)")) {
      ++torque_lines;
      EXPECT_FALSE(has(line, "support")) << line;
    }
    if (has(line, "vertical support force (N)")) {
      ++support_lines;
      EXPECT_TRUE(has(line, "axes x1y2 w l") && has(line, "pitch support moment (N m, right axis)")) << line;
    }
  }
  EXPECT_EQ(torque_lines, 1);
  EXPECT_EQ(support_lines, 1);
}

TEST(Report, FigureScriptsRedrawFromAnyDirectoryAndAfterTheReportMoved) {
  if (eval::gnuplot_terminal().empty()) GTEST_SKIP() << "gnuplot is not installed";
  test::TempDir dir;
  std::vector<std::pair<std::string, io::RunRecord>> runs;
  runs.emplace_back("mlcm", sim_run("mlcm", false));
  runs.emplace_back("fsm", sim_run("fsm", false));
  eval::ReportOptions o;
  o.out_dir = dir.path("report");
  const eval::ReportResult r = eval::write_report(runs, o);
  ASSERT_FALSE(r.figures.empty());
  std::filesystem::rename(dir.path("report"), dir.path("moved"));
  std::filesystem::create_directories(dir.path("elsewhere"));
  std::size_t redrawn = 0;
  for (const std::string& f : r.figures) {
    const std::string name = std::filesystem::path(f).stem().string();
    const std::string img = dir.path("moved/fig/" + std::filesystem::path(f).filename().string());
    ASSERT_TRUE(std::filesystem::remove(img)) << img;
    // from an unrelated directory, by absolute path; every other figure by a relative path from the parent
    const std::string cmd = redrawn % 2 == 0
                                ? "cd '" + dir.path("elsewhere") + "' && gnuplot '" + dir.path("moved/data/" + name + ".gp") + "' 2>&1"
                                : "cd '" + dir.path("") + "' && gnuplot 'moved/data/" + name + ".gp' 2>&1";
    EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
    EXPECT_TRUE(valid_image(img)) << img;
    ++redrawn;
  }
  EXPECT_GE(redrawn, 7u);  // 2 x (time series, cycles, scatter + loop), Fig. 4, comparison
  EXPECT_TRUE(std::filesystem::is_empty(dir.path("elsewhere"))) << "nothing written into the working directory";
}

}  // namespace
}  // namespace tandem
