#include "tandem/eval/report.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>

#include "tandem/core/types.hpp"
#include "tandem/eval/metrics.hpp"
#include "tandem/eval/replay.hpp"
#include "tandem/fit/mlcm_fit.hpp"
#include "tandem/io/errors.hpp"
#include "plot.hpp"

namespace tandem::eval {

namespace fs = std::filesystem;
using namespace detail;

namespace {

bool ends_with(const std::string& s, const std::string& suf) {
  return s.size() >= suf.size() && s.compare(s.size() - suf.size(), suf.size(), suf) == 0;
}
bool starts_with(const std::string& s, const std::string& pre) { return s.compare(0, pre.size(), pre) == 0; }
bool contains(const std::string& s, const std::string& x) { return s.find(x) != std::string::npos; }

/// Fixed decimals ("n/a" when not finite).
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "n/a";
  char b[64];
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  return b;
}

// ---- columns: which panel, which legend ------------------------------------------------------------

enum Panel { kKnee, kKneeVel, kInAngle, kInVel, kTorque, kLoad, kSupport, kSpeed, kTimes, kPhase, kToe, kPanelCount };
struct PanelInfo {
  const char* title;  ///< the axis name in the cycle figures
  const char* axis;   ///< the short axis name in the stacked time series
  const char* unit;
};
constexpr PanelInfo kPanels[kPanelCount] = {
    {"prosthetic knee angle", "knee angle", "deg"},
    {"prosthetic knee velocity", "knee velocity", "deg/s"},
    {"controller inputs: angles", "input angles", "deg"},
    {"controller inputs: angular velocities", "input velocities", "deg/s"},
    {"knee torque", "knee torque", "N m"},
    {"load", "load", "N"},
    {"pelvis support of the walker", "pelvis support", "N"},
    {"speed", "speed", "km/h"},
    {"MLCM period and motion lag", "MLCM period, lag", "s"},
    {"FSM phase", "FSM phase", "index"},
    {"toe height", "toe height", "m"}};

/// One plotted column: its legend (a name and the unit) and its panel.
struct Curve {
  std::string col, name, unit;
  int panel = -1;
  bool y2 = false;                   ///< on the right axis (its own unit)
  std::vector<std::string> same_as;  ///< columns identical to this one (merged into its legend)
  std::string legend() const { return name + " (" + unit + (y2 ? ", right axis" : "") + ")"; }
};

bool is_walker(const io::RunRecord& r) { return r.column_index("support_fz_n") >= 0; }

std::string hip_input_name(const io::RunRecord& r) {
  if (is_walker(r)) return "prosthetic-side hip";
  for (const auto& n : r.notes)
    if (contains(n, "hip JOINT angle stands in") || contains(n, "MLCM hip input: prosthetic-side hip joint angle"))
      return "prosthetic-side hip joint angle";
  return "prosthetic-side thigh inclination";
}

std::string estimate_name(const io::RunRecord& r, bool raw) {
  if (r.controller == "clme") return raw ? "CLME regression, Eq. 1" : "CLME Kalman estimate";
  if (r.controller == "mlcm") return raw ? "MLCM mapped knee, Eq. 1-3" : "MLCM reference";
  if (r.controller == "fsm") return raw ? "FSM raw reference" : "FSM equilibrium angle";
  return raw ? r.controller + " raw estimate" : r.controller + " reference";
}

/// The curve of column `c`, or panel -1 when the column is not plotted as a curve (time, fault masks,
/// events) or has no meaning for this run's controller (speed, period and lag without MLCM, the phase
/// without FSM, the MLCM hip input and the load without a controller that reads them).
Curve describe(const std::string& c, const io::RunRecord& r) {
  const bool sim = r.kind == "sim", walker = is_walker(r), mlcm = r.controller == "mlcm", fsm = r.controller == "fsm";
  const std::string knee = sim ? "simulated knee" : "measured knee";
  Curve k;
  k.col = c;
  auto set = [&](const std::string& name, int panel) {
    k.name = name;
    k.panel = panel;
    k.unit = kPanels[panel].unit;
  };
  if (c == "knee_measured_deg") set(knee, kKnee);
  else if (c == "knee_recorded_deg") set("recorded knee", kKnee);
  else if (c == "ref_angle_deg") set(estimate_name(r, false), kKnee);
  else if (c == "raw_angle_deg") set(estimate_name(r, true), kKnee);
  else if (c == "knee_measured_velocity_degps" || c == "knee_velocity_degps") set(knee, kKneeVel);
  else if (c == "knee_recorded_velocity_degps") set("recorded knee", kKneeVel);
  else if (c == "ref_velocity_degps") set(estimate_name(r, false), kKneeVel);
  else if (c == "raw_velocity_degps") set(estimate_name(r, true), kKneeVel);
  else if (c == "sound_hip_deg") set("sound-side hip", kInAngle);
  else if (c == "sound_knee_deg") set("sound-side knee", kInAngle);
  else if (c == "sound_hip_velocity_degps") set("sound-side hip", kInVel);
  else if (c == "sound_knee_velocity_degps") set("sound-side knee", kInVel);
  else if (c == "thigh_deg") { if (mlcm || walker) set(hip_input_name(r), kInAngle); }
  else if (c == "thigh_measured_deg") { if (mlcm) set(hip_input_name(r) + ", as the controller read it", kInAngle); }
  else if (c == "load_n") { if (mlcm || fsm || walker) set(walker ? "prosthetic foot contact force" : "prosthetic-side load cell", kLoad); }
  else if (c == "load_measured_n") { if (mlcm || fsm) set("load cell, as the controller read it", kLoad); }
  else if (c == "sound_load_n") set("sound foot contact force", kLoad);
  else if (c == "torque_nm") set(sim ? "knee torque" : "knee torque command", kTorque);
  else if (c == "torque_command_nm") set("controller command before the supervisor", kTorque);
  else if (c == "support_fz_n") set("vertical support force", kSupport);
  else if (c == "support_my_nm") { set("pitch support moment", kSupport); k.unit = "N m"; k.y2 = true; }
  else if (c == "speed_kmh") { if (mlcm) set("MLCM speed estimate", kSpeed); }
  else if (c == "scenario_speed_kmh") { if (mlcm) set("scenario speed", kSpeed); }
  else if (c == "period_s") { if (mlcm) set("MLCM gait period estimate", kTimes); }
  else if (c == "lag_s") { if (mlcm) set("MLCM motion lag", kTimes); }
  else if (c == "phase") { if (fsm) set("FSM phase", kPhase); }
  else if (c == "toe_height_prosthetic_m") set("prosthetic toe", kToe);
  else if (c == "toe_height_sound_m") set("sound toe", kToe);
  else if (c == "t_s" || c == "faults" || c == "fault_injected" || c == "supervisor_mode" || c == "heel_strike" ||
           c == "pelvis_z_m" || c == "progression_m") {
  } else {
    // a column this report does not know: its name, the panel of its unit suffix
    const bool kneeish = starts_with(c, "knee_") || starts_with(c, "ref_") || starts_with(c, "raw_");
    if (ends_with(c, "_degps")) set(c, kneeish ? kKneeVel : kInVel);
    else if (ends_with(c, "_deg")) set(c, kneeish ? kKnee : kInAngle);
    else if (ends_with(c, "_nm")) set(c, kTorque);
    else if (ends_with(c, "_n")) set(c, kLoad);
    else if (ends_with(c, "_kmh")) set(c, kSpeed);
    else if (ends_with(c, "_s")) set(c, kTimes);
  }
  return k;
}

bool all_nonfinite(const Eigen::VectorXd& x) {
  for (Eigen::Index i = 0; i < x.size(); ++i)
    if (std::isfinite(x(i))) return false;
  return true;
}

bool identical(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size()) return false;
  for (Eigen::Index i = 0; i < a.size(); ++i) {
    if (std::isfinite(a(i)) != std::isfinite(b(i))) return false;
    if (std::isfinite(a(i)) && std::abs(a(i) - b(i)) > 1e-9 * (1 + std::abs(a(i)))) return false;
  }
  return true;
}

/// The run's curves in panel order; columns with no finite value are left out, and a column identical
/// to an earlier one of the same panel is merged into its legend ("measured knee = recorded knee").
std::vector<Curve> run_curves(const io::RunRecord& r) {
  std::vector<Curve> all;
  for (const std::string& c : r.columns) {
    Curve k = describe(c, r);
    if (k.panel < 0 || all_nonfinite(r.column(c))) continue;
    all.push_back(k);
  }
  std::vector<Curve> out;
  for (Curve& k : all) {
    bool merged = false;
    for (Curve& o : out)
      if (o.panel == k.panel && o.y2 == k.y2 && identical(r.column(o.col), r.column(k.col))) {
        o.name += " = " + k.name;
        o.same_as.push_back(k.col);
        merged = true;
        break;
      }
    if (!merged) out.push_back(k);
  }
  std::stable_sort(out.begin(), out.end(), [](const Curve& a, const Curve& b) { return a.panel < b.panel; });
  return out;
}

