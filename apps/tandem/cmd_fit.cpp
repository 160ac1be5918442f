// `tandem fit <method>`: training of a coordination mapping from recorded gait, writing a parameter
// file and a report. Methods: `clme` (paper 1), `mlcm` (paper 2) and `phase` (docs/phase.md);
// docs/training.md. Each fit is a job of tandem::eval (eval::run_clme_fit_job, clme_job.hpp;
// eval::run_mlcm_fit_job, mlcm_job.hpp; eval::run_phase_fit_job, phase_job.hpp, in tandem/eval/),
// shared with the Python module; this file parses the options, draws the progress bars and prints.
//
// Adding a method: write a `FitMethod setup_<method>(CLI::App& fit)` that adds its sub-subcommand
// to `fit` and returns the action, and list it in kFitMethods below.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <memory>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>

#include "command.hpp"
#include "progress.hpp"
#include "tandem/io/files.hpp"
#include "tandem/eval/clme_job.hpp"
#include "tandem/eval/mlcm_job.hpp"
#include "tandem/eval/phase_job.hpp"
#include "tandem/fit/cross_validation.hpp"
#include "tandem/fit/mlcm_fit.hpp"
#include "tandem/fit/mlcm_strides.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/manifest.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/mlcm_groups.hpp"
#include "tandem/io/params_mlcm.hpp"

