#include "tandem/eval/benchmark.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <set>
#include <stdexcept>

#include "tandem/eval/clme_training.hpp"
#include "tandem/eval/mlcm_training.hpp"
#include "tandem/eval/phase_training.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/fit/cross_validation.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/manifest.hpp"
#include "tandem/io/params_mlcm.hpp"

namespace tandem::eval {

namespace fs = std::filesystem;

namespace {

constexpr double kR2D = 180.0 / kPi<double>;

int def_index(io::HipAngleDef d) { return d == io::HipAngleDef::kHipJoint ? 0 : 1; }
io::HipAngleDef other_def(io::HipAngleDef d) {
  return d == io::HipAngleDef::kHipJoint ? io::HipAngleDef::kThighInclination : io::HipAngleDef::kHipJoint;
}

std::vector<char> prosthetic_sides(const std::string& s) {
  std::vector<char> out;
  for (io::Side side : sides_of(parse_prosthetic_side(s))) out.push_back(io::side_letter(side));
  return out;
}

// Sample range [a, b) of a stride: t0 <= t < t1.
std::pair<Eigen::Index, Eigen::Index> stride_samples(const Eigen::VectorXd& t, const fit::GaitCycle& c) {
  const double* p = t.data();
  const Eigen::Index a = std::lower_bound(p, p + t.size(), c.start) - p;
  const Eigen::Index b = std::lower_bound(p, p + t.size(), c.end) - p;
  return {a, b};
}

void check_estimate(const EvalTrial& trial, const KneeEstimate& e) {
  const Eigen::Index n = trial.inputs.t.size();
  if (e.angle.size() != n || e.velocity.size() != n || static_cast<Eigen::Index>(e.faults.size()) != n)
    throw std::invalid_argument(trial.name + ": the estimate has " + std::to_string(e.angle.size()) + " samples, the trial " +
                                std::to_string(n));
}

bool ready(const KneeEstimate& e, Eigen::Index i) { return (e.faults[static_cast<std::size_t>(i)] & kFaultNotReady) == 0; }

bool stride_ready(const KneeEstimate& e, Eigen::Index a, Eigen::Index b) {
  for (Eigen::Index i = a; i < b; ++i)
    if (!ready(e, i)) return false;
  return true;
}

// ---- estimators --------------------------------------------------------------------------------

class ReplayEstimator final : public FoldEstimator {
 public:
  ReplayEstimator(std::unique_ptr<Controller<double>> c, double ratio, io::HipAngleDef def, std::vector<CommandOutput> out)
      : c_(std::move(c)), ratio_(ratio), def_(def), out_(std::move(out)) {}
  std::vector<KneeEstimate> estimate(const EvalTrial& trial) override {
    const ReplayInputs in = trial.inputs_for(def_);
    const std::vector<Sample<double>> samples = make_samples<double>(in, ratio_);
    std::vector<Command<double>> cmd(samples.size());
    replay_samples(*c_, samples, cmd);
    std::vector<KneeEstimate> res(out_.size());
    const Eigen::Index n = in.t.size();
    for (std::size_t k = 0; k < out_.size(); ++k) {
      KneeEstimate& e = res[k];
      e.angle.resize(n);
      e.velocity.resize(n);
      e.faults.resize(static_cast<std::size_t>(n));
      const bool raw = out_[k] == CommandOutput::kRaw;
      for (Eigen::Index i = 0; i < n; ++i) {
        const Command<double>& c = cmd[static_cast<std::size_t>(i)];
        e.angle(i) = raw ? c.raw_angle : c.ref_angle;
        e.velocity(i) = raw ? c.raw_velocity : c.ref_velocity;
        e.faults[static_cast<std::size_t>(i)] = c.faults;
      }
    }
    return res;
  }

 private:
  std::unique_ptr<Controller<double>> c_;
  double ratio_;
  io::HipAngleDef def_;
  std::vector<CommandOutput> out_;
};

class MeanCurveEstimator final : public FoldEstimator {
 public:
  explicit MeanCurveEstimator(MeanKneeCycle m) : m_(std::move(m)) {}
  std::vector<KneeEstimate> estimate(const EvalTrial& trial) override {
    return {oracle_phase_estimate(m_, trial), causal_phase_estimate(m_, trial)};
  }

