#include "tandem/eval/mlcm_training.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <stdexcept>

#include "tandem/eval/replay_trial.hpp"
#include "tandem/fit/signal.hpp"

namespace tandem::eval {

namespace {

std::string fmt_s(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", x);
  return b;
}

void need_names(const std::vector<std::string>& v, std::size_t n, const char* option) {
  if (v.empty()) return;
  if (v.size() != n)
    throw std::invalid_argument(std::string(option) + ": expected " + std::to_string(n) + " names, got " +
                                std::to_string(v.size()));
  for (const auto& s : v)
    if (s.empty()) throw std::invalid_argument(std::string(option) + ": empty marker name");
}

}  // namespace

io::SagittalMarkerSet sagittal_marker_set(const std::vector<std::string>& leg, const std::vector<std::string>& prefixes,
                                          const std::vector<std::string>& pelvis, double max_gap_s) {
  if (!(max_gap_s >= 0) || !std::isfinite(max_gap_s))
    throw std::invalid_argument("--max-marker-gap: expected a time >= 0 s, got " + std::to_string(max_gap_s));
  need_names(leg, 3, "--leg-markers");
  need_names(pelvis, 4, "--pelvis-markers");
  if (!prefixes.empty() && prefixes.size() != 2)
    throw std::invalid_argument("--side-prefixes: expected 2 prefixes, got " + std::to_string(prefixes.size()));
  io::SagittalMarkerSet ms;
  ms.max_gap_s = max_gap_s;
  if (!leg.empty()) {
    ms.hip = leg[0];
    ms.knee = leg[1];
    ms.ankle = leg[2];
  }
  if (!prefixes.empty()) {
    ms.left_prefix = prefixes[0];
    ms.right_prefix = prefixes[1];
  }
  if (!pelvis.empty()) {
    ms.pelvis_anterior = {pelvis[0], pelvis[1]};
    ms.pelvis_posterior = {pelvis[2], pelvis[3]};
  }
  return ms;
}

std::string c3d_subject_key(const std::string& path) {
  const std::string stem = std::filesystem::path(path).stem().string();
  return stem.substr(0, stem.find('_'));
}

fit::MlcmRanges mlcm_ranges(const MlcmParams<double>& p) {
  return {p.mapping.hip_min, p.mapping.hip_max, p.mapping.knee_min, p.mapping.knee_max};
}

std::vector<fit::GaitCycle> whole_strides(const ReplayInputs& in, const fit::CycleLimits& limits,
                                          std::vector<std::string>* rejected, const std::string& label) {
  const io::Side side = in.prosthetic_side == 'L' ? io::Side::kLeft : io::Side::kRight;
  std::vector<io::Event> ev;
  for (const GaitEvent& e : in.events) {
    if (e.side != in.prosthetic_side) continue;
    io::Event x;
    x.time = e.t;
    x.side = side;
    x.label = e.kind == GaitEvent::kHeelStrike ? io::kFootStrike : io::kFootOff;
    ev.push_back(x);
  }
  io::sort_events(ev);
  std::vector<std::string> why;
  std::vector<fit::GaitCycle> out;
  if (in.t.size() < 2) return out;
  const double t0 = in.t(0), t1 = in.t(in.t.size() - 1);
  for (const fit::GaitCycle& c : fit::gait_cycles(ev, side, limits, &why)) {
    if (c.start < t0 || c.end > t1) {
      why.push_back("stride " + fmt_s(c.start) + "-" + fmt_s(c.end) + " s is not inside the record " + fmt_s(t0) + "-" +
                    fmt_s(t1) + " s");
      continue;
    }
    out.push_back(c);
  }
  if (out.empty() && why.empty()) {
    // nothing refused, nothing found: say why the trial side holds no stride
    std::size_t hs = 0;
    for (const io::Event& e : ev) hs += e.label == io::kFootStrike ? 1 : 0;
    why.push_back("no whole stride: " + std::to_string(hs) + " heel strike" + (hs == 1 ? "" : "s") + " of the " +
                  (side == io::Side::kLeft ? "left" : "right") + " side in the file's events (a stride needs two)");
  }
  if (rejected)
    for (auto& w : why) rejected->push_back(label.empty() ? w : label + ": " + w);
  return out;
}

std::vector<fit::MlcmGroup> mlcm_groups_from_inputs(const ReplayInputs& in, const std::vector<fit::GaitCycle>& strides,
                                                    const std::string& label, int n, std::vector<std::string>* rejected) {
  if (n < 10) throw std::invalid_argument("MLCM groups: at least 10 samples per stride are needed");
  const bool have_progression = in.progression.size() == in.t.size();
  std::vector<fit::MlcmGroup> out;
  int k = 0;
  for (const fit::GaitCycle& c : strides) {
    fit::MlcmGroup g;
    g.label = label + ":" + std::string(1, in.prosthetic_side) + std::to_string(++k);
    g.period_s = c.duration();
    double v = std::nan("");
    if (have_progression) {
      // the least-squares slope over the samples inside the stride, as fit::progression_speed
      v = std::abs(fit::slope_within(in.t, in.progression, c.start, c.end));
    } else if (std::isfinite(in.reference_speed)) {
      v = in.reference_speed;
    }
    if (!(std::isfinite(v) && v > 0)) {
      if (rejected)
        rejected->push_back(g.label + ": no walking speed for MLCM training (the trial has no pelvis progression and no "
                                      "reference speed)");
      continue;
    }
    g.speed_ms = v;
    g.leg_length_m = in.leg_length;
    Eigen::VectorXd tq(n);
    for (int i = 0; i < n; ++i) tq(i) = c.start + c.duration() * i / n;
    g.hip_rad = fit::interpolate(in.t, in.thigh, tq);
    g.knee_rad = fit::interpolate(in.t, in.knee, tq);
    out.push_back(std::move(g));
  }
  return out;
}

MlcmParams<double> mlcm_params_from_fit(const MlcmParams<double>& base, const fit::MlcmFitResult& r) {
  MlcmParams<double> p = base;
  p.mapping = r.mapping;
  p.lag.a0 = r.lag.a0;
  p.lag.a1 = r.lag.a1;
  p.lag.a2 = r.lag.a2;
  // C_m(v) of Eq. 1 is fitted over the training speeds only: the speed estimate is held inside
  // them as well as inside the template's limits (Eq. 12), so the mapping is not extrapolated in v.
  // (Not wider than the template's: Eq. 9 must stay > 0 over the speed and period ranges, and the
  // template's limits are the estimator's design range.)
  if (!r.groups.empty()) {
    double lo = r.groups.front().speed_ms, hi = lo;
    for (const fit::MlcmGroupResult& g : r.groups) {
      lo = std::min(lo, g.speed_ms);
      hi = std::max(hi, g.speed_ms);
    }
    lo = std::max(lo, base.gait.speed_min);
    hi = std::min(hi, base.gait.speed_max);
    if (hi > lo) {
      p.gait.speed_min = lo;
      p.gait.speed_max = hi;
    }
  }
  // The file loader's rule (load_mlcm, save_mlcm): parameters a file could not hold are not used.
  if (!(std::isfinite(p.lag.a0) && std::abs(p.lag.a0) <= 10))
    throw std::invalid_argument("fitted MLCM parameters: lag.A0: expected a number in -10..10 s, got " +
                                std::to_string(p.lag.a0));
  const Status st = p.configure();
  if (!st.ok()) throw std::invalid_argument(std::string("fitted MLCM parameters: ") + st.error);
  return p;
}

MlcmTrainingResult train_mlcm(const std::vector<fit::MlcmGroup>& groups, const MlcmParams<double>& base,
                              const MlcmTrainingOptions& o) {
  fit::MlcmFitOptions fo;
  fo.lag_subdivisions = o.lag_subdivisions;
  fo.fit_lag_model = o.fit_lag_model;
  fo.lag_template = base.lag;
  fo.progress = o.progress;
  MlcmTrainingResult res;
  MlcmParams<double> b = base;
  if (o.hip_range_from_data && !groups.empty()) {
    double lo = 0, hi = 0;
    bool any = false;
    for (const fit::MlcmGroup& g : groups)
      if (g.hip_rad.size() > 0) {
        lo = any ? std::min(lo, g.hip_rad.minCoeff()) : g.hip_rad.minCoeff();
        hi = any ? std::max(hi, g.hip_rad.maxCoeff()) : g.hip_rad.maxCoeff();
        any = true;
      }
    if (any && std::isfinite(lo) && std::isfinite(hi) && hi > lo) {  // else fit_mlcm names the bad group
      b.mapping.hip_min = lo;
      b.mapping.hip_max = hi;
    }
  }
  double leg = 0;
  int legs = 0;
  for (const fit::MlcmGroup& g : groups)
    if (std::isfinite(g.leg_length_m)) {
      leg += g.leg_length_m;
      ++legs;
    }
  if (legs > 0) b.gait.leg_length = leg / legs;
  res.fit = fit::fit_mlcm(groups, mlcm_ranges(b), fo);
  res.lag_from_template = !res.fit.lag_fitted;
  try {
    res.params = mlcm_params_from_fit(b, res.fit);
  } catch (const std::invalid_argument& e) {
    if (!o.lag_fallback_to_template || !res.fit.lag_fitted) throw;
    fit::MlcmFitResult r = res.fit;
    r.lag = base.lag;
    res.params = mlcm_params_from_fit(b, r);
    res.lag_from_template = true;
    std::string why = e.what();
    if (why.rfind("fitted MLCM parameters: ", 0) == 0) why = why.substr(24);
    res.notes.push_back("Eq. 9 fitted as A0 = " + fmt_s(res.fit.lag.a0) + " s, A1 = " + fmt_s(res.fit.lag.a1) +
                        " s/m, A2 = " + fmt_s(res.fit.lag.a2) + ", refused (" + why + "): the template's A0..A2 used");
  }
  return res;
}

}  // namespace tandem::eval
