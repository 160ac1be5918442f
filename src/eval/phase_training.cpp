#include "tandem/eval/phase_training.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tandem/fit/phase_fit.hpp"

namespace tandem::eval {

namespace {

constexpr double kR2D = 180.0 / kPi<double>;

std::vector<double> heel_strikes_of(const ReplayInputs& in) {
  std::vector<double> hs;
  for (const GaitEvent& e : in.events)
    if (e.side == in.prosthetic_side && e.kind == GaitEvent::kHeelStrike) hs.push_back(e.t);
  std::sort(hs.begin(), hs.end());
  hs.erase(std::unique(hs.begin(), hs.end()), hs.end());
  return hs;
}

std::vector<double> to_std(const Eigen::VectorXd& v) { return std::vector<double>(v.data(), v.data() + v.size()); }

// One run of the real-time estimator over a trial: the commands and the state after every step.
struct Run {
  std::vector<Command<double>> cmd;
  std::vector<double> velocity, psi, x, y, phase;
  std::vector<char> has_portrait, heel_strike, toe_off;
};

Run run_estimator(const PhaseParams<double>& p, const ReplayInputs& in) {
  const std::vector<Sample<double>> samples = make_samples<double>(in, p.joint.transmission_ratio);
  PhaseController<double> c(p);
  Run r;
  const std::size_t n = samples.size();
  r.cmd.resize(n);
  r.velocity.resize(n);
  r.psi.resize(n);
  r.x.resize(n);
  r.y.resize(n);
  r.phase.resize(n);
  r.has_portrait.resize(n);
  r.heel_strike.resize(n);
  r.toe_off.resize(n);
  for (std::size_t i = 0; i < n; ++i) {
    r.cmd[i] = c.step(samples[i]);
    const PhaseState<double>& s = c.state();
    r.velocity[i] = s.velocity;
    r.psi[i] = s.psi;
    r.x[i] = s.x;
    r.y[i] = s.y;
    r.phase[i] = s.phase_out;
    r.has_portrait[i] = s.thigh_samples >= 2 && s.has_radius;
    r.heel_strike[i] = s.heel_strike;
    r.toe_off[i] = s.toe_off;
  }
  return r;
}

void configure_or_throw(PhaseParams<double>& p, const char* what) {
  const Status st = p.configure();
  if (!st.ok()) throw std::invalid_argument(std::string(what) + ": " + st.error);
}

}  // namespace

void PhaseScores::add(const PhaseScores& o) {
  samples += o.samples;
  samples_not_ready += o.samples_not_ready;
  samples_faulty += o.samples_faulty;
  strides += o.strides;
  se_angle += o.se_angle;
  se_velocity += o.se_velocity;
  sx += o.sx;
  sy += o.sy;
  sxx += o.sxx;
  syy += o.syy;
  sxy += o.sxy;
  if (samples == 0) return;
  const double n = static_cast<double>(samples);
  rmse_angle_deg = std::sqrt(se_angle / n) * kR2D;
  rmse_velocity_degps = std::sqrt(se_velocity / n) * kR2D;
  const double vx = sxx - sx * sx / n, vy = syy - sy * sy / n, cxy = sxy - sx * sy / n;
  r_angle = vx > 0 && vy > 0 ? cxy / std::sqrt(vx * vy) : 0;
}

PhaseFit fit_phase(const std::vector<const ReplayInputs*>& trials, const PhaseParams<double>& base,
                   const PhaseTrainingOptions& o) {
  if (trials.empty()) throw std::invalid_argument("fit_phase: no trials");
  if (!(o.range_margin >= 0)) throw std::invalid_argument("fit_phase: range_margin must be >= 0");
  PhaseParams<double> p = base;
  configure_or_throw(p, "fit_phase: template");
  PhaseFit out;
  out.report.trials = trials.size();

  std::vector<std::vector<double>> hs(trials.size()), truth(trials.size());
  for (std::size_t k = 0; k < trials.size(); ++k) {
    trials[k]->validate();
    hs[k] = heel_strikes_of(*trials[k]);
    truth[k] = fit::phase_from_heel_strikes(to_std(trials[k]->t), hs[k]);
  }

  // ---- pass 1: thigh centre, velocity scale, amplitude, period over whole strides -------------
  double sc = 0, sk = 0, sa = 0, sT = 0, sT2 = 0;
  std::size_t strides = 0;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    const ReplayInputs& in = *trials[k];
    if (hs[k].size() < 2) continue;
    const Run r = run_estimator(p, in);
    for (std::size_t j = 1; j < hs[k].size(); ++j) {
      double tmax = -1e9, tmin = 1e9, vmax = -1e9, vmin = 1e9;
      std::size_t n = 0;
      for (Eigen::Index i = 0; i < in.t.size(); ++i) {
        if (in.t(i) < hs[k][j - 1] || in.t(i) >= hs[k][j] || !r.has_portrait[static_cast<std::size_t>(i)]) continue;
        tmax = std::max(tmax, in.thigh(i));
        tmin = std::min(tmin, in.thigh(i));
        vmax = std::max(vmax, r.velocity[static_cast<std::size_t>(i)]);
        vmin = std::min(vmin, r.velocity[static_cast<std::size_t>(i)]);
        ++n;
      }
      if (n < 10 || !(tmax > tmin) || !(vmax > vmin)) continue;
      const double T = hs[k][j] - hs[k][j - 1];
      sc += 0.5 * (tmax + tmin);
      sk += (vmax - vmin) / (tmax - tmin);
      sa += 0.5 * (tmax - tmin);
      sT += T;
      sT2 += T * T;
      ++strides;
    }
  }
  if (strides == 0) throw std::invalid_argument("fit_phase: the trials hold no whole stride of the prosthetic side");
  const double ns = static_cast<double>(strides);
  out.report.strides = strides;
  p.portrait.thigh_center = sc / ns;
  p.portrait.velocity_scale = sk / ns;
  p.portrait.amplitude = sa / ns;
  const double Tm = sT / ns, Tsd = strides > 1 ? std::sqrt(std::max(0.0, (sT2 - ns * Tm * Tm) / (ns - 1))) : 0.1 * Tm;
  out.report.period_mean_s = Tm;
  out.report.period_sd_s = Tsd;
  p.observer.period_prior = std::clamp(Tm, p.observer.period_min, p.observer.period_max);
  p.observer.period_prior_sd = std::max(Tsd, 0.02 * Tm);
  // the maps are not used in pass 2 (psi depends only on the portrait); the observer is reset
  p.observer.offset = PhaseFourier<double>{};
  p.observer.variance = PhaseFourier<double>{};
  p.observer.variance.coef[0] = 0.01;
  configure_or_throw(p, "fit_phase: pass 1");

