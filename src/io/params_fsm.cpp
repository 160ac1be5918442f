// Loader of "method": "fsm" parameter files (docs/fsm.md).
#include "tandem/io/params_fsm.hpp"

#include <initializer_list>

#include "json_fields.hpp"

namespace tandem::io {

using detail::Field;
using detail::json;
using detail::only_keys;

namespace {

constexpr const char* kPhaseKeys[kFsmPhaseCount] = {"early_stance", "late_stance", "swing_flexion", "swing_extension"};

}  // namespace

template <typename S>
LoadedFsm<S> load_fsm(const std::string& path) {
  const detail::ParamFile file = detail::open_param_file(path, "fsm");
  const Field root(file.root, path, "");
  LoadedFsm<S> out;
  out.info = file.info;
  only_keys(root, {"tandem_params", "method", "name", "source", "activity", "hip_angle_def", "prosthetic_side", "control_rate",
                   "control_rate_range", "notes", "units", "phases", "transitions", "load_cell", "limits", "controller"});
  if (root.has("notes")) (void)root["notes"].str();

  const Field units = root["units"];
  only_keys(units, {"angle", "time", "force"});
  const std::string ang_unit = units["angle"].str();
  const double ang = angle_to_rad(parse_angle_unit(ang_unit, path + ": field units.angle"));
  // physical ranges are given in deg (N m/deg, ...) and converted to the file's angle unit
  const double deg = kPi<double> / 180.0;
  auto angles = [&](Range r, const std::string& per = "") { return r.in_unit(ang / deg, ang_unit + per); };
  auto per_angle = [&](Range r, const std::string& num) { return r.in_unit(deg / ang, num + "/" + ang_unit); };
  const Range angle_r = angles(Range::closed(-360, 360, "deg"));
  const Range velocity_r = angles(Range::closed(-1e4, 1e4, "deg"), "/s");
  const Range load_r = Range::closed(-1e5, 1e5, "N");
  const std::string time_unit = units["time"].str();
  if (time_unit != "s") units["time"].fail("\"s\"");
  const std::string force_unit = units["force"].str();
  if (force_unit != "N") units["force"].fail("\"N\"");

  FsmParams<S>& p = out.params;

  // Limits first (the core checks equilibria and thresholds against them).
  if (root.has("limits")) {
    const Field lim = root["limits"];
    only_keys(lim, {"angle_min", "angle_max", "velocity_abs_max", "max_dt"});
    if (lim.has("angle_min")) p.angle_min = S(lim["angle_min"].num(angle_r) * ang);
    if (lim.has("angle_max")) p.angle_max = S(lim["angle_max"].num(angle_r) * ang);
    if (!(p.angle_min < p.angle_max)) {
      if (lim.has("angle_min")) lim["angle_min"].fail("an angle below limits.angle_max");
      lim["angle_max"].fail("an angle above limits.angle_min");
    }
    if (lim.has("velocity_abs_max"))
      p.velocity_abs_max = S(lim["velocity_abs_max"].num(angles(Range::positive(1e4, "deg"), "/s")) * ang);
    if (lim.has("max_dt")) p.max_dt = S(lim["max_dt"].num(Range::positive(1, "s")));
  }

  // Impedance per phase: stiffness N m per angle unit, damping N m s per angle unit.
  const Field phases = root["phases"];
  only_keys(phases, {kPhaseKeys[0], kPhaseKeys[1], kPhaseKeys[2], kPhaseKeys[3]});
  for (int i = 0; i < kFsmPhaseCount; ++i) {
    const Field ph = phases[kPhaseKeys[i]];
    only_keys(ph, {"stiffness", "damping", "equilibrium"});
    p.phase[i].stiffness = S(ph["stiffness"].num(per_angle(Range::non_negative(100, "deg"), "N m")) / ang);
    p.phase[i].damping = S(ph["damping"].num(per_angle(Range::non_negative(10, "deg"), "N m s")) / ang);
    const Field eq = ph["equilibrium"];
    const double eq_rad = eq.num(angle_r) * ang;
    if (!(eq_rad >= double(p.angle_min) && eq_rad <= double(p.angle_max)))
      eq.fail("an angle within limits.angle_min..limits.angle_max");
    p.phase[i].equilibrium = S(eq_rad);
  }

  const Field tr = root["transitions"];
  only_keys(tr, {"early_stance_to_late_stance", "late_stance_to_swing_flexion", "swing_flexion_to_swing_extension",
                 "swing_extension_to_early_stance", "heel_strike_load", "min_time", "swing_timeout"});
  {
    const Field t = tr["early_stance_to_late_stance"];
    only_keys(t, {"load_min", "velocity_max"});
    p.es_ls_load = S(t["load_min"].num(Range::positive(1e4, "N")));
    p.es_ls_velocity = S(t["velocity_max"].num(velocity_r) * ang);
  }
  {
    const Field t = tr["late_stance_to_swing_flexion"];
    only_keys(t, {"load_max"});
    const Field lm = t["load_max"];
    p.toe_off_load = S(lm.num(Range::positive(1e4, "N")));
    if (!(p.toe_off_load < p.es_ls_load))
      lm.fail("a load below transitions.early_stance_to_late_stance.load_min (else stance could end under full load)");
  }
  {
    const Field t = tr["swing_flexion_to_swing_extension"];
    only_keys(t, {"angle_min", "velocity_max"});
    p.sf_se_angle = S(t["angle_min"].num(angle_r) * ang);
    p.sf_se_velocity = S(t["velocity_max"].num(velocity_r) * ang);
  }
  {
    const Field t = tr["swing_extension_to_early_stance"];
    only_keys(t, {"angle_max"});
    const Field am = t["angle_max"];
    p.se_es_angle = S(am.num(angle_r) * ang);
    if (!(p.se_es_angle < p.sf_se_angle))
      am.fail("an angle below transitions.swing_flexion_to_swing_extension.angle_min");
  }
  p.heel_strike_load = S(tr["heel_strike_load"].num(Range::positive(1e4, "N")));
  if (tr.has("min_time")) {
    const Field mt = tr["min_time"];
    only_keys(mt, {kPhaseKeys[0], kPhaseKeys[1], kPhaseKeys[2], kPhaseKeys[3]});
    for (int i = 0; i < kFsmPhaseCount; ++i) p.min_time[i] = S(mt[kPhaseKeys[i]].num(Range::non_negative(10, "s")));
  }
  if (tr.has("swing_timeout")) p.swing_timeout = S(tr["swing_timeout"].num(Range::positive(60, "s")));

  if (root.has("load_cell")) {
    const Field lc = root["load_cell"];
    only_keys(lc, {"offset", "min", "max", "rate_max", "stuck_band", "stuck_time", "recover_time"});
    if (lc.has("offset")) p.load_offset = S(lc["offset"].num(load_r));
    if (lc.has("min")) p.load_min = S(lc["min"].num(load_r));
    if (lc.has("max")) p.load_max = S(lc["max"].num(load_r));
    if (!(p.load_min < p.load_max)) {
      if (lc.has("min")) lc["min"].fail("a load below load_cell.max");
      lc["max"].fail("a load above load_cell.min");
    }
    if (!(p.load_offset > p.load_min && p.load_offset < p.load_max)) {
      if (lc.has("offset")) lc["offset"].fail("a load inside (load_cell.min, load_cell.max)");
      lc[lc.has("min") ? "min" : "max"].fail("limits that contain load_cell.offset");
    }
    if (lc.has("rate_max")) p.load_rate_max = S(lc["rate_max"].num(Range::positive(1e8, "N/s")));
    if (lc.has("stuck_band")) p.load_stuck_band = S(lc["stuck_band"].num(Range::non_negative(1e4, "N")));
    if (lc.has("stuck_time")) p.load_stuck_time = S(lc["stuck_time"].num(Range::non_negative(60, "s")));
    if (lc.has("recover_time")) p.load_recover_time = S(lc["recover_time"].num(Range::non_negative(60, "s")));
  }

  const Field ctl = root["controller"];
  only_keys(ctl, {"torque_limit", "transmission_ratio"});
  p.joint.torque_limit = S(ctl["torque_limit"].num(Range::positive(500, "N m")));
  const Field ratio = ctl["transmission_ratio"];
  p.joint.transmission_ratio = S(ratio.num(Range::closed(-1000, 1000, "")));
  if (p.joint.transmission_ratio == S(0)) ratio.fail("a non-zero number");

  const Status st = p.configure();
  if (!st.ok()) throw ParamError(path + ": field " + st.error);
  return out;
}

template LoadedFsm<float> load_fsm<float>(const std::string&);
template LoadedFsm<double> load_fsm<double>(const std::string&);

}  // namespace tandem::io
