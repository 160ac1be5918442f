#include "tandem/sim/scenarios.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <stdexcept>

#include "tandem/core/types.hpp"
#include "tandem/eval/metrics.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/io/csv_reader.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/table.hpp"

namespace tandem::sim {

namespace {
constexpr double kDeg = kPi<double> / 180.0;
constexpr double kTwoPi = 2.0 * kPi<double>;
constexpr double kG = 9.81;

double frac(double x) { return x - std::floor(x); }

std::string lower_side(char side) { return side == 'L' ? "l" : "r"; }
char other_side(char side) { return side == 'L' ? 'R' : 'L'; }

// A column of an angle CSV with every value checked (finite, inside `r`; time strictly increasing):
// an error names the file, the line and the column, before anything is simulated from it.
Eigen::VectorXd checked_column(const io::Table& tb, const std::string& name, const io::Range& r, bool increasing = false) {
  const Eigen::VectorXd v = tb.column(name);
  for (Eigen::Index i = 0; i < v.size(); ++i) {
    const std::string where = tb.path + ":" +
                              std::to_string(static_cast<std::size_t>(i) < tb.lines.size() ? tb.lines[static_cast<std::size_t>(i)]
                                                                                           : static_cast<std::size_t>(i) + 2) +
                              ": column \"" + name + "\": ";
    if (!r.contains(v(i))) throw io::DataError(where + io::range_message(r, v(i)));
    if (increasing && i > 0 && !(v(i) > v(i - 1))) throw io::DataError(where + "time does not increase");
  }
  return v;
}
const io::Range kTimeRange = io::Range::closed(-io::kMaxTrialTime, io::kMaxTrialTime, "s");
const io::Range kAngleRange = io::Range::closed(-360, 360, "deg");

void require_side(char side) {
  if (side != 'L' && side != 'R') throw std::invalid_argument("prosthetic side must be 'L' or 'R'");
}

std::vector<double> event_times(const std::vector<io::Event>& ev, char side, const char* label) {
  std::vector<double> t;
  const io::Side s = side == 'L' ? io::Side::kLeft : io::Side::kRight;
  for (const io::Event& e : ev)
    if (e.side == s && e.label == label) t.push_back(e.time);
  return t;
}

// Mean fraction of the cycles at which an event of `times` falls (the first one inside each cycle).
double mean_fraction(const std::vector<double>& times, const std::vector<double>& hs, double fallback) {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k + 1 < hs.size(); ++k)
    for (double t : times)
      if (t > hs[k] && t < hs[k + 1]) {
        sum += (t - hs[k]) / (hs[k + 1] - hs[k]);
        ++n;
        break;
      }
  return n ? sum / n : fallback;
}

}  // namespace

double GaitCycle::value(int ch, double phase) const {
  const double p = frac(phase);
  double x = a(ch, 0);
  for (Eigen::Index k = 1; k < a.cols(); ++k) {
    const double w = kTwoPi * static_cast<double>(k) * p;
    x += a(ch, k) * std::cos(w) + b(ch, k) * std::sin(w);
  }
  return x;
}

double GaitCycle::stride() const {
  double mx = -1e9, mn = 1e9;
  for (int i = 0; i < 400; ++i) {
    const double v = value(0, i / 400.0);
    mx = std::max(mx, v);
    mn = std::min(mn, v);
  }
  return 2.0 * leg_length * (std::sin(mx) + std::sin(std::fabs(mn)));
}

