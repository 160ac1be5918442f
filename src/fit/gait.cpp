#include "tandem/fit/gait.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "tandem/fit/signal.hpp"

namespace tandem::fit {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string num(double v) {
  std::ostringstream s;
  s.precision(8);
  s << v;
  return s.str();
}

void check_time(const Eigen::VectorXd& t, const char* who) {
  if (t.size() < 2) throw std::invalid_argument(std::string(who) + ": need at least 2 samples");
  for (Eigen::Index i = 1; i < t.size(); ++i)
    if (!(t(i) > t(i - 1))) throw std::invalid_argument(std::string(who) + ": time not increasing at sample " + std::to_string(i));
}

/// One pass of the biquad (direct form II transposed), started in the steady state of x(0).
void biquad_pass(Eigen::VectorXd& x, double b0, double b1, double b2, double a1, double a2) {
  double z1 = (1.0 - b0) * x(0), z2 = (b2 - a2) * x(0);
  for (Eigen::Index i = 0; i < x.size(); ++i) {
    const double in = x(i);
    const double y = b0 * in + z1;
    z1 = b1 * in - a1 * y + z2;
    z2 = b2 * in - a2 * y;
    x(i) = y;
  }
}

/// Time where x crosses `level` between samples i-1 and i (linear).
double crossing(const Eigen::VectorXd& t, const Eigen::VectorXd& x, Eigen::Index i, double level) {
  const double x0 = x(i - 1), x1 = x(i);
  const double a = x1 == x0 ? 0.5 : (level - x0) / (x1 - x0);
  return t(i - 1) + std::clamp(a, 0.0, 1.0) * (t(i) - t(i - 1));
}

}  // namespace

Eigen::VectorXd interpolate(const Eigen::VectorXd& t, const Eigen::VectorXd& x, const Eigen::VectorXd& tq) {
  check_time(t, "interpolate");
  if (x.size() != t.size()) throw std::invalid_argument("interpolate: time and signal lengths differ");
  const double eps = 1e-9 * std::max(1.0, std::fabs(t(t.size() - 1)));
  Eigen::VectorXd y(tq.size());
  Eigen::Index j = 1;
  for (Eigen::Index k = 0; k < tq.size(); ++k) {
    const double q = tq(k);
    if (!(q >= t(0) - eps && q <= t(t.size() - 1) + eps))
      throw std::invalid_argument("interpolate: time " + num(q) + " s outside the data [" + num(t(0)) + ", " +
                                  num(t(t.size() - 1)) + "] s");
    if (k > 0 && q < tq(k - 1)) j = 1;  // unsorted queries: restart the search
    while (j < t.size() - 1 && t(j) < q) ++j;
    const double a = std::clamp((q - t(j - 1)) / (t(j) - t(j - 1)), 0.0, 1.0);
    y(k) = x(j - 1) + a * (x(j) - x(j - 1));
  }
  return y;
}

Eigen::VectorXd uniform_grid(double t0, double t1, double rate) {
  if (!(rate > 0) || !std::isfinite(rate)) throw std::invalid_argument("uniform_grid: rate must be > 0, got " + num(rate));
  if (!(t1 >= t0) || !std::isfinite(t0) || !std::isfinite(t1)) throw std::invalid_argument("uniform_grid: bad interval");
  const auto n = static_cast<Eigen::Index>(std::floor((t1 - t0) * rate + 1e-6)) + 1;
  Eigen::VectorXd g(n);
  for (Eigen::Index i = 0; i < n; ++i) g(i) = t0 + static_cast<double>(i) / rate;
  return g;
}

bool is_uniform(const Eigen::VectorXd& t, double rel_tol) {
  if (t.size() < 3) return t.size() == 2 ? t(1) > t(0) : false;
  const double mean = (t(t.size() - 1) - t(0)) / static_cast<double>(t.size() - 1);
  for (Eigen::Index i = 1; i < t.size(); ++i)
    if (std::fabs((t(i) - t(i - 1)) - mean) > rel_tol * mean) return false;
  return true;
}