 private:
  MeanKneeCycle m_;
};

void append_curves(StrideCurves& to, const StrideCurves& from) {
  if (from.measured.rows() == 0) return;
  if (to.measured.rows() == 0) {
    to = from;
    return;
  }
  const Eigen::Index r0 = to.measured.rows(), k = from.measured.rows();
  to.measured.conservativeResize(r0 + k, Eigen::NoChange);
  to.estimated.conservativeResize(r0 + k, Eigen::NoChange);
  to.measured.bottomRows(k) = from.measured;
  to.estimated.bottomRows(k) = from.estimated;
  to.subject.insert(to.subject.end(), from.subject.begin(), from.subject.end());
}

// ---- text --------------------------------------------------------------------------------------

std::string f(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

/// Rows of cells as aligned text: the first column left-aligned, the others right-aligned, two spaces
/// between columns.
std::string text_table(const std::vector<std::vector<std::string>>& rows) {
  std::vector<std::size_t> w;
  for (const auto& row : rows)
    for (std::size_t c = 0; c < row.size(); ++c) {
      if (w.size() <= c) w.push_back(0);
      w[c] = std::max(w[c], row[c].size());
    }
  std::string s;
  for (const auto& row : rows) {
    s += "  ";
    for (std::size_t c = 0; c < row.size(); ++c) {
      const std::string fill(w[c] - row[c].size(), ' ');
      s += c == 0 ? row[c] + fill : "  " + fill + row[c];
    }
    s += "\n";
  }
  return s;
}

}  // namespace

// ---- trials ------------------------------------------------------------------------------------

ReplayInputs EvalTrial::inputs_for(io::HipAngleDef def) const {
  ReplayInputs in = inputs;
  const Eigen::VectorXd& h = hip_input[def_index(def)];
  if (h.size() == in.t.size()) in.thigh = h;
  return in;
}

EvalTrial make_eval_trial(const std::string& subject, const std::string& name, ReplayInputs in,
                          const fit::CycleLimits& limits) {
  in.validate();
  EvalTrial t;
  t.subject = subject;
  t.name = name;
  t.file = in.source;
  t.hip_input[0] = in.thigh;
  t.hip_input[1] = in.thigh;
  t.strides = whole_strides(in, limits, &t.notes, name);
  t.inputs = std::move(in);
  return t;
}

std::vector<EvalTrial> load_eval_trials(const EvalInputOptions& o) {
  std::vector<EvalTrial> out;
  std::vector<io::TrialManifest> manifests;
  for (const std::string& m : o.manifests) manifests.push_back(io::read_trial_manifest(m, o.manifest_base));
  std::size_t total = o.c3d.size(), done = 0;
  for (const auto& m : manifests) total += m.trials.size();
  const io::HipAngleDef def = o.hip_angle_def, alt = other_def(o.hip_angle_def);
  auto add = [&](const std::string& subject, const std::string& name, const std::string& file, char pros,
                 const std::function<ReplayInputs(const ReplayTrialOptions&)>& make, const std::vector<std::string>& notes) {
    ReplayTrialOptions ro;
    ro.sound_side = pros == 'L' ? 'R' : 'L';
    ro.velocity_cutoff_hz = o.velocity_cutoff_hz;
    ro.hip_angle_def = alt;
    const Eigen::VectorXd alt_hip = make(ro).thigh;
    ro.hip_angle_def = def;
    ReplayInputs in = make(ro);
    in.source = file;
    const std::string label = name + " " + std::string(1, pros);
    std::vector<std::string> warnings;  // what tandem replay prints on stderr for this trial side
    for (const std::string& w : in.warnings) warnings.push_back(label + ": warning: " + w);
    EvalTrial t = make_eval_trial(subject, label, std::move(in), o.stride_limits);
    t.hip_input[def_index(alt)] = alt_hip;
    t.notes.insert(t.notes.begin(), warnings.begin(), warnings.end());
    t.notes.insert(t.notes.begin(), notes.begin(), notes.end());
    out.push_back(std::move(t));
  };
  for (const auto& m : manifests) {
    const std::string side = !o.prosthetic_side.empty() ? o.prosthetic_side
                             : !m.prosthetic_side.empty() ? m.prosthetic_side : std::string("both");
    const std::vector<char> sides = prosthetic_sides(side);
    for (const io::TrialSpec& s : m.trials) {
      const io::Trial tr = io::read_gait_trial(s.file, io::resolve_column_map(s.map));
      for (char p : sides)
        add(s.subject, s.name, s.file, p, [&](const ReplayTrialOptions& ro) { return replay_inputs_from_trial(tr, ro); }, {});
      if (o.progress) o.progress(++done, total);
    }
  }
  const std::vector<char> c3d_sides = prosthetic_sides(o.prosthetic_side.empty() ? "both" : o.prosthetic_side);
  for (const std::string& file : o.c3d) {
    const io::C3dFile c3d = io::read_c3d(file);
    const fit::SagittalKinematics k = io::sagittal_from_markers(c3d, o.markers);
    const std::vector<std::string> notes = io::marker_reading_notes(k, fs::path(file).filename().string());
    for (char p : c3d_sides)
      add(c3d_subject_key(file), fs::path(file).filename().string(), file, p,
          [&](const ReplayTrialOptions& ro) { return replay_inputs_from_c3d_markers(c3d, k, ro); }, notes);
    if (o.progress) o.progress(++done, total);
  }
  return out;
}

std::vector<std::string> eval_subjects(const std::vector<EvalTrial>& trials) {
  std::vector<std::string> s;
  for (const auto& t : trials)
    if (std::find(s.begin(), s.end(), t.subject) == s.end()) s.push_back(t.subject);
  return s;
}

// ---- scores ------------------------------------------------------------------------------------

void ScoreAccumulator::add(const EvalTrial& trial, const KneeEstimate& e) {
  check_estimate(trial, e);
  const ReplayInputs& in = trial.inputs;
  for (const fit::GaitCycle& c : trial.strides) {
    const auto [a, b] = stride_samples(in.t, c);
    ++strides_;
    bool all = b > a;
    Eigen::Index ie = -1, im = -1;
    for (Eigen::Index i = a; i < b; ++i) {
      const std::uint32_t fl = e.faults[static_cast<std::size_t>(i)];
      if (fl & kFaultNotReady) {
        ++not_ready_;
        all = false;
        continue;
      }
      const double x = e.angle(i), y = in.knee(i), dv = e.velocity(i) - in.knee_velocity(i);
      if (!std::isfinite(x) || !std::isfinite(e.velocity(i)))
        throw std::invalid_argument(trial.name + ": the estimate is not finite at t = " + std::to_string(in.t(i)) + " s");
      ++n_;
      if (fl & ~static_cast<std::uint32_t>(kFaultNotReady | kFaultPeriodAssumed)) ++faulty_;
      if (fl & kFaultPeriodAssumed) ++assumed_;
      se_ += (x - y) * (x - y);
      sev_ += dv * dv;
      sx_ += x;
      sy_ += y;
      sxx_ += x * x;
      syy_ += y * y;
      sxy_ += x * y;
      if (ie < 0 || x > e.angle(ie)) ie = i;
      if (im < 0 || y > in.knee(im)) im = i;
    }
    if (!all) continue;
    ++peak_strides_;
    const double pe = (e.angle(ie) - in.knee(im)) * kR2D;
    const double te = 100.0 * (in.t(ie) - in.t(im)) / c.duration();
    peak_ += pe;
    peak_abs_ += std::abs(pe);
    timing_ += te;
    timing_abs_ += std::abs(te);
  }
}

void ScoreAccumulator::add(const ScoreAccumulator& o) {
  n_ += o.n_;
  not_ready_ += o.not_ready_;
  faulty_ += o.faulty_;
  assumed_ += o.assumed_;
  strides_ += o.strides_;
  peak_strides_ += o.peak_strides_;
  se_ += o.se_;
  sev_ += o.sev_;
  sx_ += o.sx_;
  sy_ += o.sy_;
  sxx_ += o.sxx_;
  syy_ += o.syy_;
  sxy_ += o.sxy_;
  peak_ += o.peak_;
  peak_abs_ += o.peak_abs_;
  timing_ += o.timing_;
  timing_abs_ += o.timing_abs_;
}

Scores ScoreAccumulator::scores() const {
  Scores s;
  s.samples = n_;
  s.not_ready = not_ready_;
  s.with_faults = faulty_;
  s.period_assumed = assumed_;
  s.strides = strides_;
  s.peak_strides = peak_strides_;
  if (n_ > 0) {
    const double n = static_cast<double>(n_);
    s.rmse_deg = std::sqrt(se_ / n) * kR2D;
    s.velocity_rmse_degps = std::sqrt(sev_ / n) * kR2D;
    // centred sums (divided by n): var_x = sxx/n - mean_x^2, ...
    const double mx = sx_ / n, my = sy_ / n;
    const double vx = sxx_ / n - mx * mx, vy = syy_ / n - my * my, cxy = sxy_ / n - mx * my;
    s.r = vx > 0 && vy > 0 ? cxy / std::sqrt(vx * vy) : std::nan("");
  }
  if (peak_strides_ > 0) {
    const double k = static_cast<double>(peak_strides_);
    s.peak_error_deg = peak_ / k;
    s.peak_abs_error_deg = peak_abs_ / k;
    s.timing_error_pct = timing_ / k;
    s.timing_abs_error_pct = timing_abs_ / k;
  }
  return s;
}

void StrideCurves::add(const EvalTrial& trial, const KneeEstimate& e, int n) {
  check_estimate(trial, e);
  if (n < 2) throw std::invalid_argument("stride curves: n must be >= 2");
  const ReplayInputs& in = trial.inputs;
  std::vector<std::pair<Eigen::VectorXd, Eigen::VectorXd>> rows;
  for (const fit::GaitCycle& c : trial.strides) {
    const auto [a, b] = stride_samples(in.t, c);
    if (b <= a || !stride_ready(e, a, b)) continue;
    Eigen::VectorXd m(n), x(n);
    for (int k = 0; k < n; ++k) {
      const double tq = c.start + c.duration() * k / (n - 1);
      m(k) = interpolate(in.t, in.knee, tq) * kR2D;
      x(k) = interpolate(in.t, e.angle, tq) * kR2D;
    }
    rows.emplace_back(std::move(m), std::move(x));
  }
  if (rows.empty()) return;
  if (measured.size() > 0 && measured.cols() != n) throw std::invalid_argument("stride curves: n differs between trials");
  const Eigen::Index r0 = measured.rows();
  measured.conservativeResize(r0 + static_cast<Eigen::Index>(rows.size()), n);
  estimated.conservativeResize(r0 + static_cast<Eigen::Index>(rows.size()), n);
  for (std::size_t k = 0; k < rows.size(); ++k) {
    measured.row(r0 + static_cast<Eigen::Index>(k)) = rows[k].first.transpose();
    estimated.row(r0 + static_cast<Eigen::Index>(k)) = rows[k].second.transpose();
    subject.push_back(trial.subject);
  }
}

// ---- the mean-curve baselines ------------------------------------------------------------------

double MeanKneeCycle::angle(double phase) const {
  const Eigen::Index n = knee.size();
  const double x = std::clamp(phase, 0.0, 1.0) * static_cast<double>(n);
  const Eigen::Index i = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::floor(x)), n - 1);
  const double a = x - static_cast<double>(i);
  return knee(i) + a * (knee((i + 1) % n) - knee(i));
}