GaitCycle mean_cycle_from_csv(const std::string& angles_csv, const std::string& events_csv, char side, int harmonics,
                              double leg_length) {
  require_side(side);
  if (harmonics < 1 || harmonics > 40) throw std::invalid_argument("mean cycle: harmonics must be in 1..40");
  const io::Table tb = io::read_table(angles_csv);
  const std::string pro = lower_side(side), snd = lower_side(other_side(side));
  const Eigen::VectorXd t = checked_column(tb, "time_s", kTimeRange, true);
  const Eigen::VectorXd ch[GaitCycle::kChannels] = {checked_column(tb, "hip_flexion_" + pro + "_deg", kAngleRange) * kDeg,
                                                    checked_column(tb, "hip_flexion_" + snd + "_deg", kAngleRange) * kDeg,
                                                    checked_column(tb, "knee_flexion_" + snd + "_deg", kAngleRange) * kDeg,
                                                    checked_column(tb, "knee_flexion_" + pro + "_deg", kAngleRange) * kDeg};
  for (const auto& c : ch)
    if (!c.allFinite()) throw io::DataError(angles_csv + ": non-finite angle");
  const std::vector<io::Event> ev = io::read_events_csv(events_csv);
  std::vector<double> hs = event_times(ev, side, io::kFootStrike);
  hs.erase(std::remove_if(hs.begin(), hs.end(), [&](double x) { return x < t(0) || x > t(t.size() - 1); }), hs.end());
  if (hs.size() < 2)
    throw io::DataError(events_csv + ": fewer than two heel strikes of the prosthetic side inside the trial");
  constexpr int N = 200;
  Eigen::MatrixXd mean = Eigen::MatrixXd::Zero(GaitCycle::kChannels, N);
  double period = 0;
  const int cycles = static_cast<int>(hs.size()) - 1;
  for (int k = 0; k < cycles; ++k) {
    const double t0 = hs[static_cast<std::size_t>(k)], t1 = hs[static_cast<std::size_t>(k) + 1];
    period += t1 - t0;
    for (int c = 0; c < GaitCycle::kChannels; ++c)
      for (int j = 0; j < N; ++j) mean(c, j) += eval::interpolate(t, ch[c], t0 + (t1 - t0) * j / N) / cycles;
    // the end of each cycle, for the drift correction below
  }
  // Make it periodic: remove the linear drift between the value at p = 0 and the one at p = 1.
  for (int c = 0; c < GaitCycle::kChannels; ++c) {
    double end = 0;
    for (int k = 0; k < cycles; ++k) end += eval::interpolate(t, ch[c], hs[static_cast<std::size_t>(k) + 1]) / cycles;
    const double drift = end - mean(c, 0);
    for (int j = 0; j < N; ++j) mean(c, j) -= drift * j / N;
  }
  GaitCycle g;
  g.source = angles_csv;
  g.period = period / cycles;
  g.cycles = cycles;
  g.leg_length = leg_length;
  g.a = Eigen::MatrixXd::Zero(GaitCycle::kChannels, harmonics + 1);
  g.b = Eigen::MatrixXd::Zero(GaitCycle::kChannels, harmonics + 1);
  for (int c = 0; c < GaitCycle::kChannels; ++c) {
    g.a(c, 0) = mean.row(c).mean();
    for (int k = 1; k <= harmonics; ++k) {
      double ak = 0, bk = 0;
      for (int j = 0; j < N; ++j) {
        const double w = kTwoPi * k * j / N;
        ak += mean(c, j) * std::cos(w);
        bk += mean(c, j) * std::sin(w);
      }
      g.a(c, k) = 2.0 * ak / N;
      g.b(c, k) = 2.0 * bk / N;
    }
  }
  g.stance_fraction = mean_fraction(event_times(ev, side, io::kFootOff), hs, 0.6);
  g.sound_hs = mean_fraction(event_times(ev, other_side(side), io::kFootStrike), hs, 0.5);
  g.sound_to = mean_fraction(event_times(ev, other_side(side), io::kFootOff), hs, 0.1);
  return g;
}

GaitScaling::GaitScaling(const GaitCycle& c) {
  anchor_stride = c.stride();
  anchor_speed = anchor_stride / c.period;
  // walk ratio = step length / step rate (steps/min); one cycle = two steps
  walk_ratio = (anchor_stride / 2.0) / (120.0 / c.period);
  period_max = std::max(period_max, c.period);
}