Eigen::VectorXd lowpass(const Eigen::VectorXd& x, double fs, double fc) {
  if (!(fs > 0) || !(fc > 0) || !(fc < 0.5 * fs))
    throw std::invalid_argument("lowpass: need 0 < cutoff < rate / 2, got cutoff " + num(fc) + " Hz at " + num(fs) + " Hz");
  const Eigen::Index n = x.size();
  if (n < 2) throw std::invalid_argument("lowpass: need at least 2 samples");
  if (!x.allFinite()) throw std::invalid_argument("lowpass: non-finite input");
  const double k = std::tan(kPi * fc / fs), r2 = std::sqrt(2.0);
  const double norm = 1.0 / (1.0 + r2 * k + k * k);
  const double b0 = k * k * norm, b1 = 2 * b0, b2 = b0;
  const double a1 = 2.0 * (k * k - 1.0) * norm, a2 = (1.0 - r2 * k + k * k) * norm;
  // point-reflection extension at both ends (keeps value and slope continuous)
  const Eigen::Index pad = std::min<Eigen::Index>(n - 1, std::max<Eigen::Index>(9, static_cast<Eigen::Index>(std::ceil(3.0 * fs / fc))));
  Eigen::VectorXd e(n + 2 * pad);
  for (Eigen::Index i = 0; i < pad; ++i) e(i) = 2 * x(0) - x(pad - i);
  e.segment(pad, n) = x;
  for (Eigen::Index i = 0; i < pad; ++i) e(pad + n + i) = 2 * x(n - 1) - x(n - 2 - i);
  biquad_pass(e, b0, b1, b2, a1, a2);
  e.reverseInPlace();
  biquad_pass(e, b0, b1, b2, a1, a2);
  e.reverseInPlace();
  return e.segment(pad, n);
}

io::Trial resample(const io::Trial& trial, const ResampleOptions& opt) {
  if (!(opt.rate_hz > 0) || !std::isfinite(opt.rate_hz)) throw std::invalid_argument("resample: rate must be > 0");
  if (trial.time.size() < 2) throw io::DataError(trial.source + ": resample: fewer than 2 samples");
  io::Trial out = trial;
  out.time = uniform_grid(trial.time(0), trial.time(trial.time.size() - 1), opt.rate_hz);
  const double rate_in = trial.rate();
  const bool filter = opt.antialias && rate_in > opt.rate_hz * (1 + 1e-6);
  if (filter && !is_uniform(trial.time))
    throw io::DataError(trial.source + ": resample: anti-alias filter needs uniform sampling (the trial's steps vary)");
  for (std::size_t c = 0; c < trial.channels.size(); ++c) {
    const Eigen::VectorXd& x = trial.channels[c].values;
    out.channels[c].values = interpolate(trial.time, filter ? lowpass(x, rate_in, 0.4 * opt.rate_hz) : x, out.time);
  }
  return out;
}

Eigen::VectorXd angular_velocity(const Eigen::VectorXd& t, const Eigen::VectorXd& angle, double cutoff_hz) {
  check_time(t, "angular_velocity");
  if (cutoff_hz < 0) throw std::invalid_argument("angular_velocity: cutoff must be >= 0");
  if (cutoff_hz == 0) return derivative(t, angle);
  if (!is_uniform(t)) throw std::invalid_argument("angular_velocity: filtering needs uniform sampling");
  const double fs = static_cast<double>(t.size() - 1) / (t(t.size() - 1) - t(0));
  return derivative(t, lowpass(angle, fs, cutoff_hz));
}

int add_velocities(io::Trial& trial, double cutoff_hz) {
  int added = 0;
  const std::size_t n = trial.channels.size();
  for (std::size_t c = 0; c < n; ++c) {
    const io::Channel ch = trial.channels[c];
    if (ch.quantity != io::Quantity::kAngle || trial.has(ch.joint, ch.side, io::Quantity::kVelocity)) continue;
    io::Channel v = ch;
    v.quantity = io::Quantity::kVelocity;
    v.source = "d/dt " + ch.source + (cutoff_hz > 0 ? " (low-pass " + num(cutoff_hz) + " Hz)" : "");
    v.values = angular_velocity(trial.time, ch.values, cutoff_hz);
    trial.channels.push_back(std::move(v));
    ++added;
  }
  return added;
}