double MeanKneeCycle::slope(double phase) const {
  const Eigen::Index n = knee.size();
  auto d = [&](Eigen::Index k) {  // periodic central difference at k / n, per unit phase
    return (knee((k + 1) % n) - knee((k + n - 1) % n)) * static_cast<double>(n) / 2.0;
  };
  const double x = std::clamp(phase, 0.0, 1.0) * static_cast<double>(n);
  const Eigen::Index i = std::min<Eigen::Index>(static_cast<Eigen::Index>(std::floor(x)), n - 1);
  const double a = x - static_cast<double>(i);
  return d(i) + a * (d((i + 1) % n) - d(i));
}

MeanKneeCycle mean_knee_cycle(const std::vector<const EvalTrial*>& trials, int n) {
  if (n < 4) throw std::invalid_argument("mean knee cycle: at least 4 points");
  MeanKneeCycle m;
  m.knee = Eigen::VectorXd::Zero(n);
  double period = 0;
  for (const EvalTrial* t : trials)
    for (const fit::GaitCycle& c : t->strides) {
      Eigen::VectorXd tq(n);
      for (int k = 0; k < n; ++k) tq(k) = c.start + c.duration() * k / n;
      m.knee += fit::interpolate(t->inputs.t, t->inputs.knee, tq);
      period += c.duration();
      ++m.strides;
    }
  if (m.strides == 0) throw std::invalid_argument("mean knee cycle: the training trials have no whole stride");
  m.knee /= m.strides;
  m.period_s = period / m.strides;
  return m;
}