  // ---- pass 2: maps and the load cell's event phases ------------------------------------------
  std::vector<double> psi, off;
  std::vector<double> hs_off, to_ph;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    const ReplayInputs& in = *trials[k];
    const Run r = run_estimator(p, in);
    const double Tk = hs[k].size() >= 2 ? (hs[k].back() - hs[k].front()) / double(hs[k].size() - 1) : Tm;
    for (std::size_t i = 0; i < r.cmd.size(); ++i) {
      if (truth[k][i] >= 0 && r.has_portrait[i]) {
        psi.push_back(r.psi[i]);
        off.push_back(fit::wrap_phase(truth[k][i] - r.psi[i]));
      }
      if (r.heel_strike[i] && !hs[k].empty()) {
        double best = 1e9;
        for (double h : hs[k])
          if (std::abs(in.t(Eigen::Index(i)) - h) < std::abs(best)) best = in.t(Eigen::Index(i)) - h;
        if (std::abs(best) < 0.25 * Tk) hs_off.push_back(best / Tk);
      }
      if (r.toe_off[i] && truth[k][i] >= 0) to_ph.push_back(truth[k][i]);
    }
  }
  const int mh = o.map_harmonics;
  p.observer.offset = fit::fit_phase_fourier(psi, off, mh, o.ridge);
  std::vector<double> sq(psi.size());
  double se = 0;
  for (std::size_t i = 0; i < psi.size(); ++i) {
    const double e = fit::wrap_phase(off[i] - phase_fourier_eval(p.observer.offset, psi[i]));
    sq[i] = e * e;
    se += e * e;
  }
  p.observer.variance = fit::fit_phase_fourier(psi, sq, mh, o.ridge);
  out.report.map_samples = psi.size();
  out.report.map_rmse_cycles = std::sqrt(se / static_cast<double>(psi.size()));
  if (!hs_off.empty()) {
    double m = 0;
    for (double v : hs_off) m += v;
    p.load.heel_strike_phase = m / static_cast<double>(hs_off.size());
  }
  if (!to_ph.empty()) p.load.toe_off_phase = fit::circular_mean(to_ph);
  out.report.heel_strikes = hs_off.size();
  out.report.toe_offs = to_ph.size();
  configure_or_throw(p, "fit_phase: pass 2");

  // ---- pass 3: the knee model at the estimator's own phase -------------------------------------
  std::vector<double> ph, xs, ys, knee;
  for (std::size_t k = 0; k < trials.size(); ++k) {
    const ReplayInputs& in = *trials[k];
    const Run r = run_estimator(p, in);
    for (std::size_t i = 0; i < r.cmd.size(); ++i) {
      if (truth[k][i] < 0 || (r.cmd[i].faults & (kFaultNotReady | kFaultSafeState))) continue;
      ph.push_back(r.phase[i]);
      xs.push_back(r.x[i]);
      ys.push_back(r.y[i]);
      knee.push_back(in.knee(Eigen::Index(i)));
    }
  }
  const std::array<PhaseFourier<double>, kPhaseKneeTerms> km = fit::fit_phase_knee(ph, xs, ys, knee, o.knee_harmonics, o.ridge);
  for (int j = 0; j < kPhaseKneeTerms; ++j) p.knee.term[j] = km[static_cast<std::size_t>(j)];
  const auto [xmin, xmax] = std::minmax_element(xs.begin(), xs.end());
  const auto [ymin, ymax] = std::minmax_element(ys.begin(), ys.end());
  const double xr = *xmax - *xmin, yr = *ymax - *ymin;
  p.knee.x_min = *xmin - o.range_margin * xr;
  p.knee.x_max = *xmax + o.range_margin * xr;
  p.knee.y_min = *ymin - o.range_margin * yr;
  p.knee.y_max = *ymax + o.range_margin * yr;
  double sek = 0;
  for (std::size_t i = 0; i < ph.size(); ++i) {
    const double q = phase_fourier_eval(p.knee.term[0], ph[i]) + phase_fourier_eval(p.knee.term[1], ph[i]) * xs[i] +
                     phase_fourier_eval(p.knee.term[2], ph[i]) * ys[i];
    sek += (q - knee[i]) * (q - knee[i]);
  }
  out.report.knee_samples = ph.size();
  out.report.knee_rmse_deg = std::sqrt(sek / static_cast<double>(ph.size())) * kR2D;
  configure_or_throw(p, "fit_phase: result");
  out.params = p;
  return out;
}