std::vector<io::Event> detect_contacts(const Eigen::VectorXd& t, const Eigen::VectorXd& fz_in, io::Side side,
                                       const ContactParams& p) {
  check_time(t, "detect_contacts");
  if (fz_in.size() != t.size()) throw std::invalid_argument("detect_contacts: time and force lengths differ");
  if (!(p.off_n < p.on_n) || !std::isfinite(p.on_n) || !std::isfinite(p.off_n))
    throw std::invalid_argument("detect_contacts: need off threshold < on threshold, got on " + num(p.on_n) + " N, off " +
                                num(p.off_n) + " N");
  if (p.min_contact_s < 0 || p.min_swing_s < 0) throw std::invalid_argument("detect_contacts: negative minimum duration");
  if (!fz_in.allFinite()) throw std::invalid_argument("detect_contacts: non-finite force sample");
  if (p.smooth_hz > 0 && !is_uniform(t)) throw std::invalid_argument("detect_contacts: smoothing needs uniform sampling");
  const Eigen::VectorXd fz = p.smooth_hz > 0 ? lowpass(fz_in, static_cast<double>(t.size() - 1) / (t(t.size() - 1) - t(0)), p.smooth_hz)
                                            : fz_in;
  struct Contact {
    double hs, to;  // NaN when outside the record
  };
  const double nan = std::nan("");
  std::vector<Contact> contacts;
  bool in_contact = fz(0) >= p.off_n;  // already loaded at the start: a partial contact
  double hs = in_contact ? nan : 0.0;
  Eigen::Index last_below_off = in_contact ? -1 : 0;
  bool armed = !in_contact;  // in swing, waiting for the force to exceed on_n
  if (in_contact && fz(0) < p.on_n) {
    // between the thresholds at the start: undecided; treat as a contact in progress only once on_n is reached
    in_contact = false;
    armed = false;
  }
  for (Eigen::Index i = 1; i < fz.size(); ++i) {
    if (!in_contact) {
      if (fz(i) < p.off_n) {
        last_below_off = i;
        armed = true;
      } else if (fz(i) > p.on_n) {
        in_contact = true;
        hs = (armed && last_below_off >= 0) ? crossing(t, fz, last_below_off + 1, p.off_n) : nan;
      }
    } else if (fz(i) < p.off_n) {
      contacts.push_back({hs, crossing(t, fz, i, p.off_n)});
      in_contact = false;
      last_below_off = i;
      armed = true;
    }
  }
  if (in_contact) contacts.push_back({hs, nan});
  // a swing shorter than min_swing joins its two contacts
  std::vector<Contact> merged;
  for (const Contact& c : contacts) {
    if (!merged.empty() && !std::isnan(merged.back().to) && !std::isnan(c.hs) && c.hs - merged.back().to < p.min_swing_s)
      merged.back().to = c.to;
    else
      merged.push_back(c);
  }
  std::vector<io::Event> ev;
  for (const Contact& c : merged) {
    if (!std::isnan(c.hs) && !std::isnan(c.to) && c.to - c.hs < p.min_contact_s) continue;  // a spike, not a step
    if (!std::isnan(c.hs)) ev.push_back({c.hs, side, io::kFootStrike});
    if (!std::isnan(c.to)) ev.push_back({c.to, side, io::kFootOff});
  }
  return ev;
}

std::vector<io::Event> events_from_grf(const io::Trial& trial, const ContactParams& p) {
  std::vector<io::Event> ev;
  bool any = false;
  for (const auto& c : trial.channels) {
    if (c.joint != io::Joint::kGrf) continue;
    any = true;
    const auto e = detect_contacts(trial.time, c.values, c.side, p);
    ev.insert(ev.end(), e.begin(), e.end());
  }
  if (!any) throw io::DataError(trial.source + ": no vertical ground reaction force (grf) channel for event detection");
  io::sort_events(ev);
  return ev;
}

std::vector<GaitCycle> gait_cycles(const std::vector<io::Event>& events, io::Side side, const CycleLimits& lim,
                                   std::vector<std::string>* rejected) {
  std::vector<double> hs, to;
  for (const auto& e : events) {
    if (e.side != side) continue;
    if (e.label == io::kFootStrike) hs.push_back(e.time);
    else if (e.label == io::kFootOff) to.push_back(e.time);
  }
  std::sort(hs.begin(), hs.end());
  std::sort(to.begin(), to.end());
  std::vector<GaitCycle> out;
  for (std::size_t k = 0; k + 1 < hs.size(); ++k) {
    GaitCycle c;
    c.side = side;
    c.start = hs[k];
    c.end = hs[k + 1];
    int n_to = 0;
    for (double x : to)
      if (x > c.start && x < c.end) {
        if (n_to == 0) c.toe_off = x;
        ++n_to;
      }
    std::string why;
    if (c.duration() < lim.min_s) why = "shorter than " + num(lim.min_s) + " s";
    else if (c.duration() > lim.max_s) why = "longer than " + num(lim.max_s) + " s";
    else if (lim.require_toe_off && n_to != 1) why = std::to_string(n_to) + " toe offs (need exactly 1)";
    if (why.empty()) out.push_back(c);
    else if (rejected)
      rejected->push_back(std::string(io::to_string(side)) + " cycle " + num(c.start) + ".." + num(c.end) + " s: " + why);
  }
  return out;
}

