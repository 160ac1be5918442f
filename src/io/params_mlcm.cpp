#include "tandem/io/params_mlcm.hpp"

#include <cmath>

#include "json_fields.hpp"

namespace tandem::io {

using detail::Field;
using detail::json;

namespace {

struct Interval {
  double lo, hi;
};

// [min, max] with min < max, in the file's unit, both inside the physical range `r`.
Interval range(const Field& f, const Range& r) {
  const std::vector<double> v = f.vec(2, r);
  if (!(v[0] < v[1])) f.fail("[min, max] with min < max");
  return {v[0], v[1]};
}

double num_field(const Field& obj, const char* key, double def, const Range& r) {
  return obj.has(key) ? obj[key].num(r) : def;
}

// A gain: one number (both phases) or [stance, swing], each inside `r`.
std::pair<double, double> gain_pair(const Field& f, bool& two, const Range& r) {
  if (f.value().is_array()) {
    const std::vector<double> v = f.vec(2, r);
    two = true;
    return {v[0], v[1]};
  }
  const double x = f.num(r);
  return {x, x};
}

}  // namespace

template <typename S>
LoadedMlcm<S> load_mlcm(const std::string& path) {
  const detail::ParamFile file = detail::open_param_file(path, "mlcm");
  const Field root(file.root, path, "");
  LoadedMlcm<S> out;
  out.info = file.info;

  const Field units = root["units"];
  const std::string ang_unit = units["angle"].str(), spd_unit = units["speed"].str();
  const double ang = angle_to_rad(parse_angle_unit(ang_unit, path + ": field units.angle"));
  const double spd = speed_to_ms(parse_speed_unit(spd_unit, path + ": field units.speed"));
  // physical ranges in deg and m/s, converted to the file's units
  const double deg = kPi<double> / 180.0;
  auto angles = [&](Range r, const std::string& per = "") { return r.in_unit(ang / deg, ang_unit + per); };
  auto per_angle = [&](Range r, const std::string& num) { return r.in_unit(deg / ang, num + "/" + ang_unit); };
  auto speeds = [&](Range r, const std::string& per = "") { return r.in_unit(spd, spd_unit + per); };
  const Range angle_r = angles(Range::closed(-360, 360, "deg"));
  auto expect_unit = [&](const char* key, const char* want) {
    const std::string u = units[key].str();
    if (u != want)
      throw ParamError(path + ": field units." + key + ": unknown unit \"" + u + "\" (expected \"" + want + "\")");
  };
  expect_unit("time", "s");
  expect_unit("length", "m");
  expect_unit("force", "N");
  expect_unit("torque", "N m");

  MlcmParams<S>& p = out.params;
  p.control_rate = S(out.info.control_rate);  // read and range-checked with the header

  // ---- Eq. 1-3 ----------------------------------------------------------------------------
  const Field mapping = root["mapping"];
  const Field phi_f = mapping["phi"];
  const std::vector<double> phi = phi_f.vec(6, Range::closed(-1e4, 1e4, ""));  // (B00 B10 B01 B11 B02 B12), Eq. 6
  for (int m = 0; m < 3; ++m) {
    p.mapping.b0[m] = S(phi[static_cast<std::size_t>(2 * m)]);
    // C_m = B0m + B1m v_file = B0m + (B1m / spd) v_ms
    p.mapping.b1[m] = S(phi[static_cast<std::size_t>(2 * m + 1)] / spd);
  }
  const Interval hip = range(mapping["hip_range"], angle_r);
  const Interval knee = range(mapping["knee_range"], angle_r);
  p.mapping.hip_min = S(hip.lo * ang);
  p.mapping.hip_max = S(hip.hi * ang);
  p.mapping.knee_min = S(knee.lo * ang);
  p.mapping.knee_max = S(knee.hi * ang);

  // ---- Eq. 9 ------------------------------------------------------------------------------
  const Field lag = root["lag"];
  // A0 is Eq. 9's intercept: any sign, as long as the lag is > 0 over the speed and period ranges
  // (configure() checks the corners).
  p.lag.a0 = S(lag["A0"].num(Range::closed(-10, 10, "s")));
  p.lag.a1 = S(lag["A1"].num(Range::closed(-10, 10, "s/m").in_unit(1 / spd, "per " + spd_unit)) / spd);  // s per (speed unit x s) -> s/m
  p.lag.a2 = S(lag["A2"].num(Range::closed(-10, 10, "")));
  if (lag.has("rate_max")) {
    const double r = lag["rate_max"].num(Range::positive(1, "s/s"));
    if (!(r < 1)) lag["rate_max"].fail("a number in (0, 1) s/s");
    p.lag.rate_max = S(r);
  }

  // ---- gait estimators (Sec. III-A.2, A.3) --------------------------------------------------
  const Field gait = root["gait"];
  GaitEstimatorParams<S>& g = p.gait;
  g.leg_length = S(gait["leg_length"].num(Range::closed(0.2, 2, "m")));
  if (gait.has("period_range")) {
    const Interval r = range(gait["period_range"], Range::closed(0, 10, "s"));
    if (!(r.lo > 0)) gait["period_range"].fail("[min, max] with 0 < min < max");
    g.period_min = S(r.lo);
    g.period_max = S(r.hi);
  }
  g.period_fallback = gait.has("period_fallback") ? S(gait["period_fallback"].num(Range::positive(10, "s"))) : g.period_min;
  if (gait.has("hip_max_range")) {
    const Interval r = range(gait["hip_max_range"], angle_r);
    g.hip_max_lo = S(r.lo * ang);
    g.hip_max_hi = S(r.hi * ang);
  }
  if (gait.has("hip_min_range")) {
    const Interval r = range(gait["hip_min_range"], angle_r);
    g.hip_min_lo = S(r.lo * ang);
    g.hip_min_hi = S(r.hi * ang);
  }
  if (gait.has("speed_range")) {
    const Interval r = range(gait["speed_range"], speeds(Range::closed(0, 5, "m/s")));
    if (!(r.lo > 0)) gait["speed_range"].fail("[min, max] with 0 < min < max");
    g.speed_min = S(r.lo * spd);
    g.speed_max = S(r.hi * spd);
  }
  if (gait.has("moving_range")) g.moving_range = S(gait["moving_range"].num(angles(Range::positive(180, "deg"))) * ang);

  // ---- heel strikes ------------------------------------------------------------------------
  if (root.has("heel_strike")) detail::read_heel_strike(root["heel_strike"], p.heel);

  // ---- filters, rate limits, plausibility, safe state --------------------------------------
  if (root.has("hip_filter")) p.hip_filter_window = S(root["hip_filter"]["window"].num(Range::non_negative(10, "s")));
  if (root.has("speed_rate_max"))
    p.speed_rate_max = S(root["speed_rate_max"].num(speeds(Range::positive(10, "m/s"), "/s")) * spd);
  if (root.has("delay"))
    p.rate_headroom = S(num_field(root["delay"], "rate_headroom", double(p.rate_headroom), Range::positive(100, "")));
  if (root.has("limits")) {
    const Field lim = root["limits"];
    if (lim.has("hip")) {
      const Interval r = range(lim["hip"], angle_r);
      p.hip_abs_min = S(r.lo * ang);
      p.hip_abs_max = S(r.hi * ang);
    }
    if (lim.has("hip_rate_max")) p.hip_rate_max = S(lim["hip_rate_max"].num(angles(Range::positive(1e4, "deg"), "/s")) * ang);
    if (lim.has("max_dt")) p.max_dt = S(lim["max_dt"].num(Range::positive(1, "s")));
    if (lim.has("knee_reference")) {
      const Interval r = range(lim["knee_reference"], angle_r);
      p.ref_min = S(r.lo * ang);
      p.ref_max = S(r.hi * ang);
    }
  }
  if (root.has("safe")) {
    const Field sf = root["safe"];
    if (sf.has("angle")) p.safe_angle = S(sf["angle"].num(angles(Range::closed(-180, 180, "deg"))) * ang);
    p.hold_time = S(num_field(sf, "hold_time", double(p.hold_time), Range::non_negative(60, "s")));
    p.safe_tau = S(num_field(sf, "tau", double(p.safe_tau), Range::positive(60, "s")));
  }

  // ---- Eq. 13 --------------------------------------------------------------------------------
  const Field ctl = root["controller"];
  bool two_kp = false, two_kd = false;
  const auto kp = gain_pair(ctl["kp"], two_kp, per_angle(Range::non_negative(100, "deg"), "N m"));
  const auto kd = gain_pair(ctl["kd"], two_kd, per_angle(Range::non_negative(10, "deg"), "N m s"));
  if (two_kp != two_kd) ctl["kd"].fail(two_kp ? "[stance, swing] like kp" : "one number like kp");
  out.stance_swing_gains = two_kp;
  const double torque_limit = ctl["torque_limit"].num(Range::positive(500, "N m"));
  const double ratio = ctl["transmission_ratio"].num(Range::closed(-1000, 1000, ""));
  if (ratio == 0) ctl["transmission_ratio"].fail("a non-zero number");
  p.stance.kp = S(kp.first / ang);   // N m per angle unit -> N m/rad
  p.swing.kp = S(kp.second / ang);
  p.stance.kd = S(kd.first / ang);   // N m s per angle unit -> N m s/rad
  p.swing.kd = S(kd.second / ang);
  p.stance.torque_limit = p.swing.torque_limit = S(torque_limit);
  p.stance.transmission_ratio = p.swing.transmission_ratio = S(ratio);
  p.gain_blend_time = S(num_field(ctl, "gain_blend_time", double(p.gain_blend_time), Range::non_negative(10, "s")));

  const Status st = p.configure();
  if (!st.ok()) throw ParamError(path + ": " + st.error);
  return out;
}

void save_mlcm(const std::string& path, const MlcmMapping<double>& mapping, const MlcmLagParams<double>& lag,
               const std::string& template_path, const std::string& name, const std::string& source,
               const std::string& hip_angle_def) {
  MlcmParams<double> p = load_mlcm<double>(template_path).params;
  p.mapping = mapping;
  p.lag.a0 = lag.a0;
  p.lag.a1 = lag.a1;
  p.lag.a2 = lag.a2;
  save_mlcm(path, p, template_path, name, source, hip_angle_def);
}

void save_mlcm(const std::string& path, const MlcmParams<double>& trained, const std::string& template_path,
               const std::string& name, const std::string& source, const std::string& hip_angle_def) {
  // The template must itself be a valid MLCM file; its fields other than the trained ones are kept.
  LoadedMlcm<double> base = load_mlcm<double>(template_path);
  const bool new_speeds = trained.gait.speed_min != base.params.gait.speed_min ||
                          trained.gait.speed_max != base.params.gait.speed_max;
  const bool new_leg = trained.gait.leg_length != base.params.gait.leg_length;
  base.params.mapping = trained.mapping;
  base.params.lag.a0 = trained.lag.a0;
  base.params.lag.a1 = trained.lag.a1;
  base.params.lag.a2 = trained.lag.a2;
  base.params.gait.speed_min = trained.gait.speed_min;
  base.params.gait.speed_max = trained.gait.speed_max;
  base.params.gait.leg_length = trained.gait.leg_length;
  if (!(std::isfinite(trained.lag.a0) && std::abs(trained.lag.a0) <= 10))
    throw ParamError(path + ": field lag.A0: expected a number in -10..10 s, got " + std::to_string(trained.lag.a0));
  const Status st = base.params.configure();
  if (!st.ok()) throw ParamError(path + ": " + st.error);

  json j = detail::parse_json_file(template_path);
  const Field root(j, template_path, "");
  const Field units = root["units"];
  const double ang = angle_to_rad(parse_angle_unit(units["angle"].str(), template_path + ": field units.angle"));
  const double spd = speed_to_ms(parse_speed_unit(units["speed"].str(), template_path + ": field units.speed"));
  const std::string vu = units["speed"].str();
  j["name"] = name;
  j["source"] = source;
  if (!hip_angle_def.empty())
    j["hip_angle_def"] = to_string(parse_hip_angle_def(hip_angle_def, path + ": field hip_angle_def"));
  const MlcmMapping<double>& mapping = trained.mapping;
  json& m = j["mapping"];
  m["_phi_order"] = "B00 B10 B01 B11 B02 B12 (Eq. 6); B1m per " + vu;
  // Loader: b1(SI) = phi / spd, so phi = b1(SI) spd.
  m["phi"] = {mapping.b0[0], mapping.b1[0] * spd, mapping.b0[1], mapping.b1[1] * spd, mapping.b0[2], mapping.b1[2] * spd};
  m["hip_range"] = {mapping.hip_min / ang, mapping.hip_max / ang};
  m["knee_range"] = {mapping.knee_min / ang, mapping.knee_max / ang};
  json& l = j["lag"];
  l["_eq"] = "tau = A0 + A1 v T + A2 T (Eq. 9), v in " + vu;
  l["A0"] = trained.lag.a0;
  l["A1"] = trained.lag.a1 * spd;
  l["A2"] = trained.lag.a2;
  if (new_speeds) j["gait"]["speed_range"] = {trained.gait.speed_min / spd, trained.gait.speed_max / spd};
  if (new_leg) j["gait"]["leg_length"] = trained.gait.leg_length;  // units.length is m (the loader's rule)
  detail::write_file_atomic(path, j.dump(2) + "\n");
}

template LoadedMlcm<float> load_mlcm<float>(const std::string&);
template LoadedMlcm<double> load_mlcm<double>(const std::string&);

}  // namespace tandem::io