PhaseFit fit_phase(const std::vector<ReplayInputs>& trials, const PhaseParams<double>& base, const PhaseTrainingOptions& o) {
  std::vector<const ReplayInputs*> ptr;
  for (const ReplayInputs& t : trials) ptr.push_back(&t);
  return fit_phase(ptr, base, o);
}

PhaseTrialScores score_phase_trial(const PhaseParams<double>& p, const ReplayInputs& in, const std::string& subject) {
  PhaseParams<double> q = p;
  configure_or_throw(q, "score_phase_trial");
  PhaseTrialScores out;
  out.source = in.source;
  out.subject = subject;
  out.prosthetic_side = in.prosthetic_side;
  const std::vector<double> hs = heel_strikes_of(in);
  const std::vector<double> truth = fit::phase_from_heel_strikes(to_std(in.t), hs);
  const std::vector<Sample<double>> samples = make_samples<double>(in, q.joint.transmission_ratio);
  std::vector<Command<double>> cmd(samples.size());
  PhaseController<double> c(q);
  replay_samples(c, samples, cmd);
  PhaseScores s;
  double sp = 0;
  for (std::size_t i = 0; i < cmd.size(); ++i) {
    if (truth[i] < 0) continue;
    if (cmd[i].faults & kFaultNotReady) {
      ++s.samples_not_ready;
      continue;
    }
    if (cmd[i].faults) ++s.samples_faulty;
    const double e = cmd[i].ref_angle - in.knee(Eigen::Index(i));
    const double ev = cmd[i].ref_velocity - in.knee_velocity(Eigen::Index(i));
    s.se_angle += e * e;
    s.se_velocity += ev * ev;
    const double a = cmd[i].ref_angle, b = in.knee(Eigen::Index(i));
    s.sx += a;
    s.sy += b;
    s.sxx += a * a;
    s.syy += b * b;
    s.sxy += a * b;
    ++s.samples;
    const double pe = cmd[i].gait_phase >= 0 ? fit::wrap_phase(cmd[i].gait_phase - truth[i]) : 0.5;
    sp += pe * pe;
  }
  const std::size_t whole = hs.size() >= 2 ? hs.size() - 1 : 0;
  PhaseScores pooled;
  s.strides = whole;
  pooled.add(s);
  out.scores = pooled;
  out.gait_phase_rmse = s.samples ? std::sqrt(sp / static_cast<double>(s.samples)) : 0;
  return out;
}