Eigen::VectorXd normalise_cycle(const Eigen::VectorXd& t, const Eigen::VectorXd& x, const GaitCycle& c, int n) {
  if (n < 2) throw std::invalid_argument("normalise_cycle: need n >= 2");
  if (!(c.end > c.start)) throw std::invalid_argument("normalise_cycle: cycle end before start");
  Eigen::VectorXd q(n);
  for (int k = 0; k < n; ++k) q(k) = c.start + (c.end - c.start) * static_cast<double>(k) / static_cast<double>(n - 1);
  q(n - 1) = c.end;
  return interpolate(t, x, q);
}

Eigen::MatrixXd normalise_cycles(const Eigen::VectorXd& t, const Eigen::VectorXd& x, const std::vector<GaitCycle>& cycles, int n) {
  Eigen::MatrixXd m(static_cast<Eigen::Index>(cycles.size()), n);
  for (std::size_t k = 0; k < cycles.size(); ++k) m.row(static_cast<Eigen::Index>(k)) = normalise_cycle(t, x, cycles[k], n).transpose();
  return m;
}

Eigen::VectorXd thigh_inclination(const Eigen::VectorXd& hip_joint, const Eigen::VectorXd& pelvis_tilt) {
  if (hip_joint.size() != pelvis_tilt.size()) throw std::invalid_argument("thigh_inclination: lengths differ");
  return hip_joint + pelvis_tilt;
}

Eigen::VectorXd hip_joint_from_thigh(const Eigen::VectorXd& thigh, const Eigen::VectorXd& pelvis_tilt) {
  if (thigh.size() != pelvis_tilt.size()) throw std::invalid_argument("hip_joint_from_thigh: lengths differ");
  return thigh - pelvis_tilt;
}

void add_thigh_inclination(io::Trial& trial, io::Side side) {
  const io::Channel& hip = trial.get(io::Joint::kHip, side);
  const io::Channel* tilt = trial.find(io::Joint::kPelvisTilt, io::Side::kNone);
  if (!tilt)
    throw io::DataError(trial.source + ": thigh inclination of side " + io::to_string(side) +
                        " needs the pelvis tilt, which the trial does not have (map a pelvis_tilt column)");
  if (trial.has(io::Joint::kThigh, side)) throw io::DataError(trial.source + ": trial already has a thigh channel for side " + io::to_string(side));
  io::Channel th;
  th.joint = io::Joint::kThigh;
  th.side = side;
  th.quantity = io::Quantity::kAngle;
  th.source = hip.source + " + " + tilt->source;
  th.values = thigh_inclination(hip.values, tilt->values);
  trial.channels.push_back(std::move(th));
}

Eigen::VectorXd compressive(const Eigen::VectorXd& fz) {
  if (fz.size() == 0) return fz;
  return std::abs(fz.minCoeff()) > std::abs(fz.maxCoeff()) ? Eigen::VectorXd(-fz) : fz;
}

std::vector<PlateContact> assign_plate_contacts(const Eigen::VectorXd& t, const std::vector<Eigen::VectorXd>& fz,
                                                const std::vector<io::Event>& events, const ContactParams& p,
                                                double tol) {
  std::vector<PlateContact> out;
  for (std::size_t k = 0; k < fz.size(); ++k) {
    const std::vector<io::Event> ev = detect_contacts(t, fz[k], io::Side::kNone, p);
    // pairs: a strike and the next off (a contact open at either end of the recording has one of them)
    double on = std::nan("");
    auto add = [&](double a, double b) {
      PlateContact c;
      c.plate = static_cast<int>(k);
      c.on = a;
      c.off = b;
      double best = tol;
      for (const io::Event& e : events)
        if (e.label == io::kFootStrike && e.side != io::Side::kNone && std::abs(e.time - a) <= best) {
          best = std::abs(e.time - a);
          c.side = e.side;
        }
      out.push_back(c);
    };
    for (const io::Event& e : ev) {
      if (e.label == io::kFootStrike) {
        on = e.time;
      } else if (e.label == io::kFootOff) {
        add(std::isnan(on) ? t(0) : on, e.time);
        on = std::nan("");
      }
    }
    if (!std::isnan(on)) add(on, t(t.size() - 1));
  }
  return out;
}

Eigen::VectorXd side_load_from_plates(const Eigen::VectorXd& t, const std::vector<Eigen::VectorXd>& fz,
                                      const std::vector<PlateContact>& contacts, io::Side side) {
  Eigen::VectorXd f = Eigen::VectorXd::Zero(t.size());
  for (const PlateContact& c : contacts) {
    if (c.side != side) continue;
    const Eigen::VectorXd& plate = fz.at(static_cast<std::size_t>(c.plate));
    for (Eigen::Index i = 0; i < t.size(); ++i)
      if (t(i) >= c.on && t(i) <= c.off) f(i) += std::max(0.0, plate(i));
  }
  return f;
}

}  // namespace tandem::fit
