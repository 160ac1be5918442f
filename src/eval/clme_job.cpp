#include "tandem/eval/clme_job.hpp"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <utility>

#include "tandem/core/types.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/input_names.hpp"
#include "tandem/io/manifest.hpp"
#include "tandem/io/params.hpp"

namespace tandem::eval {

namespace {

nlohmann::json scores_json(const ClmeScores& s) {
  return {{"samples", s.samples},
          {"rmse_angle_deg", s.rmse_angle_deg},
          {"rmse_velocity_degps", s.rmse_velocity_degps},
          {"r_angle", s.r_angle},
          {"r_velocity", s.r_velocity},
          {"samples_with_faults", s.samples_with_faults}};
}

nlohmann::json trials_json(const std::vector<ClmeTrialScores>& v) {
  nlohmann::json out;
  for (const auto& t : v)
    out.push_back({{"name", t.name}, {"subject", t.subject}, {"raw", scores_json(t.raw)}, {"kalman", scores_json(t.kalman)}});
  return out;
}

bool valid_label(const std::string& s) {
  if (s.empty() || s.size() > 64 || !(s[0] >= 'a' && s[0] <= 'z')) return false;
  for (char c : s)
    if (!((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_')) return false;
  return true;
}

// The options the command line checks with its parser, and those it checks together.
void check_options(const ClmeFitJob& job) {
  if (job.manifest.empty() && job.trials.empty()) throw io::OptionError("fit clme: give --manifest or --trial");
  if (!job.manifest.empty() && !job.trials.empty()) throw io::OptionError("fit clme: --manifest excludes --trial");
  if (!job.manifest.empty() && (!job.subjects.empty() || !job.maps.empty()))
    throw io::OptionError("fit clme: --subject and --map go with --trial; a manifest names them per trial");
  if (!job.prosthetic_side.empty()) {
    try {
      (void)parse_prosthetic_side(job.prosthetic_side);
    } catch (const std::invalid_argument& e) {
      throw io::OptionError(std::string("fit clme: --prosthetic-side: ") + e.what());
    }
  }
  if (!(std::isfinite(job.process_noise_deg) && job.process_noise_deg <= 1e12))
    throw io::OptionError("fit clme: --process-noise: expected 0..1e12 deg^2/s^3");
  if (!(std::isfinite(job.velocity_cutoff_hz) && job.velocity_cutoff_hz <= 1000))
    throw io::OptionError("fit clme: --velocity-cutoff: expected 0..1000 Hz");
}

}  // namespace

std::string ClmeFitJob::resolve(const std::string& spec) const { return io::resolve_option_input(spec, data_root); }

nlohmann::json ClmeFitJobResult::to_json() const {
  const double r2d = 180.0 / kPi<double>;
  const ClmeTrainingResult& r = training;
  const Eigen::MatrixXd K = r.params.mapping.K;
  const Eigen::VectorXd k = Eigen::VectorXd(r.params.mapping.k) * r2d;
  const Eigen::MatrixXd R = Eigen::MatrixXd(r.params.kalman[0].R) * r2d * r2d;
  nlohmann::json j;
  j["trials"] = trials;
  j["directions"] = directions;
  j["subjects"] = r.subjects;
  j["prosthetic_side"] = prosthetic_side;
  j["activity"] = activity;
  j["template"] = template_file;
  j["output"] = output.empty() ? nlohmann::json(nullptr) : nlohmann::json(output);
  j["inputs"] = {"sound_hip", "sound_knee"};
  j["K"] = nlohmann::json::array();
  for (Eigen::Index i = 0; i < K.rows(); ++i) {
    nlohmann::json row = nlohmann::json::array();
    for (Eigen::Index c = 0; c < K.cols(); ++c) row.push_back(K(i, c));
    j["K"].push_back(row);
  }
  j["k_deg"] = {k(0), k(1)};
  j["measurement_noise_deg"] = {{R(0, 0), R(0, 1)}, {R(1, 0), R(1, 1)}};
  j["process_noise_deg2_s3"] = r.params.kalman[0].process_noise * r2d * r2d;
  j["in_sample"] = {{"raw", scores_json(r.in_sample_raw)}, {"kalman", scores_json(r.in_sample_kalman)}};
  if (!r.in_sample_trials.empty()) j["in_sample"]["trials"] = trials_json(r.in_sample_trials);
  if (r.cross_validated) {
    nlohmann::json c;
    c["scheme"] = "leave-one-subject-out";
    c["raw"] = scores_json(r.cv_raw);
    c["kalman"] = scores_json(r.cv_kalman);
    if (!r.cv_trials.empty()) c["trials"] = trials_json(r.cv_trials);
    j["cross_validation"] = c;
  } else {
    j["cross_validation"] = nullptr;
  }
  j["seconds"] = seconds;
  return j;
}

ClmeFitJobResult run_clme_fit_job(const ClmeFitJob& job) {
  const auto t0 = std::chrono::steady_clock::now();
  check_options(job);
  // Which trials: a manifest, or trial files with subjects (one each, or one for all) and maps.
  io::TrialManifest man;
  const std::string manifest = job.resolve(job.manifest);
  if (!job.manifest.empty()) {
    man = io::read_trial_manifest(manifest, job.manifest_base);
  } else {
    if (job.subjects.size() != 1 && job.subjects.size() != job.trials.size())
      throw io::OptionError("fit clme: give one --subject per --trial (" + std::to_string(job.trials.size()) +
                            " trials, " + std::to_string(job.subjects.size()) + " subjects), or one for all");
    if (job.maps.size() != 1 && job.maps.size() != job.trials.size())
      throw io::OptionError("fit clme: give one --map for all trials or one per --trial");
    for (std::size_t i = 0; i < job.trials.size(); ++i) {
      io::TrialSpec s;
      s.file = job.resolve(job.trials[i]);
      s.subject = job.subjects[job.subjects.size() == 1 ? 0 : i];
      if (s.subject.empty()) throw io::OptionError("fit clme: --subject: expected a non-empty id");
      s.map = job.resolve(job.maps[job.maps.size() == 1 ? 0 : i]);
      s.name = s.file.substr(s.file.find_last_of('/') + 1);
      man.trials.push_back(s);
    }
  }
  ClmeFitJobResult res;
  res.template_file = job.template_file;
  res.output = job.output;
  res.no_cv = job.no_cv;
  res.process_noise_deg = job.process_noise_deg;
  res.trials = man.trials.size();
  // the option, else the manifest's, else right (the default of every command)
  res.prosthetic_side = !job.prosthetic_side.empty() ? job.prosthetic_side
                        : !man.prosthetic_side.empty() ? man.prosthetic_side
                                                       : "right";
  const ProstheticSide side = parse_prosthetic_side(res.prosthetic_side);
  res.activity = !job.activity.empty() ? job.activity : !man.activity.empty() ? man.activity : "level";
  if (!valid_label(res.activity))
    throw io::OptionError("fit clme: activity: expected a label such as level, stair_ascent, stair_descent "
                          "(lower case, digits, _), got \"" + res.activity + "\"");
  if (!(job.velocity_cutoff_hz >= 0)) throw io::OptionError("fit clme: --velocity-cutoff: expected >= 0 Hz");
  if (!(job.process_noise_deg >= 0)) throw io::OptionError("fit clme: --process-noise: expected a number > 0 (deg^2/s^3)");

  const std::string tmpl = job.resolve(job.template_file);
  // the output: never one of the inputs, never an existing file unless force; checked before the fit
  if (!job.output.empty()) {
    std::vector<std::pair<std::string, std::string>> inputs{{"--template", tmpl}, {"--manifest", manifest}};
    for (const io::TrialSpec& s : man.trials) {
      inputs.emplace_back("trial", s.file);
      inputs.emplace_back("map", s.map);
    }
    io::refuse_output_is_input("--output", job.output, inputs);
    io::check_output_free(job.output, job.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse);
  }
  const io::LoadedClme<double> base = io::load_clme<double>(tmpl);

  std::vector<fit::ClmeTrialData> data;
  for (std::size_t i = 0; i < man.trials.size(); ++i) {
    const io::TrialSpec& s = man.trials[i];
    const io::Trial tr = io::read_gait_trial(s.file, io::resolve_column_map(s.map));
    for (auto& d : clme_trial_data(tr, s.subject, s.name, side, job.velocity_cutoff_hz)) data.push_back(std::move(d));
    if (job.progress) job.progress("reading trials", i + 1, man.trials.size());
  }
  res.directions = data.size();
  ClmeTrainingOptions to;
  to.process_noise = deg2rad(deg2rad(job.process_noise_deg));
  to.cross_validate = !job.no_cv;
  if (job.progress) to.progress = [&job](std::size_t d, std::size_t n) { job.progress("leave-one-subject-out", d, n); };
  res.training = train_clme(data, base.params, to);
  const ClmeTrainingResult& r = res.training;

  std::string subjects;
  for (const auto& s : r.subjects) subjects += (subjects.empty() ? "" : ",") + s;
  std::string files = io::provenance("template", tmpl);
  if (!manifest.empty()) files += "; " + io::provenance("manifest", manifest);
  for (const io::TrialSpec& s : man.trials) {
    files += "; " + io::provenance("trial", s.file);
    if (s.map.rfind("builtin:", 0) != 0) files += "; " + io::provenance("map", s.map);
  }
  res.source = "tandem fit clme (BLUE, Vallery et al. Eq. 2-6; R from the regression residuals) on " +
               std::to_string(man.trials.size()) + " trials (" + (job.manifest.empty() ? "--trial" : job.manifest) +
               ") of subjects " + subjects + "; prosthetic side " + res.prosthetic_side +
               "; velocities by central differences" +
               (job.velocity_cutoff_hz > 0 ? " after a " + std::to_string(job.velocity_cutoff_hz) + " Hz low-pass" : "") +
               "; untrained fields (q, limits, safe state, controller) from the template; files: " + files;
  if (!job.output.empty()) {
    io::ClmeFileMeta meta;
    meta.name = job.name;
    meta.source = res.source;
    meta.activity = res.activity;
    meta.hip_angle_def = io::HipAngleDef::kHipJoint;
    meta.inputs = {"sound_hip", "sound_knee"};
    meta.outputs = {"prosthetic_knee"};
    meta.unit = io::AngleUnit::kDeg;
    meta.prosthetic_side = single_side(side);  // the regression is side-specific; both: "any"
    meta.write_prosthetic_side = true;
    write_clme_params(job.output, r.params, meta);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace tandem::eval
