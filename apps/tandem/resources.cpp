// Where the command line finds files: the naming rule is io::resolve_input (tandem/io/input_names.hpp,
// shared with the Python module); this file knows where the program's bundled files are
// (data_root(): an install layout change touches it only).
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <system_error>

#include "command.hpp"
#include "tandem/io/files.hpp"
#include "tandem/io/input_names.hpp"

namespace tandem::app {

namespace fs = std::filesystem;

namespace {

std::string g_data_dir;

/// The folder of the running executable ("" if unknown).
fs::path exe_dir() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? fs::path() : p.parent_path();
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

std::string resolve_input(const std::string& spec) { return io::resolve_option_input(spec, data_root()); }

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

}  // namespace tandem::app
