#include "tandem/io/params.hpp"

#include <Eigen/Cholesky>
#include <cinttypes>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "json_fields.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "tandem/io/params_fsm.hpp"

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

ParamInfo info_from(const Field& root, const std::string& path) {
  ParamInfo info;
  info.path = path;
  if (!root.value().is_object()) root.fail("a JSON object at the top level");
  const int version = root["tandem_params"].integer();
  if (version != 1) root["tandem_params"].fail("schema version 1");
  info.method = root["method"].str();
  if (info.method != "clme" && info.method != "mlcm" && info.method != "fsm")
    root["method"].fail_msg("unknown method \"" + info.method + "\" (expected \"clme\", \"mlcm\" or \"fsm\")");
  info.name = root.str_or("name", "");
  info.source = root.str_or("source", "");
  info.activity = root.str_or("activity", "");
  info.hip_angle_def = parse_hip_angle_def(root["hip_angle_def"].str(), path + ": field hip_angle_def");
  info.hash = file_hash(path);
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
  const double ang = angle_to_rad(parse_angle_unit(units["angle"].str(), path + ": field units.angle"));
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
  m.K = mapping["K"].mat(m.outputs(), m.inputs()).template cast<S>();
  m.k = (Eigen::Map<const Eigen::VectorXd>(mapping["k"].vec(static_cast<std::size_t>(m.outputs())).data(),
                                           m.outputs()) *
         ang)
            .template cast<S>();
  if (mapping.has("mean_h")) {
    const Field st = mapping;
    auto v = [&](const char* key, int n) -> Eigen::VectorXd {
      const std::vector<double> x = st[key].vec(static_cast<std::size_t>(n));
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
  const double nominal_dt = kal["nominal_dt"].positive();
  const double gate = kal.has("gate_chi2") ? kal["gate_chi2"].positive() : default_gate_chi2<double>();
  const int max_gated = kal.int_or("max_consecutive_gated", 50);
  if (max_gated < 1) kal["max_consecutive_gated"].fail("an integer >= 1");
  for (int jj = 0; jj < m.n_prosthetic; ++jj) {
    KalmanParams<S>& kp = p.kalman[jj];
    kp.order = m.output_order;
    kp.mode = gm;
    kp.nominal_dt = S(nominal_dt);
    kp.gate_chi2 = S(gate);
    kp.max_consecutive_gated = max_gated;
    const Field qj = q.value().is_array() ? q.at(static_cast<std::size_t>(jj)) : q;
    kp.process_noise = S(qj.positive() * ang * ang);
    const Field rj = rn.at(static_cast<std::size_t>(jj));
    const Eigen::MatrixXd R = rj.mat(m.output_order, m.output_order);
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
    auto per_joint = [&](const char* key, int jj) {
      const Field f = vb[key];
      return (f.value().is_array() ? f.at(static_cast<std::size_t>(jj)) : f).positive();
    };
    for (int jj = 0; jj < m.n_prosthetic; ++jj) {
      KalmanParams<S>& kp = p.kalman[jj];
      kp.velocity_bias = enabled;
      if (!enabled && !vb.has("process_noise") && !vb.has("initial_sd")) continue;
      kp.bias_process_noise = S(per_joint("process_noise", jj) * ang * ang);
      kp.bias_initial_sd = S(per_joint("initial_sd", jj) * ang);
    }
  }

  if (root.has("limits")) {
    const Field lim = root["limits"];
    if (lim.has("angle_min") || lim.has("angle_max")) {
      const std::vector<double> lo = lim["angle_min"].vec(static_cast<std::size_t>(m.n_human));
      const std::vector<double> hi = lim["angle_max"].vec(static_cast<std::size_t>(m.n_human));
      for (int i = 0; i < m.n_human; ++i) {
        p.angle_min[i] = S(lo[static_cast<std::size_t>(i)] * ang);
        p.angle_max[i] = S(hi[static_cast<std::size_t>(i)] * ang);
        if (!(lo[static_cast<std::size_t>(i)] < hi[static_cast<std::size_t>(i)]))
          lim["angle_max"].fail("angle_max > angle_min for every input joint");
      }
    }
    if (lim.has("velocity_abs_max")) p.velocity_abs_max = S(lim["velocity_abs_max"].positive() * ang);
    if (lim.has("accel_abs_max")) p.accel_abs_max = S(lim["accel_abs_max"].positive() * ang);
    if (lim.has("max_dt")) p.max_dt = S(lim["max_dt"].positive());
    // The prosthetic joints' range: the Kalman state and the reference are bounded to it.
    if (lim.has("output_angle_min") || lim.has("output_angle_max")) {
      const std::vector<double> lo = lim["output_angle_min"].vec(static_cast<std::size_t>(m.n_prosthetic));
      const std::vector<double> hi = lim["output_angle_max"].vec(static_cast<std::size_t>(m.n_prosthetic));
      for (int jj = 0; jj < m.n_prosthetic; ++jj) {
        if (!(lo[static_cast<std::size_t>(jj)] < hi[static_cast<std::size_t>(jj)]))
          lim["output_angle_max"].fail("output_angle_max > output_angle_min for every prosthetic joint");
        p.kalman[jj].angle_min = S(lo[static_cast<std::size_t>(jj)] * ang);
        p.kalman[jj].angle_max = S(hi[static_cast<std::size_t>(jj)] * ang);
      }
    }
    if (lim.has("output_velocity_abs_max")) {
      const Field ov = lim["output_velocity_abs_max"];
      for (int jj = 0; jj < m.n_prosthetic; ++jj)
        p.kalman[jj].velocity_abs_max =
            S((ov.value().is_array() ? ov.at(static_cast<std::size_t>(jj)) : ov).positive() * ang);
    }
  }
  if (root.has("safe")) {
    const Field sf = root["safe"];
    if (sf.has("angle")) {
      const std::vector<double> a = sf["angle"].vec(static_cast<std::size_t>(m.n_prosthetic));
      for (int jj = 0; jj < m.n_prosthetic; ++jj) p.safe_angle[jj] = S(a[static_cast<std::size_t>(jj)] * ang);
    }
    if (sf.has("hold_time")) p.hold_time = S(sf["hold_time"].non_negative());
    if (sf.has("tau")) p.safe_tau = S(sf["tau"].positive());
    if (sf.has("velocity_hold_tau")) p.velocity_hold_tau = S(sf["velocity_hold_tau"].positive());
  }

  const Field ctl = root["controller"];
  p.joint.kp = S(ctl["kp"].non_negative() / ang);  // N m per angle unit -> N m/rad
  p.joint.kd = S(ctl["kd"].non_negative() / ang);  // N m s per angle unit -> N m s/rad
  p.joint.torque_limit = S(ctl["torque_limit"].positive());
  p.joint.transmission_ratio = S(ctl["transmission_ratio"].num());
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
    json bq = json::array(), bs = json::array();
    for (int jj = 0; jj < m.n_prosthetic; ++jj) {
      bq.push_back(p.kalman[jj].bias_process_noise / (ang * ang));
      bs.push_back(p.kalman[jj].bias_initial_sd / ang);
    }
    j["kalman"]["velocity_bias"] = {{"enabled", true}, {"process_noise", bq}, {"initial_sd", bs}};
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
