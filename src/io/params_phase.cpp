#include "tandem/io/params_phase.hpp"

#include <filesystem>
#include <system_error>

#include "json_fields.hpp"

namespace tandem::io {

using detail::Field;
using detail::json;
using detail::only_keys;
using ordered = nlohmann::ordered_json;  // the file keeps the order written here

namespace {

struct Interval {
  double lo, hi;
};
// [min, max] with min < max, both inside the physical range `r`.
Interval interval(const Field& f, const Range& r) {
  const std::vector<double> v = f.vec(2, r);
  if (!(v[0] < v[1])) f.fail("[min, max] with min < max");
  return {v[0], v[1]};
}

// {"harmonics": H, "coef": [2H + 1 numbers, each inside `r`]} scaled by `scale`.
template <typename S>
PhaseFourier<S> fourier(const Field& f, double scale, const Range& r) {
  PhaseFourier<S> out;
  const int h = f["harmonics"].integer();
  if (h < 0 || h > kPhaseMaxHarmonics) f["harmonics"].fail("an integer in 0..8");
  out.harmonics = h;
  const std::vector<double> c = f["coef"].vec(static_cast<std::size_t>(2 * h + 1), r);
  for (int i = 0; i < 2 * h + 1; ++i) out.coef[i] = S(c[static_cast<std::size_t>(i)] * scale);
  return out;
}

ordered fourier_json(const PhaseFourier<double>& f, double scale) {
  ordered c = ordered::array();
  for (int i = 0; i < 2 * f.harmonics + 1; ++i) c.push_back(f.coef[i] * scale);
  return ordered{{"harmonics", f.harmonics}, {"coef", c}};
}

void expect_unit(const Field& units, const char* key, const char* want) {
  const std::string u = units[key].str();
  if (u != want) units[key].fail_msg("unknown unit \"" + u + "\" (expected \"" + want + "\")");
}

bool boolean(const Field& f) {
  if (!f.value().is_boolean()) f.fail("true or false");
  return f.value().get<bool>();
}

}  // namespace

template <typename S>
LoadedPhase<S> load_phase(const std::string& path) {
  const detail::ParamFile file = detail::open_param_file(path, "phase");
  const Field root(file.root, path, "");
  only_keys(root, {"tandem_params", "method", "name", "source", "activity", "hip_angle_def", "prosthetic_side", "units",
                   "control_rate", "control_rate_range", "portrait", "observer", "load_cell", "knee", "walking", "limits", "safe", "controller"},
            true);
  LoadedPhase<S> out;
  out.info = file.info;  // with the prosthetic_side field (read_param_info)

  const Field units = root["units"];
  only_keys(units, {"angle", "time", "force", "torque"});
  const std::string ang_unit = units["angle"].str();
  const double ang = angle_to_rad(parse_angle_unit(ang_unit, path + ": field units.angle"));
  // physical ranges are given in deg (deg/s, N m/deg) and converted to the file's angle unit
  const double deg = kPi<double> / 180.0;
  auto angles = [&](Range r, const std::string& per = "") { return r.in_unit(ang / deg, ang_unit + per); };
  auto per_angle = [&](Range r, const std::string& num) { return r.in_unit(deg / ang, num + "/" + ang_unit); };
  const Range angle_r = angles(Range::closed(-360, 360, "deg"));
  const Range phase_r = Range::closed(-1, 1, "cycles");
  const Range time_r = Range::positive(10, "s");
  expect_unit(units, "time", "s");
  expect_unit(units, "force", "N");
  expect_unit(units, "torque", "N m");

  PhaseParams<S>& p = out.params;
  p.control_rate = S(out.info.control_rate);  // read and range-checked with the header

  const Field por = root["portrait"];
  only_keys(por, {"thigh_center", "velocity_scale", "amplitude", "velocity_cutoff"}, true);
  p.portrait.thigh_center = S(por["thigh_center"].num(angles(Range::closed(-90, 90, "deg"))) * ang);
  p.portrait.velocity_scale = S(por["velocity_scale"].num(Range::positive(100, "1/s")));
  p.portrait.amplitude = S(por["amplitude"].num(angles(Range::positive(180, "deg"))) * ang);
  p.portrait.velocity_cutoff = S(por["velocity_cutoff"].num(Range::positive(1000, "Hz")));

  const Field ob = root["observer"];
  only_keys(ob, {"period_prior", "period_prior_sd", "period_range", "rate_noise", "correlation_time", "gate",
                 "output_rate_max", "offset", "variance"},
            true);
  only_keys(ob["offset"], {"harmonics", "coef"}, true);
  only_keys(ob["variance"], {"harmonics", "coef", "floor"}, true);
  p.observer.period_prior = S(ob["period_prior"].num(time_r));
  p.observer.period_prior_sd = S(ob["period_prior_sd"].num(time_r));
  const Interval pr = interval(ob["period_range"], time_r);
  p.observer.period_min = S(pr.lo);
  p.observer.period_max = S(pr.hi);
  p.observer.rate_noise = S(ob["rate_noise"].num(Range::non_negative(100, "cycles^2/s^3")));
  p.observer.correlation_time = S(ob["correlation_time"].num(time_r));
  p.observer.gate = S(ob["gate"].num(Range::positive(100, "sd")));
  p.observer.output_rate_max = S(ob["output_rate_max"].num(Range::positive(100, "cycles/s")));
  p.observer.offset = fourier<S>(ob["offset"], 1.0, phase_r);
  p.observer.variance = fourier<S>(ob["variance"], 1.0, Range::closed(-1, 1, "cycles^2"));
  p.observer.variance_floor = S(ob["variance"]["floor"].num(Range::positive(1, "cycles^2")));

  const Field lc = root["load_cell"];
  only_keys(lc, {"use", "toe_off", "heel_strike_phase", "heel_strike_sd", "toe_off_phase", "toe_off_sd", "missing_cycles",
                 "detector"},
            true);
  only_keys(lc["detector"], {"on_delta", "off_delta", "release_time", "min_interval", "fz0_mode", "fz0",
                             "calibration_time", "calibration_max_spread", "calibration_max_abs", "fz_range",
                             "stuck_time"},
            true);
  p.load.use = boolean(lc["use"]);
  p.load.use_toe_off = boolean(lc["toe_off"]);
  p.load.heel_strike_phase = S(lc["heel_strike_phase"].num(phase_r));
  p.load.heel_strike_sd = S(lc["heel_strike_sd"].num(Range::positive(1, "cycles")));
  p.load.toe_off_phase = S(lc["toe_off_phase"].num(phase_r));
  p.load.toe_off_sd = S(lc["toe_off_sd"].num(Range::positive(1, "cycles")));
  p.load.missing_cycles = S(lc["missing_cycles"].num(Range::positive(100, "cycles")));
  detail::read_heel_strike(lc["detector"], p.load.detector);

  const Field kn = root["knee"];
  only_keys(kn, {"harmonics", "coef", "thigh_range", "velocity_range"}, true);
  const int kh = kn["harmonics"].integer();
  if (kh < 0 || kh > kPhaseMaxHarmonics) kn["harmonics"].fail("an integer in 0..8");
  const Field coef = kn["coef"];
  if (!coef.value().is_array() || coef.size() != std::size_t(kPhaseKneeTerms))
    coef.fail("3 rows (constant, thigh, thigh velocity) of 2 harmonics + 1 numbers");
  for (int j = 0; j < kPhaseKneeTerms; ++j) {
    // the constant term is an angle; the thigh terms are angle per angle (unit-free)
    const Range cr = j == 0 ? angles(Range::closed(-1e4, 1e4, "deg")) : Range::closed(-1e3, 1e3, "");
    const std::vector<double> c = coef.at(std::size_t(j)).vec(static_cast<std::size_t>(2 * kh + 1), cr);
    p.knee.term[j].harmonics = kh;
    const double scale = j == 0 ? ang : 1.0;
    for (int i = 0; i < 2 * kh + 1; ++i) p.knee.term[j].coef[i] = S(c[static_cast<std::size_t>(i)] * scale);
  }
  const Interval xr = interval(kn["thigh_range"], angle_r);
  const Interval yr = interval(kn["velocity_range"], angles(Range::closed(-1e4, 1e4, "deg")));
  p.knee.x_min = S(xr.lo * ang);
  p.knee.x_max = S(xr.hi * ang);
  p.knee.y_min = S(yr.lo * ang);
  p.knee.y_max = S(yr.hi * ang);

  const Field wk = root["walking"];
  only_keys(wk, {"radius", "time_constant"}, true);
  const Interval wr = interval(wk["radius"], Range::positive(100, ""));
  p.walk_off = S(wr.lo);
  p.walk_on = S(wr.hi);
  p.walk_time_constant = S(wk["time_constant"].num(Range::positive(60, "s")));

  const Field lim = root["limits"];
  only_keys(lim, {"thigh", "thigh_rate_max", "max_dt", "knee_reference", "knee_reference_rate_max"}, true);
  const Interval th = interval(lim["thigh"], angle_r);
  p.thigh_min = S(th.lo * ang);
  p.thigh_max = S(th.hi * ang);
  p.thigh_rate_max = S(lim["thigh_rate_max"].num(angles(Range::positive(1e5, "deg"), "/s")) * ang);
  p.max_dt = S(lim["max_dt"].num(Range::positive(1, "s")));
  const Interval kr = interval(lim["knee_reference"], angle_r);
  p.ref_min = S(kr.lo * ang);
  p.ref_max = S(kr.hi * ang);
  p.ref_rate_max = S(lim["knee_reference_rate_max"].num(angles(Range::positive(1e5, "deg"), "/s")) * ang);

  const Field sf = root["safe"];
  only_keys(sf, {"angle", "hold_time", "blend_time"}, true);
  p.safe_angle = S(sf["angle"].num(angles(Range::closed(-180, 180, "deg"))) * ang);
  p.hold_time = S(sf["hold_time"].num(Range::non_negative(60, "s")));
  p.blend_time = S(sf["blend_time"].num(Range::positive(60, "s")));

  const Field ctl = root["controller"];
  only_keys(ctl, {"kp", "kd", "torque_limit", "transmission_ratio"}, true);
  p.joint.kp = S(ctl["kp"].num(per_angle(Range::non_negative(100, "deg"), "N m")) / ang);
  p.joint.kd = S(ctl["kd"].num(per_angle(Range::non_negative(10, "deg"), "N m s")) / ang);
  p.joint.torque_limit = S(ctl["torque_limit"].num(Range::positive(500, "N m")));
  const double ratio = ctl["transmission_ratio"].num(Range::closed(-1000, 1000, ""));
  if (ratio == 0) ctl["transmission_ratio"].fail("a non-zero number");
  p.joint.transmission_ratio = S(ratio);

  const Status st = p.configure();
  if (!st.ok()) throw ParamError(path + ": " + st.error);
  return out;
}

void save_phase(const std::string& path, const PhaseParams<double>& params, const PhaseFileMeta& meta) {
  PhaseParams<double> p = params;
  const Status st = p.configure();
  if (!st.ok()) throw ParamError(path + ": " + st.error);
  const double ang = angle_to_rad(meta.unit);
  const char* au = meta.unit == AngleUnit::kDeg ? "deg" : "rad";
  ordered j;
  j["tandem_params"] = 1;
  j["method"] = "phase";
  j["name"] = meta.name;
  j["source"] = meta.source;
  j["activity"] = meta.activity;
  j["hip_angle_def"] = to_string(meta.hip_angle_def);
  j["prosthetic_side"] = meta.prosthetic_side == Side::kNone ? "any" : to_string(meta.prosthetic_side);
  j["units"] = {{"angle", au}, {"time", "s"}, {"force", "N"}, {"torque", "N m"}};
  j["control_rate"] = p.control_rate;
  j["portrait"] = {{"_", std::string("x = thigh - thigh_center (") + au + "), y = -thigh velocity / velocity_scale (" + au +
                            "); psi = atan2(y, x) / 2 pi"},
                   {"thigh_center", p.portrait.thigh_center / ang},
                   {"velocity_scale", p.portrait.velocity_scale},
                   {"amplitude", p.portrait.amplitude / ang},
                   {"velocity_cutoff", p.portrait.velocity_cutoff}};
  ordered var = fourier_json(p.observer.variance, 1.0);
  var["floor"] = p.observer.variance_floor;
  j["observer"] = {{"_", "Kalman filter on (phase, phase rate); phases in cycles, rate in 1/s"},
                   {"period_prior", p.observer.period_prior},
                   {"period_prior_sd", p.observer.period_prior_sd},
                   {"period_range", {p.observer.period_min, p.observer.period_max}},
                   {"rate_noise", p.observer.rate_noise},
                   {"correlation_time", p.observer.correlation_time},
                   {"gate", p.observer.gate},
                   {"output_rate_max", p.observer.output_rate_max},
                   {"offset", fourier_json(p.observer.offset, 1.0)},
                   {"variance", var}};
  j["load_cell"] = {{"use", p.load.use},
                    {"toe_off", p.load.use_toe_off},
                    {"heel_strike_phase", p.load.heel_strike_phase},
                    {"heel_strike_sd", p.load.heel_strike_sd},
                    {"toe_off_phase", p.load.toe_off_phase},
                    {"toe_off_sd", p.load.toe_off_sd},
                    {"missing_cycles", p.load.missing_cycles},
                    {"detector", ordered(detail::heel_strike_json(p.load.detector))}};
  ordered coef = ordered::array();
  for (int t = 0; t < kPhaseKneeTerms; ++t) {
    if (p.knee.term[t].harmonics != p.knee.term[0].harmonics)
      throw ParamError(path + ": field knee.coef: every term must have the same number of harmonics");
    coef.push_back(fourier_json(p.knee.term[t], t == 0 ? 1 / ang : 1.0)["coef"]);
  }
  j["knee"] = {{"_", std::string("knee = sum_j B_j(phase) (coef[0][j] + coef[1][j] x + coef[2][j] y); B = (1, cos 2 pi p, "
                                 "sin 2 pi p, cos 4 pi p, ...); coef[0] in ") + au + ", coef[1], coef[2] per " + au},
               {"harmonics", p.knee.term[0].harmonics},
               {"coef", coef},
               {"thigh_range", {p.knee.x_min / ang, p.knee.x_max / ang}},
               {"velocity_range", {p.knee.y_min / ang, p.knee.y_max / ang}}};
  j["walking"] = {{"radius", {p.walk_off, p.walk_on}}, {"time_constant", p.walk_time_constant}};
  j["limits"] = {{"thigh", {p.thigh_min / ang, p.thigh_max / ang}},
                 {"thigh_rate_max", p.thigh_rate_max / ang},
                 {"max_dt", p.max_dt},
                 {"knee_reference", {p.ref_min / ang, p.ref_max / ang}},
                 {"knee_reference_rate_max", p.ref_rate_max / ang}};
  j["safe"] = {{"angle", p.safe_angle / ang}, {"hold_time", p.hold_time}, {"blend_time", p.blend_time}};
  j["controller"] = {{"kp", p.joint.kp * ang},
                     {"kd", p.joint.kd * ang},
                     {"torque_limit", p.joint.torque_limit},
                     {"transmission_ratio", p.joint.transmission_ratio}};

  // Written next to the target, read back, then renamed over it: an invalid result never replaces a file.
  const std::string tmp = path + ".partial~";
  detail::write_file_atomic(tmp, j.dump(2) + "\n");
  std::error_code ec;
  try {
    (void)load_phase<double>(tmp);
    (void)load_phase<float>(tmp);
  } catch (...) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    const std::string why = ec.message();
    std::filesystem::remove(tmp, ec);
    throw ParamError(path + ": cannot replace file: " + why);
  }
}

template LoadedPhase<float> load_phase<float>(const std::string&);
template LoadedPhase<double> load_phase<double>(const std::string&);

}  // namespace tandem::io