double GaitScaling::period(double v) const {
  if (!(v > 0)) return period_max;
  const double rate = std::sqrt(60.0 * v / walk_ratio);  // steps/min: v = WR rate^2 / 60
  return std::min(120.0 / rate, period_max);
}

double stance_load(double s, double body_mass) {
  if (!(s >= 0 && s <= 1)) return 0.0;
  return 1.25 * body_mass * kG * (std::sin(kPi<double> * s) + 0.3 * std::sin(3.0 * kPi<double> * s));
}

Eigen::VectorXd stance_load_from_events(const Eigen::VectorXd& t, const std::vector<io::Event>& ev, char side,
                                        double body_mass) {
  require_side(side);
  Eigen::VectorXd f = Eigen::VectorXd::Zero(t.size());
  if (t.size() == 0) return f;
  std::vector<double> hs = event_times(ev, side, io::kFootStrike), to = event_times(ev, side, io::kFootOff);
  std::sort(hs.begin(), hs.end());  // an events file need not be in time order
  std::sort(to.begin(), to.end());
  const double t_end = t(t.size() - 1);
  std::vector<std::pair<double, double>> stance;
  for (double h : hs) {
    const auto it = std::upper_bound(to.begin(), to.end(), h);
    stance.push_back({h, it != to.end() ? *it : t_end + 0.6});
  }
  if (!to.empty() && (hs.empty() || to.front() < hs.front())) stance.insert(stance.begin(), {t(0) - 0.4, to.front()});
  for (Eigen::Index i = 0; i < t.size(); ++i)
    for (const auto& [a, b] : stance)
      if (t(i) >= a && t(i) <= b && b > a) f(i) = stance_load((t(i) - a) / (b - a), body_mass);
  return f;
}

namespace {

// Fills the off-ground pre-roll at the start of a scenario: the thigh and joints still at their first
// walking value, the knee hanging, no load. Returns the number of samples.
Eigen::Index preroll_samples(const ScenarioOptions& o) {
  return o.preroll > 0 ? static_cast<Eigen::Index>(std::llround(o.preroll / o.dt)) : 0;
}

void check_options(const ScenarioOptions& o) {
  if (!(std::isfinite(o.dt) && o.dt > 0 && o.dt <= 0.01)) throw std::invalid_argument("scenario: dt must be in (0, 0.01] s");
  if (!(std::isfinite(o.preroll) && o.preroll >= 0)) throw std::invalid_argument("scenario: preroll must be >= 0 s");
  if (!(std::isfinite(o.body_mass) && o.body_mass > 0)) throw std::invalid_argument("scenario: body mass must be > 0 kg");
  require_side(o.prosthetic_side);
}

}  // namespace

