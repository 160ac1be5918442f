#include "tandem/io/params.hpp"

#include <Eigen/Cholesky>
#include <cinttypes>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "json_fields.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/params_fsm.hpp"
#include "tandem/io/params_phase.hpp"
#include "tandem/core/supervisor.hpp"

namespace tandem::io {

using detail::Field;
using detail::json;

double angle_to_rad(AngleUnit u) { return u == AngleUnit::kDeg ? kPi<double> / 180.0 : 1.0; }
double speed_to_ms(SpeedUnit u) { return u == SpeedUnit::kKmh ? 1.0 / 3.6 : 1.0; }

AngleUnit parse_angle_unit(const std::string& s, const std::string& where) {
  if (s == "deg") return AngleUnit::kDeg;
  if (s == "rad") return AngleUnit::kRad;
  throw ParamError(where + ": unknown unit \"" + s + "\" (expected \"deg\" or \"rad\")");
}
SpeedUnit parse_speed_unit(const std::string& s, const std::string& where) {
  if (s == "km/h") return SpeedUnit::kKmh;
  if (s == "m/s") return SpeedUnit::kMs;
  throw ParamError(where + ": unknown unit \"" + s + "\" (expected \"km/h\" or \"m/s\")");
}
HipAngleDef parse_hip_angle_def(const std::string& s, const std::string& where) {
  if (s == "hip_joint") return HipAngleDef::kHipJoint;
  if (s == "thigh_inclination") return HipAngleDef::kThighInclination;
  throw ParamError(where + ": unknown hip angle definition \"" + s +
                   "\" (expected \"hip_joint\" or \"thigh_inclination\")");
}
const char* to_string(HipAngleDef d) { return d == HipAngleDef::kHipJoint ? "hip_joint" : "thigh_inclination"; }

std::string file_hash(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ParamError(path + ": cannot open file");
  std::uint64_t h = 1469598103934665603ull;
  char buf[4096];
  while (f.read(buf, sizeof buf) || f.gcount() > 0) {
    for (std::streamsize i = 0; i < f.gcount(); ++i) {
      h ^= static_cast<unsigned char>(buf[i]);
      h *= 1099511628211ull;
    }
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016" PRIx64, h);
  return out;
}

namespace {

std::string fmt_num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.10g", v);
  return b;
}

ParamInfo info_from(const Field& root, const std::string& path) {
  ParamInfo info;
  info.path = path;
  if (!root.value().is_object()) root.fail("a JSON object at the top level");
  const int version = root["tandem_params"].integer();
  if (version != 1) root["tandem_params"].fail("schema version 1");
  info.method = root["method"].str();
  if (info.method != "clme" && info.method != "mlcm" && info.method != "fsm" && info.method != "phase")
    root["method"].fail_msg("unknown method \"" + info.method + "\" (expected \"clme\", \"mlcm\", \"fsm\" or \"phase\")");
  info.name = root.str_or("name", "");
  info.source = root.str_or("source", "");
  info.activity = root.str_or("activity", "");
  info.hip_angle_def = parse_hip_angle_def(root["hip_angle_def"].str(), path + ": field hip_angle_def");
  if (root.has("prosthetic_side")) {
    const Field ps = root["prosthetic_side"];
    const std::string v = ps.str();
    const std::optional<Side> side = parse_side(v);
    if (v == "any")
      info.prosthetic_side = Side::kNone;
    else if (side && v == to_string(*side))
      info.prosthetic_side = *side;
    else
      ps.fail_msg("expected \"left\", \"right\" or \"any\", got \"" + v + "\"");
  }
  info.hash = file_hash(path);
  // The design control rate (and the accepted range), common to every method.
  auto rate_ok = [](double r) { return std::isfinite(r) && r >= kControlRateMinHz && r <= kControlRateMaxHz; };
  const std::string rate_range = "a rate in " + fmt_num(kControlRateMinHz) + ".." + fmt_num(kControlRateMaxHz) + " Hz";
  const Field cr = root["control_rate"];
  info.control_rate = cr.num();
  if (!rate_ok(info.control_rate)) cr.fail(rate_range);
  info.control_rate_min = info.control_rate_max = info.control_rate;
  if (root.has("control_rate_range")) {
    const Field rr = root["control_rate_range"];
    const std::vector<double> r = rr.vec(2);
    if (!rate_ok(r[0]) || !rate_ok(r[1])) rr.fail("[min, max] with both in " + fmt_num(kControlRateMinHz) + ".." +
                                                   fmt_num(kControlRateMaxHz) + " Hz");
    if (!(r[0] <= info.control_rate && info.control_rate <= r[1]))
      rr.fail_msg("expected [min, max] with min <= control_rate (" + fmt_num(info.control_rate) + " Hz) <= max, got [" +
                  fmt_num(r[0]) + ", " + fmt_num(r[1]) + "]");
    info.control_rate_min = r[0];
    info.control_rate_max = r[1];
  }
  return info;
}

std::vector<std::string> labels(const Field& f) {
  std::vector<std::string> out;
  const std::size_t n = f.size();
  for (std::size_t i = 0; i < n; ++i) out.push_back(f.at(i).str());
  return out;
}

}  // namespace

ParamInfo read_param_info(const std::string& path) {
  const json j = detail::parse_json_file(path);
  return info_from(Field(j, path, ""), path);
}

void check_control_rate(const ParamInfo& info, double rate_hz, const std::string& what) {
  if (!(std::isfinite(rate_hz) && rate_hz >= kControlRateMinHz && rate_hz <= kControlRateMaxHz))
    throw std::invalid_argument(what + ": expected a finite rate in " + fmt_num(kControlRateMinHz) + ".." +
                                fmt_num(kControlRateMaxHz) + " Hz, got " + fmt_num(rate_hz));
  // a relative 1e-9 absorbs decimal round trips (e.g. 1 / 0.001)
  const double tol = 1e-9 * rate_hz;
  if (rate_hz < info.control_rate_min - tol || rate_hz > info.control_rate_max + tol) {
    const std::string range = info.control_rate_min == info.control_rate_max
                                  ? fmt_num(info.control_rate) + " Hz (field control_rate)"
                                  : fmt_num(info.control_rate_min) + ".." + fmt_num(info.control_rate_max) +
                                        " Hz (field control_rate_range)";
    throw ParamError(info.path + ": " + what + " " + fmt_num(rate_hz) + " Hz is outside the rates this file was designed for: " +
                     range + "; a file may declare the rates it accepts as control_rate_range [min, max] Hz");
  }
}

void check_prosthetic_side(const ParamInfo& info, Side requested, const std::string& what) {
  if (requested == Side::kNone || info.prosthetic_side == Side::kNone || info.prosthetic_side == requested) return;
  throw ParamError(info.path + ": field prosthetic_side: the file is for the " + to_string(info.prosthetic_side) +
                   " prosthetic side, not the " + to_string(requested) + " one (" + what +
                   "); fit a file for that leg, or run it on the side it was fitted for");
}

detail::ParamFile detail::open_param_file(const std::string& path, const char* method) {
  ParamFile f;
  f.root = parse_json_file(path);
  const Field root(f.root, path, "");
  f.info = info_from(root, path);
  if (f.info.method != method) root["method"].fail(std::string("\"") + method + "\"");
  return f;
}

template <typename S>
LoadedClme<S> load_clme(const std::string& path) {
  const detail::ParamFile file = detail::open_param_file(path, "clme");
  const Field root(file.root, path, "");
  LoadedClme<S> out;
  out.info = file.info;

  const Field units = root["units"];
  const std::string ang_unit = units["angle"].str();
  const double ang = angle_to_rad(parse_angle_unit(ang_unit, path + ": field units.angle"));
  // a physical range given in deg (deg/s, ...) for a field in the file's angle unit
  const double deg = kPi<double> / 180.0;
  auto deg_range = [&](Range r, const std::string& per = "") { return r.in_unit(ang / deg, ang_unit + per); };
  const std::string time_unit = units["time"].str();
  if (time_unit != "s") throw ParamError(path + ": field units.time: unknown unit \"" + time_unit + "\" (expected \"s\")");

  out.inputs = labels(root["inputs"]);
  out.outputs = labels(root["outputs"]);
  ClmeParams<S>& p = out.params;
  ClmeMapping<S>& m = p.mapping;
  m.n_human = static_cast<int>(out.inputs.size());
  m.n_prosthetic = static_cast<int>(out.outputs.size());
  if (m.n_human < 1 || m.n_human > kMaxHumanJoints) root["inputs"].fail("1..6 joint labels");
  if (m.n_prosthetic < 1 || m.n_prosthetic > kMaxProstheticJoints) root["outputs"].fail("1..2 joint labels");
  m.input_order = root.int_or("input_order", 2);
  m.output_order = root.int_or("output_order", 2);
  if (m.input_order != 2 && m.input_order != 3) root["input_order"].fail("2 or 3");
  if (m.output_order != 2 && m.output_order != 3) root["output_order"].fail("2 or 3");

  // K is dimensionless between quantities of equal derivative order and carries s^(d_in - d_out)
  // otherwise; every angular quantity scales by the same factor, so K is unit-free w.r.t. deg/rad.
  // k carries the output's angle unit.
  const Field mapping = root["mapping"];
  const Range k_range = Range::closed(-1e4, 1e4, "");  // coefficients: unit-free or s^(+-1)
  m.K = mapping["K"].mat(m.outputs(), m.inputs(), &k_range).template cast<S>();
  m.k = (Eigen::Map<const Eigen::VectorXd>(
             mapping["k"].vec(static_cast<std::size_t>(m.outputs()), deg_range(Range::closed(-1e5, 1e5, "deg"), " (/s^d)")).data(),
             m.outputs()) *
         ang)
            .template cast<S>();
  if (mapping.has("mean_h")) {
    const Field st = mapping;
    auto v = [&](const char* key, int n) -> Eigen::VectorXd {
      const std::vector<double> x =
          st[key].vec(static_cast<std::size_t>(n), deg_range(Range::closed(-1e5, 1e5, "deg"), " (/s^d)"));
      // evaluated here: an expression over the Map would outlive x (heap-use-after-free under ASan)
      return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(x.data(), n) * ang);
    };
    m.mean_h = v("mean_h", m.inputs()).template cast<S>();
    m.std_h = v("std_h", m.inputs()).template cast<S>();
    m.mean_p = v("mean_p", m.outputs()).template cast<S>();
    m.std_p = v("std_p", m.outputs()).template cast<S>();
  }