namespace tandem::app {
namespace {

using FitAction = std::function<int()>;
using FitMethod = FitAction (*)(CLI::App& fit);

// --output, --force and --name of a fit whose file is validated and re-read by `loader` before it is
// renamed into place (fit clme, fit phase).
void add_reread_output_options(CLI::App* s, std::string& output, bool& force, std::string& name, const std::string& loader) {
  s->add_option("--output", output,
                "Parameter file to write (validated, re-read by " + loader +
                    ", then renamed into place; nothing on error; refused if it exists, unless --force, and if it is "
                    "one of the inputs)");
  s->add_flag("--force", force, kForceHelp);
  s->add_option("--name", name, "\"name\" of the written parameter file")->capture_default_str();
}

// The last lines of a fit's text report: its time and the file it wrote. Returns the exit code 0.
int print_fit_footer(double seconds, const std::string& output) {
  std::printf("\n  %.3f s\n", seconds);
  if (!output.empty()) std::printf("  wrote %s\n", output.c_str());
  return 0;
}

// ---- fit mlcm ---------------------------------------------------------------------------------
// The job is tandem::eval (eval::run_mlcm_fit_job, tandem/eval/mlcm_job.hpp); this part parses the
// options, draws the progress bars and prints.

struct MlcmCliOptions {
  eval::MlcmFitJob job;
  bool json = false;
};

int run_fit_mlcm(MlcmCliOptions& o) {
  o.job.data_root = data_root();
  Progress lag_bar("lag search"), cv_bar("leave-one-group-out");
  o.job.progress = [&](const std::string& stage, std::size_t done, std::size_t total) {
    (stage == "lag search" ? lag_bar : cv_bar)(done, total);
  };
  const eval::MlcmFitJobResult res = eval::run_mlcm_fit_job(o.job);
  if (o.json) {
    std::printf("%s\n", res.to_json().dump(2).c_str());
    return 0;
  }
  const fit::MlcmFitResult& r = res.trained.fit;
  const MlcmParams<double>& tp = res.trained.params;
  std::printf("tandem fit mlcm: %zu groups from %s (lag search at dt/%d)\n", res.groups, res.input.c_str(),
              res.lag_subdivisions);
  for (const auto& n : res.notes) std::printf("  note: %s\n", n.c_str());
  std::printf("\n");
  std::printf("  %-10s %7s %7s %6s %8s %6s %9s %8s %8s %9s\n", "group", "v m/s", "v km/h", "T s", "lag s", "lag %",
              "Eq.9 s", "r", "r(Phi)", "RMSE deg");
  for (const auto& g : r.groups)
    std::printf("  %-10s %7.3f %7.2f %6.3f %8.4f %6.1f %9.4f %8.4f %8.4f %9.2f\n", g.label.c_str(), g.speed_ms,
                g.speed_ms * 3.6, g.period_s, g.search.lag_s, 100 * g.search.lag_s / g.period_s, g.lag_model_s,
                g.search.correlation, g.correlation_phi, g.rmse_deg);
  std::printf("\n  Phi (B00 B10 B01 B11 B02 B12), B1m per km/h: %.4f %.4f %.4f %.4f %.4f %.4f\n", r.phi(0), r.phi(1) / 3.6,
              r.phi(2), r.phi(3) / 3.6, r.phi(4), r.phi(5) / 3.6);
  std::printf("  Eq. 9 (%s): A0 = %.4f s, A1 = %.4f per km/h (%.4f s/m), A2 = %.4f; RMSE vs searched lags %.4f s\n",
              r.lag_fitted ? "fitted" : "template, not fitted", r.lag.a0, r.lag.a1 / 3.6, r.lag.a1, r.lag.a2,
              r.lag_rmse_s);
  if (res.trained.lag_from_template && r.lag_fitted)
    std::printf("  Eq. 9 used: the template's A0 = %.4f s, A1 = %.4f per km/h, A2 = %.4f (the fitted one is refused, see "
                "the note)\n",
                tp.lag.a0, tp.lag.a1 / 3.6, tp.lag.a2);
  std::printf("  written ranges: speed %.3f..%.3f m/s (the training speeds inside the template's), hip %.1f..%.1f deg (%s), leg length %.3f m "
              "(%s)\n",
              tp.gait.speed_min, tp.gait.speed_max, rad2deg(tp.mapping.hip_min), rad2deg(tp.mapping.hip_max),
              res.hip_range_given ? "--hip-range" : "the training hip angles", tp.gait.leg_length,
              tp.gait.leg_length != res.template_params.gait.leg_length ? "the training trials' metadata"
                                                                         : "the template's; set the wearer's");
  std::printf("  knee RMSE of the mapping over all groups: %.2f deg; %.3f s\n", r.rmse_deg, res.seconds);
  if (res.cross_validated) {
    const fit::MlcmCvResult& cv = res.cross_validation;
    std::printf("\n  Leave-one-%s-out: each group's knee predicted by the fit on the groups of the other %ss (their\n"
                "  Phi, and the lag of their Eq. 9 at this group's v and T; %s)\n",
                res.cv_by.c_str(), res.cv_by.c_str(), res.no_lag_model ? "Eq. 9 from the template" : "Eq. 9 refitted per fold");
    std::printf("  %-10s %7s %6s %9s %8s %9s\n", "group", "v m/s", "T s", "Eq.9 s", "r", "RMSE deg");
    for (const auto& g : cv.groups)
      std::printf("  %-10s %7.3f %6.3f %9.4f %8.4f %9.2f\n", g.label.c_str(), g.speed_ms, g.period_s, g.lag_s,
                  g.correlation, g.rmse_deg);
    std::printf("  cross-validated knee RMSE: %.2f deg over all groups, %.2f deg without the lowest and highest speed\n",
                cv.rmse_deg, cv.rmse_deg_interior);
  }
  if (!res.output.empty()) std::printf("  wrote %s\n", res.output.c_str());
  return 0;
}

FitAction setup_mlcm(CLI::App& fit) {
  auto o = std::make_shared<MlcmCliOptions>();
  eval::MlcmFitJob& j = o->job;
  CLI::App* s = fit.add_subcommand(
      "mlcm", "Fit MLCM (Lv et al. 2024, Eq. 1-9): per-group motion lag, Phi, and A0..A2 of Eq. 9, from a long-format "
              "CSV with one gait cycle per group, or from C3D marker trials, one group per stride (docs/training.md)");
  auto* in = s->add_option("--input", j.input, "Long-format CSV: one row per sample (a path or data:<path>)");
  auto* c3 = s->add_option("--c3d", j.c3d,
                           "C3D trial with markers and Foot Strike events, repeatable: one group per whole stride and "
                           "side, angles from the lateral leg and pelvis markers (docs/training.md)");
  in->excludes(c3);
  add_marker_options(s, j.leg_markers, j.side_prefixes, j.pelvis_markers, j.max_marker_gap_s);
  s->add_option("--samples-per-stride", j.samples_per_stride, "With --c3d: uniform samples per stride")
      ->check(CLI::Range(10, 10000))
      ->capture_default_str();
  s->add_option("--group-column", j.group_column, "Numeric column identifying a group (speed x stride mode)");
  auto* sp = s->add_option("--speed-column", j.speed_column, "Walking-speed column (unit: --speed-unit)");
  auto* fr = s->add_option("--froude-column", j.froude_column, "Froude-number column: v = Fr sqrt(g l_leg)");
  sp->excludes(fr);
  s->add_option("--speed-unit", j.speed_unit, "Unit of --speed-column: m/s or km/h")
      ->check(CLI::IsMember({"m/s", "km/h"}))
      ->capture_default_str();
  s->add_option("--leg-length", j.leg_length, "Leg length for --froude-column, m")->check(finite_range(0.2, 2, "m"));
  auto* pc = s->add_option("--period-column", j.period_column, "Gait-period column, s");
  auto* pt = s->add_option("--period-table", j.period_table,
                           "Gait periods, s, one per group in ascending order of the group value (comma separated)")
                 ->delimiter(',')
                 ->check(finite_range(0, 10, "s", true));
  auto* pf = s->add_option("--period", j.period, "One gait period for every group, s")->check(finite_range(0, 10, "s", true));
  pc->excludes(pt)->excludes(pf);
  pt->excludes(pf);
  s->add_option("--phase-column", j.phase_column, "Cycle-phase column, percent 0..100 (uniform; 100 % repeats 0 %)");
  s->add_option("--hip-column", j.hip_column, "Hip angle column, deg");
  s->add_option("--knee-column", j.knee_column, "Knee angle column, deg");
  s->add_flag("--negate-hip", j.negate_hip, "Negate the hip column (to make flexion positive)");
  s->add_flag("--negate-knee", j.negate_knee, "Negate the knee column (e.g. OpenSim knee_angle)");
  s->add_option("--hip-range", j.hip_range_deg, "Eq. 2 normalisation range MIN,MAX deg (default: the training hip angles' smallest and largest)")
      ->expected(2)
      ->delimiter(',')
      ->check(finite_range(-360, 360, "deg"));
  s->add_option("--knee-range", j.knee_range_deg, "Eq. 3 normalisation range MIN,MAX deg (default: the template's)")
      ->expected(2)
      ->delimiter(',')
      ->check(finite_range(-360, 360, "deg"));
  s->add_option("--template", j.template_file,
                "MLCM parameter file giving every untrained field (gains, limits, units): a file or preset:<name>")
      ->capture_default_str();
  s->add_option("--output", j.output,
                "Parameter file to write (atomically; nothing is written on error; refused if it exists, unless "
                "--force, and if it is one of the inputs)");
  s->add_flag("--force", j.force, kForceHelp);
  s->add_option("--hip-angle-def", j.hip_angle_def,
                "What the hip column is: hip_joint (motion capture) or thigh_inclination (thigh IMU, the paper); "
                "written to the file (required with --output)")
      ->check(CLI::IsMember({"hip_joint", "thigh_inclination"}));
  s->add_option("--name", j.name, "\"name\" of the written parameter file")->capture_default_str();
  s->add_option("--lag-subdivisions", j.lag_subdivisions,
                "Candidate lags per sample interval (1 = every sample; k = steps of dt/k, interpolated)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  s->add_flag("--no-lag-model", j.no_lag_model, "Do not fit Eq. 9; keep the template's A0, A1, A2");
  s->add_flag("--cv", j.cv,
              "Also cross-validate: leave one group out, predict its knee from its hip with the other groups' fit");
  s->add_option("--cv-by", j.cv_by,
                "Folds of --cv: group (one group out), or with --c3d: file (one trial out) or subject (the file name "
                "up to its first '_', e.g. 2014001 in 2014001_C4_05.c3d: leave-one-subject-out)")
      ->check(CLI::IsMember({"group", "file", "subject"}))
      ->capture_default_str();
  s->add_flag("--json", o->json, "Machine-readable output");
  return [o, s]() -> int {
    if (!s->parsed()) return -1;
    // the checks of the options together (--input or --c3d, the columns, --hip-angle-def) are the job's
    return run_fit_mlcm(*o);
  };
}

// ---- fit clme ---------------------------------------------------------------------------------

// The job is tandem::eval (eval::run_clme_fit_job, tandem/eval/clme_job.hpp); this part parses the
// options, draws the progress bars and prints.

struct ClmeCliOptions {
  eval::ClmeFitJob job;
  bool json = false;
};

int run_fit_clme(ClmeCliOptions& o) {
  o.job.data_root = data_root();
  Progress read_bar("reading trials"), cv_bar("leave-one-subject-out");
  o.job.progress = [&](const std::string& stage, std::size_t done, std::size_t total) {
    (stage == "reading trials" ? read_bar : cv_bar)(done, total);
  };
  const eval::ClmeFitJobResult res = eval::run_clme_fit_job(o.job);
  if (o.json) {
    std::printf("%s\n", res.to_json().dump(2).c_str());
    return 0;
  }
  const eval::ClmeTrainingResult& r = res.training;
  const double r2d = 180.0 / kPi<double>;
  const Eigen::MatrixXd K = r.params.mapping.K;
  const Eigen::VectorXd k = Eigen::VectorXd(r.params.mapping.k) * r2d;
  const Eigen::MatrixXd R = Eigen::MatrixXd(r.params.kalman[0].R) * r2d * r2d;
  const double q = r.params.kalman[0].process_noise * r2d * r2d;
  std::printf("tandem fit clme: %zu trials (%zu sound->prosthetic directions, %zu samples) of %zu subjects; "
              "prosthetic side %s; activity %s\n",
              res.trials, res.directions, r.fit.samples, r.subjects.size(), res.prosthetic_side.c_str(),
              res.activity.c_str());
  std::printf("  Eq. 1: (knee, dknee) = K (hip, knee, dhip, dknee)_sound + k\n");
  std::printf("  K = [%9.4f %9.4f %9.4f s %9.4f s]   k = %9.2f deg\n", K(0, 0), K(0, 1), K(0, 2), K(0, 3), k(0));
  std::printf("      [%7.3f/s %7.3f/s %9.4f   %9.4f  ]       %9.2f deg/s\n", K(1, 0), K(1, 1), K(1, 2), K(1, 3), k(1));
  std::printf("  Kalman R (residual covariance) = [[%.2f, %.2f], [%.2f, %.2f]] deg^2, deg^2/s, deg^2/s^2;"
              " q = %.4g deg^2/s^3 (%s)\n",
              R(0, 0), R(0, 1), R(1, 0), R(1, 1), q, res.process_noise_deg > 0 ? "--process-noise" : "template");
  std::printf("\n  %-34s %8s %10s %8s %12s %8s %7s\n", "prosthetic knee", "samples", "angle deg", "r", "vel deg/s", "r",
              "faulty");
  auto line = [](const char* what, const eval::ClmeScores& s, bool kf) {
    std::printf("  %-34s %8zu %10.2f %8.3f %12.1f %8.3f %7s\n", what, s.samples, s.rmse_angle_deg, s.r_angle,
                s.rmse_velocity_degps, s.r_velocity, kf ? std::to_string(s.samples_with_faults).c_str() : "-");
  };
  line("in-sample, raw regression (Eq. 1)", r.in_sample_raw, false);
  line("in-sample, Kalman-filtered", r.in_sample_kalman, true);
  if (r.cross_validated) {
    line("leave-one-subject-out, raw", r.cv_raw, false);
    line("leave-one-subject-out, Kalman", r.cv_kalman, true);
    std::printf("\n  held-out trials (fit on the other subjects):\n  %-44s %10s %10s %12s %12s\n", "trial", "raw deg",
                "KF deg", "raw deg/s", "KF deg/s");
    for (const auto& t : r.cv_trials)
      std::printf("  %-44s %10.2f %10.2f %12.1f %12.1f\n", (t.subject + " " + t.name).c_str(), t.raw.rmse_angle_deg,
                  t.kalman.rmse_angle_deg, t.raw.rmse_velocity_degps, t.kalman.rmse_velocity_degps);
  } else {
    std::printf("  (no cross-validation: %s)\n", res.no_cv ? "--no-cv" : "one subject only");
  }
  return print_fit_footer(res.seconds, res.output);
}

FitAction setup_clme(CLI::App& fit) {
  auto o = std::make_shared<ClmeCliOptions>();
  eval::ClmeFitJob& j = o->job;
  CLI::App* s = fit.add_subcommand(
      "clme", "Fit CLME (Vallery et al., BLUE of Eq. 2-6): sound hip and knee -> prosthetic knee, Kalman noise from "
              "the residuals; in-sample and leave-one-subject-out report (docs/training.md)");
  auto* mf = s->add_option("--manifest", j.manifest,
                           "JSON manifest of the trials: {\"trials\": [{\"subject\", \"file\", \"map\"}, ...]} "
                           "(docs/training.md)");
  s->add_option("--manifest-base", j.manifest_base,
                "Folder of the manifest's trial files (overrides its \"base\"; for a data set kept elsewhere)");
  auto* tr = s->add_option("--trial", j.trials,
                           "A trial file (.csv/.txt, .mot/.sto, .c3d); repeat for several, each with its --subject");
  mf->excludes(tr);
  s->add_option("--subject", j.subjects, "Subject id of each --trial, in the same order (or one for all)");
  s->add_option("--map", j.maps,
                "Column map of the --trial files: a JSON map file, or builtin:opensim_ik:+1 | builtin:opensim_ik:-1 | "
                "builtin:plugin_gait[:SUFFIX]; one for all or one per --trial");
  add_prosthetic_side_option(s, j.prosthetic_side,
                             "Which knee is estimated: left, right (also l, r; any case), or both (each trial used in "
                             "both directions); default: the manifest's prosthetic_side, else right. Written to the "
                             "file as prosthetic_side (both: \"any\")",
                             true);
  s->add_option("--activity", j.activity,
                "Activity label written to the file: level, stair_ascent, stair_descent, ... (default: the "
                "manifest's, else level)");
  s->add_option("--template", j.template_file,
                "CLME parameter file giving the untrained fields (process noise q, limits, safe state, controller): a "
                "file or preset:<name>")
      ->capture_default_str();
  s->add_option("--process-noise", j.process_noise_deg,
                "Kalman process noise q, deg^2/s^3 (default: the template's)")
      ->check(finite_range(0, 1e12, "deg^2/s^3"));
  s->add_option("--velocity-cutoff", j.velocity_cutoff_hz,
                "Low-pass (zero-phase Butterworth) before differentiating the angles, Hz (0: plain central "
                "difference); files' own velocity columns are used as they are")
      ->check(finite_range(0, 1000, "Hz"))
      ->capture_default_str();
  add_reread_output_options(s, j.output, j.force, j.name, "load_clme");
  s->add_flag("--no-cv", j.no_cv, "Skip leave-one-subject-out (done by default with >= 2 subjects)");
  s->add_flag("--json", o->json, "Machine-readable output");
  return [o, s]() -> int {
    if (!s->parsed()) return -1;
    // the checks of the options together (--manifest or --trial, --subject and --map) are the job's
    return run_fit_clme(*o);
  };
}

// ---- fit phase --------------------------------------------------------------------------------
// The job is tandem::eval (eval::run_phase_fit_job, tandem/eval/phase_job.hpp); this part parses the
// options, draws the progress bars and prints.

struct PhaseCliOptions {
  eval::PhaseFitJob job;
  bool json = false;
};

int run_fit_phase(PhaseCliOptions& o) {
  o.job.data_root = data_root();
  Progress read_bar("reading trials"), fold_bar("leave-one-" + o.job.cv_by + "-out");
  o.job.progress = [&](const std::string& stage, std::size_t done, std::size_t total) {
    (stage == "reading trials" ? read_bar : fold_bar)(done, total);
  };
  const eval::PhaseFitJobResult r = eval::run_phase_fit_job(o.job);
  if (o.json) {
    std::printf("%s\n", r.to_json().dump(2).c_str());
    return 0;
  }
  const double r2d = 180.0 / kPi<double>;
  const PhaseParams<double>& p = r.fit.params;
  const eval::PhaseFitReport& fr = r.fit.report;
  std::printf("tandem fit phase: %zu prosthetic-side trials from %zu files, %zu whole strides; %s; %s\n", r.trial_sides,
              r.c3d.size() + r.trials.size(), fr.strides, r.hip_angle_def.c_str(), r.load_cell.c_str());
  for (const auto& n : r.notes) std::printf("  note: %s\n", n.c_str());
  std::printf("  portrait: thigh centre %.2f deg, velocity scale %.3f 1/s, amplitude %.2f deg\n",
              p.portrait.thigh_center * r2d, p.portrait.velocity_scale, p.portrait.amplitude * r2d);
  std::printf("  stride period prior %.3f +- %.3f s; portrait map RMS %.4f cycles over %zu samples\n", fr.period_mean_s,
              fr.period_sd_s, fr.map_rmse_cycles, fr.map_samples);
  if (p.load.use)
    std::printf("  load cell: heel strike at phase %.4f (%zu), toe off at phase %.4f (%zu)%s\n", p.load.heel_strike_phase,
                fr.heel_strikes, p.load.toe_off_phase, fr.toe_offs, p.load.use_toe_off ? "" : " (not used)");
  std::printf("  knee model: %d harmonics x 3 terms, in-sample RMSE %.2f deg over %zu samples\n",
              p.knee.term[0].harmonics, fr.knee_rmse_deg, fr.knee_samples);
  std::printf("\n  %-50s %8s %8s %10s %11s %7s\n", "trial (real-time step, whole strides)", "scored", "not rdy",
              "knee deg", "vel deg/s", "r");
  auto line = [](const std::string& what, const eval::PhaseScores& s) {
    std::printf("  %-50s %8zu %8zu %10.2f %11.1f %7.3f\n", what.c_str(), s.samples, s.samples_not_ready,
                s.rmse_angle_deg, s.rmse_velocity_degps, s.r_angle);
  };
  line("in-sample, all trials", r.in_sample);
  if (r.cross_validated) {
    const eval::PhaseLosoResult& cv = r.cross_validation;
    std::printf("\n  leave-one-%s-out (fit on the others, the held-out one replayed):\n", r.cv_by.c_str());
    for (const auto& s : cv.subjects) line("held out " + s.subject, s.scores);
    line("pooled", cv.pooled);
    std::printf("  mean over %zu held-out %ss: knee %.2f deg, velocity %.1f deg/s\n", cv.subjects.size(),
                r.cv_by.c_str(), cv.mean_rmse_angle_deg, cv.mean_rmse_velocity_degps);
  }
  return print_fit_footer(r.seconds, r.output);
}

FitAction setup_phase(CLI::App& fit) {
  auto o = std::make_shared<PhaseCliOptions>();
  CLI::App* s = fit.add_subcommand(
      "phase", "Fit the phase estimator (docs/phase.md): thigh phase portrait -> gait phase (load cell aligned) -> "
               "knee, from C3D marker trials or replay trials; leave-one-subject-out with --cv");
  s->add_option("--c3d", o->job.c3d,
                "C3D trial with markers and Foot Strike / Foot Off events, repeatable: angles from the lateral leg and "
                "pelvis markers (as fit mlcm --c3d); a path or data:<path>");
  add_marker_options(s, o->job.leg_markers, o->job.side_prefixes, o->job.pelvis_markers, o->job.max_marker_gap_s);
  s->add_option("--trial", o->job.trials,
                "Another trial (angle CSV, OpenSim .mot, Plug-in-Gait C3D, read as tandem replay does), repeatable");
  s->add_option("--subject", o->job.subjects,
                "Subject id of each --trial (or one for all); default: the file name up to its first '_'");
  add_prosthetic_side_option(s, o->job.prosthetic_side,
                             "Which leg stands in for the prosthesis: left, right (also l, r; any case) or both (each "
                             "trial used once per side; the file says \"any\")",
                             true)
      ->capture_default_str();
  s->add_option("--hip-angle-def", o->job.hip_angle_def,
                "The thigh input: thigh_inclination (thigh IMU) or hip_joint (motion capture); written to the file")
      ->check(CLI::IsMember({"hip_joint", "thigh_inclination"}))
      ->capture_default_str();
  s->add_option("--template", o->job.template_file,
                "Phase parameter file giving every untrained field (controller, limits, observer constants, load-cell "
                "thresholds): a file or preset:<name>")
      ->capture_default_str();
  s->add_option("--harmonics", o->job.harmonics, "Harmonics of the knee model")->check(CLI::Range(1, kPhaseMaxHarmonics))
      ->capture_default_str();
  s->add_flag("--no-load-cell", o->job.no_load_cell, "Train for a device without a load cell (thigh only)");
  s->add_flag("--no-toe-off", o->job.no_toe_off, "Align the phase at heel strikes only, not at toe offs");
  add_reread_output_options(s, o->job.output, o->job.force, o->job.name, "load_phase");
  s->add_option("--data-source", o->job.data_source,
                "Where the training data come from and their licence, appended to the file's \"source\"");
  s->add_flag("--cv", o->job.cv, "Also cross-validate through the real-time step");
  s->add_option("--cv-by", o->job.cv_by,
                "Folds of --cv: subject (the file name up to its first '_', or --subject) or file")
      ->check(CLI::IsMember({"subject", "file"}))
      ->capture_default_str();
  s->add_flag("--json", o->json, "Machine-readable output");
  return [o, s]() -> int {
    if (!s->parsed()) return -1;
    // the checks of the options together (inputs, --subject, the marker options) are the job's
    return run_fit_phase(*o);
  };
}

// ---- fit ---------------------------------------------------------------------------------------

constexpr FitMethod kFitMethods[] = {&setup_clme, &setup_mlcm, &setup_phase};

const RegisterCommand reg("fit", [](CLI::App& app) -> std::function<int()> {
  CLI::App* fit = app.add_subcommand("fit", "Train a coordination mapping from recorded gait and write a parameter file");
  fit->require_subcommand(1);
  auto actions = std::make_shared<std::vector<FitAction>>();
  for (FitMethod m : kFitMethods) actions->push_back(m(*fit));
  return [actions]() -> int {
    for (const FitAction& a : *actions) {
      const int rc = a();
      if (rc >= 0) return rc;
    }
    return 1;
  };
});

}  // namespace
}  // namespace tandem::app