KneeEstimate oracle_phase_estimate(const MeanKneeCycle& m, const EvalTrial& trial) {
  const Eigen::VectorXd& t = trial.inputs.t;
  const Eigen::Index n = t.size();
  KneeEstimate e;
  e.angle = Eigen::VectorXd::Constant(n, m.angle(0));
  e.velocity = Eigen::VectorXd::Zero(n);
  e.faults.assign(static_cast<std::size_t>(n), kFaultNotReady);
  for (const fit::GaitCycle& c : trial.strides)
    for (Eigen::Index i = 0; i < n; ++i) {
      if (t(i) < c.start || t(i) > c.end) continue;
      const double ph = (t(i) - c.start) / c.duration();
      e.angle(i) = m.angle(ph);
      e.velocity(i) = m.slope(ph) / c.duration();
      e.faults[static_cast<std::size_t>(i)] = 0;
    }
  return e;
}

KneeEstimate causal_phase_estimate(const MeanKneeCycle& m, const EvalTrial& trial) {
  const Eigen::VectorXd& t = trial.inputs.t;
  const Eigen::Index n = t.size();
  std::vector<double> hs;
  for (const GaitEvent& g : trial.inputs.events)
    if (g.side == trial.inputs.prosthetic_side && g.kind == GaitEvent::kHeelStrike) hs.push_back(g.t);
  std::sort(hs.begin(), hs.end());
  const fit::CycleLimits lim;
  KneeEstimate e;
  e.angle = Eigen::VectorXd::Constant(n, m.angle(0));
  e.velocity = Eigen::VectorXd::Zero(n);
  e.faults.assign(static_cast<std::size_t>(n), kFaultNotReady);
  std::size_t j = 0;  // heel strikes at or before t(i): hs[0 .. j-1]
  for (Eigen::Index i = 0; i < n; ++i) {
    while (j < hs.size() && hs[j] <= t(i)) ++j;
    if (j == 0) continue;
    const double last = hs[j - 1];
    double T = m.period_s;
    if (j >= 2) {
      const double d = last - hs[j - 2];
      if (d >= lim.min_s && d <= lim.max_s) T = d;
    }
    const double ph = (t(i) - last) / T;
    e.faults[static_cast<std::size_t>(i)] = 0;
    if (ph >= 1) {
      e.angle(i) = m.angle(1);
      e.velocity(i) = 0;
    } else {
      e.angle(i) = m.angle(ph);
      e.velocity(i) = m.slope(ph) / T;
    }
  }
  return e;
}