PhaseLosoResult loso_phase(const std::vector<ReplayInputs>& trials, const std::vector<std::string>& keys,
                           const PhaseParams<double>& base, const PhaseTrainingOptions& o,
                           const std::function<void(std::size_t, std::size_t)>& progress) {
  if (keys.size() != trials.size()) throw std::invalid_argument("loso_phase: one key per trial expected");
  std::vector<std::string> order;
  for (const std::string& k : keys)
    if (std::find(order.begin(), order.end(), k) == order.end()) order.push_back(k);
  if (order.size() < 2) throw std::invalid_argument("loso_phase: at least 2 subjects (keys) needed");
  PhaseLosoResult out;
  std::vector<PhaseTrialScores> per_trial(trials.size());
  for (std::size_t f = 0; f < order.size(); ++f) {
    std::vector<const ReplayInputs*> train;
    for (std::size_t i = 0; i < trials.size(); ++i)
      if (keys[i] != order[f]) train.push_back(&trials[i]);
    PhaseFit fit;
    try {
      fit = fit_phase(train, base, o);
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument("loso_phase: fold without " + order[f] + ": " + e.what());
    }
    PhaseSubjectScores sub;
    sub.subject = order[f];
    sub.fit = fit.report;
    for (std::size_t i = 0; i < trials.size(); ++i) {
      if (keys[i] != order[f]) continue;
      per_trial[i] = score_phase_trial(fit.params, trials[i], keys[i]);
      sub.scores.add(per_trial[i].scores);
    }
    out.subjects.push_back(sub);
    if (progress) progress(f + 1, order.size());
  }
  out.trials = per_trial;
  for (const PhaseSubjectScores& s : out.subjects) {
    out.mean_rmse_angle_deg += s.scores.rmse_angle_deg / static_cast<double>(out.subjects.size());
    out.mean_rmse_velocity_degps += s.scores.rmse_velocity_degps / static_cast<double>(out.subjects.size());
    out.pooled.add(s.scores);
  }
  return out;
}

}  // namespace tandem::eval
