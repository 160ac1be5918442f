#include "tandem/eval/eval_job.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <set>
#include <stdexcept>

#include "tandem/eval/benchmark_report.hpp"
#include "tandem/eval/mlcm_training.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/input_names.hpp"
#include "tandem/io/manifest.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/params_phase.hpp"

namespace tandem::eval {

namespace {

nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

// The figures of a Scores (mean and sd rows carry only these)
nlohmann::json stats_json(const Scores& s) {
  return {{"rmse_deg", num(s.rmse_deg)},
          {"r", num(s.r)},
          {"velocity_rmse_degps", num(s.velocity_rmse_degps)},
          {"peak_error_deg", num(s.peak_error_deg)},
          {"peak_abs_error_deg", num(s.peak_abs_error_deg)},
          {"timing_error_pct", num(s.timing_error_pct)},
          {"timing_abs_error_pct", num(s.timing_abs_error_pct)}};
}

// The figures and the counts behind them
nlohmann::json scores_json(const Scores& s) {
  nlohmann::json j = {{"samples", s.samples},
                      {"not_ready", s.not_ready},
                      {"samples_with_other_faults", s.with_faults},
                      {"samples_period_assumed", s.period_assumed},
                      {"strides", s.strides},
                      {"peak_strides", s.peak_strides},
                      {"coverage", num(s.coverage())}};
  j.update(stats_json(s));
  return j;
}

}  // namespace

nlohmann::json EvalJobResult::to_json() const {
  nlohmann::json j;
  j["scheme"] = "leave-one-subject-out; whole strides of the prosthetic side; samples flagged not ready excluded";
  j["subjects"] = result.subjects;
  j["trial_sides"] = result.trials;
  j["strides"] = result.strides;
  for (const auto& in : inputs) j["inputs"].push_back({{"role", in.role}, {"path", in.path}, {"hash", in.hash}});
  for (const auto& m : methods) {
    nlohmann::json outs = nlohmann::json::array();
    for (const auto& o : m.outputs) outs.push_back({{"key", o.key}, {"label", o.label}});
    j["methods"].push_back({{"id", m.id}, {"fitted", m.fitted}, {"outputs", outs}, {"description", m.description}});
  }
  for (const auto& o : result.outputs)
    j["summary"][o.output.key] = {{"label", o.output.label},
                                  {"method", o.method},
                                  {"subjects_scored", o.subjects_scored},
                                  {"mean", stats_json(o.mean)},
                                  {"sd", stats_json(o.sd)},
                                  {"pooled", scores_json(o.pooled)}};
  for (const auto& ss : result.per_subject) {
    nlohmann::json s{{"subject", ss.subject}, {"trials", ss.trials}, {"strides", ss.strides}};
    for (std::size_t k = 0; k < ss.outputs.size(); ++k) s["scores"][result.outputs[k].output.key] = scores_json(ss.outputs[k]);
    j["per_subject"].push_back(s);
  }
  for (const auto& f : result.folds)
    j["folds"].push_back({{"held_out", f.held_out},
                          {"train_subjects", f.train_subjects},
                          {"train_trial_sides", f.train_trials},
                          {"train_strides", f.train_strides},
                          {"test_trial_sides", f.test_trials},
                          {"notes", f.notes}});
  for (const auto& [m, s] : result.method_seconds) j["method_seconds"][m] = s;
  j["notes"] = result.notes;
  j["report"] = report_html.empty() ? nlohmann::json(nullptr) : nlohmann::json(report_html);
  j["report_warnings"] = report_warnings;
  j["seconds"] = seconds;
  return j;
}

std::string EvalJob::resolve(const std::string& spec) const { return io::resolve_option_input(spec, data_root); }

EvalJobResult run_eval_job(const EvalJob& job) {
  const auto t0 = std::chrono::steady_clock::now();
  if (job.manifests.empty() && job.c3d.empty()) throw std::invalid_argument("eval: give --manifest or --c3d trials");
  if ((!job.leg_markers.empty() || !job.side_prefixes.empty() || !job.pelvis_markers.empty()) && job.c3d.empty())
    throw io::OptionError("eval: --leg-markers, --side-prefixes and --pelvis-markers belong to --c3d");
  if (!(job.velocity_cutoff_hz >= 0)) throw io::OptionError("eval: --velocity-cutoff: expected >= 0 Hz");
  const std::set<std::string> chosen(job.methods.begin(), job.methods.end());
  if (chosen.count("")) throw io::OptionError("eval: --methods: empty method name");

  // Methods: the standard ones chosen (standard_methods, in its order), then the fixed files.
  MethodTemplates tp;
  const std::string ct = job.resolve(job.clme_template), mt = job.resolve(job.mlcm_template);
  tp.clme = io::load_clme<double>(ct).params;
  tp.clme_name = job.clme_template;
  tp.mlcm = io::load_mlcm<double>(mt).params;
  tp.mlcm_name = job.mlcm_template;
  tp.mlcm_hip_def = io::parse_hip_angle_def(job.hip_angle_def, "--hip-angle-def");
  const io::LoadedPhase<double> phase_template = io::load_phase<double>(job.resolve(job.phase_template));
  tp.phase = phase_template.params;
  tp.phase_name = job.phase_template;
  tp.phase_hip_def = phase_template.info.hip_angle_def;
  std::vector<EvalMethod> standard = standard_methods(tp);
  std::string known;
  for (const auto& m : standard) known += (known.empty() ? "" : ", ") + m.id;
  for (const auto& c : chosen)
    if (std::none_of(standard.begin(), standard.end(), [&](const EvalMethod& m) { return m.id == c; }))
      throw io::OptionError("eval: --methods: unknown method \"" + c + "\" (expected " + known + ")");
  std::vector<EvalMethod> fixed;
  std::vector<std::string> fixed_paths;
  for (const auto& p : job.params) {
    fixed_paths.push_back(job.resolve(p));
    fixed.push_back(fixed_params_method(fixed_paths.back()));
  }

  // the page's folder: refused when it exists (unless --force) or names an input, before the work
  const io::Overwrite ow = job.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse;
  if (!job.report.empty()) {
    std::vector<std::pair<std::string, std::string>> ins{
        {"--clme-template", ct}, {"--mlcm-template", mt}, {"--phase-template", job.resolve(job.phase_template)}};
    for (const auto& m : job.manifests) ins.emplace_back("--manifest", job.resolve(m));
    for (const auto& c : job.c3d) ins.emplace_back("--c3d", job.resolve(c));
    for (const auto& p : fixed_paths) ins.emplace_back("--params", p);
    io::refuse_output_is_input("--report", job.report, ins);
    io::check_output_free(job.report, ow);
  }

  EvalJobResult res;
  EvalInputOptions io_opt;
  for (const auto& m : job.manifests) io_opt.manifests.push_back(job.resolve(m));
  io_opt.manifest_base = job.manifest_base;
  for (const auto& c : job.c3d) io_opt.c3d.push_back(job.resolve(c));
  io_opt.markers = sagittal_marker_set(job.leg_markers, job.side_prefixes, job.pelvis_markers, job.max_marker_gap_s);
  io_opt.prosthetic_side = job.prosthetic_side;
  io_opt.hip_angle_def = io::parse_hip_angle_def(job.hip_angle_def, "--hip-angle-def");
  io_opt.velocity_cutoff_hz = job.velocity_cutoff_hz;
  if (job.progress) io_opt.progress = [&job](std::size_t d, std::size_t n) { job.progress("reading trials", d, n); };
  res.trials = load_eval_trials(io_opt);

  // Inputs and their hashes.
  for (const auto& m : io_opt.manifests) {
    res.inputs.push_back({"manifest", m, io::file_hash(m)});
    for (const auto& s : io::read_trial_manifest(m, io_opt.manifest_base).trials) res.inputs.push_back({"trial", s.file, io::file_hash(s.file)});
  }
  for (const auto& c : io_opt.c3d) res.inputs.push_back({"c3d", c, io::file_hash(c)});

  for (EvalMethod& m : standard)
    if (chosen.empty() || chosen.count(m.id)) res.methods.push_back(std::move(m));
  const auto used = [&](const char* id) {
    return std::any_of(res.methods.begin(), res.methods.end(), [&](const EvalMethod& m) { return m.id == id; });
  };
  if (used("clme")) res.inputs.push_back({"template", ct, io::file_hash(ct)});
  if (used("mlcm")) res.inputs.push_back({"template", mt, io::file_hash(mt)});
  for (std::size_t i = 0; i < fixed.size(); ++i) {
    res.methods.push_back(std::move(fixed[i]));
    res.inputs.push_back({"params", fixed_paths[i], io::file_hash(fixed_paths[i])});
  }

  BenchmarkOptions bo;
  if (job.progress) bo.progress = [&job](std::size_t d, std::size_t n) { job.progress("leave-one-subject-out", d, n); };
  res.result = run_benchmark(res.trials, res.methods, bo);
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (!job.report.empty()) {
    io::StagedDirectory staged(job.report, ow, "index.html");
    BenchmarkReportOptions ro;
    ro.out_dir = staged.path();
    ro.command = job.command;
    ro.seconds = res.seconds;
    ro.inputs = res.inputs;
    const ReportResult rr = write_benchmark_report(res.result, res.methods, res.trials, ro);
    staged.commit();
    res.report_html = (std::filesystem::path(staged.target()) / "index.html").string();
    res.report_warnings = rr.warnings;
    res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  return res;
}

}  // namespace tandem::eval
