#include "tandem/io/input_names.hpp"

#include "tandem/io/errors.hpp"

#include <algorithm>
#include <filesystem>
#include <system_error>

namespace tandem::io {

namespace fs = std::filesystem;

namespace {

constexpr std::string_view kPreset = "preset:";
constexpr std::string_view kData = "data:";

bool starts_with(const std::string& s, std::string_view p) { return s.rfind(p, 0) == 0; }

std::string preset_list(const std::string& data_root) {
  std::string s;
  for (const std::string& n : bundled_presets(data_root)) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none found" : s;
}

}  // namespace

bool is_bundled_name(const std::string& name) { return starts_with(name, kPreset) || starts_with(name, kData); }

std::vector<std::string> bundled_presets(const std::string& data_root) {
  const fs::path params = fs::path(data_root) / "params";
  std::vector<std::string> names;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(params, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (it->path().extension() == ".json")
      names.push_back(fs::relative(it->path(), params, ec).replace_extension().string());
  std::sort(names.begin(), names.end());
  return names;
}

std::string resolve_input(const std::string& name, const std::string& data_root, PlainPath plain) {
  if (starts_with(name, kPreset)) {
    std::string rel = name.substr(kPreset.size());
    if (rel.size() > 5 && rel.compare(rel.size() - 5, 5, ".json") == 0) rel.resize(rel.size() - 5);
    const fs::path p = fs::path(data_root) / "params" / (rel + ".json");
    std::error_code ec;
    if (rel.empty() || rel.find("..") != std::string::npos || !fs::is_regular_file(p, ec))
      throw InputNameError(name + ": no such bundled preset (looked for " + p.string() + "; bundled presets: " +
                           preset_list(data_root) + ")");
    return p.string();
  }
  if (starts_with(name, kData)) {
    const std::string rel = name.substr(kData.size());
    if (rel.empty() || rel.find("..") != std::string::npos)
      throw InputNameError(name + ": expected data:<folder>/<file> naming a bundled data file (under " +
                           (fs::path(data_root) / "data").string() + ")");
    return (fs::path(data_root) / "data" / rel).string();
  }
  if (plain == PlainPath::kOrBundled && !name.empty()) {
    const fs::path p(name);
    std::error_code ec;
    if (p.is_absolute() || fs::exists(p, ec)) return name;
    const fs::path in_root = fs::path(data_root) / p;
    if (!data_root.empty() && fs::exists(in_root, ec)) return in_root.lexically_normal().string();
  }
  return name;
}

std::string resolve_option_input(const std::string& name, const std::string& data_root) {
  try {
    return resolve_input(name, data_root);
  } catch (const InputNameError& e) {
    throw OptionError(e.what());
  }
}

}  // namespace tandem::io