  const Field kal = root["kalman"];
  const std::string mode = kal.str_or("mode", "time_varying");
  KalmanGainMode gm;
  if (mode == "time_varying")
    gm = KalmanGainMode::kTimeVarying;
  else if (mode == "steady_state")
    gm = KalmanGainMode::kSteadyState;
  else
    kal["mode"].fail("\"time_varying\" or \"steady_state\"");
  const Field q = kal["process_noise"];
  const Field rn = kal["measurement_noise"];
  if (rn.size() != static_cast<std::size_t>(m.n_prosthetic))
    rn.fail("one " + std::to_string(m.output_order) + " x " + std::to_string(m.output_order) +
            " covariance per prosthetic joint");
  const double nominal_dt = kal["nominal_dt"].num(Range::closed(5e-5, 0.1, "s"));
  if (!(std::fabs(nominal_dt * out.info.control_rate - 1.0) <= 1e-6))
    kal["nominal_dt"].fail("1 / control_rate = " + fmt_num(1.0 / out.info.control_rate) + " s (the design rate " +
                           fmt_num(out.info.control_rate) + " Hz)");
  const double gate =
      kal.has("gate_chi2") ? kal["gate_chi2"].num(Range::positive(1e6, "")) : default_gate_chi2<double>();
  const int max_gated = kal.has("max_consecutive_gated") ? kal["max_consecutive_gated"].integer(1, 1000000) : 50;
  for (int jj = 0; jj < m.n_prosthetic; ++jj) {
    KalmanParams<S>& kp = p.kalman[jj];
    kp.order = m.output_order;
    kp.mode = gm;
    kp.nominal_dt = S(nominal_dt);
    kp.gate_chi2 = S(gate);
    kp.max_consecutive_gated = max_gated;
    const Field qj = q.value().is_array() ? q.at(static_cast<std::size_t>(jj)) : q;
    kp.process_noise = S(qj.num(deg_range(Range::positive(1e12, "deg"), "^2/s^3").in_unit(ang / deg, ang_unit + "^2/s^3")) * ang * ang);
    const Field rj = rn.at(static_cast<std::size_t>(jj));
    // covariances of angle (deg^2), velocity ((deg/s)^2), acceleration: one generous bound
    const Range r_range = deg_range(Range::closed(-1e12, 1e12, "deg"), "^2 (/s^d)").in_unit(ang / deg, ang_unit + "^2 (/s^d)");
    const Eigen::MatrixXd R = rj.mat(m.output_order, m.output_order, &r_range);
    for (int d = 0; d < m.output_order; ++d)
      if (!(R(d, d) > 0)) rj.fail_msg("negative or zero variance on the diagonal (entry " + std::to_string(d) + ")");
    if ((R - R.transpose()).cwiseAbs().maxCoeff() > 1e-9 * (1.0 + R.cwiseAbs().maxCoeff()))
      rj.fail_msg("covariance matrix is not symmetric");
    Eigen::LLT<Eigen::MatrixXd> llt(R);
    if (llt.info() != Eigen::Success) rj.fail_msg("covariance matrix is not positive definite");
    kp.R = (R * ang * ang).template cast<S>();
  }
  // Optional velocity-offset state: {"enabled": bool, "process_noise": angle^2/s^3 (one number or one
  // per prosthetic joint), "initial_sd": angle/s (likewise)}.
  if (kal.has("velocity_bias")) {
    const Field vb = kal["velocity_bias"];
    const Field en = vb["enabled"];
    if (!en.value().is_boolean()) en.fail("true or false");
    const bool enabled = en.value().get<bool>();
    // q_b like kalman.process_noise (angle^2/s^3), the initial sd in angle/s
    const Range qb_range = deg_range(Range::positive(1e12, "deg"), "^2/s^3").in_unit(ang / deg, ang_unit + "^2/s^3");
    const Range sd_range = deg_range(Range::positive(1e4, "deg"), "/s");
    const Range prior_range = deg_range(Range::closed(0, 1e4, "deg"), "/s");
    auto per_joint = [&](const char* key, int jj, const Range& r) {
      const Field f = vb[key];
      return (f.value().is_array() ? f.at(static_cast<std::size_t>(jj)) : f).num(r);
    };
    for (int jj = 0; jj < m.n_prosthetic; ++jj) {
      KalmanParams<S>& kp = p.kalman[jj];
      kp.velocity_bias = enabled;
      if (!enabled && !vb.has("process_noise") && !vb.has("initial_sd")) continue;
      kp.bias_process_noise = S(per_joint("process_noise", jj, qb_range) * ang * ang);
      kp.bias_initial_sd = S(per_joint("initial_sd", jj, sd_range) * ang);
      if (vb.has("velocity_prior_sd"))
        kp.velocity_prior_sd = S(per_joint("velocity_prior_sd", jj, prior_range) * ang);
      if (vb.has("start_blend_s")) kp.start_blend = S(per_joint("start_blend_s", jj, Range::closed(0, 10, "s")));
    }
  }

