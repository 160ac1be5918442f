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
  only_keys(root, {"tandem_params", "method", "name", "source", "activity", "hip_angle_def", "notes", "units", "phases",
                   "transitions", "load_cell", "limits", "controller"});
  if (root.has("notes")) (void)root["notes"].str();

  const Field units = root["units"];
  only_keys(units, {"angle", "time", "force"});
  const double ang = angle_to_rad(parse_angle_unit(units["angle"].str(), path + ": field units.angle"));
  const std::string time_unit = units["time"].str();
  if (time_unit != "s") units["time"].fail("\"s\"");
  const std::string force_unit = units["force"].str();
  if (force_unit != "N") units["force"].fail("\"N\"");

  FsmParams<S>& p = out.params;

  // Limits first (the core checks equilibria and thresholds against them).
  if (root.has("limits")) {
    const Field lim = root["limits"];
    only_keys(lim, {"angle_min", "angle_max", "velocity_abs_max", "max_dt"});
    if (lim.has("angle_min")) p.angle_min = S(lim["angle_min"].num() * ang);
    if (lim.has("angle_max")) p.angle_max = S(lim["angle_max"].num() * ang);
    if (!(p.angle_min < p.angle_max)) {
      if (lim.has("angle_min")) lim["angle_min"].fail("an angle below limits.angle_max");
      lim["angle_max"].fail("an angle above limits.angle_min");
    }
    if (lim.has("velocity_abs_max")) p.velocity_abs_max = S(lim["velocity_abs_max"].positive() * ang);
    if (lim.has("max_dt")) p.max_dt = S(lim["max_dt"].positive());
  }

  // Impedance per phase: stiffness N m per angle unit, damping N m s per angle unit.
  const Field phases = root["phases"];
  only_keys(phases, {kPhaseKeys[0], kPhaseKeys[1], kPhaseKeys[2], kPhaseKeys[3]});
  for (int i = 0; i < kFsmPhaseCount; ++i) {
    const Field ph = phases[kPhaseKeys[i]];
    only_keys(ph, {"stiffness", "damping", "equilibrium"});
    p.phase[i].stiffness = S(ph["stiffness"].non_negative() / ang);
    p.phase[i].damping = S(ph["damping"].non_negative() / ang);
    const Field eq = ph["equilibrium"];
    const double eq_rad = eq.num() * ang;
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
    p.es_ls_load = S(t["load_min"].positive());
    p.es_ls_velocity = S(t["velocity_max"].num() * ang);
  }
  {
    const Field t = tr["late_stance_to_swing_flexion"];
    only_keys(t, {"load_max"});
    const Field lm = t["load_max"];
    p.toe_off_load = S(lm.positive());
    if (!(p.toe_off_load < p.es_ls_load))
      lm.fail("a load below transitions.early_stance_to_late_stance.load_min (else stance could end under full load)");
  }
  {
    const Field t = tr["swing_flexion_to_swing_extension"];
    only_keys(t, {"angle_min", "velocity_max"});
    p.sf_se_angle = S(t["angle_min"].num() * ang);
    p.sf_se_velocity = S(t["velocity_max"].num() * ang);
  }
  {
    const Field t = tr["swing_extension_to_early_stance"];
    only_keys(t, {"angle_max"});
    const Field am = t["angle_max"];
    p.se_es_angle = S(am.num() * ang);
    if (!(p.se_es_angle < p.sf_se_angle))
      am.fail("an angle below transitions.swing_flexion_to_swing_extension.angle_min");
  }
  p.heel_strike_load = S(tr["heel_strike_load"].positive());
  if (tr.has("min_time")) {
    const Field mt = tr["min_time"];
    only_keys(mt, {kPhaseKeys[0], kPhaseKeys[1], kPhaseKeys[2], kPhaseKeys[3]});
    for (int i = 0; i < kFsmPhaseCount; ++i) p.min_time[i] = S(mt[kPhaseKeys[i]].non_negative());
  }
  if (tr.has("swing_timeout")) p.swing_timeout = S(tr["swing_timeout"].positive());

  if (root.has("load_cell")) {
    const Field lc = root["load_cell"];
    only_keys(lc, {"offset", "min", "max", "rate_max", "stuck_band", "stuck_time", "recover_time"});
    if (lc.has("offset")) p.load_offset = S(lc["offset"].num());
    if (lc.has("min")) p.load_min = S(lc["min"].num());
    if (lc.has("max")) p.load_max = S(lc["max"].num());
    if (!(p.load_min < p.load_max)) {
      if (lc.has("min")) lc["min"].fail("a load below load_cell.max");
      lc["max"].fail("a load above load_cell.min");
    }
    if (!(p.load_offset > p.load_min && p.load_offset < p.load_max)) {
      if (lc.has("offset")) lc["offset"].fail("a load inside (load_cell.min, load_cell.max)");
      lc[lc.has("min") ? "min" : "max"].fail("limits that contain load_cell.offset");
    }
    if (lc.has("rate_max")) p.load_rate_max = S(lc["rate_max"].positive());
    if (lc.has("stuck_band")) p.load_stuck_band = S(lc["stuck_band"].non_negative());
    if (lc.has("stuck_time")) p.load_stuck_time = S(lc["stuck_time"].non_negative());
    if (lc.has("recover_time")) p.load_recover_time = S(lc["recover_time"].non_negative());
  }

  const Field ctl = root["controller"];
  only_keys(ctl, {"torque_limit", "transmission_ratio"});
  p.joint.torque_limit = S(ctl["torque_limit"].positive());
  const Field ratio = ctl["transmission_ratio"];
  p.joint.transmission_ratio = S(ratio.num());
  if (p.joint.transmission_ratio == S(0)) ratio.fail("a non-zero number");

  const Status st = p.configure();
  if (!st.ok()) throw ParamError(path + ": field " + st.error);
  return out;
}

template LoadedFsm<float> load_fsm<float>(const std::string&);
template LoadedFsm<double> load_fsm<double>(const std::string&);

}  // namespace tandem::io