Scenario scenario_from_speed(const std::string& name, const GaitCycle& c, const GaitScaling& sc,
                             const std::function<double(double)>& speed, double duration, const ScenarioOptions& o) {
  check_options(o);
  if (!(std::isfinite(duration) && duration > 0)) throw std::invalid_argument("scenario: duration must be > 0 s");
  const Eigen::Index pre = preroll_samples(o);
  const Eigen::Index n = pre + static_cast<Eigen::Index>(std::llround(duration / o.dt)) + 1;
  Scenario s;
  s.name = name;
  s.prosthetic_side = o.prosthetic_side;
  s.t.resize(n);
  s.thigh.resize(n);
  s.human.resize(n, 4);
  s.grf_y.resize(n);
  s.grf_x = Eigen::VectorXd::Zero(n);
  s.knee_recorded.resize(n);
  s.speed.resize(n);
  s.walk_start = static_cast<double>(pre) * o.dt;
  const double bw_half = 0.5 * o.body_mass * kG;
  double phase = 0, prev_phase = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const double t = static_cast<double>(i) * o.dt;
    s.t(i) = t;
    const bool walking = i >= pre;
    const double v = walking ? std::max(0.0, speed(t - s.walk_start)) : 0.0;
    if (!std::isfinite(v)) throw std::invalid_argument("scenario: speed profile is not finite");
    if (walking && i > pre) phase += o.dt / sc.period(v);
    const double ah = std::clamp(sc.hip_factor(v), 0.0, 2.0);
    const double ak = std::pow(ah, sc.knee_exponent);
    s.speed(i) = v;
    s.thigh(i) = o.stand_hip + ah * (c.value(0, phase) - o.stand_hip);
    s.human(i, 0) = o.stand_hip + ah * (c.value(1, phase) - o.stand_hip);
    s.human(i, 1) = o.stand_knee + ak * (c.value(2, phase) - o.stand_knee);
    s.knee_recorded(i) = o.stand_knee + ak * (c.value(3, phase) - o.stand_knee);
    // Load: off the ground in the pre-roll, put down over 0.3 s, standing BW/2, walking stance loads.
    const double w = std::clamp(ah / o.walk_load_amplitude, 0.0, 1.0);
    const double p = frac(phase);
    const double walk = p < c.stance_fraction ? stance_load(p / c.stance_fraction, o.body_mass) : 0.0;
    const double down = walking ? std::min(1.0, (t - s.walk_start) / 0.3) : 0.0;
    s.grf_y(i) = down * ((1.0 - w) * bw_half + w * walk);
    // Events of full-amplitude cycles (phase crossings of the event fractions).
    if (walking && i > pre && w >= 1.0) {
      auto crossed = [&](double f) { return std::floor(phase - f) > std::floor(prev_phase - f); };
      const char pro = s.prosthetic_side, snd = other_side(pro);
      if (crossed(0.0)) s.events.push_back({t, pro, true});
      if (crossed(c.stance_fraction)) s.events.push_back({t, pro, false});
      if (crossed(c.sound_hs)) s.events.push_back({t, snd, true});
      if (crossed(c.sound_to)) s.events.push_back({t, snd, false});
    }
    prev_phase = phase;
  }
  // Velocities of the observed joints (central differences of the generated angles).
  Eigen::MatrixXd h(n, 4);
  h.leftCols(2) = s.human.leftCols(2);
  for (int j = 0; j < 2; ++j) {
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index a = std::max<Eigen::Index>(0, i - 1), b = std::min<Eigen::Index>(n - 1, i + 1);
      h(i, 2 + j) = (s.human(b, j) - s.human(a, j)) / (s.t(b) - s.t(a));
    }
  }
  s.human = h;
  s.notes.push_back("generated from the mean cycle of " + std::filesystem::path(c.source).filename().string() + " (" +
                    std::to_string(c.cycles) + " cycles, " + std::to_string(c.period).substr(0, 5) +
                    " s); hip joint angle stands in for the thigh inclination");
  s.notes.push_back("vertical load synthesised from the cycle's events for a " + std::to_string(o.body_mass).substr(0, 4) +
                    " kg subject, not recorded");
  return s;
}

namespace {

// The arrays of a recording of m samples at dt played with an off-ground pre-roll of `preroll` s
// (`pre` samples, returned) before it: sized, the loads zero, walk_start at the end of the pre-roll.
Scenario recorded_frame(const std::string& source, char side, Eigen::Index m, double dt, double preroll,
                        Eigen::Index& pre) {
  pre = preroll > 0 ? static_cast<Eigen::Index>(std::llround(preroll / dt)) : 0;
  const Eigen::Index n = pre + m;
  Scenario s;
  s.name = std::filesystem::path(source).stem().string();
  s.prosthetic_side = side;
  s.t.resize(n);
  s.thigh.resize(n);
  s.human.resize(n, 4);
  s.grf_y = Eigen::VectorXd::Zero(n);
  s.grf_x = Eigen::VectorXd::Zero(n);
  s.knee_recorded.resize(n);
  s.walk_start = static_cast<double>(pre) * dt;
  return s;
}

}  // namespace