  if (root.has("limits")) {
    const Field lim = root["limits"];
    if (lim.has("angle_min") || lim.has("angle_max")) {
      const Range a_range = deg_range(Range::closed(-360, 360, "deg"));
      const std::vector<double> lo = lim["angle_min"].vec(static_cast<std::size_t>(m.n_human), a_range);
      const std::vector<double> hi = lim["angle_max"].vec(static_cast<std::size_t>(m.n_human), a_range);
      for (int i = 0; i < m.n_human; ++i) {
        p.angle_min[i] = S(lo[static_cast<std::size_t>(i)] * ang);
        p.angle_max[i] = S(hi[static_cast<std::size_t>(i)] * ang);
        if (!(lo[static_cast<std::size_t>(i)] < hi[static_cast<std::size_t>(i)]))
          lim["angle_max"].fail("angle_max > angle_min for every input joint");
      }
    }
    if (lim.has("velocity_abs_max"))
      p.velocity_abs_max = S(lim["velocity_abs_max"].num(deg_range(Range::positive(1e4, "deg"), "/s")) * ang);
    if (lim.has("accel_abs_max"))
      p.accel_abs_max = S(lim["accel_abs_max"].num(deg_range(Range::positive(1e7, "deg"), "/s^2")) * ang);
    if (lim.has("max_dt")) p.max_dt = S(lim["max_dt"].num(Range::positive(1, "s")));
    // The prosthetic joints' range: the Kalman state and the reference are bounded to it.
    if (lim.has("output_angle_min") || lim.has("output_angle_max")) {
      const Range o_range = deg_range(Range::closed(-360, 360, "deg"));
      const std::vector<double> lo = lim["output_angle_min"].vec(static_cast<std::size_t>(m.n_prosthetic), o_range);
      const std::vector<double> hi = lim["output_angle_max"].vec(static_cast<std::size_t>(m.n_prosthetic), o_range);
      for (int jj = 0; jj < m.n_prosthetic; ++jj) {
        if (!(lo[static_cast<std::size_t>(jj)] < hi[static_cast<std::size_t>(jj)]))
          lim["output_angle_max"].fail("output_angle_max > output_angle_min for every prosthetic joint");
        p.kalman[jj].angle_min = S(lo[static_cast<std::size_t>(jj)] * ang);
        p.kalman[jj].angle_max = S(hi[static_cast<std::size_t>(jj)] * ang);
      }
    }
    if (lim.has("output_velocity_abs_max")) {
      const Field ov = lim["output_velocity_abs_max"];
      const Range v_range = deg_range(Range::positive(1e4, "deg"), "/s");
      for (int jj = 0; jj < m.n_prosthetic; ++jj)
        p.kalman[jj].velocity_abs_max =
            S((ov.value().is_array() ? ov.at(static_cast<std::size_t>(jj)) : ov).num(v_range) * ang);
    }
  }
  if (root.has("safe")) {
    const Field sf = root["safe"];
    if (sf.has("angle")) {
      const std::vector<double> a =
          sf["angle"].vec(static_cast<std::size_t>(m.n_prosthetic), deg_range(Range::closed(-180, 180, "deg")));
      for (int jj = 0; jj < m.n_prosthetic; ++jj) p.safe_angle[jj] = S(a[static_cast<std::size_t>(jj)] * ang);
    }
    if (sf.has("hold_time")) p.hold_time = S(sf["hold_time"].num(Range::non_negative(60, "s")));
    if (sf.has("tau")) p.safe_tau = S(sf["tau"].num(Range::positive(60, "s")));
    if (sf.has("velocity_hold_tau")) p.velocity_hold_tau = S(sf["velocity_hold_tau"].num(Range::positive(60, "s")));
  }

