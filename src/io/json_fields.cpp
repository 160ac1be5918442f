#include "json_fields.hpp"

#include <set>
#include <vector>

namespace tandem::io::detail {

namespace {

// One open object or array while parsing: its dotted path, the keys seen so far (objects) or the
// number of elements so far (arrays).
struct Open {
  bool object = false;
  std::string path;
  std::set<std::string> keys;
  std::string key;  // the key whose value comes next (objects)
  std::size_t count = 0;  // elements (arrays)
};

std::string child_path(const std::vector<Open>& stack) {
  if (stack.empty()) return "";
  const Open& top = stack.back();
  if (top.object) return top.path.empty() ? top.key : top.path + "." + top.key;
  return top.path + "[" + std::to_string(top.count) + "]";
}

}  // namespace

json parse_json_text(const std::string& text, const std::string& name) {
  if (text.size() > kMaxJsonBytes)
    throw ParamError(name + ": " + std::to_string(text.size()) + " bytes of JSON, more than the limit of " +
                     std::to_string(kMaxJsonBytes >> 20) + " MiB");
  std::vector<Open> stack;
  const json::parser_callback_t cb = [&](int depth, json::parse_event_t ev, json& parsed) -> bool {
    switch (ev) {
      case json::parse_event_t::object_start:
      case json::parse_event_t::array_start: {
        const std::string p = child_path(stack);
        if (depth >= kMaxJsonDepth)
          throw ParamError(name + ": field " + (p.empty() ? std::string("(top level)") : p) + ": JSON nested deeper than " +
                           std::to_string(kMaxJsonDepth) + " levels");
        Open o;
        o.object = ev == json::parse_event_t::object_start;
        o.path = p;
        stack.push_back(std::move(o));
        break;
      }
      case json::parse_event_t::key: {
        Open& top = stack.back();
        top.key = parsed.get<std::string>();
        if (!top.keys.insert(top.key).second)
          throw ParamError(name + ": field " + child_path(stack) +
                           ": duplicated key (each field may appear once in an object; which value was meant?)");
        break;
      }
      case json::parse_event_t::object_end:
      case json::parse_event_t::array_end:
        stack.pop_back();
        if (!stack.empty() && !stack.back().object) ++stack.back().count;
        break;
      case json::parse_event_t::value:
        if (!stack.empty() && !stack.back().object) ++stack.back().count;
        break;
    }
    return true;
  };
  try {
    return json::parse(text, cb);
  } catch (const json::exception& e) {
    // parse_error (with line and column), and out_of_range for a number literal that overflows (1e400)
    throw ParamError(name + ": not valid JSON (" + std::string(e.what()) + ")");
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
  const Range force_r = Range::closed(-1e5, 1e5, "N");
  auto num = [&](const char* key, S def, const Range& r) { return hs.has(key) ? S(hs[key].num(r)) : def; };
  h.on_delta = num("on_delta", h.on_delta, Range::positive(1e4, "N"));
  h.off_delta = num("off_delta", h.off_delta, Range::closed(-1e4, 1e4, "N"));
  if (!(double(h.off_delta) < double(h.on_delta))) hs["off_delta"].fail("a number < on_delta (hysteresis)");
  h.release_time = num("release_time", h.release_time, Range::non_negative(10, "s"));
  h.min_interval = num("min_interval", h.min_interval, Range::positive(10, "s"));
  if (hs.has("fz0_mode")) {
    const std::string m = hs["fz0_mode"].str();
    if (m == "fixed")
      h.fz0_mode = Fz0Mode::kFixed;
    else if (m == "startup")
      h.fz0_mode = Fz0Mode::kStartup;
    else
      hs["fz0_mode"].fail("\"fixed\" or \"startup\"");
  }
  h.fz0 = num("fz0", h.fz0, force_r);
  h.calibration_time = num("calibration_time", h.calibration_time, Range::positive(60, "s"));
  h.calibration_max_spread = num("calibration_max_spread", h.calibration_max_spread, Range::positive(1e4, "N"));
  h.calibration_max_abs = num("calibration_max_abs", h.calibration_max_abs, Range::positive(1e5, "N"));
  if (hs.has("fz_range")) {
    const Field f = hs["fz_range"];
    const std::vector<double> v = f.vec(2, force_r);
    if (!(v[0] < v[1])) f.fail("[min, max] with min < max");
    h.fz_min = S(v[0]);
    h.fz_max = S(v[1]);
  }
  h.stuck_time = num("stuck_time", h.stuck_time, Range::positive(60, "s"));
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

json parse_json_file(const std::string& path) {
  std::string text;
  try {
    text = read_file(path, kMaxJsonBytes, "a JSON file");
  } catch (const DataError& e) {
    throw ParamError(e.what());
  }
  return parse_json_text(text, path);
}

void write_file_atomic(const std::string& path, const std::string& text) {
  try {
    io::write_file_atomic(path, text, Overwrite::kReplace);
  } catch (const DataError& e) {
    throw ParamError(e.what());
  }
}

}  // namespace tandem::io::detail