Scenario scenario_recorded(const std::string& angles_csv, const std::string& events_csv, char side,
                           const ScenarioOptions& o) {
  require_side(side);
  check_options(o);
  const io::Table tb = io::read_table(angles_csv);
  const std::string pro = lower_side(side), snd = lower_side(other_side(side));
  const Eigen::VectorXd t = checked_column(tb, "time_s", kTimeRange, true);
  const Eigen::Index m = t.size();
  if (m < 3) throw io::DataError(angles_csv + ": fewer than 3 samples");
  const std::vector<io::Event> ev = io::read_events_csv(events_csv);
  const double dt = (t(m - 1) - t(0)) / static_cast<double>(m - 1);
  Eigen::Index pre = 0;
  Scenario s = recorded_frame(angles_csv, side, m, dt, o.preroll, pre);
  const Eigen::Index n = s.t.size();
  const Eigen::VectorXd thigh = checked_column(tb, "hip_flexion_" + pro + "_deg", kAngleRange) * kDeg;
  const Eigen::VectorXd hip = checked_column(tb, "hip_flexion_" + snd + "_deg", kAngleRange) * kDeg;
  const Eigen::VectorXd knee = checked_column(tb, "knee_flexion_" + snd + "_deg", kAngleRange) * kDeg;
  const Eigen::VectorXd pk = checked_column(tb, "knee_flexion_" + pro + "_deg", kAngleRange) * kDeg;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index j = std::max<Eigen::Index>(0, i - pre);
    s.t(i) = static_cast<double>(i) * dt;
    s.thigh(i) = thigh(j);
    s.human(i, 0) = hip(j);
    s.human(i, 1) = knee(j);
    s.knee_recorded(i) = pk(j);
  }
  // velocities of the observed joints
  for (int c = 0; c < 2; ++c)
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index a = std::max<Eigen::Index>(0, i - 1), b = std::min<Eigen::Index>(n - 1, i + 1);
      s.human(i, 2 + c) = (s.human(b, c) - s.human(a, c)) / (s.t(b) - s.t(a));
    }
  // Load of the prosthetic foot from its events (on the trial's clock), after the pre-roll.
  const double shift = s.walk_start - t(0);
  const double t_walk_end = s.t(n - 1);
  const Eigen::VectorXd load = stance_load_from_events(t, ev, side, o.body_mass);
  for (Eigen::Index i = pre; i < n; ++i) s.grf_y(i) = load(i - pre);
  for (const io::Event& e : ev) {
    const double te = e.time + shift;
    if (te < s.walk_start || te > t_walk_end) continue;
    s.events.push_back({te, e.side == io::Side::kLeft ? 'L' : 'R', e.label == io::kFootStrike});
  }
  std::sort(s.events.begin(), s.events.end(), [](const auto& x, const auto& y) { return x.t < y.t; });
  s.notes.push_back("recorded trial " + std::filesystem::path(angles_csv).filename().string() +
                    "; hip joint angle stands in for the thigh inclination");
  s.notes.push_back("vertical load synthesised from the trial's events for a " + std::to_string(o.body_mass).substr(0, 4) +
                    " kg subject, not recorded");
  if (pre > 0) s.notes.push_back("off-ground pre-roll of " + std::to_string(o.preroll).substr(0, 4) + " s added");
  return s;
}