// ---- faults ----------------------------------------------------------------------------------------

struct FaultSummary {
  std::array<std::uint64_t, kFaultBitCount> count{};
  std::uint64_t steps = 0, faulty = 0;
  std::uint32_t seen = 0;
};

FaultSummary fault_summary(const io::RunRecord& r) {
  FaultSummary s;
  if (r.column_index("faults") < 0) return s;
  const Eigen::VectorXd f = r.column("faults");
  for (Eigen::Index i = 0; i < f.size(); ++i) {
    ++s.steps;
    if (!std::isfinite(f(i)) || f(i) <= 0) continue;
    const auto bits = static_cast<std::uint32_t>(f(i));
    if (bits) ++s.faulty;
    s.seen |= bits;
    for (int b = 0; b < kFaultBitCount; ++b)
      if (bits & (1u << b)) ++s.count[static_cast<std::size_t>(b)];
  }
  return s;
}

std::string fault_names(std::uint32_t bits) {
  std::string s;
  for (int b = 0; b < kFaultBitCount; ++b)
    if (bits & (1u << b)) s += (s.empty() ? "" : ", ") + std::string(fault_name(1u << b));
  return s.empty() ? "none" : s;
}

/// Time windows of injected faults (the `fault_injected` column of a `tandem sim` run).
std::vector<std::pair<double, double>> fault_windows(const io::RunRecord& r) {
  std::vector<std::pair<double, double>> w;
  if (r.column_index("fault_injected") < 0) return w;
  const Eigen::VectorXd t = r.column("t_s"), f = r.column("fault_injected");
  Eigen::Index start = -1;
  for (Eigen::Index i = 0; i <= t.size(); ++i) {
    const bool on = i < t.size() && std::isfinite(f(i)) && f(i) != 0;
    if (on && start < 0) start = i;
    if (!on && start >= 0) {
      w.emplace_back(t(start), t(i - 1));
      start = -1;
    }
  }
  return w;
}

bool is_fault_run(const io::RunRecord& r) {
  if (!fault_windows(r).empty()) return true;
  for (const auto& n : r.notes)
    if (starts_with(n, "fault ")) return true;
  return false;
}

// ---- gait cycles -----------------------------------------------------------------------------------

char cycle_side(const io::RunRecord& r) {
  if (auto it = r.metrics.find("prosthetic_side_left"); it != r.metrics.end() && std::isfinite(it->second))
    return it->second > 0.5 ? 'L' : 'R';
  int nl = 0, nr = 0;
  for (const auto& e : r.events)
    if (e.kind == "heel_strike") (e.side == 'L' ? nl : nr)++;
  return nl >= nr ? 'L' : 'R';
}

std::vector<std::pair<double, double>> run_cycles(const io::RunRecord& r) {
  const Eigen::VectorXd t = r.column("t_s");
  std::vector<std::pair<double, double>> out;
  if (t.size() < 2) return out;
  for (const auto& c : gait_cycles(gait_events(r), cycle_side(r)))
    if (c.first >= t(0) && c.second <= t(t.size() - 1) && c.second - c.first > 0.3 && c.second - c.first < 3.0)
      out.push_back(c);
  return out;
}

std::string data_setting(const io::RunRecord& r, std::size_t ncycles) {
  return "Data: " + r.input + " (" + r.kind + ", " + fmt(r.metrics.count("rate_hz") ? r.metrics.at("rate_hz") : std::nan(""), 4) +
         " Hz, " + std::to_string(ncycles) + " cycles of the " + (cycle_side(r) == 'L' ? "left" : "right") +
         " side); parameters " + r.params_name + " (hash " + r.params_hash + ").";
}

/// The recorded knee a run is judged against: `knee_recorded_deg` in a simulation, else the measured knee.
std::string truth_column(const io::RunRecord& r) {
  if (r.column_index("knee_recorded_deg") >= 0 && !all_nonfinite(r.column("knee_recorded_deg"))) return "knee_recorded_deg";
  return r.column_index("knee_measured_deg") >= 0 ? "knee_measured_deg" : "";
}

/// The run's own knee in the controller comparison: the simulated knee of a simulation, the
/// controller's estimate (reference) of a replay.
std::string own_knee_column(const io::RunRecord& r) {
  if (r.kind == "sim" && truth_column(r) == "knee_recorded_deg") return "knee_measured_deg";
  return r.column_index("ref_angle_deg") >= 0 ? "ref_angle_deg" : "";
}

/// RMSE and r over the samples where both are finite.
std::pair<double, double> rmse_r(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  double n = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0, se = 0;
  for (Eigen::Index i = 0; i < std::min(a.size(), b.size()); ++i) {
    if (!std::isfinite(a(i)) || !std::isfinite(b(i))) continue;
    n += 1;
    sa += a(i);
    sb += b(i);
    saa += a(i) * a(i);
    sbb += b(i) * b(i);
    sab += a(i) * b(i);
    se += (a(i) - b(i)) * (a(i) - b(i));
  }
  if (n < 2) return {std::nan(""), std::nan("")};
  const double va = saa - sa * sa / n, vb = sbb - sb * sb / n, cab = sab - sa * sb / n;
  return {std::sqrt(se / n), va > 0 && vb > 0 ? cab / std::sqrt(va * vb) : std::nan("")};
}

// ---- metrics: groups, names, formats ---------------------------------------------------------------

enum MetricGroup { kTracking, kGait, kTorqueJoint, kFaults, kBookkeeping, kGroupCount };
constexpr const char* kGroupNames[kGroupCount] = {"Tracking (estimate or simulated knee vs the recorded knee)", "Gait",
                                                  "Torque and joint", "Faults", "Run"};

struct MetricInfo {
  int group = kBookkeeping;
  std::string label;
  bool hidden = false;  ///< shown elsewhere (the per-bit fault counts: the fault table)
};

/// "knee_rmse_deg" -> "knee rmse (deg)" for a key without a hand-written name.
std::string generic_label(std::string k) {
  static const std::pair<const char*, const char*> units[] = {{"_degps", "deg/s"}, {"_deg", "deg"}, {"_pct", "% of cycle"},
                                                              {"_nm", "N m"},       {"_ms", "m/s"},  {"_kmh", "km/h"},
                                                              {"_hz", "Hz"},        {"_j", "J"},     {"_s", "s"},
                                                              {"_m", "m"},          {"_n", "N"}};
  std::string unit;
  for (const auto& [suf, u] : units)
    if (ends_with(k, suf)) {
      k = k.substr(0, k.size() - std::string(suf).size());
      unit = u;
      break;
    }
  std::replace(k.begin(), k.end(), '_', ' ');
  return unit.empty() ? k : k + " (" + unit + ")";
}

