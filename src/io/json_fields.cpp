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