Scenario scenario_from_recording(const eval::ReplayInputs& in, const ScenarioOptions& o) {
  check_options(o);
  in.validate();
  const Eigen::Index m = in.t.size();
  if (m < 3) throw io::DataError(in.source + ": fewer than 3 samples");
  const double dt = (in.t(m - 1) - in.t(0)) / static_cast<double>(m - 1);
  for (Eigen::Index i = 1; i < m; ++i)
    if (std::abs(in.t(i) - in.t(i - 1) - dt) > 0.01 * dt)
      throw io::DataError(in.source + ": not uniformly sampled (interval " + std::to_string(in.t(i) - in.t(i - 1)) +
                          " s at t = " + std::to_string(in.t(i)) + " s, mean " + std::to_string(dt) +
                          " s): a scenario is played at its mean rate");
  Eigen::Index pre = 0;
  Scenario s = recorded_frame(in.source, in.prosthetic_side, m, dt, o.preroll, pre);
  const Eigen::Index n = s.t.size();
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index j = std::max<Eigen::Index>(0, i - pre);
    const bool walking = i >= pre;  // the pre-roll holds the first sample still: no velocity
    s.t(i) = static_cast<double>(i) * dt;
    s.thigh(i) = in.thigh(j);
    s.human(i, 0) = in.sound_hip(j);
    s.human(i, 1) = in.sound_knee(j);
    s.human(i, 2) = walking ? in.sound_hip_velocity(j) : 0.0;
    s.human(i, 3) = walking ? in.sound_knee_velocity(j) : 0.0;
    s.knee_recorded(i) = in.knee(j);
    if (walking) s.grf_y(i) = in.load(j);
  }
  const double shift = s.walk_start - in.t(0);
  for (const eval::GaitEvent& e : in.events) {
    const double te = e.t + shift;
    if (te < s.walk_start || te > s.t(n - 1)) continue;
    s.events.push_back({te, e.side, e.kind == eval::GaitEvent::kHeelStrike});
  }
  std::sort(s.events.begin(), s.events.end(), [](const auto& x, const auto& y) { return x.t < y.t; });
  s.notes.push_back("recorded trial " + std::filesystem::path(in.source).filename().string() + " as tandem replay reads it");
  s.notes.insert(s.notes.end(), in.notes.begin(), in.notes.end());
  for (const auto& w : in.warnings) s.notes.push_back("warning: " + w);
  if (pre > 0) s.notes.push_back("off-ground pre-roll of " + std::to_string(o.preroll).substr(0, 4) + " s added");
  for (const auto& f : in.files) s.files.push_back(f.second);
  if (s.files.empty()) s.files.push_back(in.source);
  return s;
}

Scenario scenario_steady(const GaitCycle& c, int strides, const ScenarioOptions& o) {
  if (strides < 1) throw std::invalid_argument("steady scenario: strides must be >= 1");
  const GaitScaling sc(c);
  const double v = c.speed();
  Scenario s = scenario_from_speed(
      "steady", c, sc, [v](double t) { return v * std::min(1.0, t); }, 1.0 + strides * c.period, o);
  s.notes.push_back("steady walking at the recorded speed " + std::to_string(ms2kmh(v)).substr(0, 4) +
                    " km/h (Eq. 11 stride / period)");
  return s;
}

Scenario scenario_speed_ramp(const GaitCycle& c, double v_max, double rate, const ScenarioOptions& o) {
  if (!(std::isfinite(v_max) && v_max > 0 && v_max < 3)) throw std::invalid_argument("ramp: v_max must be in (0, 3) m/s");
  if (!(std::isfinite(rate) && rate > 0)) throw std::invalid_argument("ramp: rate must be > 0 m/s^2");
  const GaitScaling sc(c);
  const double T = v_max / rate;
  Scenario s = scenario_from_speed(
      "ramp", c, sc, [=](double t) { return t < T ? rate * t : std::max(0.0, v_max - rate * (t - T)); }, 2 * T + 2.0, o);
  s.notes.push_back("speed ramp 0 -> " + std::to_string(ms2kmh(v_max)).substr(0, 4) + " -> 0 km/h at " +
                    std::to_string(ms2kmh(rate)).substr(0, 4) +
                    " km/h per s, patterns scaled from one recorded cycle (constant walk ratio)");
  return s;
}