// ---- methods -----------------------------------------------------------------------------------

std::vector<ReplayInputs> TrainingFold::inputs() const {
  std::vector<ReplayInputs> v;
  v.reserve(train.size());
  for (const EvalTrial* t : train) v.push_back(t->inputs);
  return v;
}

std::unique_ptr<FoldEstimator> replay_estimator(std::unique_ptr<Controller<double>> c, double ratio, io::HipAngleDef def,
                                                std::vector<CommandOutput> outputs) {
  if (!c) throw std::invalid_argument("replay estimator: no controller");
  return std::make_unique<ReplayEstimator>(std::move(c), ratio, def, std::move(outputs));
}

std::vector<EvalMethod> standard_methods(const MethodTemplates& tp) {
  const ClmeMapping<double>& cm = tp.clme.mapping;
  if (cm.n_human != 2 || cm.n_prosthetic != 1 || cm.input_order != 2 || cm.output_order != 2)
    throw std::invalid_argument("eval: the CLME template must have the paper's layout (2 human joints, 1 prosthetic, "
                                "orders 2/2), got " + std::to_string(cm.n_human) + " / " + std::to_string(cm.n_prosthetic) +
                                " / " + std::to_string(cm.input_order) + " / " + std::to_string(cm.output_order));
  std::vector<EvalMethod> m;

  m.push_back({"mean_curve",
               {{"oracle", "mean curve, phase from the events (oracle bound)"},
                {"causal", "mean curve, causal phase"}},
               "The training subjects' mean knee angle over the gait cycle (every whole stride of their trials, "
               "resampled to 100 points, averaged over strides), read at the held-out wearer's gait phase. Oracle "
               "bound: the phase of each scored stride from its own two heel strikes (known in advance, not "
               "realisable on a device). Causal: the phase since the last heel strike divided by the previous "
               "stride's duration (at a trial's first stride, the training strides' mean duration), held at 100 % "
               "until the next heel strike. Velocity: the curve's slope times the phase rate.",
               true,
               [](const TrainingFold& f, std::vector<std::string>&) -> std::unique_ptr<FoldEstimator> {
                 return std::make_unique<MeanCurveEstimator>(mean_knee_cycle(f.train));
               }});

  m.push_back({"clme",
               {{"clme_raw", "CLME raw regression (Eq. 1)"}, {"clme_kalman", "CLME Kalman-filtered"}},
               "CLME (Vallery et al.): BLUE of Eq. 2-6 on every sample of the training trials (sound hip and knee "
               "angles and velocities to the prosthetic knee angle and velocity), the Kalman measurement noise from "
               "the regression residuals, every other field from the template " + tp.clme_name +
                   " (as tandem fit clme); replayed through the ClmeController's step(): the raw output of Eq. 1 and "
                   "the Kalman-filtered estimate.",
               true,
               [base = tp.clme](const TrainingFold& f, std::vector<std::string>&) -> std::unique_ptr<FoldEstimator> {
                 std::vector<fit::ClmeTrialData> data;
                 for (const EvalTrial* t : f.train) data.push_back(clme_trial_data(t->inputs, t->subject, t->name));
                 const fit::ClmeFitResult r = fit::fit_clme_trials(data, fit::ClmeLayout{});
                 const ClmeParams<double> p = clme_params_from_fit(base, r);
                 return replay_estimator(std::make_unique<ClmeController<double>>(p), double(p.joint.transmission_ratio),
                                         io::HipAngleDef::kHipJoint, {CommandOutput::kRaw, CommandOutput::kReference});
               }});

  m.push_back({"mlcm",
               {{"mlcm", "MLCM fitted"}},
               "MLCM (Lv et al.): one group per whole stride of the training trials (hip input: " +
                   std::string(io::to_string(tp.mlcm_hip_def)) + ", resampled to " +
                   std::to_string(tp.mlcm_samples_per_stride) +
                   " points; speed from the pelvis progression over the stride), fit::fit_mlcm (lag search per stride, "
                   "Phi of Eq. 7, Eq. 9 refitted; the template's A0..A2 when the fitted ones are not a valid file, e.g. "
                   "A0 <= 0), the normalisation ranges and every other field from the template " + tp.mlcm_name +
                   " (as tandem fit mlcm --c3d); replayed through the MlcmController's step() with the load "
                   "synthesised from the file's events.",
               true,
               [tp](const TrainingFold& f, std::vector<std::string>& notes) -> std::unique_ptr<FoldEstimator> {
                 std::vector<fit::MlcmGroup> groups;
                 std::vector<std::string> refused;
                 for (const EvalTrial* t : f.train) {
                   std::vector<fit::MlcmGroup> g =
                       mlcm_groups_from_inputs(t->inputs_for(tp.mlcm_hip_def), t->strides, t->name,
                                               tp.mlcm_samples_per_stride, &refused);
                   groups.insert(groups.end(), std::make_move_iterator(g.begin()), std::make_move_iterator(g.end()));
                 }
                 if (!refused.empty())
                   notes.push_back(std::to_string(refused.size()) + " training strides without a speed left out (" +
                                   refused.front() + (refused.size() > 1 ? ", ..." : "") + ")");
                 MlcmTrainingOptions mo;
                 mo.lag_fallback_to_template = true;
                 const MlcmTrainingResult r = train_mlcm(groups, tp.mlcm, mo);
                 notes.insert(notes.end(), r.notes.begin(), r.notes.end());
                 auto c = std::make_unique<MlcmController<double>>(r.params);
                 if (!c->init_status().ok()) throw std::invalid_argument(std::string("MLCM: ") + c->init_status().error);
                 return replay_estimator(std::move(c), double(r.params.stance.transmission_ratio), tp.mlcm_hip_def,
                                         {CommandOutput::kReference});
               }});

  m.push_back({"phase",
               {{"phase", "phase estimator fitted"}},
               "The phase estimator (docs/phase.md): a continuous gait phase from the thigh's phase portrait (thigh "
               "angle against its scaled velocity), a Kalman phase observer aligned by the load cell's heel strikes "
               "and toe offs, and the knee as a Fourier series of the phase with thigh-dependent coefficients. "
               "eval::fit_phase on the training trials (thigh input: " +
                   std::string(io::to_string(tp.phase_hip_def)) +
                   "; portrait centre and scales, stride period prior, portrait-to-phase maps, event phases and the "
                   "knee model), every other field from the template " + tp.phase_name +
                   " (as tandem fit phase); replayed through the PhaseController's step() with the load synthesised "
                   "from the file's events.",
               true,
               [tp](const TrainingFold& f, std::vector<std::string>&) -> std::unique_ptr<FoldEstimator> {
                 std::vector<ReplayInputs> train;
                 train.reserve(f.train.size());
                 for (const EvalTrial* t : f.train) train.push_back(t->inputs_for(tp.phase_hip_def));
                 const PhaseFit fit = fit_phase(train, tp.phase);
                 return replay_estimator(std::make_unique<PhaseController<double>>(fit.params),
                                         fit.params.joint.transmission_ratio, tp.phase_hip_def,
                                         {CommandOutput::kReference});
               }});
  return m;
}