MetricInfo metric_info(const std::string& k) {
  static const std::map<std::string, std::pair<int, const char*>> known = {
      {"knee_rmse_deg", {kTracking, "knee angle RMSE (deg)"}},
      {"knee_correlation", {kTracking, "knee angle correlation r"}},
      {"knee_max_abs_error_deg", {kTracking, "knee angle max |error| (deg)"}},
      {"knee_velocity_rmse_degps", {kTracking, "knee velocity RMSE (deg/s)"}},
      {"knee_velocity_correlation", {kTracking, "knee velocity correlation r"}},
      {"knee_velocity_max_abs_error_degps", {kTracking, "knee velocity max |error| (deg/s)"}},
      {"raw_knee_rmse_deg", {kTracking, "raw mapping: knee angle RMSE (deg)"}},
      {"raw_knee_correlation", {kTracking, "raw mapping: knee angle r"}},
      {"raw_knee_max_abs_error_deg", {kTracking, "raw mapping: knee max |error| (deg)"}},
      {"raw_knee_velocity_rmse_degps", {kTracking, "raw mapping: knee velocity RMSE (deg/s)"}},
      {"raw_knee_velocity_correlation", {kTracking, "raw mapping: knee velocity r"}},
      {"raw_knee_velocity_max_abs_error_degps", {kTracking, "raw mapping: knee velocity max |error| (deg/s)"}},
      {"ref_rmse_deg", {kTracking, "simulated knee vs own reference, RMSE (deg)"}},
      {"peak_flexion_error_deg", {kTracking, "peak flexion error, mean signed (deg)"}},
      {"peak_flexion_abs_error_deg", {kTracking, "peak flexion |error|, mean (deg)"}},
      {"peak_timing_error_pct", {kTracking, "peak flexion timing error, mean signed (% of cycle)"}},
      {"peak_timing_abs_error_pct", {kTracking, "peak flexion timing |error|, mean (% of cycle)"}},
      {"cycles", {kGait, "complete gait cycles"}},
      {"stride_length_m", {kGait, "stride length (m)"}},
      {"stride_count", {kGait, "strides"}},
      {"reference_speed_ms", {kGait, "reference speed (m/s)"}},
      {"speed_estimate_mean_ms", {kGait, "MLCM speed estimate, mean (m/s)"}},
      {"speed_error_mean_abs_ms", {kGait, "MLCM speed |error|, mean (m/s)"}},
      {"speed_error_sd_abs_ms", {kGait, "MLCM speed |error|, sd (m/s)"}},
      {"speed_error_mean_signed_ms", {kGait, "MLCM speed error, mean signed (m/s)"}},
      {"speed_estimates", {kGait, "MLCM speed estimates scored"}},
      {"heel_strikes_detected", {kGait, "heel strikes detected"}},
      {"heel_strikes_expected", {kGait, "heel strikes in the scenario"}},
      {"duration_s", {kGait, "duration (s)"}},
      {"max_abs_torque_nm", {kTorqueJoint, "max |torque| (N m)"}},
      {"rms_torque_nm", {kTorqueJoint, "RMS torque (N m)"}},
      {"torque_limit_nm", {kTorqueJoint, "supervisor torque limit (N m)"}},
      {"torque_within_limit", {kTorqueJoint, "torque within the limit"}},
      {"actuator_abs_work_j", {kTorqueJoint, "actuator |work| (J)"}},
      {"knee_min_deg", {kTorqueJoint, "knee min (deg)"}},
      {"knee_max_deg", {kTorqueJoint, "knee max (deg)"}},
      {"angle_min_deg", {kTorqueJoint, "angle limit, min (deg)"}},
      {"angle_max_deg", {kTorqueJoint, "angle limit, max (deg)"}},
      {"angle_within_limits", {kTorqueJoint, "knee within the angle limits"}},
      {"faulty_steps", {kFaults, "steps with fault bits"}},
      {"faulty_step_fraction", {kFaults, "steps with fault bits (%)"}},
      {"nonfinite_torque_steps", {kFaults, "steps with a non-finite torque"}},
      {"finite", {kFaults, "every value finite"}},
      {"missing_samples", {kFaults, "missing samples"}},
      {"supervisor_latched", {kFaults, "supervisor latched"}},
      {"supervisor_faulted_s", {kFaults, "time in the supervisor's fault state (s)"}},
      {"samples", {kBookkeeping, "samples"}},
      {"steps", {kBookkeeping, "control steps"}},
      {"rate_hz", {kBookkeeping, "control rate (Hz)"}},
      {"prosthetic_side_left", {kBookkeeping, "prosthetic side"}},
  };
  MetricInfo m;
  if (auto it = known.find(k); it != known.end()) {
    m.group = it->second.first;
    m.label = it->second.second;
    return m;
  }
  m.label = generic_label(k);
  for (int b = 0; b < kFaultBitCount; ++b) {
    const std::string n = fault_name(1u << b);
    if (k == "fault_" + n || k == "fault_steps_" + n) {
      m.group = kFaults;
      m.hidden = true;
      return m;
    }
  }
  if (starts_with(k, "fault") && k.size() > 5 && std::isdigit(static_cast<unsigned char>(k[5]))) {
    const std::size_t u = k.find('_');
    m.group = kFaults;
    m.label = "injected fault " + k.substr(5, u - 5) + ": " + generic_label(k.substr(u + 1));
    if (ends_with(k, "_faults_raised")) m.label = "injected fault " + k.substr(5, u - 5) + ": fault bits raised";
    return m;
  }
  if (starts_with(k, "stance_") || starts_with(k, "stride_") || starts_with(k, "speed_") || contains(k, "cycles"))
    m.group = kGait;
  else if (contains(k, "torque") || contains(k, "work"))
    m.group = kTorqueJoint;
  else if (contains(k, "fault") || contains(k, "supervisor"))
    m.group = kFaults;
  else if (contains(k, "rmse") || contains(k, "correlation") || contains(k, "error"))
    m.group = kTracking;
  if (starts_with(k, "stance_percent_")) m.label = "stance, " + k.substr(15) + " (% of cycle)";
  if (starts_with(k, "stance_to_swing_")) m.label = "stance to swing ratio, " + k.substr(16);
  return m;
}

/// A metric value as a reader wants it: counts as integers, yes/no, fault names, decimals by unit.
std::string format_metric(const std::string& k, double v) {
  if (!std::isfinite(v)) return "n/a";
  if (ends_with(k, "_faults_raised")) return fault_names(static_cast<std::uint32_t>(v));
  if (k == "prosthetic_side_left") return v > 0.5 ? "left" : "right";
  if (k == "finite" || ends_with(k, "within_limit") || ends_with(k, "within_limits") || ends_with(k, "latched"))
    return v > 0.5 ? "yes" : "no";
  if (k == "faulty_step_fraction") return fixed(100 * v, 1);
  const bool count = k == "cycles" || k == "samples" || k == "steps" || k == "faulty_steps" || ends_with(k, "_count") ||
                     starts_with(k, "heel_strikes") || k == "speed_estimates" || k == "missing_samples" ||
                     starts_with(k, "stance_cycles") || starts_with(k, "fault_") || k == "nonfinite_torque_steps";
  if (count) return fixed(v, 0);
  if (contains(k, "correlation")) return fixed(v, 3);
  if (ends_with(k, "_degps")) return fixed(v, 1);
  if (ends_with(k, "_deg") || ends_with(k, "_nm") || ends_with(k, "_j")) return fixed(v, 2);
  if (ends_with(k, "_pct")) return fixed(v, 1);
  if (ends_with(k, "_ms") || ends_with(k, "_m") || ends_with(k, "_s")) return fixed(v, 3);
  if (ends_with(k, "_hz")) return fmt(v, 4);
  if (starts_with(k, "stance_to_swing") || starts_with(k, "stance_percent")) return fixed(v, 2);
  return fmt(v, 4);
}

// ---- the series as gnuplot reads them ----------------------------------------------------------------

void write_series(const std::string& path, const io::RunRecord& r) {
  std::string s = "#";
  for (const auto& c : r.columns) s += " " + c;
  s += "\n";
  s.reserve(static_cast<std::size_t>(r.series.size()) * 10);
  for (Eigen::Index i = 0; i < r.series.rows(); ++i) {
    for (Eigen::Index c = 0; c < r.series.cols(); ++c) {
      if (c) s += ' ';
      s += fmt(r.series(i, c), 9);
    }
    s += "\n";
  }
  write_text(path, s);
}

constexpr std::array<int, 4> kDash = {1, 2, 4, 5};  ///< solid, dashed, dash-dot, dash-dot-dot

/// Line style of the k-th curve of a panel: colour, dash type and width differ, so that two curves on
/// top of each other stay visible (the first is the widest).
std::string line_style(std::size_t k) {
  return "lw " + fixed(k == 0 ? 2.6 : k == 1 ? 1.9 : 1.5, 1) + " dt " + std::to_string(kDash[k % kDash.size()]) +
         " lc rgb '" + kColours[k % kColours.size()] + "'";
}

/// A mean +- sd data file of `cols` over `cycles` (percent, then mean and sd of each column).
void write_profiles(const std::string& path, const io::RunRecord& r, const std::vector<std::string>& cols,
                    const std::vector<std::pair<double, double>>& cycles) {
  const Eigen::VectorXd t = r.column("t_s");
  std::vector<CycleProfile> prof;
  for (const auto& c : cols) prof.push_back(cycle_profile(t, r.column(c), cycles, 101));
  std::string s = "# percent";
  for (const auto& c : cols) s += " " + c + "_mean " + c + "_sd";
  s += "\n";
  for (int k = 0; k < 101; ++k) {
    s += fmt(prof[0].percent(k), 6);
    for (const auto& p : prof) {
      s += ' ';
      s += fmt(p.mean(k), 9);
      s += ' ';
      s += fmt(p.sd(k), 9);
    }
    s += "\n";
  }
  write_text(path, s);
}

/// Plot clauses of mean +- sd bands and lines for the columns 2, 3 (mean, sd), 4, 5, ... of `file`.
std::string profile_plot(const std::string& file, const std::vector<std::string>& legends, std::size_t first_style = 0) {
  std::string gp;
  for (std::size_t k = 0; k < legends.size(); ++k) {
    const std::string col = kColours[(k + first_style) % kColours.size()];
    const int m = 2 + 2 * static_cast<int>(k), sdc = m + 1;
    gp += (k ? ", " : "") + file + " u 1:($" + std::to_string(m) + "-$" + std::to_string(sdc) + "):($" + std::to_string(m) +
          "+$" + std::to_string(sdc) + ") w filledcurves lc rgb '" + col + "' notitle, " + file + " u 1:" +
          std::to_string(m) + " w l " + line_style(k + first_style) + " t " + gp_quote(legends[k]);
  }
  return gp;
}

struct RunCtx {
  std::string label, base, series;  ///< label, file stem, path of the series data file
  const io::RunRecord* r = nullptr;
  std::vector<Curve> curves;
  std::vector<std::pair<double, double>> cycles, windows;
  FaultSummary faults;
  bool fault_run = false;
  int partner = -1;  ///< the fault-free run of the same controller, parameters and input
};

