#include "tandem/eval/metrics.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tandem/fit/signal.hpp"

namespace tandem::eval {

namespace {
void require(bool c, const char* msg) {
  if (!c) throw std::invalid_argument(msg);
}
double mean(const std::vector<double>& v) {
  double s = 0;
  for (double x : v) s += x;
  return v.empty() ? 0.0 : s / static_cast<double>(v.size());
}
double sd(const std::vector<double>& v) {
  if (v.size() < 2) return 0.0;
  const double m = mean(v);
  double s = 0;
  for (double x : v) s += (x - m) * (x - m);
  return std::sqrt(s / static_cast<double>(v.size() - 1));
}
void check_time(const Eigen::VectorXd& t) {
  for (Eigen::Index i = 1; i < t.size(); ++i) require(t(i) > t(i - 1), "metrics: time not increasing");
}
}  // namespace

TrackingError tracking_error(const Eigen::VectorXd& e, const Eigen::VectorXd& m) {
  require(e.size() == m.size() && e.size() >= 2, "tracking_error: sizes differ or fewer than 2 samples");
  require(e.allFinite() && m.allFinite(), "tracking_error: non-finite value");
  TrackingError r;
  r.rmse = std::sqrt((e - m).squaredNorm() / static_cast<double>(e.size()));
  r.max_abs = (e - m).cwiseAbs().maxCoeff();
  const Eigen::VectorXd ec = e.array() - e.mean(), mc = m.array() - m.mean();
  const double den = std::sqrt(ec.squaredNorm() * mc.squaredNorm());
  r.correlation = den > 0 ? ec.dot(mc) / den : 0.0;
  return r;
}

double interpolate(const Eigen::VectorXd& t, const Eigen::VectorXd& x, double q) {
  require(t.size() == x.size() && t.size() >= 1, "interpolate: sizes differ or empty");
  if (q <= t(0)) return x(0);
  if (q >= t(t.size() - 1)) return x(x.size() - 1);
  const double* b = t.data();
  const auto it = std::upper_bound(b, b + t.size(), q);
  const Eigen::Index i = (it - b) - 1;
  const double a = (q - t(i)) / (t(i + 1) - t(i));
  return x(i) + a * (x(i + 1) - x(i));
}

std::vector<std::pair<double, double>> gait_cycles(const std::vector<GaitEvent>& events, char side) {
  std::vector<double> hs;
  for (const GaitEvent& e : events)
    if (e.side == side && e.kind == GaitEvent::kHeelStrike) hs.push_back(e.t);
  std::sort(hs.begin(), hs.end());
  std::vector<std::pair<double, double>> c;
  for (std::size_t i = 1; i < hs.size(); ++i)
    if (hs[i] > hs[i - 1]) c.emplace_back(hs[i - 1], hs[i]);
  return c;
}

PeakFlexionError peak_flexion_error(const Eigen::VectorXd& t, const Eigen::VectorXd& est, const Eigen::VectorXd& meas,
                                    const std::vector<std::pair<double, double>>& cycles) {
  require(t.size() == est.size() && t.size() == meas.size(), "peak_flexion_error: sizes differ");
  check_time(t);
  PeakFlexionError r;
  for (const auto& [t0, t1] : cycles) {
    const auto [first, end] = fit::samples_within(t, t0, t1);
    Eigen::Index ie = -1, im = -1;
    for (Eigen::Index i = first; i < end; ++i) {
      if (ie < 0 || est(i) > est(ie)) ie = i;
      if (im < 0 || meas(i) > meas(im)) im = i;
    }
    if (ie < 0) continue;  // no samples in this cycle
    const double T = t1 - t0;
    r.peak_error.push_back(est(ie) - meas(im));
    r.timing_error.push_back(100.0 * (t(ie) - t(im)) / T);
  }
  r.cycles = static_cast<int>(r.peak_error.size());
  r.mean_peak_error = mean(r.peak_error);
  r.mean_timing_error = mean(r.timing_error);
  std::vector<double> a, b;
  for (double x : r.peak_error) a.push_back(std::abs(x));
  for (double x : r.timing_error) b.push_back(std::abs(x));
  r.mean_abs_peak_error = mean(a);
  r.mean_abs_timing_error = mean(b);
  return r;
}

StanceSwing stance_swing(const std::vector<GaitEvent>& events, char side) {
  std::vector<GaitEvent> ev;
  for (const GaitEvent& e : events)
    if (e.side == side) ev.push_back(e);
  std::sort(ev.begin(), ev.end(), [](const GaitEvent& a, const GaitEvent& b) { return a.t < b.t; });
  StanceSwing r;
  // A complete cycle: heel strike, then toe off, then the next heel strike (nothing else between).
  for (std::size_t i = 0; i + 2 < ev.size(); ++i) {
    if (ev[i].kind != GaitEvent::kHeelStrike || ev[i + 1].kind != GaitEvent::kToeOff ||
        ev[i + 2].kind != GaitEvent::kHeelStrike)
      continue;
    const double stance = ev[i + 1].t - ev[i].t, swing = ev[i + 2].t - ev[i + 1].t;
    if (!(stance > 0 && swing > 0)) continue;
    r.per_cycle_ratio.push_back(stance / swing);
    r.per_cycle_stance_percent.push_back(100.0 * stance / (stance + swing));
  }
  r.cycles = static_cast<int>(r.per_cycle_ratio.size());
  r.stance_to_swing = mean(r.per_cycle_ratio);
  r.stance_to_swing_sd = sd(r.per_cycle_ratio);
  r.stance_percent = mean(r.per_cycle_stance_percent);
  r.stance_percent_sd = sd(r.per_cycle_stance_percent);
  return r;
}

std::vector<double> stride_lengths(const Eigen::VectorXd& t, const Eigen::VectorXd& x,
                                   const std::vector<std::pair<double, double>>& cycles) {
  require(t.size() == x.size() && t.size() >= 2, "stride_lengths: sizes differ or fewer than 2 samples");
  check_time(t);
  std::vector<double> out;
  for (const auto& [t0, t1] : cycles) {
    if (t0 < t(0) || t1 > t(t.size() - 1)) continue;  // cycle not covered by the recording
    out.push_back(std::abs(interpolate(t, x, t1) - interpolate(t, x, t0)));
  }
  return out;
}

SpeedError speed_error(const std::vector<double>& est, double actual) {
  require(std::isfinite(actual), "speed_error: non-finite actual speed");
  SpeedError r;
  std::vector<double> a, s;
  for (double v : est) {
    require(std::isfinite(v), "speed_error: non-finite estimate");
    a.push_back(std::abs(v - actual));
    s.push_back(v - actual);
  }
  r.n = static_cast<int>(est.size());
  r.mean_abs = mean(a);
  r.sd_abs = sd(a);
  r.mean_signed = mean(s);
  return r;
}

CycleTracking per_cycle_tracking(const Eigen::VectorXd& t, const Eigen::VectorXd& est, const Eigen::VectorXd& meas,
                                 const std::vector<std::pair<double, double>>& cycles) {
  require(t.size() == est.size() && t.size() == meas.size(), "per_cycle_tracking: sizes differ");
  check_time(t);
  CycleTracking r;
  for (const auto& [t0, t1] : cycles) {
    const auto [a, end] = fit::samples_within(t, t0, t1);
    const Eigen::Index b = end - 1;
    if (b - a + 1 < 2) continue;
    const TrackingError te = tracking_error(est.segment(a, b - a + 1), meas.segment(a, b - a + 1));
    r.rmse.push_back(te.rmse);
    r.correlation.push_back(te.correlation);
  }
  r.cycles = static_cast<int>(r.rmse.size());
  r.rmse_mean = mean(r.rmse);
  r.rmse_sd = sd(r.rmse);
  r.correlation_mean = mean(r.correlation);
  return r;
}

CycleProfile cycle_profile(const Eigen::VectorXd& t, const Eigen::VectorXd& x,
                           const std::vector<std::pair<double, double>>& cycles, int n) {
  require(t.size() == x.size() && t.size() >= 2, "cycle_profile: sizes differ or fewer than 2 samples");
  require(n >= 2, "cycle_profile: n must be >= 2");
  check_time(t);
  std::vector<std::pair<double, double>> ok;
  for (const auto& c : cycles)
    if (c.first >= t(0) && c.second <= t(t.size() - 1) && c.second > c.first) ok.push_back(c);
  CycleProfile p;
  p.cycles = static_cast<int>(ok.size());
  p.percent = Eigen::VectorXd::LinSpaced(n, 0.0, 100.0);
  p.rows.resize(p.cycles, n);
  for (int c = 0; c < p.cycles; ++c)
    for (int k = 0; k < n; ++k)
      p.rows(c, k) = interpolate(t, x, ok[static_cast<std::size_t>(c)].first +
                                           p.percent(k) / 100.0 * (ok[static_cast<std::size_t>(c)].second -
                                                                   ok[static_cast<std::size_t>(c)].first));
  p.mean = Eigen::VectorXd::Zero(n);
  p.sd = Eigen::VectorXd::Zero(n);
  if (p.cycles > 0) {
    p.mean = p.rows.colwise().mean().transpose();
    if (p.cycles > 1)
      for (int k = 0; k < n; ++k)
        p.sd(k) = std::sqrt((p.rows.col(k).array() - p.mean(k)).square().sum() / static_cast<double>(p.cycles - 1));
  }
  return p;
}

}  // namespace tandem::eval
