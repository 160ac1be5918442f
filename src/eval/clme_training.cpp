#include "tandem/eval/clme_training.hpp"

#include <cctype>
#include <optional>

#include <filesystem>
#include <stdexcept>
#include <system_error>

#include "tandem/eval/offline.hpp"
#include "tandem/fit/gait.hpp"

namespace tandem::eval {

namespace {

Eigen::VectorXd velocity_of(const io::Trial& t, io::Joint j, io::Side s, double cutoff_hz) {
  if (const io::Channel* v = t.find(j, s, io::Quantity::kVelocity)) return v->values;
  return fit::angular_velocity(t.time, t.get(j, s).values, cutoff_hz);
}

fit::ClmeTrialData one_direction(const io::Trial& t, const std::string& subject, const std::string& name,
                                 io::Side prosthetic, double cutoff_hz) {
  const io::Side sound = prosthetic == io::Side::kLeft ? io::Side::kRight : io::Side::kLeft;
  fit::ClmeTrialData d;
  d.subject = subject;
  d.name = name + (prosthetic == io::Side::kLeft ? " (knee l from r)" : " (knee r from l)");
  d.t = t.time;
  const Eigen::Index n = t.time.size();
  d.H.resize(n, 4);
  d.H.col(0) = t.get(io::Joint::kHip, sound).values;
  d.H.col(1) = t.get(io::Joint::kKnee, sound).values;
  d.H.col(2) = velocity_of(t, io::Joint::kHip, sound, cutoff_hz);
  d.H.col(3) = velocity_of(t, io::Joint::kKnee, sound, cutoff_hz);
  d.P.resize(n, 2);
  d.P.col(0) = t.get(io::Joint::kKnee, prosthetic).values;
  d.P.col(1) = velocity_of(t, io::Joint::kKnee, prosthetic, cutoff_hz);
  if (!d.H.allFinite() || !d.P.allFinite()) throw io::DataError(t.source + ": non-finite hip or knee sample");
  return d;
}

ClmeScores scores_of(const Eigen::MatrixXd& pred, const Eigen::MatrixXd& truth, std::size_t faulty) {
  const fit::PredictionScores s = fit::score_prediction(pred, truth);
  ClmeScores c;
  c.rmse_angle_deg = rad2deg(s.rmse(0));
  c.rmse_velocity_degps = rad2deg(s.rmse(1));
  c.r_angle = s.correlation(0);
  c.r_velocity = s.correlation(1);
  c.samples = s.samples;
  c.samples_with_faults = faulty;
  return c;
}

// Prediction and truth of the prosthetic knee (joint 0): columns angle, velocity.
struct KneeRows {
  Eigen::MatrixXd raw, kalman, truth;
  std::size_t faulty = 0;
};

KneeRows run_one(const ClmeParams<double>& p, const fit::ClmeTrialData& t) {
  const int np = p.mapping.n_prosthetic;
  const ClmeOfflineResult r = run_clme_offline(p, t.t, t.H);
  KneeRows k;
  const Eigen::Index n = t.t.size();
  k.raw.resize(n, 2);
  k.kalman.resize(n, 2);
  k.truth.resize(n, 2);
  k.raw << r.raw.col(0), r.raw.col(np);
  k.kalman << r.filtered.col(0), r.filtered.col(np);
  k.truth << t.P.col(0), t.P.col(np);
  k.faulty = static_cast<std::size_t>((r.faults.array() != 0).count());
  return k;
}

// One trial's scores (raw regression and Kalman output against the measured knee).
ClmeTrialScores trial_scores(const KneeRows& k, const std::string& name, const std::string& subject) {
  ClmeTrialScores s;
  s.name = name;
  s.subject = subject;
  s.raw = scores_of(k.raw, k.truth, 0);
  s.kalman = scores_of(k.kalman, k.truth, k.faulty);
  return s;
}

// Scores pooled over the samples of all trials' rows.
void pooled_scores(const std::vector<KneeRows>& rows, ClmeScores& raw, ClmeScores& kalman) {
  Eigen::Index n = 0;
  std::size_t faulty = 0;
  for (const KneeRows& k : rows) {
    n += k.truth.rows();
    faulty += k.faulty;
  }
  Eigen::MatrixXd R(n, 2), K(n, 2), T(n, 2);
  n = 0;
  for (const KneeRows& k : rows) {
    R.middleRows(n, k.raw.rows()) = k.raw;
    K.middleRows(n, k.raw.rows()) = k.kalman;
    T.middleRows(n, k.raw.rows()) = k.truth;
    n += k.raw.rows();
  }
  raw = scores_of(R, T, 0);
  kalman = scores_of(K, T, faulty);
}

}  // namespace

ProstheticSide parse_prosthetic_side(const std::string& s) {
  if (const std::optional<io::Side> side = io::parse_side(s))
    return *side == io::Side::kLeft ? ProstheticSide::kLeft : ProstheticSide::kRight;
  std::string low;
  for (char c : s) low += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (low == "both") return ProstheticSide::kBoth;
  throw std::invalid_argument("prosthetic side: expected " + std::string(io::kSideSpellings) + ", or both, got \"" + s + "\"");
}

std::vector<io::Side> sides_of(ProstheticSide s) {
  if (s == ProstheticSide::kLeft) return {io::Side::kLeft};
  if (s == ProstheticSide::kRight) return {io::Side::kRight};
  return {io::Side::kLeft, io::Side::kRight};
}

io::Side single_side(ProstheticSide s) {
  return s == ProstheticSide::kLeft ? io::Side::kLeft : s == ProstheticSide::kRight ? io::Side::kRight : io::Side::kNone;
}

std::vector<fit::ClmeTrialData> clme_trial_data(const io::Trial& trial, const std::string& subject,
                                                const std::string& name, ProstheticSide side, double velocity_cutoff_hz) {
  std::vector<fit::ClmeTrialData> out;
  if (side == ProstheticSide::kRight || side == ProstheticSide::kBoth)
    out.push_back(one_direction(trial, subject, name, io::Side::kRight, velocity_cutoff_hz));
  if (side == ProstheticSide::kLeft || side == ProstheticSide::kBoth)
    out.push_back(one_direction(trial, subject, name, io::Side::kLeft, velocity_cutoff_hz));
  return out;
}

fit::ClmeTrialData clme_trial_data(const ReplayInputs& in, const std::string& subject, const std::string& name) {
  in.validate();
  fit::ClmeTrialData d;
  d.subject = subject;
  d.name = name;
  d.t = in.t;
  d.H.resize(in.t.size(), 4);
  d.H << in.sound_hip, in.sound_knee, in.sound_hip_velocity, in.sound_knee_velocity;
  d.P.resize(in.t.size(), 2);
  d.P << in.knee, in.knee_velocity;
  return d;
}

ClmeParams<double> clme_params_from_fit(const ClmeParams<double>& base, const fit::ClmeFitResult& f) {
  const ClmeMapping<double>& m = f.mapping;
  const ClmeMapping<double>& b = base.mapping;
  if (m.n_human != b.n_human || m.n_prosthetic != b.n_prosthetic || m.input_order != b.input_order ||
      m.output_order != b.output_order)
    throw std::invalid_argument("the fitted layout (" + std::to_string(m.n_human) + " human joints, " +
                                std::to_string(m.n_prosthetic) + " prosthetic) differs from the template's (" +
                                std::to_string(b.n_human) + ", " + std::to_string(b.n_prosthetic) + ")");
  ClmeParams<double> p = base;
  p.mapping = m;
  for (int j = 0; j < m.n_prosthetic; ++j) {
    p.kalman[j].R = f.residual_cov[static_cast<std::size_t>(j)];
    // the velocity prior of a start with the offset state: the training knee velocity's spread
    if (p.kalman[j].velocity_bias && m.output_order >= 2) p.kalman[j].velocity_prior_sd = m.std_p(m.n_prosthetic + j);
    // no start blend: a fitted mapping's offset is its training subjects' (leave one subject out on
    // the shared Schreiber subjects the template's 1 s blend costs the fitted Kalman 0.14 deg)
    p.kalman[j].start_blend = 0;
  }
  const Status st = p.configure();
  if (!st.ok()) throw std::invalid_argument(std::string("fitted CLME parameters: ") + st.error);
  return p;
}

ClmeTrialScores score_clme_trial(const ClmeParams<double>& p, const fit::ClmeTrialData& t) {
  return trial_scores(run_one(p, t), t.name, t.subject);
}

void score_clme_trials(const ClmeParams<double>& p, const std::vector<fit::ClmeTrialData>& trials,
                       const std::vector<std::size_t>& which, ClmeScores& raw, ClmeScores& kalman,
                       std::vector<ClmeTrialScores>* per_trial) {
  std::vector<KneeRows> rows;
  for (std::size_t i : which) {
    rows.push_back(run_one(p, trials.at(i)));
    if (per_trial) per_trial->push_back(trial_scores(rows.back(), trials[i].name, trials[i].subject));
  }
  pooled_scores(rows, raw, kalman);
}

ClmeTrainingResult train_clme(const std::vector<fit::ClmeTrialData>& trials, const ClmeParams<double>& base_in,
                              const ClmeTrainingOptions& o) {
  if (trials.empty()) throw std::invalid_argument("fit clme: no trials");
  ClmeParams<double> base = base_in;
  if (o.process_noise != 0) {
    if (!(o.process_noise > 0)) throw std::invalid_argument("process noise: expected a number > 0");
    for (int j = 0; j < base.mapping.n_prosthetic; ++j) base.kalman[j].process_noise = o.process_noise;
  }
  fit::ClmeLayout layout;
  layout.n_human = base.mapping.n_human;
  layout.n_prosthetic = base.mapping.n_prosthetic;
  layout.input_order = base.mapping.input_order;
  layout.output_order = base.mapping.output_order;

  ClmeTrainingResult r;
  r.subjects = fit::subjects_of(trials);
  r.fit = fit::fit_clme_trials(trials, layout);
  r.params = clme_params_from_fit(base, r.fit);
  std::vector<std::size_t> all(trials.size());
  for (std::size_t i = 0; i < all.size(); ++i) all[i] = i;
  score_clme_trials(r.params, trials, all, r.in_sample_raw, r.in_sample_kalman, &r.in_sample_trials);

  if (o.cross_validate && r.subjects.size() >= 2) {
    r.cross_validated = true;
    r.loso = fit::loso_clme(trials, layout, o.progress);
    // Kalman runs of every fold's parameters on its held-out trials; pooled like the raw figures.
    std::vector<fit::ClmeTrialData> ordered;
    std::vector<ClmeParams<double>> fold_params;
    std::vector<std::size_t> fold_of;
    for (std::size_t f = 0; f < r.loso.folds.size(); ++f) {
      fold_params.push_back(clme_params_from_fit(base, r.loso.folds[f].fit));
      for (std::size_t i : r.loso.folds[f].test) {
        ordered.push_back(trials[i]);
        fold_of.push_back(f);
      }
    }
    std::vector<KneeRows> rows;
    for (std::size_t i = 0; i < ordered.size(); ++i) {
      rows.push_back(run_one(fold_params[fold_of[i]], ordered[i]));
      r.cv_trials.push_back(trial_scores(rows.back(), ordered[i].name, ordered[i].subject));
    }
    pooled_scores(rows, r.cv_raw, r.cv_kalman);
  }
  return r;
}

void write_clme_params(const std::string& path, const ClmeParams<double>& p_in, const io::ClmeFileMeta& meta) {
  namespace fs = std::filesystem;
  ClmeParams<double> p = p_in;
  const Status st = p.configure();
  if (!st.ok()) throw std::invalid_argument(path + ": not written: " + st.error);
  const fs::path target(path);
  if (target.filename().empty()) throw std::invalid_argument(path + ": not a file name");
  if (fs::is_directory(target)) throw std::invalid_argument(path + ": is a directory");
  if (!target.parent_path().empty() && !fs::is_directory(target.parent_path()))
    throw std::invalid_argument(path + ": folder " + target.parent_path().string() + " does not exist");
  fs::path tmp = target;
  tmp += ".partial~";
  std::error_code ec;
  try {
    io::save_clme(tmp.string(), p, meta);
    (void)io::load_clme<double>(tmp.string());
    (void)io::load_clme<float>(tmp.string());
  } catch (...) {
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, target, ec);
  if (ec) {
    std::error_code ec2;
    fs::remove(tmp, ec2);
    throw io::ParamError(path + ": cannot write file: " + ec.message());
  }
}

}  // namespace tandem::eval
