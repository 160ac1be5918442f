// `tandem eval`: the leave-one-subject-out benchmark of every knee estimator (docs/evaluation.md).
// Per fold (one held-out subject) every method is trained on the other subjects and replayed over the
// held-out subject's trials through the real step(); whole strides are scored. Prints the per-subject
// and summary tables (or --json) and writes the HTML page with --report. The engine is
// tandem::eval (eval::run_eval_job, tandem/eval/eval_job.hpp); this file parses options and prints.
#include <cstdio>
#include <memory>

#include "command.hpp"
#include "progress.hpp"
#include "tandem/eval/eval_job.hpp"

namespace tandem::app {
namespace {

using eval::EvalJob;
using eval::EvalJobResult;

struct EvalCliOptions {
  EvalJob job;
  bool json = false;
};

int run_eval_cmd(EvalCliOptions& o) {
  o.job.command = invocation().empty() ? "tandem eval" : invocation();
  o.job.data_root = data_root();
  Progress read_bar("reading trials"), fold_bar("leave-one-subject-out");
  o.job.progress = [&](const std::string& stage, std::size_t done, std::size_t total) {
    (stage == "reading trials" ? read_bar : fold_bar)(done, total);
  };
  const EvalJobResult r = eval::run_eval_job(o.job);
  if (o.json) {
    std::printf("%s\n", r.to_json().dump(2).c_str());
    return 0;
  }
  const std::size_t files = o.job.c3d.size();
  std::printf("tandem eval: leave-one-subject-out over %zu subjects, %zu trial sides (%zu C3D marker trials, %zu "
              "manifest(s)), %zu whole strides\n\n",
              r.result.subjects.size(), r.result.trials, files, o.job.manifests.size(), r.result.strides);
  std::printf("%s", eval::benchmark_table(r.result).c_str());
  if (!r.result.notes.empty()) {
    std::printf("\ntrial notes:\n");
    for (const auto& n : r.result.notes) std::printf("  %s\n", n.c_str());
  }
  std::printf("\n  time per method (training and estimating, all folds):");
  for (const auto& [m, s] : r.result.method_seconds) std::printf(" %s %.3f s", m.c_str(), s);
  std::printf("\n");
  if (!r.report_html.empty()) {
    for (const auto& w : r.report_warnings) std::fprintf(stderr, "tandem eval: report: %s\n", w.c_str());
    std::printf("  report: %s\n", r.report_html.c_str());
  }
  std::printf("  %.3f s\n", r.seconds);
  return 0;
}

const RegisterCommand reg("eval", [](CLI::App& app) -> std::function<int()> {
  auto o = std::make_shared<EvalCliOptions>();
  CLI::App* s = app.add_subcommand(
      "eval", "Leave-one-subject-out benchmark of every knee estimator (mean-curve baselines, CLME, MLCM, the phase "
              "estimator, parameter files): fit on the other subjects, replay the held-out one through step(), score whole strides "
              "(docs/evaluation.md)");
  s->add_option("--manifest", o->job.manifests,
                "Trial manifest (JSON: subject, file, map per trial; as tandem fit clme; or data:<path>), repeatable");
  s->add_option("--manifest-base", o->job.manifest_base,
                "Folder of the manifests' trial files (overrides their \"base\"; for a data set kept elsewhere)");
  s->add_option("--c3d", o->job.c3d,
                "C3D marker trial with Foot Strike / Foot Off events, repeatable; subject = file name up to its first "
                "'_' (as fit mlcm --cv-by subject); a path or data:<path>");
  add_marker_options(s, o->job.leg_markers, o->job.side_prefixes, o->job.pelvis_markers, o->job.max_marker_gap_s);
  add_prosthetic_side_option(s, o->job.prosthetic_side,
                             "Which knee is estimated: left, right (also l, r; any case), or both (default: a "
                             "manifest's prosthetic_side, else both: each able-bodied trial serves both sides)",
                             true);
  s->add_option("--hip-angle-def", o->job.hip_angle_def,
                "The MLCM hip input of the fitted MLCM: thigh_inclination (the paper's thigh IMU) or hip_joint")
      ->check(CLI::IsMember({"thigh_inclination", "hip_joint"}))
      ->capture_default_str();
  s->add_option("--velocity-cutoff", o->job.velocity_cutoff_hz,
                "Low-pass (zero-phase Butterworth) before differentiating the angles, Hz (0: central differences)")
      ->capture_default_str();
  s->add_option("--methods", o->job.methods, "Standard methods to run, comma separated: mean_curve,clme,mlcm,phase (default all)")
      ->delimiter(',');
  s->add_option("--params", o->job.params,
                "A parameter file (any method) scored on every subject without fitting, e.g. preset:clme/vallery2009_level; repeatable");
  s->add_option("--clme-template", o->job.clme_template, "CLME file giving the untrained fields of the fitted CLME")
      ->capture_default_str();
  s->add_option("--mlcm-template", o->job.mlcm_template,
                "MLCM file giving the untrained fields, ranges and lag template of the fitted MLCM")
      ->capture_default_str();
  s->add_option("--phase-template", o->job.phase_template,
                "Phase file giving the untrained fields of the fitted phase estimator (controller, limits, observer "
                "constants, load-cell detector)")
      ->capture_default_str();
  s->add_option("--report", o->job.report, "Folder of the HTML page (index.html, fig/, data/); refused if it exists, unless --force");
  s->add_flag("--force", o->job.force, kForceHelp);
  s->add_flag("--json", o->json, "Machine-readable output");
  return [o]() -> int { return run_eval_cmd(*o); };
});

}  // namespace
}  // namespace tandem::app