Scenario scenario_start_stop(const GaitCycle& c, double stand_before, int strides, double stand_after,
                             const ScenarioOptions& o) {
  if (!(stand_before >= 0 && stand_after >= 0 && strides >= 1)) throw std::invalid_argument("start_stop: bad durations");
  const GaitScaling sc(c);
  const double v = c.speed();
  const double t_stop = stand_before + 1.0 + strides * c.period;
  Scenario s = scenario_from_speed(
      "start_stop", c, sc,
      [=](double t) {
        if (t < stand_before) return 0.0;
        if (t < stand_before + 1.0) return v * (t - stand_before);
        if (t < t_stop) return v;
        return std::max(0.0, v * (1.0 - (t - t_stop) / 0.5));
      },
      t_stop + 0.5 + stand_after, o);
  s.notes.push_back("standing, start within 1 s, steady walking, sudden stop within 0.5 s, standing");
  return s;
}

namespace {
const char* kBtkAngles = "data/btk_plugingait/PiG_Motion3_FF_angles.csv";
const char* kBtkEvents = "data/btk_plugingait/PiG_Motion3_FF_events.csv";
}  // namespace

std::vector<std::pair<std::string, std::string>> scenario_names() {
  return {{"steady", "10 strides of the mean cycle of the bundled BTK trial at its speed (~4 km/h)"},
          {"recorded", "the bundled BTK trial PiG_Motion3_FF as recorded (~3 s)"},
          {"ramp", "speed 0 -> 4.5 -> 0 km/h at 0.1 km/h per s (MLCM paper), 94 s"},
          {"start_stop", "stand 3 s, start, 6 strides, sudden stop, stand 3 s"},
          {"FILE_angles.csv", "any angle CSV like data/btk_plugingait/ (with FILE_events.csv), as recorded"},
          {"FILE.c3d, FILE.mot, FILE.sto", "any recording tandem replay reads (model angles or markers, force plates), as "
                                           "recorded"}};
}

Scenario make_scenario(const std::string& name, const ScenarioOptions& o,
                       const std::function<std::string(const std::string&)>& resource) {
  if (name == "recorded" || name == "steady" || name == "ramp" || name == "start_stop") {
    const std::string angles = resource(kBtkAngles), events = resource(kBtkEvents);
    Scenario s;
    if (name == "recorded") {
      s = scenario_recorded(angles, events, o.prosthetic_side, o);
    } else {
      const GaitCycle c = mean_cycle_from_csv(angles, events, o.prosthetic_side);
      s = name == "steady" ? scenario_steady(c, 10, o)
          : name == "ramp" ? scenario_speed_ramp(c, kmh2ms(4.5), kmh2ms(0.1), o)
                           : scenario_start_stop(c, 3.0, 6, 3.0, o);
    }
    s.files = {angles, events};
    return s;
  }
  const std::filesystem::path p(name);
  if (p.extension() == ".csv") {
    std::string stem = p.stem().string();
    const std::string suffix = "_angles";
    if (stem.size() > suffix.size() && stem.compare(stem.size() - suffix.size(), suffix.size(), suffix) == 0)
      stem.resize(stem.size() - suffix.size());
    const std::filesystem::path events = p.parent_path() / (stem + "_events.csv");
    if (!std::filesystem::exists(p)) throw io::DataError(name + ": cannot open file");
    if (!std::filesystem::exists(events))
      throw io::DataError(name + ": no events file " + events.string() + " beside it (time_s,side,event)");
    Scenario s = scenario_recorded(name, events.string(), o.prosthetic_side, o);
    s.files = {name, events.string()};
    return s;
  }
  if (p.extension() == ".c3d" || p.extension() == ".mot" || p.extension() == ".sto") {
    eval::ReplayTrialOptions ro;
    ro.trial = name;
    ro.sound_side = o.prosthetic_side == 'L' ? 'R' : 'L';
    ro.hip_angle_def = io::HipAngleDef::kThighInclination;  // the simulated thigh is an inclination
    ro.synth_load_n = o.body_mass * 9.81;
    return scenario_from_recording(eval::load_replay_trial(ro), o);
  }
  std::string known;
  for (const auto& [k, d] : scenario_names()) known += (known.empty() ? "" : ", ") + k;
  throw std::invalid_argument("unknown scenario '" + name + "' (expected one of: " + known + ")");
}

}  // namespace tandem::sim