EvalMethod fixed_params_method(const std::string& path, const std::string& key_in) {
  const io::ParamInfo info = io::read_param_info(path);
  const std::string key = key_in.empty() ? info.name : key_in;
  EvalMethod m;
  m.id = key;
  m.fitted = false;
  m.file = info;
  std::vector<CommandOutput> outs;
  if (info.method == "clme") {
    m.outputs = {{key + "_raw", key + " (file), raw regression"}, {key + "_kalman", key + " (file), Kalman-filtered"}};
    outs = {CommandOutput::kRaw, CommandOutput::kReference};
  } else {
    m.outputs = {{key, key + " (file)"}};
    outs = {CommandOutput::kReference};
  }
  m.description = "The parameter file " + path + " (" + info.method + ", \"" + info.name + "\", FNV-1a " + info.hash +
                  "), the same in every fold (no fitting), replayed through the controller's step()" +
                  (info.method == "fsm" ? "; FSM: the reference is the phase's impedance equilibrium, not an estimate of "
                                          "the knee, and is scored like one anyway"
                                        : "") +
                  ".";
  m.train = [path, outs](const TrainingFold&, std::vector<std::string>&) -> std::unique_ptr<FoldEstimator> {
    ReplayController<double> rc = load_replay_controller<double>(path);
    return replay_estimator(std::move(rc.controller), rc.transmission_ratio, rc.info.hip_angle_def, outs);
  };
  return m;
}

// ---- the benchmark -----------------------------------------------------------------------------

int BenchmarkResult::output_index(const std::string& key) const {
  for (std::size_t i = 0; i < outputs.size(); ++i)
    if (outputs[i].output.key == key) return static_cast<int>(i);
  return -1;
}