/// The report's comparison groups: runs of the same kind on the same recording (a replay's trial stem,
/// with `_angles`/`_ik` and the extension dropped, so the angle CSV and the C3D of one trial meet).
std::string input_key(const io::RunRecord& r) {
  std::string stem = fs::path(r.input).stem().string();
  for (const char* suf : {"_angles", "_ik"})
    if (ends_with(stem, suf)) stem = stem.substr(0, stem.size() - std::string(suf).size());
  return r.kind + ": " + (r.kind == "sim" ? r.input : stem);
}

}  // namespace

std::string gnuplot_terminal(const std::string& gnuplot, const std::string& format) {
  const std::string cmd = shell_quote(gnuplot) + " -e 'set terminal' 2>&1";
  FILE* p = popen(cmd.c_str(), "r");
  if (!p) return "";
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  if (rc != 0 || out.find("svg") == std::string::npos) return "";
  auto has = [&](const std::string& t) {
    std::istringstream is(out);
    std::string line;
    while (std::getline(is, line)) {
      std::istringstream ls(line);
      std::string first;
      ls >> first;
      if (first == t) return true;
    }
    return false;
  };
  if (format == "svg") return has("svg") ? "svg" : "";
  if (has("pngcairo")) return "pngcairo";
  if (has("png")) return "png";
  if (format == "png") return "";
  return has("svg") ? "svg" : "";
}