  const Field ctl = root["controller"];
  // gains per angle unit: a range in N m/deg is multiplied (not divided) by the unit factor
  p.joint.kp = S(ctl["kp"].num(Range::non_negative(100, "N m/deg").in_unit(deg / ang, "N m/" + ang_unit)) / ang);
  p.joint.kd = S(ctl["kd"].num(Range::non_negative(10, "N m s/deg").in_unit(deg / ang, "N m s/" + ang_unit)) / ang);
  p.joint.torque_limit = S(ctl["torque_limit"].num(Range::positive(500, "N m")));
  p.joint.transmission_ratio = S(ctl["transmission_ratio"].num(Range::closed(-1000, 1000, "")));
  if (p.joint.transmission_ratio == S(0)) ctl["transmission_ratio"].fail("a non-zero number");

  const Status st = p.configure();
  if (!st.ok()) throw ParamError(path + ": " + st.error);
  return out;
}

template <typename S>
std::unique_ptr<Controller<S>> load_controller(const std::string& path) {
  const ParamInfo info = read_param_info(path);
  if (info.method == "clme") return std::make_unique<ClmeController<S>>(load_clme<S>(path).params);
  if (info.method == "mlcm") {
    auto c = std::make_unique<MlcmController<S>>(load_mlcm<S>(path).params);
    if (!c->init_status().ok()) throw ParamError(path + ": " + c->init_status().error);
    return c;
  }
  if (info.method == "fsm") return std::make_unique<FsmController<S>>(load_fsm<S>(path).params);
  if (info.method == "phase") return std::make_unique<PhaseController<S>>(load_phase<S>(path).params);
  throw ParamError(path + ": field method: \"" + info.method + "\" is not available in this build");
}

