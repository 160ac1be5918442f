#include "tandem/eval/report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "tandem/core/types.hpp"
#include "tandem/eval/metrics.hpp"
#include "tandem/eval/replay.hpp"
#include "tandem/fit/mlcm_fit.hpp"
#include "tandem/io/errors.hpp"
#include "plot.hpp"

namespace tandem::eval {

namespace fs = std::filesystem;
using namespace detail;

namespace {

bool ends_with(const std::string& s, const std::string& suf) {
  return s.size() >= suf.size() && s.compare(s.size() - suf.size(), suf.size(), suf) == 0;
}

struct Group {
  std::string title, ylabel;
  std::vector<std::string> cols;
};

/// Columns of a run grouped into panels by quantity (the unit suffix and the name).
std::vector<Group> panel_groups(const io::RunRecord& r) {
  Group knee{"knee angle", "deg", {}}, kvel{"knee velocity", "deg/s", {}}, inp{"inputs (angles)", "deg", {}},
      ivel{"inputs (velocities)", "deg/s", {}}, tq{"torque", "N m", {}}, load{"load", "N", {}}, spd{"speed", "km/h", {}},
      sec{"period and lag", "s", {}}, ph{"FSM phase", "phase", {}};
  for (const std::string& c : r.columns) {
    // the prosthetic knee: measured (replay: knee_measured_*; sim: knee_measured_deg, knee_velocity_degps),
    // recorded, reference and raw mapping; other angles and velocities are inputs
    const bool kneeish = c.find("knee_measured") == 0 || c.find("knee_recorded") == 0 || c == "knee_velocity_degps" ||
                         c.find("ref_") == 0 || c.find("raw_") == 0;
    if (c == "t_s" || c == "faults" || c == "heel_strike" || ends_with(c, "_m")) continue;
    if (ends_with(c, "_degps")) (kneeish ? kvel : ivel).cols.push_back(c);
    else if (ends_with(c, "_deg")) (kneeish ? knee : inp).cols.push_back(c);
    else if (ends_with(c, "_nm")) tq.cols.push_back(c);
    else if (ends_with(c, "_n")) load.cols.push_back(c);
    else if (ends_with(c, "_kmh") || ends_with(c, "_ms")) spd.cols.push_back(c);
    else if (ends_with(c, "_s")) sec.cols.push_back(c);
    else if (c == "phase") ph.cols.push_back(c);
  }
  std::vector<Group> out;
  for (Group* g : {&knee, &kvel, &inp, &ivel, &tq, &load, &spd, &sec, &ph})
    if (!g->cols.empty()) out.push_back(*g);
  return out;
}


char cycle_side(const io::RunRecord& r) {
  if (auto it = r.metrics.find("prosthetic_side_left"); it != r.metrics.end() && std::isfinite(it->second))
    return it->second > 0.5 ? 'L' : 'R';
  int nl = 0, nr = 0;
  for (const auto& e : r.events)
    if (e.kind == "heel_strike") (e.side == 'L' ? nl : nr)++;
  return nl >= nr ? 'L' : 'R';
}

std::vector<std::pair<double, double>> run_cycles(const io::RunRecord& r) {
  const Eigen::VectorXd t = r.column("t_s");
  std::vector<std::pair<double, double>> out;
  if (t.size() < 2) return out;
  for (const auto& c : gait_cycles(gait_events(r), cycle_side(r)))
    if (c.first >= t(0) && c.second <= t(t.size() - 1) && c.second - c.first > 0.3 && c.second - c.first < 3.0)
      out.push_back(c);
  return out;
}

std::string data_setting(const io::RunRecord& r, std::size_t ncycles) {
  std::string s = "Data: " + r.input + " (" + r.kind + ", " + fmt(r.metrics.count("rate_hz") ? r.metrics.at("rate_hz") : std::nan(""), 4) +
                  " Hz, " + std::to_string(ncycles) + " cycles of the " + (cycle_side(r) == 'L' ? "left" : "right") +
                  " side); parameters " + r.params_name + " (hash " + r.params_hash + ").";
  return s;
}

}  // namespace

std::string gnuplot_terminal(const std::string& gnuplot, const std::string& format) {
  const std::string cmd = shell_quote(gnuplot) + " -e 'set terminal' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "";
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  if (rc != 0 || out.find("svg") == std::string::npos) return "";
  auto has = [&](const std::string& t) {
    std::istringstream is(out);
    std::string line;
    while (std::getline(is, line)) {
      std::istringstream ls(line);
      std::string first;
      ls >> first;
      if (first == t) return true;
    }
    return false;
  };
  if (format == "svg") return has("svg") ? "svg" : "";
  if (has("pngcairo")) return "pngcairo";
  if (has("png")) return "png";
  if (format == "png") return "";
  return has("svg") ? "svg" : "";
}

ReportResult write_report(const std::vector<std::pair<std::string, io::RunRecord>>& runs, const ReportOptions& o) {
  if (runs.empty()) throw std::invalid_argument("report: no runs");
  ReportResult res;
  const fs::path out(o.out_dir);
  std::error_code ec;
  fs::create_directories(out / "fig", ec);
  fs::create_directories(out / "data", ec);
  if (ec) throw io::DataError(o.out_dir + ": cannot create directory: " + ec.message());
  res.terminal = gnuplot_terminal(o.gnuplot, o.format);
  Plotter pl;
  pl.gnuplot = o.gnuplot;
  pl.terminal = res.terminal;
  pl.ext = res.terminal == "svg" ? ".svg" : ".png";
  pl.fig_dir = (out / "fig").string();
  pl.data_dir = (out / "data").string();
  pl.figures = &res.figures;
  pl.warnings = &res.warnings;

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>tandem report</title>\n"
       << "<style>body{font-family:sans-serif;max-width:1100px;margin:auto}table{border-collapse:collapse}"
          "td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}td.n{text-align:right}img{max-width:100%}"
          ".cap{color:#333;font-size:90%}.warn{color:#b00}code{background:#f4f4f4}</style></head><body>\n"
       << "<h1>tandem report</h1>\n<p>Report command: <code>" << html_escape(o.command) << "</code></p>\n";
  if (res.terminal.empty())
    html << "<p class=\"warn\">gnuplot was not found: no figures (install gnuplot-nox).</p>\n";

  // ---- runs overview -----------------------------------------------------------------------
  html << "<h2>Runs</h2>\n<table><tr><th>run</th><th>kind</th><th>controller</th><th>parameters</th><th>hash</th>"
          "<th>input</th><th>command</th></tr>\n";
  for (const auto& [label, r] : runs)
    html << "<tr><td><a href=\"#" << safe_name(label) << "\">" << html_escape(label) << "</a></td><td>" << html_escape(r.kind)
         << "</td><td>" << html_escape(r.controller) << "</td><td>" << html_escape(r.params_name) << "<br><small>"
         << html_escape(r.params_path) << "</small></td><td><code>" << html_escape(r.params_hash) << "</code></td><td>"
         << html_escape(r.input) << "</td><td><code>" << html_escape(r.command) << "</code></td></tr>\n";
  html << "</table>\n";

  // ---- metrics table -----------------------------------------------------------------------
  std::set<std::string> keys;
  for (const auto& [label, r] : runs)
    for (const auto& [k, v] : r.metrics) keys.insert(k);
  html << "<h2>Metrics</h2>\n<p class=\"cap\">Units in the names (_deg, _degps, _pct of the gait cycle, _ms = m/s, "
          "_nm). Tracking metrics compare ref_angle / ref_velocity (and raw_*) with knee_measured over the whole run; "
          "cycle metrics use the prosthetic side's heel strikes (docs/replay.md).</p>\n<table><tr><th>metric</th>";
  std::string csv = "metric";
  for (const auto& [label, r] : runs) {
    html << "<th>" << html_escape(label) << "</th>";
    csv += "," + csv_field(label);
  }
  html << "</tr>\n";
  csv += "\n";
  for (const std::string& k : keys) {
    html << "<tr><td>" << html_escape(k) << "</td>";
    csv += csv_field(k);
    for (const auto& [label, r] : runs) {
      auto it = r.metrics.find(k);
      html << "<td class=\"n\">" << (it == r.metrics.end() ? "" : fmt(it->second, 5)) << "</td>";
      csv += "," + (it == r.metrics.end() ? std::string() : full_precision(it->second));
    }
    html << "</tr>\n";
    csv += "\n";
  }
  html << "</table>\n<p><a href=\"metrics.csv\">metrics.csv</a></p>\n";
  write_text((out / "metrics.csv").string(), csv);

  // ---- Table III -------------------------------------------------------------------------------
  bool any_speed = false;
  for (const auto& [label, r] : runs) any_speed = any_speed || r.metrics.count("speed_error_mean_abs_ms");
  html << "<h2>Speed estimation error (MLCM Table III style)</h2>\n";
  if (any_speed) {
    html << "<table><tr><th>run</th><th>actual speed (km/h)</th><th>estimated, mean (km/h)</th>"
            "<th>|error| mean &plusmn; sd (km/h)</th><th>estimates</th></tr>\n";
    for (const auto& [label, r] : runs) {
      if (!r.metrics.count("speed_error_mean_abs_ms")) continue;
      const auto& m = r.metrics;
      html << "<tr><td>" << html_escape(label) << "</td><td class=\"n\">" << fmt(3.6 * m.at("reference_speed_ms"))
           << "</td><td class=\"n\">" << fmt(3.6 * m.at("speed_estimate_mean_ms")) << "</td><td class=\"n\">"
           << fmt(3.6 * m.at("speed_error_mean_abs_ms"), 3) << " &plusmn; " << fmt(3.6 * m.at("speed_error_sd_abs_ms"), 3)
           << "</td><td class=\"n\">" << fmt(m.at("speed_estimates")) << "</td></tr>\n";
    }
    html << "</table>\n"
         << caption_block("The estimate is the controller's speed (Eq. 10-12) at each detected heel strike after the "
                          "first (the first still holds the start-up values). Paper 2, Table III: 4 subjects on a "
                          "treadmill at 1.8-4.5 km/h, the thigh inclination from an IMU, errors 0.03-0.65 km/h. Here: "
                          "the recordings listed, their own reference speed (given, or the slope of pelvis_tx), "
                          "a few strides each, the parameter file's leg length (not necessarily the subject's).");
  } else {
    html << "<p>No run has both a reference speed and a speed estimate.</p>\n";
  }

  // ---- per run -----------------------------------------------------------------------------
  for (std::size_t ri = 0; ri < runs.size(); ++ri) {
    const std::string& label = runs[ri].first;
    const io::RunRecord& r = runs[ri].second;
    const std::string base = std::to_string(ri) + "_" + safe_name(label);
    html << "<h2 id=\"" << safe_name(label) << "\">" << html_escape(label) << ": " << html_escape(r.controller) << " "
         << html_escape(r.kind) << "</h2>\n<p>Parameters <b>" << html_escape(r.params_name) << "</b> (<code>"
         << html_escape(r.params_path) << "</code>, FNV-1a <code>" << html_escape(r.params_hash) << "</code>); input <code>"
         << html_escape(r.input) << "</code>; command <code>" << html_escape(r.command) << "</code></p>\n";
    if (!r.files.empty()) {
      html << "<p>Files read:</p><ul>";
      for (const io::UsedFile& u : r.files)
        html << "<li>" << html_escape(u.role) << " <code>" << html_escape(u.path) << "</code> (FNV-1a <code>"
             << html_escape(u.hash) << "</code>)</li>";
      html << "</ul>\n";
    }
    if (!r.notes.empty()) {
      html << "<ul>";
      for (const auto& n : r.notes) html << "<li>" << html_escape(n) << "</li>";
      html << "</ul>\n";
    }
    // data file: the time series, whitespace separated
    const std::string dat = (out / "data" / (base + "_series.dat")).string();
    {
      std::string s = "#";
      for (const auto& c : r.columns) s += " " + c;
      s += "\n";
      for (Eigen::Index i = 0; i < r.series.rows(); ++i) {
        for (Eigen::Index c = 0; c < r.series.cols(); ++c) {
          if (c) s += ' ';
          s += fmt(r.series(i, c), 9);
        }
        s += "\n";
      }
      write_text(dat, s);
    }
    const auto cycles = run_cycles(r);
    const char side = cycle_side(r);

    // time series
    const std::vector<Group> groups = panel_groups(r);
    if (!groups.empty()) {
      std::ostringstream gp;
      gp << "set datafile missing 'n/a'\nset multiplot layout " << groups.size() << ",1 title "
         << gp_quote(label + ": " + r.controller + " " + r.kind)
         << "\nset grid\nset key outside right top\nset lmargin at screen 0.08\nset rmargin at screen 0.70\n";
      for (const auto& e : r.events)
        if (e.side == side && e.kind == "heel_strike")
          gp << "set arrow from " << fmt(e.t, 9) << ", graph 0 to " << fmt(e.t, 9)
             << ", graph 1 nohead dt 2 lc rgb '#999999'\n";
      for (std::size_t g = 0; g < groups.size(); ++g) {
        gp << "set ylabel " << gp_quote(groups[g].ylabel) << "\n";
        gp << (g + 1 == groups.size() ? "set xlabel 't (s)'\n" : "unset xlabel\n");
        gp << "plot ";
        for (std::size_t k = 0; k < groups[g].cols.size(); ++k) {
          const auto idx = r.column_index(groups[g].cols[k]) + 1;
          gp << (k ? ", " : "") << gp_quote(dat) << " u 1:" << idx << " w l lw 1.5 lc rgb '" << kColours[k % kColours.size()]
             << "' t " << gp_quote(groups[g].cols[k]);
        }
        gp << "\n";
      }
      gp << "unset multiplot\n";
      const std::string rel = pl.run(base + "_timeseries", gp.str(), 1000, 40 + 190 * static_cast<int>(groups.size()));
      html << "<h3>Time series</h3>\n" << figure_html(rel, label + " time series")
           << caption_block(data_setting(r, cycles.size()) + " Dashed lines: heel strikes of the prosthetic side.");
    }

    // cycle-normalised mean +- sd (CLME Fig. 2 style)
    if (!cycles.empty() && r.column_index("knee_measured_deg") >= 0) {
      const Eigen::VectorXd t = r.column("t_s");
      std::vector<Group> cg;
      for (const Group& g : groups)
        if (g.title == "knee angle" || g.title == "knee velocity") cg.push_back(g);
      std::ostringstream gp;
      gp << "set multiplot layout 1," << cg.size() << " title "
         << gp_quote(label + ": mean +- sd over " + std::to_string(cycles.size()) + " cycles") << "\nset grid\n"
         << "set xlabel 'gait cycle (%)'\nset xrange [0:100]\nset key top left\nset style fill transparent solid 0.2 noborder\n";
      for (std::size_t g = 0; g < cg.size(); ++g) {
        const std::string cdat = (out / "data" / (base + "_cycles" + std::to_string(g) + ".dat")).string();
        std::vector<CycleProfile> prof;
        for (const auto& c : cg[g].cols) prof.push_back(cycle_profile(t, r.column(c), cycles, 101));
        std::string s = "# percent";
        for (const auto& c : cg[g].cols) s += " " + c + "_mean " + c + "_sd";
        s += "\n";
        for (int k = 0; k < 101; ++k) {
          s += fmt(prof[0].percent(k), 6);
          for (const auto& p : prof) {
            s += ' ';
            s += fmt(p.mean(k), 9);
            s += ' ';
            s += fmt(p.sd(k), 9);
          }
          s += "\n";
        }
        write_text(cdat, s);
        gp << "set ylabel " << gp_quote(cg[g].title + " (" + cg[g].ylabel + ")") << "\nplot ";
        for (std::size_t k = 0; k < cg[g].cols.size(); ++k) {
          const std::string col = kColours[k % kColours.size()];
          const int m = 2 + 2 * static_cast<int>(k), sdc = m + 1;
          gp << (k ? ", " : "") << gp_quote(cdat) << " u 1:($" << m << "-$" << sdc << "):($" << m << "+$" << sdc
             << ") w filledcurves lc rgb '" << col << "' notitle, " << gp_quote(cdat) << " u 1:" << m << " w l lw 2 lc rgb '"
             << col << "' t " << gp_quote(cg[g].cols[k]);
        }
        gp << "\n";
      }
      gp << "unset multiplot\n";
      const std::string rel = pl.run(base + "_cycles", gp.str(), 1100, 420);
      std::string cap = data_setting(r, cycles.size()) + " Each cycle (heel strike to heel strike of the prosthetic "
                        "side) resampled to 0..100 %; line = mean, band = +-1 sd.";
      if (r.controller == "clme")
        cap += " CLME Fig. 2 (paper 1): measured knee (knee_measured) vs the raw regression of Eq. 1 (raw_*) and the "
               "Kalman estimate (ref_*). Paper: its own non-impaired subject, goniometer-gyroscope units, treadmill "
               "3 km/h, the mapping fitted on that subject's data. Here: another subject, motion capture, "
               "overground or treadmill as the input says, velocities differentiated offline; with the paper's "
               "preset the velocity offset k is biased on other subjects (docs/clme.md).";
      else if (r.controller == "mlcm")
        cap += " MLCM: the mapped knee (raw_*: Eq. 1-3 on the lagged hip) and the reference after the safe-state "
               "blend and limits (ref_*).";
      else if (r.controller == "fsm")
        cap += " FSM: ref_* is the phase's equilibrium angle (an impedance set point, not an estimate).";
      html << "<h3>Gait-cycle-normalised</h3>\n" << figure_html(rel, label + " cycles") << caption_block(cap);
    }

    // MLCM Fig. 4: lag curve and hip-knee diagrams
    if (!cycles.empty() && r.column_index("thigh_deg") >= 0 && r.column_index("knee_measured_deg") >= 0) {
      const Eigen::VectorXd t = r.column("t_s");
      const int n = 100;  // points per cycle, 0 .. 99 % (periodic)
      const CycleProfile hp = cycle_profile(t, r.column("thigh_deg"), cycles, n + 1);
      const CycleProfile kp = cycle_profile(t, r.column("knee_measured_deg"), cycles, n + 1);
      const double d2r = kPi<double> / 180.0;
      fit::MlcmGroup g;
      g.cycles = hp.cycles;
      g.hip_rad.resize(static_cast<Eigen::Index>(n) * hp.cycles);
      g.knee_rad.resize(g.hip_rad.size());
      double period = 0;
      for (int c = 0; c < hp.cycles; ++c) {
        g.hip_rad.segment(static_cast<Eigen::Index>(c) * n, n) = hp.rows.row(c).head(n).transpose() * d2r;
        g.knee_rad.segment(static_cast<Eigen::Index>(c) * n, n) = kp.rows.row(c).head(n).transpose() * d2r;
        period += cycles[static_cast<std::size_t>(c)].second - cycles[static_cast<std::size_t>(c)].first;
      }
      period /= hp.cycles;
      g.period_s = period;
      g.speed_ms = 1;
      g.label = label;
      try {
        const fit::MlcmLagSearch ls = fit::search_lag(g, fit::MlcmRanges{}, 1);
        const std::string ldat = (out / "data" / (base + "_lag.dat")).string();
        std::string s = "# lag_s lag_pct correlation\n";
        for (Eigen::Index c = 0; c < ls.correlation_curve.size(); ++c)
          s += fmt(static_cast<double>(c) * period / n, 6) + " " + fmt(static_cast<double>(c), 6) + " " +
               fmt(ls.correlation_curve(c), 9) + "\n";
        write_text(ldat, s);
        const Eigen::VectorXd hmean = hp.mean.head(n), kmean = kp.mean.head(n);
        const Eigen::VectorXd hlag = fit::lagged_cyclic(hmean, ls.lag_samples);
        const std::string hdat = (out / "data" / (base + "_hipknee.dat")).string();
        s = "# hip_deg hip_lagged_deg knee_deg\n";
        for (int k = 0; k <= n; ++k) {
          const int kk = k % n;  // close the loop
          s += fmt(hmean(kk), 9) + " " + fmt(hlag(kk), 9) + " " + fmt(kmean(kk), 9) + "\n";
        }
        write_text(hdat, s);
        double used = std::nan("");
        if (r.column_index("lag_s") >= 0) used = r.column("lag_s").tail(std::max<Eigen::Index>(1, t.size() / 2)).mean();
        std::ostringstream gp;
        gp << "set multiplot layout 1,3 title " << gp_quote(label + ": MLCM Fig. 4 (motion lag)") << "\nset grid\n"
           << "set xlabel 'candidate lag (s)'\nset ylabel 'r(mapped, measured knee)'\nset key bottom left\n"
           << "set arrow from " << fmt(ls.lag_s, 6) << ", graph 0 to " << fmt(ls.lag_s, 6)
           << ", graph 1 nohead dt 2 lc rgb '#d62728'\n";
        if (std::isfinite(used))
          gp << "set arrow from " << fmt(used, 6) << ", graph 0 to " << fmt(used, 6) << ", graph 1 nohead dt 3 lc rgb '#2ca02c'\n";
        gp << "plot " << gp_quote(ldat) << " u 1:3 w l lw 2 lc rgb '#1f77b4' t 'correlation'\n"
           << "unset arrow\nset xlabel 'hip angle (deg)'\nset ylabel 'knee angle (deg)'\nset key top left\n"
           << "plot " << gp_quote(hdat) << " u 1:3 w lp pt 7 ps 0.4 lc rgb '#7f7f7f' t 'without lag'\n"
           << "plot " << gp_quote(hdat) << " u 2:3 w lp pt 7 ps 0.4 lc rgb '#1f77b4' t "
           << gp_quote("with lag " + fmt(ls.lag_s, 3) + " s") << "\nunset multiplot\n";
        const std::string rel = pl.run(base + "_fig4", gp.str(), 1200, 400);
        html << "<h3>Motion lag (MLCM Fig. 4)</h3>\n" << figure_html(rel, label + " Fig. 4")
             << caption_block(data_setting(r, cycles.size()) + " Computed by the report from the series (thigh_deg, "
                              "knee_measured_deg): the cycles resampled to 100 points each and concatenated; for every "
                              "candidate lag 0..T the hip is shifted back cyclically and the best quadratic knee(hip) "
                              "(Eq. 1 at fixed speed, normalised with Table II's ranges) is fitted "
                              "(fit::search_lag); red: best lag " + fmt(ls.lag_s, 4) + " s = " +
                              fmt(100 * ls.lag_s / period, 3) + " % of T = " + fmt(period, 4) + " s, r = " +
                              fmt(ls.correlation, 4) + (std::isfinite(used) ? "; green: the lag the controller used "
                              "(mean of lag_s over the second half of the run) " + fmt(used, 4) + " s" : std::string()) +
                              ". Diagrams: mean cycle. Paper 2: groups averaged over >= 20 cycles per speed and "
                              "stride mode, thigh inclination from an IMU, treadmill; here a few cycles of one "
                              "recording, the hip input as the notes above say.");
      } catch (const std::exception& e) {
        res.warnings.push_back(label + ": Fig. 4 not computed: " + e.what());
      }
    }
  }
  if (!res.warnings.empty()) {
    html << "<h2>Warnings</h2>\n<ul>";
    for (const auto& w : res.warnings) html << "<li>" << html_escape(w) << "</li>";
    html << "</ul>\n";
  }
  html << "<p class=\"cap\">Figures: gnuplot, terminal " << html_escape(res.terminal.empty() ? "none" : res.terminal)
       << ". Data files and scripts: data/.</p>\n</body></html>\n";
  res.html = (out / "index.html").string();
  write_text(res.html, html.str());
  return res;
}

}  // namespace tandem::eval
