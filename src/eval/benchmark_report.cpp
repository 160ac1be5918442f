#include "tandem/eval/benchmark_report.hpp"

#include <cmath>
#include <filesystem>
#include <set>
#include <sstream>

#include "plot.hpp"
#include "tandem/io/errors.hpp"

namespace tandem::eval {

namespace fs = std::filesystem;
using namespace detail;

namespace {

std::string num(double v, int decimals) {
  if (!std::isfinite(v)) return "&ndash;";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

std::string mean_sd(const OutputSummary& o, double Scores::*f, int d) {
  if (!std::isfinite(o.mean.*f)) return "&ndash;";
  return num(o.mean.*f, d) + (std::isfinite(o.sd.*f) ? " &plusmn; " + num(o.sd.*f, d) : "");
}

/// Column mean and sample sd of the rows of M.
void col_stats(const Eigen::MatrixXd& M, Eigen::VectorXd& mean, Eigen::VectorXd& sd) {
  mean = M.colwise().mean().transpose();
  sd = Eigen::VectorXd::Zero(M.cols());
  if (M.rows() > 1)
    for (Eigen::Index k = 0; k < M.cols(); ++k)
      sd(k) = std::sqrt((M.col(k).array() - mean(k)).square().sum() / static_cast<double>(M.rows() - 1));
}

const char* kStyle =
    "body{font-family:sans-serif;max-width:1150px;margin:auto;padding:0 12px;line-height:1.35}"
    "table{border-collapse:collapse;margin:6px 0}td,th{border:1px solid #ccc;padding:3px 7px;font-size:90%}"
    "th{background:#f2f2f2}td.n{text-align:right;white-space:nowrap}td.k{white-space:nowrap}img{max-width:100%}"
    ".cap{color:#333;font-size:90%}.warn{color:#b00}code{background:#f4f4f4;word-break:break-all}"
    "tr.base td{background:#eef3f8}small{color:#555}";

}  // namespace

ReportResult write_benchmark_report(const BenchmarkResult& r, const std::vector<EvalMethod>& methods,
                                    const std::vector<EvalTrial>& trials, const BenchmarkReportOptions& o) {
  ReportResult res;
  const fs::path out(o.out_dir);
  Plotter pl = page_plotter(o.out_dir, o.gnuplot, o.format, res.terminal, res.figures, res.warnings);

  std::size_t total_samples = 0;
  for (const EvalTrial& t : trials) total_samples += static_cast<std::size_t>(t.inputs.t.size());
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>tandem eval</title>\n<style>" << kStyle
    << "</style></head><body>\n<h1>tandem eval: knee estimators on unseen subjects</h1>\n"
    << "<p>Leave one subject out: for each of the " << r.subjects.size() << " subjects, every method is trained on the "
    << "trials of the other subjects and estimates the knee of the held-out subject's trials, replayed sample by sample "
    << "through the controller's real <code>step()</code>. " << r.trials << " trial sides (a trial with its prosthetic "
    << "side; able-bodied data serve both sides), " << r.strides << " whole strides scored.</p>\n"
    << "<p>Inputs: " << o.inputs.size() << " files, listed with their hashes and the command under <a href=\"#inputs\">"
    << "Command and inputs</a>" << (o.seconds >= 0 ? "; reading, training and scoring took " + num(o.seconds, 2) + " s (wall time)" : std::string())
    << ". Methods and folds: <a href=\"#methods\">Methods</a>, <a href=\"#folds\">Folds</a>.</p>\n";
  if (res.terminal.empty()) h << "<p class=\"warn\">gnuplot was not found: no figures (install gnuplot-nox).</p>\n";

  // ---- summary ---------------------------------------------------------------------------------
  h << "<h2>Summary</h2>\n<table><tr><th>output</th><th>method</th><th>subjects</th><th>knee RMSE (deg)<br><small>mean "
       "&plusmn; sd over subjects</small></th><th>pooled<br><small>deg</small></th><th>r</th><th>|peak flexion error| "
       "(deg)</th><th>|peak timing error| (% cycle)</th><th>knee velocity RMSE (deg/s)</th><th>coverage<br><small>scored / "
       "not ready samples</small></th></tr>\n";
  for (const OutputSummary& s : r.outputs) {
    h << "<tr" << (s.method == "mean_curve" ? " class=\"base\"" : "") << "><td class=\"k\"><a href=\"#out_"
      << safe_name(s.output.key) << "\">" << html_escape(s.output.key) << "</a></td><td>" << html_escape(s.output.label)
      << (s.method == "mean_curve" ? " <small>(baseline)</small>" : "")
      << "</td><td class=\"n\">" << s.subjects_scored << "/" << r.subjects.size() << "</td><td class=\"n\"><b>"
      << mean_sd(s, &Scores::rmse_deg, 2) << "</b></td><td class=\"n\">" << num(s.pooled.rmse_deg, 2)
      << "</td><td class=\"n\">" << mean_sd(s, &Scores::r, 3) << "</td><td class=\"n\">"
      << mean_sd(s, &Scores::peak_abs_error_deg, 1) << "</td><td class=\"n\">" << mean_sd(s, &Scores::timing_abs_error_pct, 1)
      << "</td><td class=\"n\">" << mean_sd(s, &Scores::velocity_rmse_degps, 0) << "</td><td class=\"n\">"
      << num(100 * s.pooled.coverage(), 1) << " %<br><small>" << s.pooled.samples << " / " << s.pooled.not_ready
      << (s.pooled.period_assumed ? "<br>" + std::to_string(s.pooled.period_assumed) + " period assumed" : std::string())
      << "</small></td></tr>\n";
  }
  h << "</table>\n"
    << caption_block(
           "Scored: the samples of every whole stride of the prosthetic side (heel strike to the next heel strike of "
           "that side, from the file's events; t0 <= t < t1), and only where the estimator reports ready (samples "
           "flagged not ready are excluded and counted under coverage). RMSE and r per subject over all its scored "
           "samples; mean and sd over the subjects; pooled: over every scored sample of every subject. Peak flexion: "
           "the largest knee angle of a stride, estimate minus measured, and its timing in % of the stride, mean of "
           "the absolute values over the strides whose samples are all ready. Shaded rows: the baselines; the oracle bound "
           "knows each scored stride's heel strikes in advance. Period assumed: scored samples on MLCM's start values of "
           "period and speed (no period measured between two heel strikes yet).");

  // ---- per subject -----------------------------------------------------------------------------
  h << "<h2>Per subject</h2>\n";
  {
    const std::string dat = (out / "data" / "per_subject_rmse.dat").string();
    std::string s = "# index subject";
    for (const auto& os : r.outputs) s += " " + os.output.key;
    s += "\n";
    for (std::size_t i = 0; i < r.per_subject.size(); ++i) {
      s += std::to_string(i) + " " + safe_name(r.per_subject[i].subject);
      for (const Scores& sc : r.per_subject[i].outputs) {
        s += ' ';
        s += fmt(sc.rmse_deg, 6);
      }
      s += "\n";
    }
    write_text(dat, s);
    std::ostringstream gp;
    gp << "set datafile missing 'n/a'\nset grid ytics\nset key outside right top\nset ylabel 'knee RMSE (deg)'\n"
       << "set xlabel 'held-out subject'\nset xtics rotate by -30\nset yrange [0:*]\nset xrange [-0.5:"
       << (static_cast<double>(r.per_subject.size()) - 0.5) << "]\nset title "
       << gp_quote("knee angle RMSE of each held-out subject, per method") << "\nplot ";
    for (std::size_t k = 0; k < r.outputs.size(); ++k)
      gp << (k ? ", " : "") << pl.file(dat) << " u 1:" << (k + 3) << (k == 0 ? ":xtic(2)" : "") << " w lp lw 2 pt "
         << (5 + static_cast<int>(k) % 8) << " ps 1.2 lc rgb '" << kColours[k % kColours.size()] << "' t "
         << gp_quote(r.outputs[k].output.key);
    gp << "\n";
    h << figure_html(pl.run("per_subject_rmse", gp.str(), 1100, 430), "per-subject knee RMSE");
  }
  h << "<table><tr><th>subject</th><th>trial sides</th><th>strides</th>";
  for (const auto& os : r.outputs) h << "<th>" << html_escape(os.output.key) << "</th>";
  h << "</tr>\n";
  for (const SubjectScores& ss : r.per_subject) {
    h << "<tr><td class=\"k\">" << html_escape(ss.subject) << "</td><td class=\"n\">" << ss.trials.size()
      << "</td><td class=\"n\">" << ss.strides << "</td>";
    for (const Scores& sc : ss.outputs) {
      h << "<td class=\"n\">" << num(sc.rmse_deg, 2);
      if (sc.not_ready > 0) h << "<br><small>" << sc.not_ready << " not ready</small>";
      h << "</td>";
    }
    h << "</tr>\n";
  }
  h << "</table>\n"
    << caption_block("Knee angle RMSE (deg) of each held-out subject over its scored samples; \"not ready\": samples of "
                     "whole strides excluded because the estimator flagged them. A dash: nothing scored (see the folds "
                     "below for the reason).");

  // ---- one figure per output ---------------------------------------------------------------------
  h << "<h2>Estimated vs measured knee over the gait cycle</h2>\n"
    << caption_block("Each whole stride whose samples are all ready, normalised to 0..100 % of the gait cycle (heel "
                     "strike to heel strike of the prosthetic side); lines: mean over the strides of every held-out "
                     "subject, bands: +- 1 sd. Left: the measured knee (black) and the estimate; right: estimate minus "
                     "measured.");
  for (std::size_t k = 0; k < r.outputs.size(); ++k) {
    const OutputSummary& os = r.outputs[k];
    const std::string name = "cycle_" + std::to_string(k) + "_" + safe_name(os.output.key);
    h << "<h3 id=\"out_" << safe_name(os.output.key) << "\">" << html_escape(os.output.key) << ": "
      << html_escape(os.output.label) << "</h3>\n";
    const StrideCurves& c = os.curves;
    if (c.measured.rows() == 0) {
      h << "<p class=\"warn\">No stride of this output was ready over all its samples: no figure.</p>\n";
      continue;
    }
    Eigen::VectorXd mm, ms, em, es, dm, ds;
    col_stats(c.measured, mm, ms);
    col_stats(c.estimated, em, es);
    col_stats(c.estimated - c.measured, dm, ds);
    const Eigen::Index n = c.measured.cols();
    std::string s = "# percent measured_mean measured_sd estimate_mean estimate_sd error_mean error_sd (deg)\n";
    for (Eigen::Index i = 0; i < n; ++i)
      s += fmt(100.0 * static_cast<double>(i) / static_cast<double>(n - 1), 6) + " " + fmt(mm(i), 8) + " " + fmt(ms(i), 8) +
           " " + fmt(em(i), 8) + " " + fmt(es(i), 8) + " " + fmt(dm(i), 8) + " " + fmt(ds(i), 8) + "\n";
    const std::string dat = (out / "data" / (name + ".dat")).string();
    write_text(dat, s);
    const std::set<std::string> subj(c.subject.begin(), c.subject.end());
    const std::string col = kColours[(k + 1) % kColours.size()];
    std::ostringstream gp;
    gp << "set multiplot layout 1,2 title " << gp_quote(os.output.label + ": " + std::to_string(c.measured.rows()) +
                                                        " strides of " + std::to_string(subj.size()) + " held-out subjects")
       << "\nset grid\nset xlabel 'gait cycle (%)'\nset xrange [0:100]\nset style fill transparent solid 0.2 noborder\n"
       << "set key top left\nset ylabel 'knee angle (deg)'\nset yrange [*<-10:80<*]\nplot " << pl.file(dat)
       << " u 1:($2-$3):($2+$3) w filledcurves lc rgb '#555555' notitle, " << pl.file(dat)
       << " u 1:2 w l lw 2 lc rgb '#000000' t 'measured', " << pl.file(dat) << " u 1:($4-$5):($4+$5) w filledcurves lc rgb '"
       << col << "' notitle, " << pl.file(dat) << " u 1:4 w l lw 2 lc rgb '" << col << "' t 'estimated'\n"
       << "set ylabel 'estimate - measured (deg)'\nset yrange [*<-30:30<*]\nset key top right\nplot " << pl.file(dat)
       << " u 1:($6-$7):($6+$7) w filledcurves lc rgb '" << col << "' notitle, " << pl.file(dat) << " u 1:6 w l lw 2 lc rgb '"
       << col << "' t 'error', 0 w l lc rgb '#000000' dt 2 notitle\nunset multiplot\n";
    h << figure_html(pl.run(name, gp.str(), 1100, 380), os.output.label)
      << "<p class=\"cap\">Knee RMSE " << mean_sd(os, &Scores::rmse_deg, 2) << " deg over the subjects (pooled "
      << num(os.pooled.rmse_deg, 2) << " deg); " << os.pooled.peak_strides << " of " << os.pooled.strides
      << " strides fully ready.</p>\n";
  }

  // ---- methods -----------------------------------------------------------------------------------
  h << "<h2 id=\"methods\">Methods</h2>\n<table><tr><th>method</th><th>outputs</th><th>what it is</th></tr>\n";
  for (const EvalMethod& m : methods) {
    std::string outs;
    for (const auto& x : m.outputs) outs += (outs.empty() ? "" : "<br>") + html_escape(x.key);
    h << "<tr><td class=\"k\">" << html_escape(m.id) << (m.fitted ? "" : "<br><small>fixed file</small>") << "</td><td class=\"k\">"
      << outs << "</td><td>" << html_escape(m.description) << "</td></tr>\n";
  }
  h << "</table>\n";
  if (!r.method_seconds.empty()) {
    h << "<p class=\"cap\">Time per method (training and estimating, all folds): ";
    for (std::size_t i = 0; i < r.method_seconds.size(); ++i)
      h << (i ? ", " : "") << html_escape(r.method_seconds[i].first) << " " << num(r.method_seconds[i].second, 3) << " s";
    h << ".</p>\n";
  }

  // ---- folds -------------------------------------------------------------------------------------
  h << "<h2 id=\"folds\">Folds</h2>\n<table><tr><th>held out</th><th>training subjects</th><th>training trial sides</th><th>training "
       "strides</th><th>held-out trial sides</th><th>notes</th></tr>\n";
  for (const FoldInfo& f : r.folds) {
    std::string notes;
    for (const auto& n : f.notes) notes += (notes.empty() ? "" : "<br>") + html_escape(n);
    h << "<tr><td class=\"k\">" << html_escape(f.held_out) << "</td><td class=\"n\">" << f.train_subjects.size()
      << "</td><td class=\"n\">" << f.train_trials << "</td><td class=\"n\">" << f.train_strides << "</td><td class=\"n\">"
      << f.test_trials << "</td><td>" << notes << "</td></tr>\n";
  }
  h << "</table>\n";

  // ---- inputs ------------------------------------------------------------------------------------
  h << "<h2 id=\"inputs\">Command and inputs</h2>\n<p><code>" << html_escape(o.command) << "</code></p>\n"
    << "<table><tr><th>role</th><th>file</th><th>FNV-1a 64</th></tr>\n";
  for (const ReportInput& in : o.inputs)
    h << "<tr><td class=\"k\">" << html_escape(in.role) << "</td><td><code>" << html_escape(in.path) << "</code></td><td><code>"
      << html_escape(in.hash) << "</code></td></tr>\n";
  h << "</table>\n<table><tr><th>trial side</th><th>subject</th><th>samples</th><th>whole strides</th></tr>\n";
  for (const EvalTrial& t : trials)
    h << "<tr><td class=\"k\">" << html_escape(t.name) << "</td><td class=\"k\">" << html_escape(t.subject)
      << "</td><td class=\"n\">" << t.inputs.t.size() << "</td><td class=\"n\">" << t.strides.size() << "</td></tr>\n";
  h << "</table>\n<p class=\"cap\">" << total_samples << " samples in all.</p>\n";
  if (!trials.empty() && !trials.front().inputs.notes.empty()) {
    h << "<p>How the replay inputs were prepared (first trial side; the others alike):</p><ul>";
    for (const auto& n : trials.front().inputs.notes) h << "<li>" << html_escape(n) << "</li>";
    h << "</ul>\n";
  }
  if (!r.notes.empty()) {
    h << "<h2>Notes</h2>\n<ul>";
    for (const auto& n : r.notes) h << "<li>" << html_escape(n) << "</li>";
    h << "</ul>\n";
  }
  if (!res.warnings.empty()) {
    h << "<h2>Warnings</h2>\n<ul>";
    for (const auto& w : res.warnings) h << "<li>" << html_escape(w) << "</li>";
    h << "</ul>\n";
  }
  h << "<p class=\"cap\">Figures: gnuplot, terminal " << html_escape(res.terminal.empty() ? "none" : res.terminal)
    << ". Data files and scripts: data/. Written by tandem eval (docs/evaluation.md).</p>\n</body></html>\n";
  res.html = (out / "index.html").string();
  write_text(res.html, h.str());
  return res;
}

}  // namespace tandem::eval
