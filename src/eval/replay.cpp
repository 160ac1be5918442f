#include "tandem/eval/replay.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tandem/io/params_fsm.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/params_phase.hpp"

namespace tandem::eval {

namespace {

constexpr double kR2D = 180.0 / kPi<double>;

void need(bool c, const std::string& msg) {
  if (!c) throw std::invalid_argument("replay inputs: " + msg);
}

void check_vec(const Eigen::VectorXd& v, Eigen::Index n, const char* name, bool optional = false) {
  if (optional && v.size() == 0) return;
  need(v.size() == n, std::string(name) + ": expected " + std::to_string(n) + " samples, got " + std::to_string(v.size()));
  need(v.allFinite(), std::string(name) + ": non-finite value");
}

}  // namespace

void ReplayInputs::validate() const {
  const Eigen::Index n = t.size();
  need(n >= 2, "fewer than 2 samples");
  need(t.allFinite(), "t: non-finite value");
  for (Eigen::Index i = 1; i < n; ++i)
    need(t(i) > t(i - 1), "t: not increasing at sample " + std::to_string(i));
  need(prosthetic_side == 'L' || prosthetic_side == 'R', "prosthetic_side: expected L or R");
  check_vec(sound_hip, n, "sound_hip");
  check_vec(sound_knee, n, "sound_knee");
  check_vec(sound_hip_velocity, n, "sound_hip_velocity");
  check_vec(sound_knee_velocity, n, "sound_knee_velocity");
  check_vec(sound_hip_accel, n, "sound_hip_accel", true);
  check_vec(sound_knee_accel, n, "sound_knee_accel", true);
  check_vec(thigh, n, "thigh");
  check_vec(load, n, "load");
  check_vec(knee, n, "knee");
  check_vec(knee_velocity, n, "knee_velocity");
  check_vec(progression, n, "progression", true);
}

template <typename S>
std::vector<Sample<S>> make_samples(const ReplayInputs& in, double ratio) {
  in.validate();
  if (!(std::isfinite(ratio) && ratio != 0)) throw std::invalid_argument("make_samples: transmission ratio must be finite and non-zero");
  const Eigen::Index n = in.t.size();
  const bool acc = in.sound_hip_accel.size() == n && in.sound_knee_accel.size() == n;
  std::vector<Sample<S>> out(static_cast<std::size_t>(n));
  for (Eigen::Index i = 0; i < n; ++i) {
    Sample<S>& s = out[static_cast<std::size_t>(i)];
    s.t = S(in.t(i));
    s.seq = static_cast<std::uint32_t>(i);
    s.human_angle[0] = S(in.sound_hip(i));
    s.human_angle[1] = S(in.sound_knee(i));
    s.human_velocity[0] = S(in.sound_hip_velocity(i));
    s.human_velocity[1] = S(in.sound_knee_velocity(i));
    if (acc) {
      s.human_accel[0] = S(in.sound_hip_accel(i));
      s.human_accel[1] = S(in.sound_knee_accel(i));
    }
    s.thigh_angle = S(in.thigh(i));
    s.load_fz = S(in.load(i));
    s.motor_angle = S(in.knee(i) * ratio);
    s.motor_velocity = S(in.knee_velocity(i) * ratio);
  }
  return out;
}

template <typename S>
void replay_samples(Controller<S>& c, const std::vector<Sample<S>>& in, std::vector<Command<S>>& out) {
  if (out.size() != in.size()) throw std::invalid_argument("replay_samples: output size differs from input size");
  c.reset();
  const std::size_t n = in.size();
  for (std::size_t i = 0; i < n; ++i) out[i] = c.step(in[i]);
}

template <typename S>
ReplayController<S> load_replay_controller(const std::string& path, const std::string& expected) {
  ReplayController<S> r;
  r.info = io::read_param_info(path);
  if (!expected.empty() && r.info.method != expected)
    throw io::ParamError(path + ": field method: expected \"" + expected + "\" (--controller), got \"" + r.info.method + "\"");
  if (r.info.method == "clme") {
    const io::LoadedClme<S> l = io::load_clme<S>(path);
    r.transmission_ratio = double(l.params.joint.transmission_ratio);
    r.clme_input_order = l.params.mapping.input_order;
    if (l.params.mapping.n_human != 2)
      throw io::ParamError(path + ": replay feeds 2 observed human joints (sound hip, sound knee); the file has " +
                           std::to_string(l.params.mapping.n_human));
    r.controller = std::make_unique<ClmeController<S>>(l.params);
  } else if (r.info.method == "mlcm") {
    const io::LoadedMlcm<S> l = io::load_mlcm<S>(path);
    r.transmission_ratio = double(l.params.stance.transmission_ratio);
    auto c = std::make_unique<MlcmController<S>>(l.params);
    if (!c->init_status().ok()) throw io::ParamError(path + ": " + c->init_status().error);
    r.controller = std::move(c);
  } else if (r.info.method == "fsm") {
    const io::LoadedFsm<S> l = io::load_fsm<S>(path);
    r.transmission_ratio = double(l.params.joint.transmission_ratio);
    r.controller = std::make_unique<FsmController<S>>(l.params);
  } else if (r.info.method == "phase") {
    const io::LoadedPhase<S> l = io::load_phase<S>(path);
    r.transmission_ratio = double(l.params.joint.transmission_ratio);
    r.controller = std::make_unique<PhaseController<S>>(l.params);
  } else {
    r.controller = io::load_controller<S>(path);  // names the unknown method
  }
  return r;
}

template <typename S>
io::RunRecord replay(Controller<S>& c, const ReplayInputs& in, const ReplayMeta& meta) {
  const std::vector<Sample<S>> samples = make_samples<S>(in, meta.transmission_ratio);
  std::vector<Command<S>> cmd(samples.size());
  replay_samples(c, samples, cmd);

  io::RunRecord r;
  r.kind = "replay";
  r.controller = c.name();
  r.params_path = meta.params_path;
  r.params_name = meta.params_name;
  r.params_hash = meta.params_hash;
  r.input = in.source;
  r.command = meta.command;
  const std::string cname = c.name();
  for (const std::string& nt : in.notes) {  // notes on channels this controller does not read are left out
    if (nt.rfind("MLCM hip input", 0) == 0 && cname != "mlcm" && cname != "phase") continue;
    if (nt.rfind("load:", 0) == 0 && cname == "clme") continue;
    r.notes.push_back(nt);
  }
  for (const std::string& w : in.warnings) r.notes.push_back("warning: " + w);
  r.notes.insert(r.notes.end(), meta.notes.begin(), meta.notes.end());
  r.notes.push_back(std::string("open loop: the recorded knee (fed as the motor angle through the transmission) moves, "
                                "not the prosthesis; torque_nm is what the controller would command. Scalar: ") +
                    (sizeof(S) == sizeof(float) ? "float" : "double"));
  for (const GaitEvent& e : in.events)
    r.events.push_back({e.t, e.side, e.kind == GaitEvent::kHeelStrike ? "heel_strike" : "toe_off"});

  const std::string name = c.name();
  const bool clme = name == "clme", mlcm = name == "mlcm", fsm = name == "fsm", phase = name == "phase";
  const bool all = !clme && !mlcm && !fsm && !phase;
  using Get = double (*)(const ReplayInputs&, const Command<S>&, Eigen::Index);
  std::vector<std::pair<std::string, Get>> cols;
  auto add = [&](const char* n, Get g) { cols.emplace_back(n, g); };
  add("t_s", [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.t(i); });
  if (clme || all) {
    add("sound_hip_deg", [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.sound_hip(i) * kR2D; });
    add("sound_knee_deg", [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.sound_knee(i) * kR2D; });
    add("sound_hip_velocity_degps",
        [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.sound_hip_velocity(i) * kR2D; });
    add("sound_knee_velocity_degps",
        [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.sound_knee_velocity(i) * kR2D; });
  }
  if (mlcm || phase || all)
    add("thigh_deg", [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.thigh(i) * kR2D; });
  if (mlcm || fsm || phase || all)
    add("load_n", [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.load(i); });
  add("knee_measured_deg", [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.knee(i) * kR2D; });
  add("knee_measured_velocity_degps",
      [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.knee_velocity(i) * kR2D; });
  add("ref_angle_deg", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.ref_angle) * kR2D; });
  add("ref_velocity_degps",
      [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.ref_velocity) * kR2D; });
  if (clme || mlcm || phase || all) {
    add("raw_angle_deg", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.raw_angle) * kR2D; });
    add("raw_velocity_degps",
        [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.raw_velocity) * kR2D; });
  }
  add("torque_nm", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.torque); });
  if (mlcm || all) {
    add("speed_kmh", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.speed) * 3.6; });
    add("period_s", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.period); });
    add("lag_s", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.lag); });
  }
  if (phase) add("period_s", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.period); });
  if (phase || all)
    add("gait_phase", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.gait_phase); });
  if (fsm || all) add("phase", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.phase); });
  if (mlcm || fsm || phase || all)
    add("heel_strike", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return k.heel_strike ? 1.0 : 0.0; });
  add("faults", [](const ReplayInputs&, const Command<S>& k, Eigen::Index) { return double(k.faults); });
  if (in.progression.size() == in.t.size())
    add("progression_m", [](const ReplayInputs& x, const Command<S>&, Eigen::Index i) { return x.progression(i); });

  const Eigen::Index n = in.t.size();
  r.series.resize(n, static_cast<Eigen::Index>(cols.size()));
  for (std::size_t c2 = 0; c2 < cols.size(); ++c2) {
    r.columns.push_back(cols[c2].first);
    for (Eigen::Index i = 0; i < n; ++i)
      r.series(i, static_cast<Eigen::Index>(c2)) = cols[c2].second(in, cmd[static_cast<std::size_t>(i)], i);
  }

  r.metrics["prosthetic_side_left"] = in.prosthetic_side == 'L' ? 1.0 : 0.0;
  r.prosthetic_side = io::side_of_letter(in.prosthetic_side);
  if (std::isfinite(in.reference_speed)) r.metrics["reference_speed_ms"] = in.reference_speed;
  r.metrics["samples"] = static_cast<double>(n);
  r.metrics["rate_hz"] = static_cast<double>(n - 1) / (in.t(n - 1) - in.t(0));
  const FaultCounters& fc = c.counters();
  r.metrics["faulty_steps"] = static_cast<double>(fc.faulty_steps);
  for (int b = 0; b < kFaultBitCount; ++b)
    if (fc.count[b]) r.metrics[std::string("fault_") + fault_name(1u << b)] = fc.count[b];
  double tmax = 0;
  int nonfinite = 0;
  for (const auto& k : cmd) {
    if (!std::isfinite(double(k.torque))) ++nonfinite;
    else tmax = std::max(tmax, std::abs(double(k.torque)));
  }
  r.metrics["max_abs_torque_nm"] = nonfinite ? std::nan("") : tmax;  // std::max would hide a NaN
  r.metrics["nonfinite_torque_steps"] = nonfinite;
  if (fsm)
    r.notes.push_back("FSM: ref_angle_deg is the phase's impedance equilibrium, not an estimate of the knee; the "
                      "tracking metrics compare it with the measured knee anyway");
  add_run_metrics(r);
  if (r.metrics["cycles"] == 0)
    r.notes.push_back("no complete gait cycle of the prosthetic side inside the recording (" +
                      std::to_string(in.t(n - 1) - in.t(0)) + " s): no cycle metrics" +
                      (mlcm ? "; MLCM's period, speed and lag stay at their start-up values (no second heel strike)" : ""));
  return r;
}