void save_clme(const std::string& path, const ClmeParams<double>& p, const ClmeFileMeta& meta) {
  const ClmeMapping<double>& m = p.mapping;
  const double ang = angle_to_rad(meta.unit);
  json j;
  j["tandem_params"] = 1;
  j["method"] = "clme";
  j["name"] = meta.name;
  j["source"] = meta.source;
  j["activity"] = meta.activity;
  j["hip_angle_def"] = to_string(meta.hip_angle_def);
  if (meta.write_prosthetic_side)
    j["prosthetic_side"] = meta.prosthetic_side == Side::kNone ? "any" : to_string(meta.prosthetic_side);
  // the design rate is the Kalman filter's nominal rate (rounded to 1e-6 Hz: 1 / 0.001 is 1000)
  j["control_rate"] = std::round(1e6 / p.kalman[0].nominal_dt) / 1e6;
  j["units"] = {{"angle", meta.unit == AngleUnit::kDeg ? "deg" : "rad"}, {"time", "s"}};
  j["inputs"] = meta.inputs;
  j["outputs"] = meta.outputs;
  j["input_order"] = m.input_order;
  j["output_order"] = m.output_order;
  auto rows = [](const Eigen::MatrixXd& M) {
    json a = json::array();
    for (Eigen::Index r = 0; r < M.rows(); ++r) {
      json row = json::array();
      for (Eigen::Index c = 0; c < M.cols(); ++c) row.push_back(M(r, c));
      a.push_back(row);
    }
    return a;
  };
  auto vec = [](const Eigen::VectorXd& v) {
    json a = json::array();
    for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(v(i));
    return a;
  };
  j["mapping"]["K"] = rows(m.K);
  j["mapping"]["k"] = vec(Eigen::VectorXd(m.k) / ang);
  if (m.mean_h.size() == m.inputs()) {
    j["mapping"]["mean_h"] = vec(Eigen::VectorXd(m.mean_h) / ang);
    j["mapping"]["std_h"] = vec(Eigen::VectorXd(m.std_h) / ang);
    j["mapping"]["mean_p"] = vec(Eigen::VectorXd(m.mean_p) / ang);
    j["mapping"]["std_p"] = vec(Eigen::VectorXd(m.std_p) / ang);
  }
  const KalmanParams<double>& k0 = p.kalman[0];
  j["kalman"]["mode"] = k0.mode == KalmanGainMode::kSteadyState ? "steady_state" : "time_varying";
  j["kalman"]["nominal_dt"] = k0.nominal_dt;
  j["kalman"]["gate_chi2"] = k0.gate_chi2;
  j["kalman"]["max_consecutive_gated"] = k0.max_consecutive_gated;
  json q = json::array(), rn = json::array();
  for (int jj = 0; jj < m.n_prosthetic; ++jj) {
    q.push_back(p.kalman[jj].process_noise / (ang * ang));
    rn.push_back(rows(Eigen::MatrixXd(p.kalman[jj].R) / (ang * ang)));
  }
  j["kalman"]["process_noise"] = q;
  j["kalman"]["measurement_noise"] = rn;
  if (k0.velocity_bias) {
    json bq = json::array(), bs = json::array(), bv = json::array(), bt = json::array();
    for (int jj = 0; jj < m.n_prosthetic; ++jj) {
      bq.push_back(p.kalman[jj].bias_process_noise / (ang * ang));
      bs.push_back(p.kalman[jj].bias_initial_sd / ang);
      bv.push_back(p.kalman[jj].velocity_prior_sd / ang);
      bt.push_back(p.kalman[jj].start_blend);
    }
    j["kalman"]["velocity_bias"] = {{"enabled", true}, {"process_noise", bq}, {"initial_sd", bs}, {"velocity_prior_sd", bv},
                                    {"start_blend_s", bt}};
  } else {
    j["kalman"]["velocity_bias"] = {{"enabled", false}};
  }
  json lo = json::array(), hi = json::array(), safe = json::array();
  for (int i = 0; i < m.n_human; ++i) {
    lo.push_back(p.angle_min[i] / ang);
    hi.push_back(p.angle_max[i] / ang);
  }
  json olo = json::array(), ohi = json::array(), ov = json::array();
  for (int jj = 0; jj < m.n_prosthetic; ++jj) {
    safe.push_back(p.safe_angle[jj] / ang);
    olo.push_back(p.kalman[jj].angle_min / ang);
    ohi.push_back(p.kalman[jj].angle_max / ang);
    ov.push_back(p.kalman[jj].velocity_abs_max / ang);
  }
  j["limits"] = {{"angle_min", lo},
                 {"angle_max", hi},
                 {"velocity_abs_max", p.velocity_abs_max / ang},
                 {"accel_abs_max", p.accel_abs_max / ang},
                 {"max_dt", p.max_dt},
                 {"output_angle_min", olo},
                 {"output_angle_max", ohi},
                 {"output_velocity_abs_max", ov}};
  j["safe"] = {{"angle", safe}, {"hold_time", p.hold_time}, {"tau", p.safe_tau}, {"velocity_hold_tau", p.velocity_hold_tau}};
  j["controller"] = {{"kp", p.joint.kp * ang},
                     {"kd", p.joint.kd * ang},
                     {"torque_limit", p.joint.torque_limit},
                     {"transmission_ratio", p.joint.transmission_ratio}};
  detail::write_file_atomic(path, j.dump(2) + "\n");
}

template LoadedClme<float> load_clme<float>(const std::string&);
template LoadedClme<double> load_clme<double>(const std::string&);
template std::unique_ptr<Controller<float>> load_controller<float>(const std::string&);
template std::unique_ptr<Controller<double>> load_controller<double>(const std::string&);

}  // namespace tandem::io
