#include "tandem/io/params_supervisor.hpp"

#include <cmath>
#include <set>

#include "json_fields.hpp"

namespace tandem::io {

using detail::Field;
using detail::json;

namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

// A number field with its conversion to SI and its physical range (in the file's unit, which the
// key names): a value outside it is an error naming the field, the value and the range.
struct NumField {
  const char* key;
  double factor;  // file unit -> SI
  Range range;
};

template <typename S>
LoadedSupervisor<S> from_json(const json& j, const std::string& name) {
  const Field root(j, name, "");
  if (!j.is_object()) root.fail("a JSON object at the top level");
  if (root.has("tandem_params") && root["tandem_params"].integer() != 1) root["tandem_params"].fail("schema version 1");
  const Field sv = root["supervisor"];
  if (!sv.value().is_object()) sv.fail("an object");
  LoadedSupervisor<S> out;
  SupervisorParams<S>& p = out.params;

  struct Binding {
    NumField f;
    S* target;
  };
  using R = Range;
  const Binding nums[] = {
      {{"gear_ratio", 1.0, R::closed(-1000, 1000, "")}, &p.gear_ratio},
      {{"torque_constant_nm_per_a", 1.0, R::positive(10, "N m/A")}, &p.torque_constant},
      {{"current_continuous_a", 1.0, R::positive(500, "A")}, &p.current_continuous},
      {{"current_peak_a", 1.0, R::positive(1000, "A")}, &p.current_peak},
      {{"thermal_tau_s", 1.0, R::positive(3600, "s")}, &p.thermal_tau},
      {{"thermal_release", 1.0, R::positive(1, "")}, &p.thermal_release},
      {{"angle_min_deg", kDeg, R::closed(-180, 180, "deg")}, &p.angle_min},
      {{"angle_max_deg", kDeg, R::closed(-180, 180, "deg")}, &p.angle_max},
      {{"soft_zone_deg", kDeg, R::positive(90, "deg")}, &p.soft_zone},
      {{"soft_stiffness_nm_per_deg", 1.0 / kDeg, R::non_negative(100, "N m/deg")}, &p.soft_stiffness},
      {{"soft_damping_nm_s_per_deg", 1.0 / kDeg, R::non_negative(10, "N m s/deg")}, &p.soft_damping},
      {{"velocity_limit_deg_s", kDeg, R::positive(5000, "deg/s")}, &p.velocity_limit},
      {{"velocity_damping_nm_s_per_deg", 1.0 / kDeg, R::non_negative(10, "N m s/deg")}, &p.velocity_damping},
      {{"torque_limit_nm", 1.0, R::positive(500, "N m")}, &p.torque_limit},
      {{"torque_rate_limit_nm_s", 1.0, R::positive(1e6, "N m/s")}, &p.torque_rate_limit},
      {{"angle_margin_deg", kDeg, R::non_negative(90, "deg")}, &p.angle_margin},
      {{"velocity_plausible_deg_s", kDeg, R::positive(1e4, "deg/s")}, &p.velocity_plausible},
      {{"accel_plausible_deg_s2", kDeg, R::positive(1e7, "deg/s^2")}, &p.accel_plausible},
      {{"angle_jump_tolerance_deg", kDeg, R::non_negative(360, "deg")}, &p.angle_jump_tolerance},
      {{"velocity_jump_tolerance_deg_s", kDeg, R::non_negative(1e4, "deg/s")}, &p.velocity_jump_tolerance},
      {{"frozen_time_s", 1.0, R::positive(60, "s")}, &p.frozen_time},
      {{"frozen_velocity_deg_s", kDeg, R::positive(1e4, "deg/s")}, &p.frozen_velocity},
      {{"nominal_dt_s", 1.0, R::closed(5e-5, 0.1, "s")}, &p.nominal_dt},
      {{"stale_periods", 1.0, R::closed(1.5, 100, "")}, &p.stale_periods},
      {{"fault_latch_time_s", 1.0, R::non_negative(10, "s")}, &p.fault_latch_time},
      {{"safe_damping_nm_s_per_deg", 1.0 / kDeg, R::non_negative(10, "N m s/deg")}, &p.safe_damping},
      {{"hold_stiffness_nm_per_deg", 1.0 / kDeg, R::non_negative(100, "N m/deg")}, &p.hold_stiffness},
      {{"hold_damping_nm_s_per_deg", 1.0 / kDeg, R::non_negative(10, "N m s/deg")}, &p.hold_damping},
      {{"safe_torque_limit_nm", 1.0, R::non_negative(500, "N m")}, &p.safe_torque_limit},
      {{"soft_start_time_s", 1.0, R::non_negative(60, "s")}, &p.soft_start_time},
      {{"fade_out_time_s", 1.0, R::non_negative(60, "s")}, &p.fade_out_time},
  };
  std::set<std::string> known = {"safe_state", "estop_action", "fallback", "comment"};
  for (const Binding& b : nums) {
    known.insert(b.f.key);
    if (!sv.has(b.f.key)) continue;
    *b.target = S(sv[b.f.key].num(b.f.range) * b.f.factor);
  }
  for (auto it = sv.value().begin(); it != sv.value().end(); ++it)
    if (!known.count(it.key())) sv[it.key()].fail_msg("unknown field (check the spelling and the unit suffix)");

  if (sv.has("safe_state")) {
    const std::string s = sv["safe_state"].str();
    if (s == "damping")
      p.safe_state = SafeState::kDamping;
    else if (s == "zero_torque")
      p.safe_state = SafeState::kZeroTorque;
    else if (s == "hold")
      p.safe_state = SafeState::kHold;
    else
      sv["safe_state"].fail("\"damping\", \"zero_torque\" or \"hold\"");
  }
  if (sv.has("estop_action")) {
    const std::string s = sv["estop_action"].str();
    if (s == "zero_torque")
      p.estop_action = EstopAction::kZeroTorque;
    else if (s == "safe_state")
      p.estop_action = EstopAction::kSafeState;
    else
      sv["estop_action"].fail("\"zero_torque\" or \"safe_state\"");
  }

  FallbackParams<S>& fp = out.fallback;
  if (sv.has("fallback")) {
    const Field fb = sv["fallback"];
    if (!fb.value().is_object()) fb.fail("an object");
    const std::set<std::string> fknown = {"fallback_time_s", "transition_rate_nm_s", "hot_standby", "input_faults"};
    for (auto it = fb.value().begin(); it != fb.value().end(); ++it)
      if (!fknown.count(it.key())) fb[it.key()].fail_msg("unknown field (check the spelling and the unit suffix)");
    if (fb.has("fallback_time_s")) fp.fallback_time = S(fb["fallback_time_s"].num(Range::non_negative(10, "s")));
    if (fb.has("transition_rate_nm_s"))
      fp.transition_rate = S(fb["transition_rate_nm_s"].num(Range::positive(1e6, "N m/s")));
    if (fb.has("hot_standby")) {
      const Field h = fb["hot_standby"];
      if (!h.value().is_boolean()) h.fail("true or false");
      fp.hot_standby = h.value().get<bool>();
    }
    if (fb.has("input_faults")) {
      const Field list = fb["input_faults"];
      const std::size_t n = list.size();
      if (n == 0) list.fail("at least one fault name");
      std::uint32_t mask = 0;
      for (std::size_t i = 0; i < n; ++i) {
        const std::string nm = list.at(i).str();
        std::uint32_t bit = 0;
        for (int b = 0; b < kFaultBitCount; ++b)
          if (nm == fault_name(1u << b)) bit = 1u << b;
        if (bit == 0) list.at(i).fail("a fault name such as \"non_finite_input\" or \"stale_input\"");
        mask |= bit;
      }
      fp.input_fault_mask = mask;
    }
  }

  Status st = p.validate();
  if (!st.ok()) throw ParamError(name + ": field supervisor: " + st.error + " (after conversion to SI)");
  st = fp.validate();
  if (!st.ok()) throw ParamError(name + ": field supervisor: " + st.error);
  return out;
}

}  // namespace

template <typename S>
LoadedSupervisor<S> load_supervisor(const std::string& path) {
  return from_json<S>(detail::parse_json_file(path), path);
}

template <typename S>
LoadedSupervisor<S> parse_supervisor(const std::string& json_text, const std::string& name) {
  return from_json<S>(detail::parse_json_text(json_text, name), name);
}

template LoadedSupervisor<float> load_supervisor<float>(const std::string&);
template LoadedSupervisor<double> load_supervisor<double>(const std::string&);
template LoadedSupervisor<float> parse_supervisor<float>(const std::string&, const std::string&);
template LoadedSupervisor<double> parse_supervisor<double>(const std::string&, const std::string&);

}  // namespace tandem::io