ReportResult write_report(const std::vector<std::pair<std::string, io::RunRecord>>& runs, const ReportOptions& o) {
  if (runs.empty()) throw std::invalid_argument("report: no runs");
  ReportResult res;
  const fs::path out(o.out_dir);
  Plotter pl = page_plotter(o.out_dir, o.gnuplot, o.format, res.terminal, res.figures, res.warnings);

  // ---- what every run has --------------------------------------------------------------------------
  std::vector<RunCtx> ctx(runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    RunCtx& c = ctx[i];
    c.label = runs[i].first;
    c.r = &runs[i].second;
    c.base = std::to_string(i) + "_" + safe_name(c.label);
    c.series = (out / "data" / (c.base + "_series.dat")).string();
    c.curves = run_curves(*c.r);
    c.cycles = run_cycles(*c.r);
    c.windows = fault_windows(*c.r);
    c.faults = fault_summary(*c.r);
    c.fault_run = is_fault_run(*c.r);
    write_series(c.series, *c.r);
  }
  for (std::size_t i = 0; i < runs.size(); ++i) {
    if (!ctx[i].fault_run) continue;
    for (std::size_t j = 0; j < runs.size(); ++j) {
      const io::RunRecord &a = *ctx[i].r, &b = *ctx[j].r;
      if (!ctx[j].fault_run && a.kind == b.kind && a.controller == b.controller && a.params_hash == b.params_hash &&
          a.input == b.input) {
        ctx[i].partner = static_cast<int>(j);
        break;
      }
    }
  }

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html><head><meta charset=\"utf-8\"><title>tandem report</title>\n"
       << "<style>body{font-family:sans-serif;max-width:1150px;margin:auto;padding:0 12px;line-height:1.35}"
          "table{border-collapse:collapse;margin:6px 0}td,th{border:1px solid #ccc;padding:2px 6px;font-size:90%}"
          "th{background:#f2f2f2}td.n{text-align:right;white-space:nowrap}tr.g td{background:#e8eef5;font-weight:bold}"
          "img{max-width:100%}.cap{color:#333;font-size:90%}.warn{color:#b00}code{background:#f4f4f4;word-break:break-all}"
          "small{color:#555}small.h{font-family:monospace;white-space:nowrap}td.m{min-width:17em}td.t{font-size:80%;max-width:16em}</style></head><body>\n"
       << "<h1>tandem report</h1>\n<p>Report command: <code>" << html_escape(o.command) << "</code></p>\n";
  if (res.terminal.empty())
    html << "<p class=\"warn\">gnuplot was not found: no figures (install gnuplot-nox).</p>\n";
  html << "<p>Contents: <a href=\"#runs\">runs</a>, <a href=\"#comparison\">controller comparison</a>, "
          "<a href=\"#summary\">summary across trials</a>, <a href=\"#metrics\">metrics</a>, <a href=\"#faults\">faults</a>";
  for (const RunCtx& c : ctx) html << ", <a href=\"#" << safe_name(c.label) << "\">" << html_escape(c.label) << "</a>";
  html << ".</p>\n";

  // ---- runs overview ---------------------------------------------------------------------------------
  html << "<h2 id=\"runs\">Runs</h2>\n<table><tr><th>run</th><th>kind</th><th>controller</th><th>parameters<br><small>"
          "name, FNV-1a hash, file</small></th><th>input<br><small>and the command</small></th></tr>\n";
  for (const auto& [label, r] : runs)
    html << "<tr><td><a href=\"#" << safe_name(label) << "\">" << html_escape(label) << "</a></td><td>" << html_escape(r.kind)
         << "</td><td>" << html_escape(r.controller) << "</td><td>" << html_escape(r.params_name) << " <small class=\"h\">"
         << html_escape(r.params_hash) << "</small><br><small>" << html_escape(r.params_path) << "</small></td><td>"
         << html_escape(r.input) << "<br><small><code>" << html_escape(r.command) << "</code></small></td></tr>\n";
  html << "</table>\n";

  // ---- controller comparison: every controller against the recorded knee ------------------------------
  html << "<h2 id=\"comparison\">Controller comparison</h2>\n";
  {
    std::map<std::string, std::vector<std::size_t>> groups;
    std::vector<std::string> order;
    for (std::size_t i = 0; i < ctx.size(); ++i) {
      if (ctx[i].fault_run || truth_column(*ctx[i].r).empty() || own_knee_column(*ctx[i].r).empty()) continue;
      const std::string key = input_key(*ctx[i].r);
      if (!groups.count(key)) order.push_back(key);
      groups[key].push_back(i);
    }
    int drawn = 0;
    for (std::size_t g = 0; g < order.size(); ++g) {
      const std::vector<std::size_t>& idx = groups[order[g]];
      if (idx.size() < 2) continue;
      const RunCtx& first = ctx[idx[0]];
      const io::RunRecord& r0 = *first.r;
      const std::string truth = truth_column(r0);
      const bool sim = r0.kind == "sim";
      const std::string name = "comparison_" + std::to_string(g);
      std::ostringstream gp;
      gp << "set datafile missing 'n/a'\nset multiplot layout 2,2 title "
         << gp_quote("every controller against the recorded knee: " + order[g]) << "\nset grid\nset key below vertical maxcols 1 font \',9\' samplen 2\n";
      // time series: the recorded knee, each run's knee; torque
      gp << "set xlabel 't (s)'\nset ylabel 'knee angle (deg)'\nplot " << pl.file(first.series) << " u 1:"
         << r0.column_index(truth) + 1 << " w l lw 3.5 lc rgb '#000000' t 'recorded knee (deg)'";
      for (std::size_t k = 0; k < idx.size(); ++k)
        gp << ", " << pl.file(ctx[idx[k]].series) << " u 1:" << ctx[idx[k]].r->column_index(own_knee_column(*ctx[idx[k]].r)) + 1
           << " w l " << line_style(k + 1) << " t "
           << gp_quote(ctx[idx[k]].label + ": " + (sim ? "simulated knee" : estimate_name(*ctx[idx[k]].r, false)) + " (deg)");
      gp << "\nset ylabel 'knee torque (N m)'\nplot ";
      bool any_torque = false;
      for (std::size_t k = 0; k < idx.size(); ++k) {
        const Eigen::Index tc = ctx[idx[k]].r->column_index("torque_nm");
        if (tc < 0) continue;
        gp << (any_torque ? ", " : "") << pl.file(ctx[idx[k]].series) << " u 1:" << tc + 1 << " w l " << line_style(k + 1)
           << " t " << gp_quote(ctx[idx[k]].label + ": torque (N m)");
        any_torque = true;
      }
      if (!any_torque) gp << "NaN notitle";
      // cycle-normalised means of the same, each run over its own cycles
      gp << "\nset xlabel 'gait cycle (%)'\nset xrange [0:100]\nset style fill transparent solid 0.15 noborder\n"
         << "set ylabel 'knee angle, mean +- sd (deg)'\nplot ";
      std::string tq = "NaN notitle";
      bool any_cycles = false, any_tq_cycles = false;
      for (std::size_t k = 0; k < idx.size(); ++k) {
        const RunCtx& c = ctx[idx[k]];
        if (c.cycles.empty()) continue;
        const std::string f = (out / "data" / (name + "_" + c.base + ".dat")).string();
        std::vector<std::string> cols = {truth_column(*c.r), own_knee_column(*c.r)};
        const bool has_tq = c.r->column_index("torque_nm") >= 0;
        if (has_tq) cols.push_back("torque_nm");
        write_profiles(f, *c.r, cols, c.cycles);
        if (!any_cycles)
          gp << pl.file(f) << " u 1:2 w l lw 3.5 lc rgb '#000000' t "
             << gp_quote("recorded knee (" + c.label + ", " + std::to_string(c.cycles.size()) + " cycles)");
        gp << ", " << pl.file(f) << " u 1:($4-$5):($4+$5) w filledcurves lc rgb '" << kColours[(k + 1) % kColours.size()]
           << "' notitle, " << pl.file(f) << " u 1:4 w l " << line_style(k + 1) << " t " << gp_quote(c.label);
        if (has_tq) {
          tq = std::string(any_tq_cycles ? tq + ", " : "") + pl.file(f) + " u 1:($6-$7):($6+$7) w filledcurves lc rgb '" +
               kColours[(k + 1) % kColours.size()] + "' notitle, " + pl.file(f) + " u 1:6 w l " + line_style(k + 1) +
               " t " + gp_quote(c.label);
          any_tq_cycles = true;
        }
        any_cycles = true;
      }
      if (!any_cycles) gp << "NaN notitle";
      gp << "\nset ylabel 'knee torque, mean +- sd (N m)'\nplot " << tq << "\nunset multiplot\n";
      html << "<h3>" << html_escape(order[g]) << "</h3>\n" << figure_html(pl.run(name, gp.str(), 1150, 820), "comparison " + order[g])
           << caption_block(std::string("Every run of this recording (fault-injection runs are compared with their "
                                        "fault-free run in their own section): the recorded knee (black) and ") +
                            (sim ? "the knee each controller made the simulated joint follow" :
                                   "each controller's estimate of the knee (its reference; for FSM the phase's "
                                   "equilibrium angle, a set point rather than an estimate)") +
                            ", and the torque each commanded. Bottom: each cycle (heel strike to heel strike of the "
                            "prosthetic side) resampled to 0..100 %; line = mean, band = +-1 sd.");
      ++drawn;
    }
    if (drawn == 0)
      html << "<p>No two runs share a recording (a comparison needs at least two controllers on the same trial or "
              "scenario).</p>\n";
  }

  // ---- summary across trials ---------------------------------------------------------------------------
  html << "<h2 id=\"summary\">Summary across trials</h2>\n";
  {
    std::map<std::string, std::vector<std::size_t>> by;
    for (std::size_t i = 0; i < ctx.size(); ++i)
      if (!ctx[i].fault_run) by[ctx[i].r->controller + " (" + ctx[i].r->kind + ")"].push_back(i);
    struct Col {
      const char* key;
      const char* head;
      int decimals;
      bool abs;
    };
    const Col cols[] = {{"knee_rmse_deg", "knee RMSE (deg)", 2, false},
                        {"knee_correlation", "knee r", 3, false},
                        {"peak_flexion_abs_error_deg", "|peak flexion error| (deg)", 2, false},
                        {"peak_timing_abs_error_pct", "|peak timing error| (% cycle)", 1, false},
                        {"max_abs_torque_nm", "max |torque| (N m)", 1, false}};
    html << "<table><tr><th>controller (kind)</th><th>runs</th><th>cycles</th>";
    for (const Col& c : cols) html << "<th>" << c.head << "<br><small>mean &plusmn; sd [min, max]</small></th>";
    html << "<th>steps with fault bits (%)<br><small>mean [min, max]</small></th></tr>\n";
    for (const auto& [name, idx] : by) {
      std::size_t ncyc = 0;
      for (std::size_t i : idx) ncyc += ctx[i].cycles.size();
      html << "<tr><td>" << html_escape(name) << "<br><small>";
      for (std::size_t k = 0; k < idx.size(); ++k) html << (k ? ", " : "") << html_escape(ctx[idx[k]].label);
      html << "</small></td><td class=\"n\">" << idx.size() << "</td><td class=\"n\">" << ncyc << "</td>";
      auto stats = [&](const std::vector<double>& v, int d, bool with_sd) {
        if (v.empty()) return std::string("n/a");
        double m = 0, lo = v[0], hi = v[0];
        for (double x : v) {
          m += x;
          lo = std::min(lo, x);
          hi = std::max(hi, x);
        }
        m /= static_cast<double>(v.size());
        double sd = 0;
        for (double x : v) sd += (x - m) * (x - m);
        sd = v.size() > 1 ? std::sqrt(sd / static_cast<double>(v.size() - 1)) : std::nan("");
        std::string s = fixed(m, d);
        if (with_sd && std::isfinite(sd)) s += " &plusmn; " + fixed(sd, d);
        if (v.size() > 1) s += "<br><small>[" + fixed(lo, d) + ", " + fixed(hi, d) + "]</small>";
        return s;
      };
      for (const Col& c : cols) {
        std::vector<double> v;
        for (std::size_t i : idx)
          if (auto it = ctx[i].r->metrics.find(c.key); it != ctx[i].r->metrics.end() && std::isfinite(it->second))
            v.push_back(c.abs ? std::abs(it->second) : it->second);
        html << "<td class=\"n\">" << stats(v, c.decimals, true)
             << (!v.empty() && v.size() < idx.size() ? "<br><small>(" + std::to_string(v.size()) + " of " +
                                                           std::to_string(idx.size()) + " runs)</small>"
                                                     : std::string())
             << "</td>";
      }
      std::vector<double> fv;
      for (std::size_t i : idx)
        if (ctx[i].faults.steps) fv.push_back(100.0 * static_cast<double>(ctx[i].faults.faulty) / static_cast<double>(ctx[i].faults.steps));
      html << "<td class=\"n\">" << stats(fv, 1, false) << "</td></tr>\n";
    }
    html << "</table>\n"
         << caption_block("Per controller and kind of run, over the runs of this report without injected faults: mean, "
                          "sd (over runs, n-1) and range of each run's figure. A replay's knee figures compare the "
                          "controller's estimate with the measured knee; a simulation's compare the simulated knee with "
                          "the recorded one. n/a: no run has the figure (e.g. no complete gait cycle).");
  }

  // ---- metrics table, grouped ----------------------------------------------------------------------------
  std::set<std::string> keys;
  for (const auto& [label, r] : runs)
    for (const auto& [k, v] : r.metrics) keys.insert(k);
  html << "<h2 id=\"metrics\">Metrics</h2>\n<table><tr><th>metric</th>";
  std::string csv = "metric";
  for (const auto& [label, r] : runs) {
    html << "<th>" << html_escape(label) << "</th>";
    csv += "," + csv_field(label);
  }
  html << "</tr>\n";
  csv += "\n";
  for (const std::string& k : keys) {
    csv += csv_field(k);
    for (const auto& [label, r] : runs) {
      auto it = r.metrics.find(k);
      csv += "," + (it == r.metrics.end() ? std::string() : full_precision(it->second));
    }
    csv += "\n";
  }
  for (int g = 0; g < kGroupCount; ++g) {
    std::vector<std::pair<std::string, MetricInfo>> rows;
    for (const std::string& k : keys) {
      MetricInfo mi = metric_info(k);
      if (mi.group == g && !mi.hidden) rows.emplace_back(k, mi);
    }
    if (rows.empty()) continue;
    html << "<tr class=\"g\"><td colspan=\"" << runs.size() + 1 << "\">" << kGroupNames[g] << "</td></tr>\n";
    for (const auto& [k, mi] : rows) {
      html << "<tr><td class=\"m\">" << html_escape(mi.label) << " <small><code>" << html_escape(k) << "</code></small></td>";
      const bool names = ends_with(k, "_faults_raised");  // a list of fault names: wraps
      for (const auto& [label, r] : runs) {
        auto it = r.metrics.find(k);
        html << "<td class=\"" << (names ? "t" : "n") << "\">"
             << (it == r.metrics.end() ? "" : html_escape(format_metric(k, it->second))) << "</td>";
      }
      html << "</tr>\n";
    }
  }
  html << "</table>\n"
       << caption_block("Tracking: the controller's reference (ref_*; raw_*: the mapping before the filter or limits) "
                        "vs the measured knee of a replay, or the simulated vs the recorded knee of a simulation, over "
                        "the whole run; cycle figures use the prosthetic side's heel strikes (docs/replay.md). The "
                        "per-bit fault counts are in the fault table below. Every metric at full precision: ")
       << "<p><a href=\"metrics.csv\">metrics.csv</a></p>\n";
  write_text((out / "metrics.csv").string(), csv);

  // ---- faults, by name -------------------------------------------------------------------------------------
  html << "<h2 id=\"faults\">Faults</h2>\n";
  {
    std::uint32_t seen = 0;
    for (const RunCtx& c : ctx) seen |= c.faults.seen;
    html << "<table><tr><th>fault bit</th>";
    for (const RunCtx& c : ctx) html << "<th>" << html_escape(c.label) << "</th>";
    html << "</tr>\n<tr><td>any fault bit</td>";
    for (const RunCtx& c : ctx)
      html << "<td class=\"n\">" << c.faults.faulty << " <small>("
           << fixed(c.faults.steps ? 100.0 * static_cast<double>(c.faults.faulty) / static_cast<double>(c.faults.steps) : 0, 1)
           << " %)</small></td>";
    html << "</tr>\n";
    for (int b = 0; b < kFaultBitCount; ++b) {
      if (!(seen & (1u << b))) continue;
      html << "<tr><td><code>" << fault_name(1u << b) << "</code> <small>(bit " << b << ")</small></td>";
      for (const RunCtx& c : ctx) {
        const std::uint64_t n = c.faults.count[static_cast<std::size_t>(b)];
        html << "<td class=\"n\">";
        if (n)
          html << n << " <small>(" << fixed(100.0 * static_cast<double>(n) / static_cast<double>(c.faults.steps), 1)
               << " %)</small>";
        html << "</td>";
      }
      html << "</tr>\n";
    }
    html << "<tr><td>injected faults</td>";
    for (const RunCtx& c : ctx) {
      html << "<td>";
      for (const auto& n : c.r->notes)
        if (starts_with(n, "fault ")) html << html_escape(n) << "<br>";
      html << "</td>";
    }
    html << "</tr>\n</table>\n"
         << caption_block("Steps (control samples) in which each fault bit was raised, from the runs' fault columns "
                          "(a step can raise several bits); the names are the core's (include/tandem/core/types.hpp). "
                          "not_ready is a status, not a failure: the estimator has not yet seen what it needs. The "
                          "per-run time series show when each bit fired.");
  }

  // ---- Table III -------------------------------------------------------------------------------------------
  bool any_speed = false, any_mlcm = false;
  for (const auto& [label, r] : runs) {
    any_speed = any_speed || r.metrics.count("speed_error_mean_abs_ms");
    any_mlcm = any_mlcm || r.controller == "mlcm";
  }
  if (any_mlcm) html << "<h2>Speed estimation error (MLCM Table III style)</h2>\n";
  if (any_speed) {
    html << "<table><tr><th>run</th><th>actual speed (km/h)</th><th>estimated, mean (km/h)</th>"
            "<th>|error| mean &plusmn; sd (km/h)</th><th>estimates</th></tr>\n";
    for (const auto& [label, r] : runs) {
      if (!r.metrics.count("speed_error_mean_abs_ms")) continue;
      const auto& m = r.metrics;
      html << "<tr><td>" << html_escape(label) << "</td><td class=\"n\">" << fixed(3.6 * m.at("reference_speed_ms"), 2)
           << "</td><td class=\"n\">" << fixed(3.6 * m.at("speed_estimate_mean_ms"), 2) << "</td><td class=\"n\">"
           << fixed(3.6 * m.at("speed_error_mean_abs_ms"), 2) << " &plusmn; " << fixed(3.6 * m.at("speed_error_sd_abs_ms"), 2)
           << "</td><td class=\"n\">" << fixed(m.at("speed_estimates"), 0) << "</td></tr>\n";
    }
    html << "</table>\n"
         << caption_block("The estimate is the controller's speed (Eq. 10-12) at each detected heel strike after the "
                          "first (the first still holds the start-up values). Paper 2, Table III: 4 subjects on a "
                          "treadmill at 1.8-4.5 km/h, the thigh inclination from an IMU, errors 0.03-0.65 km/h. Here: "
                          "the recordings listed, their own reference speed (given, or the slope of pelvis_tx), "
                          "a few strides each, the parameter file's leg length (not necessarily the subject's).");
  } else if (any_mlcm) {
    html << "<p>No MLCM run has both a reference speed and a speed estimate (no progression in the data, or no "
            "cycle closed).</p>\n";
  }

  // ---- per run ----------------------------------------------------------------------------------------------
  for (std::size_t ri = 0; ri < ctx.size(); ++ri) {
    const RunCtx& c = ctx[ri];
    const std::string& label = c.label;
    const io::RunRecord& r = *c.r;
    const std::string& base = c.base;
    const RunCtx* partner = c.partner >= 0 ? &ctx[static_cast<std::size_t>(c.partner)] : nullptr;
    html << "<h2 id=\"" << safe_name(label) << "\">" << html_escape(label) << ": " << html_escape(r.controller) << " "
         << html_escape(r.kind) << "</h2>\n<p>Parameters <b>" << html_escape(r.params_name) << "</b> (<code>"
         << html_escape(r.params_path) << "</code>, FNV-1a <code>" << html_escape(r.params_hash) << "</code>); input <code>"
         << html_escape(r.input) << "</code>; command <code>" << html_escape(r.command) << "</code></p>\n";
    if (!r.files.empty()) {
      html << "<p>Files read:</p><ul>";
      for (const io::UsedFile& u : r.files)
        html << "<li>" << html_escape(u.role) << " <code>" << html_escape(u.path) << "</code> (FNV-1a <code>"
             << html_escape(u.hash) << "</code>)</li>";
      html << "</ul>\n";
    }
    if (!r.notes.empty()) {
      html << "<ul>";
      for (const auto& n : r.notes) html << "<li>" << html_escape(n) << "</li>";
      html << "</ul>\n";
    }
    const char side = cycle_side(r);
    const Eigen::VectorXd t = r.column("t_s");

    // time series: one panel per quantity with curves, the fault bits last
    std::vector<int> panels;
    for (const Curve& k : c.curves)
      if (panels.empty() || panels.back() != k.panel) panels.push_back(k.panel);
    std::vector<int> bits;
    for (int b = 0; b < kFaultBitCount; ++b)
      if (c.faults.seen & (1u << b)) bits.push_back(b);
    const std::size_t npanels = panels.size() + (bits.empty() ? 0 : 1);
    if (npanels > 0 && t.size() > 1) {
      std::ostringstream gp;
      gp << "set datafile missing 'n/a'\nset multiplot layout " << npanels << ",1 title "
         << gp_quote(label + ": " + r.controller + " " + r.kind) << "\nset grid\nset key outside right top\n"
         << "set lmargin at screen 0.16\nset rmargin at screen 0.62\nset xrange [" << fmt(t(0), 9) << ":"
         << fmt(t(t.size() - 1), 9) << "]\n";
      for (std::size_t w = 0; w < c.windows.size(); ++w)
        gp << "set object " << w + 1 << " rect from " << fmt(c.windows[w].first, 9) << ", graph 0 to "
           << fmt(c.windows[w].second, 9) << ", graph 1 behind fc rgb '#f6c6c6' fs solid 1.0 noborder\n";
      bool any_hs = false;
      for (const auto& e : r.events)
        if (e.side == side && e.kind == "heel_strike") {
          gp << "set arrow from " << fmt(e.t, 9) << ", graph 0 to " << fmt(e.t, 9) << ", graph 1 nohead dt 2 lc rgb '#999999'\n";
          any_hs = true;
        }
      for (std::size_t p = 0; p < panels.size(); ++p) {
        const int pn = panels[p];
        std::vector<const Curve*> cs;
        for (const Curve& k : c.curves)
          if (k.panel == pn) cs.push_back(&k);
        gp << "set ylabel " << gp_quote(std::string(kPanels[pn].axis) + " (" + kPanels[pn].unit + ")") << "\n";
        gp << (p + 1 == npanels ? "set xlabel 't (s)'\n" : "unset xlabel\n");
        bool y2 = false;
        for (const Curve* k : cs)
          if (k->y2) {
            gp << "set y2tics\nset ytics nomirror\nset y2label " << gp_quote(k->name + " (" + k->unit + ")") << "\n";
            y2 = true;
          }
        gp << "plot ";
        std::string sep;
        // the fault-free run of the same controller underneath, in grey
        if (partner && (pn == kKnee || pn == kTorque)) {
          const std::string col = pn == kKnee ? "knee_measured_deg" : "torque_nm";
          const Eigen::Index pc = partner->r->column_index(col);
          if (pc >= 0) {
            gp << pl.file(partner->series) << " u 1:" << pc + 1 << " w l lw 4 lc rgb '#bbbbbb' t "
               << gp_quote("fault-free run " + partner->label + ": " + describe(col, *partner->r).legend());
            sep = ", ";
          }
        }
        for (std::size_t k = 0; k < cs.size(); ++k) {
          gp << sep << pl.file(c.series) << " u 1:" << r.column_index(cs[k]->col) + 1 << (cs[k]->y2 ? " axes x1y2" : "")
             << " w l " << line_style(k) << " t " << gp_quote(cs[k]->legend());
          sep = ", ";
        }
        if (p == 0 && !c.windows.empty()) gp << ", keyentry w boxes fs solid 1.0 lc rgb '#f6c6c6' t 'fault injected'";
        if (p == 0 && any_hs) gp << ", keyentry w l dt 2 lc rgb '#999999' t 'heel strike (prosthetic side)'";
        gp << "\n";
        if (y2) gp << "unset y2tics\nunset y2label\nset ytics mirror\n";
      }
      if (!bits.empty()) {
        const Eigen::Index fc = r.column_index("faults") + 1;
        gp << "set ylabel 'fault bits raised'\nset xlabel 't (s)'\nset yrange [0.5:" << bits.size() + 0.5 << "]\nset ytics (";
        for (std::size_t k = 0; k < bits.size(); ++k)
          gp << (k ? ", " : "") << gp_quote(fault_name(1u << bits[k])) << " " << k + 1;
        gp << ") font ',9'\nset grid noytics\nplot ";
        for (std::size_t k = 0; k < bits.size(); ++k)
          gp << (k ? ", " : "") << pl.file(c.series) << " u 1:((int($" << fc << ") & " << (1u << bits[k]) << ") != 0 ? "
             << k + 1 << " : 1/0) w p pt 5 ps 0.35 lc rgb '" << kColours[k % kColours.size()] << "' notitle";
        gp << "\n";
      }
      gp << "unset multiplot\n";
      const int h = 60 + 200 * static_cast<int>(panels.size()) + (bits.empty() ? 0 : 60 + 22 * static_cast<int>(bits.size()));
      const std::string rel = pl.run(base + "_timeseries", gp.str(), 1150, h);
      std::string cap = data_setting(r, c.cycles.size()) + " Dashed lines: heel strikes of the prosthetic side.";
      if (!c.windows.empty()) cap += " Shaded: the injected fault's window.";
      if (partner) cap += " Grey: the fault-free run " + partner->label + " (same controller, parameters and input).";
      if (!bits.empty()) cap += " Bottom panel: the steps in which each fault bit was raised.";
      cap += " Panels only for the quantities this controller has.";
      html << "<h3>Time series</h3>\n" << figure_html(rel, label + " time series") << caption_block(cap);
    }

    // gait-cycle-normalised mean +- sd: knee angle, knee velocity, torque (CLME Fig. 2 style)
    std::vector<int> cpanels;
    for (int pn : {kKnee, kKneeVel, kTorque})
      if (std::find(panels.begin(), panels.end(), pn) != panels.end()) cpanels.push_back(pn);
    if (!c.cycles.empty() && !cpanels.empty()) {
      std::ostringstream gp;
      gp << "set datafile missing 'n/a'\nset multiplot layout 1," << cpanels.size() << " title "
         << gp_quote(label + ": mean +- sd over " + std::to_string(c.cycles.size()) + " gait cycles") << "\nset grid\n"
         << "set xlabel 'gait cycle (%)'\nset xrange [0:100]\nset key below vertical maxcols 1 font \',9\' samplen 2\nset style fill transparent solid 0.2 noborder\n";
      for (std::size_t g = 0; g < cpanels.size(); ++g) {
        std::vector<std::string> cols, legends;
        for (const Curve& k : c.curves)
          if (k.panel == cpanels[g] && !k.y2) {
            cols.push_back(k.col);
            legends.push_back(k.legend());
          }
        const std::string cdat = (out / "data" / (base + "_cycles" + std::to_string(g) + ".dat")).string();
        write_profiles(cdat, r, cols, c.cycles);
        gp << "set ylabel " << gp_quote(std::string(kPanels[cpanels[g]].title) + " (" + kPanels[cpanels[g]].unit + ")")
           << "\nplot " << profile_plot(pl.file(cdat), legends) << "\n";
      }
      gp << "unset multiplot\n";
      const std::string rel = pl.run(base + "_cycles", gp.str(), 1150, 470);
      std::string cap = data_setting(r, c.cycles.size()) + " Each cycle (heel strike to heel strike of the prosthetic "
                        "side) resampled to 0..100 %; line = mean, band = +-1 sd; right: the torque over the gait cycle.";
      if (r.controller == "clme")
        cap += " CLME Fig. 2 (paper 1): measured knee vs the raw regression of Eq. 1 and the Kalman estimate. Paper: "
               "its own non-impaired subject, goniometer-gyroscope units, treadmill 3 km/h, the mapping fitted on that "
               "subject's data. Here: another subject, motion capture, overground or treadmill as the input says, "
               "velocities differentiated offline; with the paper's preset the velocity offset k is biased on other "
               "subjects (docs/clme.md).";
      else if (r.controller == "mlcm")
        cap += " MLCM: the mapped knee (Eq. 1-3 on the lagged hip) and the reference after the safe-state blend and "
               "limits.";
      else if (r.controller == "fsm")
        cap += " FSM: its reference is the phase's equilibrium angle (an impedance set point, not an estimate).";
      html << "<h3>Gait-cycle-normalised</h3>\n" << figure_html(rel, label + " cycles") << caption_block(cap);
    }

    // estimated vs measured (identity line) and the angle-torque loop
    const std::string truth = truth_column(r);
    std::vector<const Curve*> ys;
    for (const Curve& k : c.curves)
      if (k.panel == kKnee && k.col != truth && std::find(k.same_as.begin(), k.same_as.end(), truth) == k.same_as.end())
        ys.push_back(&k);
    const bool loop = r.column_index("knee_measured_deg") >= 0 && r.column_index("torque_nm") >= 0;
    if (!truth.empty() && (!ys.empty() || loop)) {
      std::ostringstream gp;
      const Eigen::VectorXd tv = r.column(truth);
      double lo = INFINITY, hi = -INFINITY;
      auto span = [&](const Eigen::VectorXd& x) {
        for (Eigen::Index i = 0; i < x.size(); ++i)
          if (std::isfinite(x(i))) {
            lo = std::min(lo, x(i));
            hi = std::max(hi, x(i));
          }
      };
      span(tv);
      for (const Curve* y : ys) span(r.column(y->col));
      const int nfig = (ys.empty() ? 0 : 1) + (loop ? 1 : 0);
      gp << "set datafile missing 'n/a'\nset multiplot layout 1," << nfig << " title "
         << gp_quote(label + ": knee estimate vs recorded knee, and the knee angle-torque loop") << "\nset grid\nset key below vertical maxcols 1 font \',9\' samplen 2\n";
      std::string cap;
      if (!ys.empty() && std::isfinite(lo)) {
        const double pad = 0.05 * (hi - lo) + 0.5;
        gp << "set key inside top left opaque box font ',9' samplen 2\nset size ratio -1\nset xrange [" << fmt(lo - pad, 6) << ":" << fmt(hi + pad, 6) << "]\nset yrange ["
           << fmt(lo - pad, 6) << ":" << fmt(hi + pad, 6) << "]\nset xlabel "
           << gp_quote(describe(truth, r).name + " (deg)") << "\nset ylabel " << gp_quote(r.kind == "sim" ? "knee (deg)" : "estimate (deg)")
           << "\nplot x w l dt 2 lw 1.5 lc rgb '#000000' t 'identity (y = x)'";
        for (std::size_t k = 0; k < ys.size(); ++k) {
          const auto [e, rr] = rmse_r(r.column(ys[k]->col), tv);
          gp << ", " << pl.file(c.series) << " u " << r.column_index(truth) + 1 << ":" << r.column_index(ys[k]->col) + 1
             << " w p pt " << 7 - 2 * static_cast<int>(k % 2) << " ps 0.45 lc rgb '" << kColours[k % kColours.size()] << "' t "
             << gp_quote(ys[k]->legend() + ":") << ", keyentry w l lc rgb '#ffffff' t "
             << gp_quote("RMSE " + fixed(e, 1) + " deg, r = " + fixed(rr, 3));
        }
        gp << "\nset size noratio\nset autoscale xy\nset key below vertical maxcols 1 font \',9\' samplen 2 noopaque nobox\n";
        cap += "Left: every sample of the run, y = x where the estimate equals the recorded knee; RMSE and r over the "
               "whole run. ";
      }
      if (loop) {
        const std::string ldat = (out / "data" / (base + "_loop.dat")).string();
        gp << "set xlabel " << gp_quote(describe("knee_measured_deg", r).name + " angle (deg)")
           << "\nset ylabel 'knee torque (N m)'\n";
        if (!c.cycles.empty()) {
          write_profiles(ldat, r, {"knee_measured_deg", "torque_nm"}, c.cycles);
          gp << "plot " << pl.file(c.series) << " u " << r.column_index("knee_measured_deg") + 1 << ":"
             << r.column_index("torque_nm") + 1 << " w l lw 0.6 lc rgb '#cccccc' t 'every sample', " << pl.file(ldat)
             << " u 2:4 w l lw 2.5 lc rgb '#1f77b4' t " << gp_quote("mean cycle (" + std::to_string(c.cycles.size()) + " cycles)")
             << ", " << pl.file(ldat) << " every ::0::0 u 2:4 w p pt 7 ps 1.6 lc rgb '#d62728' t 'heel strike (0 %)', "
             << pl.file(ldat) << " every ::60::60 u 2:4 w p pt 9 ps 1.6 lc rgb '#2ca02c' t '60 % of the cycle'\n";
          cap += "Right: the knee torque against the knee angle over the mean gait cycle (the loop's direction: heel "
                 "strike, red, to 60 %, green), every sample in grey.";
        } else {
          gp << "plot " << pl.file(c.series) << " u " << r.column_index("knee_measured_deg") + 1 << ":"
             << r.column_index("torque_nm") + 1 << " w l lw 1.5 lc rgb '#1f77b4' t 'every sample (no complete cycle)'\n";
          cap += "Right: the knee torque against the knee angle, every sample (no complete gait cycle for a mean).";
        }
      }
      gp << "unset multiplot\n";
      if (r.controller == "fsm") cap += " FSM: the reference is an equilibrium angle, not an estimate of the knee.";
      if (r.kind == "replay") cap += " The replay is open loop: the torque is what the controller would command to a knee that is where the person's knee was.";
      html << "<h3>Estimate vs recorded knee; angle-torque loop</h3>\n"
           << figure_html(pl.run(base + "_scatter_loop", gp.str(), nfig == 2 ? 1150 : 640, 600), label + " scatter and loop")
           << caption_block(cap);
    }

    // MLCM Fig. 4: lag curve and thigh-knee diagrams (MLCM runs only)
    if (r.controller == "mlcm" && !c.cycles.empty() && r.column_index("thigh_deg") >= 0 && r.column_index("knee_measured_deg") >= 0) {
      const int n = 100;  // points per cycle, 0 .. 99 % (periodic)
      const CycleProfile hp = cycle_profile(t, r.column("thigh_deg"), c.cycles, n + 1);
      const CycleProfile kp = cycle_profile(t, r.column("knee_measured_deg"), c.cycles, n + 1);
      const double d2r = kPi<double> / 180.0;
      fit::MlcmGroup g;
      g.cycles = hp.cycles;
      g.hip_rad.resize(static_cast<Eigen::Index>(n) * hp.cycles);
      g.knee_rad.resize(g.hip_rad.size());
      double period = 0;
      for (int cc = 0; cc < hp.cycles; ++cc) {
        g.hip_rad.segment(static_cast<Eigen::Index>(cc) * n, n) = hp.rows.row(cc).head(n).transpose() * d2r;
        g.knee_rad.segment(static_cast<Eigen::Index>(cc) * n, n) = kp.rows.row(cc).head(n).transpose() * d2r;
        period += c.cycles[static_cast<std::size_t>(cc)].second - c.cycles[static_cast<std::size_t>(cc)].first;
      }
      period /= hp.cycles;
      g.period_s = period;
      g.speed_ms = 1;
      g.label = label;
      try {
        const fit::MlcmRanges ranges{};
        const fit::MlcmLagSearch ls = fit::search_lag(g, ranges, 1);
        const std::string ldat = (out / "data" / (base + "_lag.dat")).string();
        std::string s = "# lag_s lag_pct correlation\n";
        double rmin = 1;
        for (Eigen::Index cc = 0; cc < ls.correlation_curve.size(); ++cc) {
          s += fmt(static_cast<double>(cc) * period / n, 6) + " " + fmt(static_cast<double>(cc), 6) + " " +
               fmt(ls.correlation_curve(cc), 9) + "\n";
          if (std::isfinite(ls.correlation_curve(cc))) rmin = std::min(rmin, ls.correlation_curve(cc));
        }
        write_text(ldat, s);
        const Eigen::VectorXd hmean = hp.mean.head(n), kmean = kp.mean.head(n);
        const Eigen::VectorXd hlag = fit::lagged_cyclic(hmean, ls.lag_samples);
        const std::string hdat = (out / "data" / (base + "_hipknee.dat")).string();
        s = "# thigh_deg thigh_lagged_deg knee_deg\n";
        for (int k = 0; k <= n; ++k) {
          const int kk = k % n;  // close the loop
          s += fmt(hmean(kk), 9) + " " + fmt(hlag(kk), 9) + " " + fmt(kmean(kk), 9) + "\n";
        }
        write_text(hdat, s);
        double used = std::nan("");
        if (r.column_index("lag_s") >= 0) used = r.column("lag_s").tail(std::max<Eigen::Index>(1, t.size() / 2)).mean();
        const double ylo = std::max(-1.0, rmin - 0.05), yhi = 1.0;
        const std::string hip = hip_input_name(r);
        // the fitted quadratic in degrees: knee_n = c0 + c1 h_n + c2 h_n^2 on Table II's normalisation
        const double hmin = ranges.hip_min / d2r, hmax = ranges.hip_max / d2r, kmin = ranges.knee_min / d2r,
                     kmax = ranges.knee_max / d2r;
        std::ostringstream gp;
        gp << "set datafile missing 'n/a'\nset multiplot layout 1,3 title " << gp_quote(label + ": MLCM Fig. 4 (motion lag)")
           << "\nset grid\nset key below vertical maxcols 1 font \',9\' samplen 2\n"
           << "set xlabel 'candidate lag (s)'\nset ylabel 'correlation r (fitted vs measured knee)'\nset yrange ["
           << fmt(ylo, 4) << ":" << fmt(yhi, 4) << "]\n$best << EOD\n" << fmt(ls.lag_s, 6) << " " << fmt(ylo, 4) << "\n"
           << fmt(ls.lag_s, 6) << " " << fmt(yhi, 4) << "\nEOD\n";
        if (std::isfinite(used)) gp << "$used << EOD\n" << fmt(used, 6) << " " << fmt(ylo, 4) << "\n" << fmt(used, 6) << " " << fmt(yhi, 4) << "\nEOD\n";
        gp << "plot " << pl.file(ldat) << " u 1:3 w l lw 2 lc rgb '#1f77b4' t 'r at each candidate lag', $best u 1:2 w l dt 2 "
           << "lw 2 lc rgb '#d62728' t " << gp_quote("best lag " + fixed(ls.lag_s, 3) + " s (r = " + fixed(ls.correlation, 3) + ")");
        if (std::isfinite(used))
          gp << ", $used u 1:2 w l dt 3 lw 2 lc rgb '#2ca02c' t " << gp_quote("lag the controller used, " + fixed(used, 3) + " s");
        gp << "\nset autoscale y\nset xlabel " << gp_quote(hip + " (deg)") << "\nset ylabel 'knee angle (deg)'\n"
           << "plot " << pl.file(hdat) << " u 1:3 w lp pt 7 ps 0.4 lc rgb '#7f7f7f' t 'mean cycle, no lag'\n"
           << "set key inside top right opaque box\nset xlabel " << gp_quote((starts_with(hip, "prosthetic-side ") ? hip.substr(16) : hip) + ", lagged " + fixed(ls.lag_s, 3) + " s (deg)") << "\n"
           << "hn(x) = (x - (" << fmt(hmin, 9) << ")) * 2.0 / (" << fmt(hmax - hmin, 9) << ") - 1\n"
           << "q(x) = (" << fmt(ls.coeffs[0], 12) << " + " << fmt(ls.coeffs[1], 12) << " * hn(x) + " << fmt(ls.coeffs[2], 12)
           << " * hn(x)**2 + 1) * " << fmt(0.5 * (kmax - kmin), 9) << " + (" << fmt(kmin, 9) << ")\n"
           << "set xrange [" << fmt(hlag.minCoeff() - 1, 6) << ":" << fmt(hlag.maxCoeff() + 1, 6) << "]\nset samples 200\n"
           << "plot " << pl.file(hdat) << " u 2:3 w p pt 7 ps 0.5 lc rgb '#1f77b4' t 'mean cycle, lagged', q(x) w l lw 2.5 "
           << "lc rgb '#d62728' t 'fitted quadratic knee(lagged thigh)'\nunset multiplot\n";
        const std::string rel = pl.run(base + "_fig4", gp.str(), 1150, 500);
        html << "<h3>Motion lag (MLCM Fig. 4)</h3>\n" << figure_html(rel, label + " Fig. 4")
             << caption_block(data_setting(r, c.cycles.size()) + " Computed by the report from the series (the MLCM hip "
                              "input " + hip + " and the measured knee): the cycles resampled to 100 points each and "
                              "concatenated; for every candidate lag 0..T the thigh angle is shifted back cyclically and "
                              "the best quadratic knee(thigh) (Eq. 1 at fixed speed, normalised with Table II's ranges) is "
                              "fitted (fit::search_lag); best lag " + fixed(ls.lag_s, 3) + " s = " +
                              fixed(100 * ls.lag_s / period, 1) + " % of T = " + fixed(period, 3) + " s, r = " +
                              fixed(ls.correlation, 3) + (std::isfinite(used) ? "; the lag the controller used (mean of "
                              "lag_s over the second half of the run) " + fixed(used, 3) + " s" : std::string()) +
                              ". Right: the mean cycle against the lagged thigh angle and the fitted quadratic. Paper 2: "
                              "groups averaged over >= 20 cycles per speed and stride mode, thigh inclination from an "
                              "IMU, treadmill; here a few cycles of one recording, the hip input as the notes above say.");
      } catch (const std::exception& e) {
        res.warnings.push_back(label + ": Fig. 4 not computed: " + e.what());
      }
    }
  }
  if (!res.warnings.empty()) {
    html << "<h2>Warnings</h2>\n<ul>";
    for (const auto& w : res.warnings) html << "<li>" << html_escape(w) << "</li>";
    html << "</ul>\n";
  }
  html << "<p class=\"cap\">Figures: gnuplot, terminal " << html_escape(res.terminal.empty() ? "none" : res.terminal)
       << ". Data files and scripts: data/ (<code>gnuplot data/NAME.gp</code> redraws fig/NAME from any directory).</p>\n"
          "</body></html>\n";
  res.html = (out / "index.html").string();
  write_text(res.html, html.str());
  return res;
}

}  // namespace tandem::eval
