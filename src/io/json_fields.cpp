#include "json_fields.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <system_error>

namespace tandem::io::detail {

json parse_json_file(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw ParamError(path + ": cannot open file");
  std::stringstream ss;
  ss << f.rdbuf();
  try {
    return json::parse(ss.str());
  } catch (const json::exception& e) {
    // parse_error, and out_of_range for a number literal that overflows (e.g. 1e400)
    throw ParamError(path + ": not valid JSON (" + std::string(e.what()) + ")");
  }
}

void only_keys(const Field& f, std::initializer_list<const char*> allowed, bool comments) {
  if (!f.value().is_object()) f.fail("an object");
  for (auto it = f.value().begin(); it != f.value().end(); ++it) {
    if (comments && !it.key().empty() && it.key()[0] == '_') continue;
    bool known = false;
    for (const char* a : allowed)
      if (it.key() == a) known = true;
    if (!known) {
      std::string list;
      for (const char* a : allowed) list += (list.empty() ? "" : ", ") + std::string(a);
      const std::string where = f.path().empty() ? it.key() : f.path() + "." + it.key();
      throw ParamError(f.file() + ": field " + where + ": unknown field (expected one of: " + list + ")");
    }
  }
}

template <typename S>
void read_heel_strike(const Field& hs, HeelStrikeParams<S>& h) {
  auto pos = [&](const char* key, S def) { return hs.has(key) ? S(hs[key].positive()) : def; };
  auto nonneg = [&](const char* key, S def) { return hs.has(key) ? S(hs[key].non_negative()) : def; };
  auto num = [&](const char* key, S def) { return hs.has(key) ? S(hs[key].num()) : def; };
  h.on_delta = pos("on_delta", h.on_delta);
  h.off_delta = num("off_delta", h.off_delta);
  if (!(double(h.off_delta) < double(h.on_delta))) hs["off_delta"].fail("a number < on_delta (hysteresis)");
  h.release_time = nonneg("release_time", h.release_time);
  h.min_interval = pos("min_interval", h.min_interval);
  if (hs.has("fz0_mode")) {
    const std::string m = hs["fz0_mode"].str();
    if (m == "fixed")
      h.fz0_mode = Fz0Mode::kFixed;
    else if (m == "startup")
      h.fz0_mode = Fz0Mode::kStartup;
    else
      hs["fz0_mode"].fail("\"fixed\" or \"startup\"");
  }
  h.fz0 = num("fz0", h.fz0);
  h.calibration_time = pos("calibration_time", h.calibration_time);
  h.calibration_max_spread = pos("calibration_max_spread", h.calibration_max_spread);
  h.calibration_max_abs = pos("calibration_max_abs", h.calibration_max_abs);
  if (hs.has("fz_range")) {
    const Field f = hs["fz_range"];
    const std::vector<double> v = f.vec(2);
    if (!(v[0] < v[1])) f.fail("[min, max] with min < max");
    h.fz_min = S(v[0]);
    h.fz_max = S(v[1]);
  }
  h.stuck_time = pos("stuck_time", h.stuck_time);
}

template void read_heel_strike<float>(const Field&, HeelStrikeParams<float>&);
template void read_heel_strike<double>(const Field&, HeelStrikeParams<double>&);

json heel_strike_json(const HeelStrikeParams<double>& h) {
  return json{{"on_delta", h.on_delta},
              {"off_delta", h.off_delta},
              {"release_time", h.release_time},
              {"min_interval", h.min_interval},
              {"fz0_mode", h.fz0_mode == Fz0Mode::kFixed ? "fixed" : "startup"},
              {"fz0", h.fz0},
              {"calibration_time", h.calibration_time},
              {"calibration_max_spread", h.calibration_max_spread},
              {"calibration_max_abs", h.calibration_max_abs},
              {"fz_range", {h.fz_min, h.fz_max}},
              {"stuck_time", h.stuck_time}};
}

void write_file_atomic(const std::string& path, const std::string& text) {
  const std::filesystem::path target(path);
  std::filesystem::path tmp = target;
  tmp += ".tmp~";
  {
    std::ofstream f(tmp, std::ios::binary | std::ios::trunc);
    if (!f) throw ParamError(path + ": cannot write file");
    f << text;
    f.flush();
    if (!f) {
      f.close();
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw ParamError(path + ": write failed");
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, target, ec);
  if (ec) {
    std::filesystem::remove(tmp, ec);
    throw ParamError(path + ": cannot replace file: " + ec.message());
  }
}

}  // namespace tandem::io::detail
