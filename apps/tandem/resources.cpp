// Where the command line finds files: plain paths as given, bundled presets and data by an explicit
// name (docs/parameter_files.md, "Naming files"). The one resolver of the program: an install
// layout change touches data_root() only.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <system_error>

#include "command.hpp"
#include "tandem/io/files.hpp"

namespace tandem::app {

namespace fs = std::filesystem;

namespace {

std::string g_data_dir;

constexpr const char* kPreset = "preset:";
constexpr const char* kData = "data:";

bool starts_with(const std::string& s, const char* p) { return s.rfind(p, 0) == 0; }

/// The folder of the running executable ("" if unknown).
fs::path exe_dir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : p.parent_path();
}

/// The bundled presets, "clme/vallery2009_level", ..., for messages.
std::string preset_list(const fs::path& params) {
  std::vector<std::string> names;
  std::error_code ec;
  for (auto it = fs::recursive_directory_iterator(params, ec); !ec && it != fs::recursive_directory_iterator();
       it.increment(ec))
    if (it->path().extension() == ".json")
      names.push_back(fs::relative(it->path(), params, ec).replace_extension().string());
  std::sort(names.begin(), names.end());
  std::string s;
  for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
  return s.empty() ? "none found" : s;
}

}  // namespace

void set_data_dir(const std::string& dir) { g_data_dir = dir; }

std::string data_root() {
  if (!g_data_dir.empty()) return g_data_dir;
  // Run from its build folder: the source tree it was built from. Installed: share/tandem.
  std::error_code ec;
  const fs::path exe = exe_dir();
  if (!exe.empty() && fs::equivalent(exe, TANDEM_BINARY_DIR, ec) && !ec) return TANDEM_SOURCE_DIR;
  if (!exe.empty()) {
    const fs::path installed = (exe / TANDEM_INSTALL_DATA_REL).lexically_normal();
    if (fs::is_directory(installed, ec)) return installed.string();
  }
  return TANDEM_INSTALL_DATA_DIR;
}

std::string bundled(const std::string& relative) { return (fs::path(data_root()) / relative).string(); }

std::string resolve_input(const std::string& spec) {
  if (starts_with(spec, kPreset)) {
    std::string name = spec.substr(std::string(kPreset).size());
    if (name.size() > 5 && name.compare(name.size() - 5, 5, ".json") == 0) name.resize(name.size() - 5);
    const fs::path params = fs::path(data_root()) / "params";
    const fs::path p = params / (name + ".json");
    std::error_code ec;
    if (name.empty() || name.find("..") != std::string::npos || !fs::is_regular_file(p, ec))
      throw UsageError(spec + ": no such bundled preset (looked for " + p.string() + "; bundled presets: " +
                       preset_list(params) + ")");
    return p.string();
  }
  if (starts_with(spec, kData)) {
    const std::string name = spec.substr(std::string(kData).size());
    if (name.empty() || name.find("..") != std::string::npos)
      throw UsageError(spec + ": expected data:<folder>/<file> naming a bundled data file");
    return (fs::path(data_root()) / "data" / name).string();
  }
  return spec;
}

CLI::Validator finite_range(double lo, double hi, const std::string& unit, bool lo_open) {
  const io::Range r{lo, hi, lo_open, unit};
  return CLI::Validator(
      [r](std::string& s) -> std::string {
        double v = 0;
        std::size_t pos = 0;
        try {
          v = std::stod(s, &pos);
        } catch (const std::exception&) {
          return "expected a number in " + r.text() + ", got \"" + s + "\"";
        }
        if (pos != s.size() || !r.contains(v)) return "expected a number in " + r.text() + ", got \"" + s + "\"";
        return std::string();
      },
      "NUMBER in " + r.text());
}

void refuse_output_is_input(const std::string& out_option, const std::string& out,
                            const std::vector<std::pair<std::string, std::string>>& option_and_input) {
  for (const auto& [opt, in] : option_and_input)
    if (io::same_file(out, in))
      throw UsageError(out_option + " " + out + " and " + opt + " " + in +
                       " are the same file: an output never replaces one of the run's inputs");
}

}  // namespace tandem::app
