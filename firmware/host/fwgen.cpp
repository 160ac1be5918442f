// tandem_fwgen: writes the firmware's data source (fw_table.hpp) from parameter files and a recorded
// gait file, on the host, so the target needs no file I/O and no JSON parser.
//
//   tandem_fwgen --out fw_data.cpp --input angles.csv [--events events.csv] [--root DIR] [--samples N]
//                [params.json ...]
//
// The parameters are read by the normal loader (tandem::io::load_clme<float>, ...: validated, SI,
// float) and written as hex-float literals (exact). Only the configurable fields are written; the
// firmware calls the params' configure() itself (docs/firmware.md: "Configure on the target").
//
// Input stream (SI): sound side = left (hip_flexion_l_deg, knee_flexion_l_deg), velocities by central
// differences (one-sided at the ends); prosthetic side = right: thigh_angle = hip_flexion_r, the knee
// encoder stands in as knee_flexion_r; load_fz = 700 N in right stance, 0 N in right swing, from the
// events file (synthetic: the recording has no load cell).
//
// Adding a method: write an emitter (see emit_clme) and add it to kEmitters.
#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "tandem/io/params.hpp"
#include "tandem/io/table.hpp"

namespace {

using tandem::io::DataError;

std::string flt(float v) {
  if (std::isnan(v)) return "std::numeric_limits<float>::quiet_NaN()";
  if (std::isinf(v)) return v > 0 ? "std::numeric_limits<float>::infinity()" : "-std::numeric_limits<float>::infinity()";
  char b[64];
  std::snprintf(b, sizeof b, "%af", static_cast<double>(v));
  return b;
}

/// Writes assignments `lhs = value;` into the body of a make function.
struct Emit {
  std::ostringstream body;
  void f(const std::string& lhs, float v) { body << "  " << lhs << " = " << flt(v) << ";\n"; }
  void i(const std::string& lhs, long v) { body << "  " << lhs << " = " << v << ";\n"; }
  void raw(const std::string& line) { body << "  " << line << "\n"; }
  template <typename M>
  void mat(const std::string& lhs, const M& m) {
    body << "  " << lhs << ".resize(" << m.rows() << ", " << m.cols() << ");\n";
    for (Eigen::Index r = 0; r < m.rows(); ++r)
      for (Eigen::Index c = 0; c < m.cols(); ++c) f(lhs + "(" + std::to_string(r) + ", " + std::to_string(c) + ")", m(r, c));
  }
  template <typename V>
  void vec(const std::string& lhs, const V& v) {
    body << "  " << lhs << ".resize(" << v.size() << ");\n";
    for (Eigen::Index k = 0; k < v.size(); ++k) f(lhs + "(" + std::to_string(k) + ")", v(k));
  }
  template <typename T>
  void arr(const std::string& lhs, const T* a, int n) {
    for (int k = 0; k < n; ++k) f(lhs + "[" + std::to_string(k) + "]", a[k]);
  }
};

/// What an emitter returns: the C++ types and the header to include.
struct EntryCode {
  std::string include;          ///< e.g. "tandem/core/controller.hpp"
  std::string params_type;      ///< e.g. "tandem::ClmeParams<float>"
  std::string controller_type;  ///< e.g. "tandem::ClmeController<float>"
  std::string name;             ///< "<method>/<preset name>"
  float transmission_ratio = 1;
};

EntryCode emit_clme(const std::string& path, Emit& e) {
  const tandem::io::LoadedClme<float> L = tandem::io::load_clme<float>(path);
  const tandem::ClmeParams<float>& p = L.params;
  const tandem::ClmeMapping<float>& m = p.mapping;
  e.i("p.mapping.n_human", m.n_human);
  e.i("p.mapping.n_prosthetic", m.n_prosthetic);
  e.i("p.mapping.input_order", m.input_order);
  e.i("p.mapping.output_order", m.output_order);
  e.mat("p.mapping.K", m.K);
  e.vec("p.mapping.k", m.k);
  if (m.mean_h.size() > 0) {
    e.vec("p.mapping.mean_h", m.mean_h);
    e.vec("p.mapping.std_h", m.std_h);
    e.vec("p.mapping.mean_p", m.mean_p);
    e.vec("p.mapping.std_p", m.std_p);
  }
  for (int j = 0; j < tandem::kMaxProstheticJoints; ++j) {
    const tandem::KalmanParams<float>& k = p.kalman[j];
    const std::string kj = "p.kalman[" + std::to_string(j) + "]";
    e.i(kj + ".order", k.order);
    e.f(kj + ".process_noise", k.process_noise);
    if (k.R.size() > 0) e.mat(kj + ".R", k.R);
    e.raw(kj + ".mode = tandem::KalmanGainMode(" + std::to_string(static_cast<int>(k.mode)) + ");");
    e.f(kj + ".nominal_dt", k.nominal_dt);
    e.f(kj + ".gate_chi2", k.gate_chi2);
    e.i(kj + ".max_consecutive_gated", k.max_consecutive_gated);
  }
  e.arr("p.angle_min", p.angle_min, tandem::kMaxHumanJoints);
  e.arr("p.angle_max", p.angle_max, tandem::kMaxHumanJoints);
  e.f("p.velocity_abs_max", p.velocity_abs_max);
  e.f("p.accel_abs_max", p.accel_abs_max);
  e.f("p.max_dt", p.max_dt);
  e.f("p.velocity_hold_tau", p.velocity_hold_tau);
  e.f("p.hold_time", p.hold_time);
  e.arr("p.safe_angle", p.safe_angle, tandem::kMaxProstheticJoints);
  e.f("p.safe_tau", p.safe_tau);
  e.f("p.joint.kp", p.joint.kp);
  e.f("p.joint.kd", p.joint.kd);
  e.f("p.joint.torque_limit", p.joint.torque_limit);
  e.f("p.joint.transmission_ratio", p.joint.transmission_ratio);
  return {"tandem/core/controller.hpp", "tandem::ClmeParams<float>", "tandem::ClmeController<float>",
          "clme/" + L.info.name, p.joint.transmission_ratio};
}

// method -> emitter. MLCM/FSM: add {"mlcm", &emit_mlcm} once their loaders exist.
const std::map<std::string, std::function<EntryCode(const std::string&, Emit&)>> kEmitters = {
    {"clme", &emit_clme},
};

struct Record {
  double t;
  double ha[2], hv[2];
  double thigh, load, knee, knee_v;
};

std::vector<double> central_diff(const Eigen::VectorXd& x, const Eigen::VectorXd& t) {
  const Eigen::Index n = x.size();
  std::vector<double> v(static_cast<std::size_t>(n), 0.0);
  for (Eigen::Index i = 0; i < n; ++i) {
    const Eigen::Index a = i > 0 ? i - 1 : i, b = i + 1 < n ? i + 1 : i;
    v[static_cast<std::size_t>(i)] = (x(b) - x(a)) / (t(b) - t(a));
  }
  return v;
}

// Stance intervals of one side from "time_s,side,event" rows ("Foot Strike" / "Foot Off").
std::vector<std::pair<double, bool>> read_events(const std::string& path, const std::string& side) {
  std::ifstream f(path);
  if (!f) throw DataError(path + ": cannot open");
  std::string line;
  std::getline(f, line);
  if (line.rfind("time_s,side,event", 0) != 0) throw DataError(path + ": line 1: expected header time_s,side,event");
  std::vector<std::pair<double, bool>> ev;  // (time, stance after it)
  int ln = 1;
  while (std::getline(f, line)) {
    ++ln;
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string t, s, what;
    std::getline(ss, t, ',');
    std::getline(ss, s, ',');
    std::getline(ss, what);
    if (!what.empty() && what.back() == '\r') what.pop_back();
    if (s != side) continue;
    if (what != "Foot Strike" && what != "Foot Off")
      throw DataError(path + ": line " + std::to_string(ln) + ": unknown event \"" + what + "\"");
    ev.emplace_back(std::stod(t), what == "Foot Strike");
  }
  return ev;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    std::string out, input, events, root = ".";
    long max_samples = 0;
    std::vector<std::string> params;
    for (int a = 1; a < argc; ++a) {
      const std::string s = argv[a];
      auto next = [&]() -> std::string {
        if (a + 1 >= argc) throw std::runtime_error(s + ": expected a value");
        return argv[++a];
      };
      if (s == "--out") out = next();
      else if (s == "--input") input = next();
      else if (s == "--events") events = next();
      else if (s == "--root") root = next();
      else if (s == "--samples") max_samples = std::stol(next());
      else if (!s.empty() && s[0] == '-') throw std::runtime_error("unknown option " + s);
      else params.push_back(s);
    }
    if (out.empty() || input.empty()) throw std::runtime_error("usage: tandem_fwgen --out FILE --input CSV [--events CSV] [--root DIR] [params.json ...]");
    auto full = [&](const std::string& rel) { return rel.size() && rel[0] == '/' ? rel : root + "/" + rel; };

    // ---- recorded stream --------------------------------------------------------------------
    const tandem::io::Table tab = tandem::io::read_table(full(input));
    const double d2r = tandem::kPi<double> / 180.0;
    const Eigen::VectorXd t = tab.column("time_s");
    const Eigen::VectorXd hip = tab.column("hip_flexion_l_deg") * d2r, knee = tab.column("knee_flexion_l_deg") * d2r;
    const Eigen::VectorXd thigh = tab.column("hip_flexion_r_deg") * d2r, pknee = tab.column("knee_flexion_r_deg") * d2r;
    for (Eigen::Index i = 1; i < t.size(); ++i)
      if (!(t(i) > t(i - 1))) throw DataError(full(input) + ": time_s not increasing at row " + std::to_string(i + 2));
    const std::vector<double> hv = central_diff(hip, t), kv = central_diff(knee, t), pkv = central_diff(pknee, t);
    std::vector<std::pair<double, bool>> ev;
    if (!events.empty()) ev = read_events(full(events), "Right");
    Eigen::Index n = t.size();
    if (max_samples > 0 && max_samples < n) n = max_samples;

    std::ostringstream o;
    o << "// GENERATED by tandem_fwgen (firmware/host/fwgen.cpp). Do not edit.\n"
      << "// inputs: " << input << (events.empty() ? "" : " + " + events) << ", " << n << " samples\n";
    std::vector<EntryCode> entries;
    std::vector<std::string> bodies;
    std::vector<std::string> includes;
    for (const std::string& pf : params) {
      const tandem::io::ParamInfo info = tandem::io::read_param_info(full(pf));
      const auto it = kEmitters.find(info.method);
      if (it == kEmitters.end())
        throw std::runtime_error(pf + ": method \"" + info.method + "\" has no firmware emitter (firmware/host/fwgen.cpp)");
      Emit e;
      entries.push_back(it->second(full(pf), e));
      o << "// controller " << entries.size() - 1 << ": " << pf << " (file hash " << info.hash << ")\n";
      bodies.push_back(e.body.str());
      includes.push_back(entries.back().include);
    }
    o << "#include <cstddef>\n#include <cstdint>\n#include <limits>\n#include <new>\n\n#include \"fw_table.hpp\"\n";
    for (const std::string& inc : includes) o << "#include \"" << inc << "\"\n";
    o << "\nnamespace tandem::fw {\n\nconst char* const kInputSource = \"" << input << "\";\n";
    o << "const std::size_t kInputCount = " << n << ";\n";
    o << "// t, seq, {hip, knee}, {hip_vel, knee_vel}, thigh, load_fz, knee_angle, knee_velocity (SI)\n";
    o << "const InputRecord kInputs[] = {\n";
    for (Eigen::Index i = 0; i < n; ++i) {
      bool stance = !ev.empty() && !ev.front().second;  // before the first event: the opposite of it
      for (const auto& [te, st] : ev)
        if (te <= t(i) + 1e-9) stance = st;
      const auto F = [](double x) { return flt(static_cast<float>(x)); };
      const std::size_t k = static_cast<std::size_t>(i);
      o << "    {" << F(t(i)) << ", " << i << "u, {" << F(hip(i)) << ", " << F(knee(i)) << "}, {" << F(hv[k]) << ", "
        << F(kv[k]) << "}, " << F(thigh(i)) << ", " << F(stance ? 700.0 : 0.0) << ", " << F(pknee(i)) << ", "
        << F(pkv[k]) << "},\n";
    }
    o << "};\n\nnamespace {\n";
    for (std::size_t k = 0; k < entries.size(); ++k) {
      const EntryCode& c = entries[k];
      o << "\nalignas(" << c.controller_type << ") unsigned char g_storage_" << k << "[sizeof(" << c.controller_type
        << ")];\n"
        << "Controller<float>* make_" << k << "(Status& status) {\n"
        << "  " << c.params_type << " p;  // on the stack: only the controller's own copy stays in RAM\n"
        << bodies[k] << "  status = p.configure();\n  if (!status.ok()) return nullptr;\n"
        << "  return new (g_storage_" << k << ") " << c.controller_type << "(p);\n}\n";
    }
    o << "\n}  // namespace\n\nconst std::size_t kControllerCount = " << entries.size() << ";\n";
    o << "const ControllerEntry kControllers[] = {\n";
    for (std::size_t k = 0; k < entries.size(); ++k)
      o << "    {\"" << entries[k].name << "\", \"" << params[k] << "\", &make_" << k << ", "
        << flt(entries[k].transmission_ratio) << "},\n";
    o << "    {nullptr, nullptr, nullptr, 1.0f},  // end of table\n};\n\n}  // namespace tandem::fw\n";

    const std::string tmp = out + ".tmp";
    {
      std::ofstream f(tmp);
      f << o.str();
      if (!f) throw std::runtime_error(tmp + ": cannot write");
    }
    if (std::rename(tmp.c_str(), out.c_str()) != 0) throw std::runtime_error(out + ": cannot write");
    return 0;
  } catch (const std::exception& ex) {
    std::cerr << "tandem_fwgen: " << ex.what() << "\n";
    return 1;
  }
}
