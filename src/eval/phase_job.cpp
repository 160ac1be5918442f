#include "tandem/eval/phase_job.hpp"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <utility>

#include "tandem/core/types.hpp"
#include "tandem/eval/clme_training.hpp"
#include "tandem/eval/mlcm_training.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/input_names.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/params_phase.hpp"

namespace tandem::eval {

namespace {

nlohmann::json phase_scores_json(const PhaseScores& s) {
  return {{"samples", s.samples},          {"samples_not_ready", s.samples_not_ready},
          {"samples_faulty", s.samples_faulty}, {"strides", s.strides},
          {"rmse_angle_deg", s.rmse_angle_deg}, {"rmse_velocity_degps", s.rmse_velocity_degps},
          {"r_angle", s.r_angle}};
}

std::string stem_of(const std::string& file) { return std::filesystem::path(file).stem().string(); }

// The options the command line checks with its parser, checked again for the other callers.
void check_options(const PhaseFitJob& job) {
  if (job.c3d.empty() && job.trials.empty()) throw io::OptionError("fit phase: give --c3d or --trial files");
  if (!job.subjects.empty() && job.subjects.size() != 1 && job.subjects.size() != job.trials.size())
    throw io::OptionError("fit phase: give one --subject per --trial (" + std::to_string(job.trials.size()) +
                          " trials, " + std::to_string(job.subjects.size()) + " subjects), or one for all");
  if (job.c3d.empty() && (!job.leg_markers.empty() || !job.side_prefixes.empty() || !job.pelvis_markers.empty()))
    throw io::OptionError("fit phase: --leg-markers, --side-prefixes and --pelvis-markers belong to --c3d");
  if (job.hip_angle_def != "hip_joint" && job.hip_angle_def != "thigh_inclination")
    throw io::OptionError("fit phase: --hip-angle-def: expected hip_joint or thigh_inclination, got \"" +
                          job.hip_angle_def + "\"");
  if (job.cv_by != "subject" && job.cv_by != "file")
    throw io::OptionError("fit phase: --cv-by: expected subject or file, got \"" + job.cv_by + "\"");
  if (job.harmonics < 1 || job.harmonics > kPhaseMaxHarmonics)
    throw io::OptionError("fit phase: --harmonics: expected 1.." + std::to_string(kPhaseMaxHarmonics) + ", got " +
                          std::to_string(job.harmonics));
  try {
    (void)parse_prosthetic_side(job.prosthetic_side);
  } catch (const std::invalid_argument& e) {
    throw io::OptionError(std::string("fit phase: --prosthetic-side: ") + e.what());
  }
}

}  // namespace

std::string PhaseFitJob::resolve(const std::string& spec) const { return io::resolve_option_input(spec, data_root); }

nlohmann::json PhaseFitJobResult::to_json() const {
  const double r2d = 180.0 / kPi<double>;
  const PhaseParams<double>& p = fit.params;
  const PhaseFitReport& fr = fit.report;
  nlohmann::json j;
  j["c3d"] = c3d;
  j["trials"] = trials;
  j["notes"] = notes;
  j["prosthetic_side"] = prosthetic_side;
  j["hip_angle_def"] = hip_angle_def;
  j["load_cell"] = load_cell;
  j["template"] = template_file;
  j["output"] = output.empty() ? nlohmann::json(nullptr) : nlohmann::json(output);
  j["fit"] = {{"trials", fr.trials},
              {"strides", fr.strides},
              {"thigh_center_deg", p.portrait.thigh_center * r2d},
              {"velocity_scale_per_s", p.portrait.velocity_scale},
              {"amplitude_deg", p.portrait.amplitude * r2d},
              {"period_mean_s", fr.period_mean_s},
              {"period_sd_s", fr.period_sd_s},
              {"heel_strike_phase", p.load.heel_strike_phase},
              {"toe_off_phase", p.load.toe_off_phase},
              {"heel_strikes", fr.heel_strikes},
              {"toe_offs", fr.toe_offs},
              {"map_samples", fr.map_samples},
              {"map_rmse_cycles", fr.map_rmse_cycles},
              {"knee_samples", fr.knee_samples},
              {"knee_rmse_deg", fr.knee_rmse_deg}};
  nlohmann::json ji;
  ji["pooled"] = phase_scores_json(in_sample);
  for (const auto& t : in_sample_trials)
    ji["trials"].push_back({{"source", t.source}, {"subject", t.subject}, {"scores", phase_scores_json(t.scores)}});
  j["in_sample"] = ji;
  if (cross_validated) {
    const PhaseLosoResult& cv = cross_validation;
    nlohmann::json c;
    c["scheme"] = "leave-one-" + cv_by + "-out through the real-time step; whole strides; not-ready samples excluded";
    for (const auto& s : cv.subjects) c["folds"].push_back({{"held_out", s.subject}, {"scores", phase_scores_json(s.scores)}});
    for (const auto& t : cv.trials)
      c["trials"].push_back({{"source", t.source}, {"subject", t.subject}, {"gait_phase_rmse", t.gait_phase_rmse},
                             {"scores", phase_scores_json(t.scores)}});
    c["mean_rmse_angle_deg"] = cv.mean_rmse_angle_deg;
    c["mean_rmse_velocity_degps"] = cv.mean_rmse_velocity_degps;
    c["pooled"] = phase_scores_json(cv.pooled);
    j["cross_validation"] = c;
  } else {
    j["cross_validation"] = nullptr;
  }
  j["seconds"] = seconds;
  return j;
}

PhaseFitJobResult run_phase_fit_job(const PhaseFitJob& job) {
  const auto t0 = std::chrono::steady_clock::now();
  check_options(job);
  const std::string tmpl = job.resolve(job.template_file);
  std::vector<std::string> c3d, other;
  for (const std::string& f : job.c3d) c3d.push_back(job.resolve(f));
  for (const std::string& f : job.trials) other.push_back(job.resolve(f));
  // the output: never one of the inputs, never an existing file unless force; checked before the fit
  if (!job.output.empty()) {
    std::vector<std::pair<std::string, std::string>> inputs{{"--template", tmpl}};
    for (const std::string& f : c3d) inputs.emplace_back("--c3d", f);
    for (const std::string& f : other) inputs.emplace_back("--trial", f);
    io::refuse_output_is_input("--output", job.output, inputs);
    io::check_output_free(job.output, job.force ? io::Overwrite::kReplace : io::Overwrite::kRefuse);
  }
  io::LoadedPhase<double> base = io::load_phase<double>(tmpl);  // before the trials: a bad template costs nothing
  std::vector<char> pros;  // prosthetic sides to train
  for (io::Side sd : sides_of(parse_prosthetic_side(job.prosthetic_side))) pros.push_back(io::side_letter(sd));
  const io::HipAngleDef hdef = io::parse_hip_angle_def(job.hip_angle_def, "--hip-angle-def");

  PhaseFitJobResult res;
  res.c3d = job.c3d;
  res.trials = job.trials;
  res.prosthetic_side = job.prosthetic_side;
  res.hip_angle_def = job.hip_angle_def;
  res.template_file = job.template_file;
  res.output = job.output;
  res.cv_by = job.cv_by;

  // every file once, each of its prosthetic sides a trial; keys: the folds of the cross-validation
  std::vector<ReplayInputs> trials;
  std::vector<std::string> keys, subjects;
  auto add_sides = [&](const std::string& file, const std::string& subject, auto&& inputs_for_sound_side) {
    for (char ps : pros) {
      ReplayInputs in = inputs_for_sound_side(ps == 'L' ? 'R' : 'L');
      in.source = file + " (prosthetic " + std::string(1, ps) + ")";
      trials.push_back(std::move(in));
      keys.push_back(job.cv_by == "file" ? stem_of(file) : subject);
      subjects.push_back(subject);
    }
  };
  const std::size_t total = c3d.size() + other.size();
  std::size_t done = 0;
  const io::SagittalMarkerSet ms = sagittal_marker_set(job.leg_markers, job.side_prefixes, job.pelvis_markers, job.max_marker_gap_s);
  for (const std::string& file : c3d) {
    const io::C3dFile c3d_file = io::read_c3d(file);
    const fit::SagittalKinematics k = io::sagittal_from_markers(c3d_file, ms);
    for (std::string& n : io::marker_reading_notes(k, file)) res.notes.push_back(std::move(n));
    add_sides(file, c3d_subject_key(file), [&](char sound) {
      ReplayTrialOptions ro;
      ro.sound_side = sound;
      ro.hip_angle_def = hdef;
      return replay_inputs_from_c3d_markers(c3d_file, k, ro);
    });
    if (job.progress) job.progress("reading trials", ++done, total);
  }
  for (std::size_t i = 0; i < other.size(); ++i) {
    const std::string& file = other[i];
    const std::string subject = job.subjects.empty() ? c3d_subject_key(file)
                                                     : job.subjects[job.subjects.size() == 1 ? 0 : i];
    add_sides(file, subject, [&](char sound) {
      ReplayTrialOptions ro;
      ro.trial = file;
      ro.sound_side = sound;
      ro.hip_angle_def = hdef;
      return load_replay_trial(ro);
    });
    if (job.progress) job.progress("reading trials", ++done, total);
  }
  res.trial_sides = trials.size();
  for (const ReplayInputs& in : trials) {
    // a trial side that trains nothing is said, not dropped silently: fit_phase uses the intervals
    // between successive heel strikes of the prosthetic side with at least 10 samples of the record
    std::vector<double> hs;
    for (const GaitEvent& e : in.events)
      if (e.side == in.prosthetic_side && e.kind == GaitEvent::kHeelStrike) hs.push_back(e.t);
    std::sort(hs.begin(), hs.end());
    hs.erase(std::unique(hs.begin(), hs.end()), hs.end());
    bool any = false;
    for (std::size_t j = 1; j < hs.size() && !any; ++j) {
      Eigen::Index n = 0;
      for (Eigen::Index i = 0; i < in.t.size(); ++i) n += (in.t(i) >= hs[j - 1] && in.t(i) < hs[j]) ? 1 : 0;
      any = n >= 10;
    }
    if (!any)
      res.notes.push_back(in.source + ": no stride (" + std::to_string(hs.size()) + " heel strike" + (hs.size() == 1 ? "" : "s") +
                          " of the prosthetic side" + (hs.size() >= 2 ? ", no two with 10 samples of the record between them" : "") +
                          "): not used");
  }
  if (job.no_load_cell) base.params.load.use = false;
  if (job.no_toe_off) base.params.load.use_toe_off = false;
  PhaseTrainingOptions to;
  to.knee_harmonics = job.harmonics;
  res.fit = fit_phase(trials, base.params, to);

  // in-sample: the parameters to write, replayed over the training trials
  for (std::size_t i = 0; i < trials.size(); ++i) {
    res.in_sample_trials.push_back(score_phase_trial(res.fit.params, trials[i], subjects[i]));
    res.in_sample.add(res.in_sample_trials.back().scores);
  }
  std::vector<std::string> distinct;
  for (const std::string& key : keys)
    if (std::find(distinct.begin(), distinct.end(), key) == distinct.end()) distinct.push_back(key);
  res.cross_validated = job.cv && distinct.size() >= 2;
  if (job.cv && !res.cross_validated) res.notes.push_back("--cv: one " + job.cv_by + " only, no cross-validation");
  if (res.cross_validated) {
    const std::string stage = "leave-one-" + job.cv_by + "-out";
    std::function<void(std::size_t, std::size_t)> fold_progress;
    if (job.progress) fold_progress = [&job, &stage](std::size_t d, std::size_t n) { job.progress(stage, d, n); };
    res.cross_validation = loso_phase(trials, keys, base.params, to, fold_progress);
  }

  std::string subject_list;
  for (const std::string& s : subjects)
    if (subject_list.find(s) == std::string::npos) subject_list += (subject_list.empty() ? "" : ",") + s;
  const PhaseParams<double>& p = res.fit.params;
  res.load_cell = !p.load.use           ? "no load cell (thigh only)"
                  : p.load.use_toe_off ? "load cell heel strikes and toe offs"
                                        : "load cell heel strikes";
  res.source = "tandem fit phase on " + std::to_string(job.c3d.size()) + " C3D marker trial(s) and " +
               std::to_string(job.trials.size()) + " other trial(s) of subjects " + subject_list +
               " (prosthetic side " + job.prosthetic_side + ", " + job.hip_angle_def + ", " + res.load_cell + ", " +
               std::to_string(res.fit.report.strides) + " whole strides); untrained fields from " + job.template_file +
               (job.data_source.empty() ? "" : "; data: " + job.data_source);
  if (!job.output.empty()) {
    io::PhaseFileMeta meta;
    meta.name = job.name;
    meta.source = res.source;
    meta.activity = base.info.activity.empty() ? "level" : base.info.activity;
    meta.hip_angle_def = hdef;
    meta.prosthetic_side = single_side(parse_prosthetic_side(job.prosthetic_side));  // both: "any"
    io::save_phase(job.output, res.fit.params, meta);
  }
  res.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return res;
}

}  // namespace tandem::eval