BenchmarkResult run_benchmark(const std::vector<EvalTrial>& trials, const std::vector<EvalMethod>& methods,
                              const BenchmarkOptions& o) {
  BenchmarkResult res;
  res.subjects = eval_subjects(trials);
  if (res.subjects.size() < 2)
    throw std::invalid_argument("eval: leave-one-subject-out needs at least 2 subjects, got " +
                                std::to_string(res.subjects.size()));
  if (methods.empty()) throw std::invalid_argument("eval: no methods");
  // a parameter file for one leg is scored on that leg's trial sides only: refused before any work
  for (const EvalMethod& m : methods)
    if (m.file)
      for (const EvalTrial& t : trials)
        io::check_prosthetic_side(*m.file, t.inputs.prosthetic_side == 'L' ? io::Side::kLeft : io::Side::kRight,
                                  "tandem eval scores " + t.name + " with it; choose the leg with --prosthetic-side");
  std::set<std::string> keys;
  for (const EvalMethod& m : methods) {
    if (!m.train) throw std::invalid_argument("eval: method " + m.id + " has no training function");
    for (const MethodOutput& out : m.outputs) {
      if (!keys.insert(out.key).second) throw std::invalid_argument("eval: two outputs named \"" + out.key + "\"");
      OutputSummary s;
      s.output = out;
      s.method = m.id;
      s.fitted = m.fitted;
      res.outputs.push_back(s);
    }
    res.method_seconds.emplace_back(m.id, 0.0);
  }
  res.trials = trials.size();
  for (const EvalTrial& t : trials) {
    res.strides += t.strides.size();
    for (const std::string& n : t.notes)  // a file's note comes with each of its sides: once
      if (std::find(res.notes.begin(), res.notes.end(), n) == res.notes.end()) res.notes.push_back(n);
  }
  const std::size_t nout = res.outputs.size();
  std::vector<ScoreAccumulator> pooled(nout);
  for (std::size_t fi = 0; fi < res.subjects.size(); ++fi) {
    const std::string& s = res.subjects[fi];
    TrainingFold fold;
    fold.held_out = s;
    std::vector<const EvalTrial*> test;
    FoldInfo info;
    info.held_out = s;
    for (const EvalTrial& t : trials) {
      if (t.subject == s) {
        test.push_back(&t);
      } else {
        fold.train.push_back(&t);
        info.train_strides += t.strides.size();
        if (std::find(info.train_subjects.begin(), info.train_subjects.end(), t.subject) == info.train_subjects.end())
          info.train_subjects.push_back(t.subject);
      }
    }
    info.train_trials = fold.train.size();
    info.test_trials = test.size();
    SubjectScores ss;
    ss.subject = s;
    for (const EvalTrial* t : test) {
      ss.trials.push_back(t->name);
      ss.strides += t->strides.size();
    }
    std::vector<ScoreAccumulator> acc(nout);
    std::size_t col = 0;
    for (std::size_t mi = 0; mi < methods.size(); ++mi) {
      const EvalMethod& m = methods[mi];
      const auto t0 = std::chrono::steady_clock::now();
      std::vector<std::string> notes;
      // Scores and curves of this method are kept only when every held-out trial was estimated.
      std::vector<ScoreAccumulator> macc(m.outputs.size());
      std::vector<StrideCurves> mcur(m.outputs.size());
      try {
        std::unique_ptr<FoldEstimator> est = m.train(fold, notes);
        for (const EvalTrial* t : test) {
          const std::vector<KneeEstimate> e = est->estimate(*t);
          if (e.size() != m.outputs.size())
            throw std::invalid_argument("gave " + std::to_string(e.size()) + " estimates for " +
                                        std::to_string(m.outputs.size()) + " outputs");
          for (std::size_t k = 0; k < e.size(); ++k) {
            macc[k].add(*t, e[k]);
            mcur[k].add(*t, e[k], o.curve_points);
          }
        }
        for (std::size_t k = 0; k < m.outputs.size(); ++k) {
          acc[col + k] = macc[k];
          append_curves(res.outputs[col + k].curves, mcur[k]);
        }
      } catch (const std::exception& e) {
        notes.push_back(std::string("not scored on this subject: ") + e.what());
      }
      for (const auto& n : notes) info.notes.push_back(m.id + ": " + n);
      res.method_seconds[mi].second += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      col += m.outputs.size();
    }
    for (std::size_t k = 0; k < nout; ++k) {
      ss.outputs.push_back(acc[k].scores());
      pooled[k].add(acc[k]);
    }
    res.per_subject.push_back(std::move(ss));
    res.folds.push_back(std::move(info));
    if (o.progress) o.progress(fi + 1, res.subjects.size());
  }

  // Mean and sd over the subjects that were scored.
  for (std::size_t k = 0; k < nout; ++k) {
    OutputSummary& os = res.outputs[k];
    os.pooled = pooled[k].scores();
    using Field = double Scores::*;
    const Field fields[] = {&Scores::rmse_deg,       &Scores::r,
                            &Scores::velocity_rmse_degps, &Scores::peak_error_deg,
                            &Scores::peak_abs_error_deg,  &Scores::timing_error_pct,
                            &Scores::timing_abs_error_pct};
    for (Field fl : fields) {
      std::vector<double> v;
      for (const SubjectScores& ss : res.per_subject)
        if (std::isfinite(ss.outputs[k].*fl)) v.push_back(ss.outputs[k].*fl);
      if (v.empty()) continue;
      double mean = 0;
      for (double x : v) mean += x;
      mean /= static_cast<double>(v.size());
      double var = 0;
      for (double x : v) var += (x - mean) * (x - mean);
      os.mean.*fl = mean;
      os.sd.*fl = v.size() > 1 ? std::sqrt(var / static_cast<double>(v.size() - 1)) : std::nan("");
    }
    for (const SubjectScores& ss : res.per_subject) os.subjects_scored += ss.outputs[k].samples > 0 ? 1 : 0;
    os.mean.samples = os.pooled.samples;
    os.mean.not_ready = os.pooled.not_ready;
    os.mean.strides = os.pooled.strides;
    os.mean.peak_strides = os.pooled.peak_strides;
  }
  return res;
}