std::vector<GaitEvent> gait_events(const io::RunRecord& r) {
  std::vector<GaitEvent> ev;
  for (const auto& e : r.events) {
    GaitEvent g;
    g.t = e.t;
    g.side = e.side;
    g.kind = e.kind == "heel_strike" ? GaitEvent::kHeelStrike : GaitEvent::kToeOff;
    ev.push_back(g);
  }
  return ev;
}

void add_run_metrics(io::RunRecord& r) {
  auto& m = r.metrics;
  const Eigen::VectorXd t = r.column("t_s");
  if (t.size() < 2) {
    m["cycles"] = 0;
    return;
  }
  const bool has_meas = r.column_index("knee_measured_deg") >= 0;
  // Cycles of the prosthetic side.
  const std::vector<GaitEvent> ev = gait_events(r);
  char side = 'L';
  if (r.prosthetic_side != io::Side::kNone) {
    side = io::side_letter(r.prosthetic_side);
  } else if (auto it = m.find("prosthetic_side_left"); it != m.end() && std::isfinite(it->second)) {
    side = it->second > 0.5 ? 'L' : 'R';
  } else {
    int nl = 0, nr = 0;
    for (const auto& e : ev)
      if (e.kind == GaitEvent::kHeelStrike) (e.side == 'L' ? nl : nr)++;
    side = nl >= nr ? 'L' : 'R';
  }
  std::vector<std::pair<double, double>> cycles;
  for (const auto& c : gait_cycles(ev, side))
    if (c.first >= t(0) && c.second <= t(t.size() - 1)) cycles.push_back(c);
  m["cycles"] = static_cast<double>(cycles.size());

  auto tracking = [&](const std::string& est, const std::string& meas, const std::string& prefix, const char* unit) {
    if (r.column_index(est) < 0 || r.column_index(meas) < 0 || t.size() < 2) return;
    const Eigen::VectorXd e = r.column(est), x = r.column(meas);
    if (!e.allFinite() || !x.allFinite()) return;
    const TrackingError te = tracking_error(e, x);
    m[prefix + "_rmse_" + unit] = te.rmse;
    m[prefix + "_correlation"] = te.correlation;
    m[prefix + "_max_abs_error_" + unit] = te.max_abs;
    if (!cycles.empty()) {
      const CycleTracking ct = per_cycle_tracking(t, e, x, cycles);
      if (ct.cycles > 0) {
        m[prefix + "_cycle_rmse_mean_" + unit] = ct.rmse_mean;
        m[prefix + "_cycle_rmse_sd_" + unit] = ct.rmse_sd;
      }
    }
  };
  if (has_meas) {
    tracking("ref_angle_deg", "knee_measured_deg", "knee", "deg");
    tracking("ref_velocity_degps", "knee_measured_velocity_degps", "knee_velocity", "degps");
    tracking("raw_angle_deg", "knee_measured_deg", "raw_knee", "deg");
    tracking("raw_velocity_degps", "knee_measured_velocity_degps", "raw_knee_velocity", "degps");
    const Eigen::VectorXd e = r.column("ref_angle_deg"), x = r.column("knee_measured_deg");
    if (!cycles.empty() && e.allFinite() && x.allFinite()) {
      const PeakFlexionError pf = peak_flexion_error(t, e, x, cycles);
      if (pf.cycles > 0) {
        m["peak_flexion_error_deg"] = pf.mean_peak_error;
        m["peak_flexion_abs_error_deg"] = pf.mean_abs_peak_error;
        m["peak_timing_error_pct"] = pf.mean_timing_error;
        m["peak_timing_abs_error_pct"] = pf.mean_abs_timing_error;
      }
    }
  }
  for (char s : {'L', 'R'}) {
    const StanceSwing ss = stance_swing(ev, s);
    if (ss.cycles == 0) continue;
    const std::string k(1, s);
    m["stance_to_swing_" + k] = ss.stance_to_swing;
    m["stance_to_swing_sd_" + k] = ss.stance_to_swing_sd;
    m["stance_percent_" + k] = ss.stance_percent;
    m["stance_percent_sd_" + k] = ss.stance_percent_sd;
    m["stance_cycles_" + k] = ss.cycles;
  }
  if (r.column_index("progression_m") >= 0 && !cycles.empty()) {
    const std::vector<double> sl = stride_lengths(t, r.column("progression_m"), cycles);
    if (!sl.empty()) {
      double s = 0;
      for (double x : sl) s += x;
      m["stride_length_m"] = s / static_cast<double>(sl.size());
      m["stride_count"] = static_cast<double>(sl.size());
    }
  }
  if (auto it = m.find("reference_speed_ms");
      it != m.end() && std::isfinite(it->second) && r.column_index("speed_kmh") >= 0 && r.column_index("heel_strike") >= 0) {
    const Eigen::VectorXd v = r.column("speed_kmh"), hs = r.column("heel_strike");
    std::vector<double> est;
    int seen = 0;
    for (Eigen::Index i = 0; i < v.size(); ++i)
      if (hs(i) > 0.5 && ++seen > 1) est.push_back(v(i) / 3.6);
    m["speed_estimates"] = static_cast<double>(est.size());
    if (!est.empty()) {
      const SpeedError se = speed_error(est, it->second);
      m["speed_error_mean_abs_ms"] = se.mean_abs;
      m["speed_error_sd_abs_ms"] = se.sd_abs;
      m["speed_error_mean_signed_ms"] = se.mean_signed;
      double s = 0;
      for (double x : est) s += x;
      m["speed_estimate_mean_ms"] = s / static_cast<double>(est.size());
    }
  }
}

#define TANDEM_INSTANTIATE_REPLAY(S)                                                                          \
  template std::vector<Sample<S>> make_samples<S>(const ReplayInputs&, double);                               \
  template void replay_samples<S>(Controller<S>&, const std::vector<Sample<S>>&, std::vector<Command<S>>&); \
  template ReplayController<S> load_replay_controller<S>(const std::string&, const std::string&);             \
  template io::RunRecord replay<S>(Controller<S>&, const ReplayInputs&, const ReplayMeta&);

TANDEM_INSTANTIATE_REPLAY(float)
TANDEM_INSTANTIATE_REPLAY(double)

}  // namespace tandem::eval