std::string benchmark_table(const BenchmarkResult& r) {
  const std::size_t nout = r.outputs.size();
  std::string s;
  // per-subject knee RMSE
  s += "knee angle RMSE on the held-out subject, deg (whole strides; fit on the other subjects)\n";
  {
    std::vector<std::vector<std::string>> t;
    std::vector<std::string> head = {"subject", "strides"};
    for (const auto& o : r.outputs) head.push_back(o.output.key);
    t.push_back(head);
    for (const SubjectScores& ss : r.per_subject) {
      std::vector<std::string> row = {ss.subject, std::to_string(ss.strides)};
      for (std::size_t k = 0; k < nout; ++k) row.push_back(f(ss.outputs[k].rmse_deg, 2));
      t.push_back(row);
    }
    auto line = [&](const char* label, auto get) {
      std::vector<std::string> row = {label, ""};
      for (const OutputSummary& o : r.outputs) row.push_back(get(o));
      t.push_back(row);
    };
    line("mean", [](const OutputSummary& o) { return f(o.mean.rmse_deg, 2); });
    line("sd", [](const OutputSummary& o) { return f(o.sd.rmse_deg, 2); });
    line("pooled", [](const OutputSummary& o) { return f(o.pooled.rmse_deg, 2); });
    s += text_table(t);
  }

  // samples excluded (not ready), per subject, when any
  bool any_not_ready = false;
  for (const auto& o : r.outputs) any_not_ready = any_not_ready || o.pooled.not_ready > 0;
  if (any_not_ready) {
    s += "\nsamples of whole strides excluded because the estimator was not ready (kFaultNotReady) / scored\n";
    std::vector<std::vector<std::string>> t;
    std::vector<std::string> head = {"subject"};
    for (const auto& o : r.outputs) head.push_back(o.output.key);
    t.push_back(head);
    for (const SubjectScores& ss : r.per_subject) {
      std::vector<std::string> row = {ss.subject};
      for (std::size_t k = 0; k < nout; ++k)
        row.push_back(std::to_string(ss.outputs[k].not_ready) + "/" + std::to_string(ss.outputs[k].samples));
      t.push_back(row);
    }
    std::vector<std::string> row = {"all"};
    for (const OutputSummary& o : r.outputs)
      row.push_back(std::to_string(o.pooled.not_ready) + "/" + std::to_string(o.pooled.samples));
    t.push_back(row);
    s += text_table(t);
  } else {
    s += "\nno sample was excluded: every estimate was ready over every whole stride\n";
  }

  // summary
  s += "\nsummary: mean +- sd over the held-out subjects; pooled over every scored sample\n";
  {
    std::vector<std::vector<std::string>> t;
    t.push_back({"output", "knee RMSE deg", "pooled", "r", "|peak err| deg", "|timing| %", "vel RMSE deg/s", "coverage"});
    for (const OutputSummary& o : r.outputs) {
      auto ms = [&](double Scores::*fl, int d) { return f(o.mean.*fl, d) + " +- " + f(o.sd.*fl, d); };
      t.push_back({o.output.key, ms(&Scores::rmse_deg, 2), f(o.pooled.rmse_deg, 2), ms(&Scores::r, 3),
                   ms(&Scores::peak_abs_error_deg, 1), ms(&Scores::timing_abs_error_pct, 1),
                   ms(&Scores::velocity_rmse_degps, 0), f(100 * o.pooled.coverage(), 1) + " %"});
    }
    s += text_table(t);
  }
  s += "\n";
  for (const OutputSummary& o : r.outputs)
    s += "  " + o.output.key + ": " + o.output.label + "; " + std::to_string(o.subjects_scored) + "/" +
         std::to_string(r.subjects.size()) + " subjects, " + std::to_string(o.pooled.samples) + " samples scored, " +
         std::to_string(o.pooled.not_ready) + " not ready, peaks over " + std::to_string(o.pooled.peak_strides) + "/" +
         std::to_string(o.pooled.strides) + " strides" +
         (o.pooled.period_assumed ? ", " + std::to_string(o.pooled.period_assumed) + " scored with the start-up gait period (period_assumed)" : "") +
         (o.pooled.with_faults ? ", " + std::to_string(o.pooled.with_faults) + " scored samples with other fault bits" : "") +
         "\n";
  bool any = false;
  for (const FoldInfo& fo : r.folds)
    for (const std::string& n : fo.notes) {
      if (!any) s += "\nfold notes:\n";
      any = true;
      s += "  held out " + fo.held_out + ": " + n + "\n";
    }
  return s;
}

}  // namespace tandem::eval
