#include "tandem/io/opensim.hpp"

#include "tandem/io/files.hpp"

#include <cstdlib>
#include <fstream>
#include <sstream>

namespace tandem::io {

namespace {

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && (s[b] == ' ' || s[b] == '\t' || s[b] == '\r')) ++b;
  while (e > b && (s[e - 1] == ' ' || s[e - 1] == '\t' || s[e - 1] == '\r')) --e;
  return s.substr(b, e - b);
}

/// Strips trailing delimiters (some OpenSim writers pad every line with tabs to the column count).
std::string rstrip_tabs(const std::string& s) {
  std::size_t e = s.size();
  while (e > 0 && (s[e - 1] == '\t' || s[e - 1] == '\r' || s[e - 1] == ' ')) --e;
  return s.substr(0, e);
}

}  // namespace

StorageFile read_storage(const std::string& path) {
  const std::string text = read_file(path, kMaxTextTableBytes, "an OpenSim storage file (.mot/.sto)");

  StorageFile f;
  f.path = path;
  std::istringstream lines(text);
  std::string line;
  std::size_t lineno = 0;
  bool end = false;
  while (std::getline(lines, line)) {
    ++lineno;
    const std::string t = trim(line);
    if (t == "endheader") {
      end = true;
      break;
    }
    if (lineno == 1 && t.find('=') == std::string::npos) f.name = t;
    const auto eq = t.find('=');
    if (eq != std::string::npos) f.header[trim(t.substr(0, eq))] = trim(t.substr(eq + 1));
  }
  if (!end) throw DataError(path + ": no `endheader` line (read " + std::to_string(lineno) + " lines): not an OpenSim storage file or truncated header");
  f.header_lines = lineno;
  if (auto it = f.header.find("inDegrees"); it != f.header.end()) {
    f.has_in_degrees = true;
    if (it->second == "yes") f.in_degrees = true;
    else if (it->second == "no") f.in_degrees = false;
    else throw DataError(path + ": header: inDegrees must be yes or no, got \"" + it->second + "\"");
  }

  // The table: rest of the text, trailing tab padding removed line by line.
  std::string rest;
  while (std::getline(lines, line)) {
    rest += rstrip_tabs(line);
    rest += '\n';
  }
  if (!text.empty() && text.back() != '\n' && !rest.empty()) rest.pop_back();  // keep a missing final line end visible
  TableOptions opt;
  opt.delimiter = '\t';
  opt.allow_non_finite = true;
  opt.require_final_newline = true;
  // Line numbers in messages must be those of the file: pad with the header's line count.
  std::string padded(f.header_lines, '\n');
  padded += rest;
  opt.skip_lines = f.header_lines;
  f.table = parse_table(padded, path, opt);
  if (f.table.names.empty() || f.table.names[0] != "time")
    throw DataError(path + ":" + std::to_string(f.header_lines + 1) + ": first column must be \"time\", got \"" +
                    (f.table.names.empty() ? std::string() : f.table.names[0]) + "\"");

  auto check_count = [&](const char* key, std::size_t actual, const char* what) {
    auto it = f.header.find(key);
    if (it == f.header.end()) return;
    char* e = nullptr;
    const long v = std::strtol(it->second.c_str(), &e, 10);
    if (it->second.empty() || *e != '\0' || v < 0)
      throw DataError(path + ": header: " + key + " is not a count: \"" + it->second + "\"");
    if (static_cast<std::size_t>(v) != actual)
      throw DataError(path + ": header says " + key + "=" + it->second + " but the file has " + std::to_string(actual) +
                      " " + what + " (truncated or inconsistent file)");
  };
  check_count("nRows", static_cast<std::size_t>(f.table.rows()), "data rows");
  check_count("nColumns", f.table.names.size(), "columns");
  check_count("datarows", static_cast<std::size_t>(f.table.rows()), "data rows");
  check_count("datacolumns", f.table.names.size(), "columns");
  return f;
}

Trial storage_to_trial(const StorageFile& f, const ColumnMap& map) {
  for (const ColumnSpec& c : map.columns) {
    if (!f.has_in_degrees || c.quantity == Quantity::kForce || c.unit == Unit::kAuto) continue;
    const bool deg = c.unit == Unit::kDeg || c.unit == Unit::kDegPerS;
    if (deg != f.in_degrees)
      throw DataError(f.path + ": column \"" + c.column + "\": the map (" + map.origin + ") says " + to_string(c.unit) +
                      " but the header says inDegrees=" + (f.in_degrees ? "yes" : "no"));
  }
  const Unit au = f.has_in_degrees ? (f.in_degrees ? Unit::kDeg : Unit::kRad) : Unit::kAuto;
  Trial t = table_to_trial(f.table, map, au);
  if (f.has_in_degrees) t.metadata["opensim:inDegrees"] = f.in_degrees ? 1.0 : 0.0;
  return t;
}

Trial read_opensim(const std::string& path, const ColumnMap& map) { return storage_to_trial(read_storage(path), map); }

ColumnMap opensim_ik_map(double knee_sign) {
  ColumnMap m;
  m.origin = knee_sign < 0 ? "built-in OpenSim IK map (knee flexion negative: Gait2354/Gait2392/Gait10dof18musc)"
                           : "built-in OpenSim IK map (knee flexion positive: Rajagopal-based IK)";
  m.time_column = "time";
  m.add("hip_flexion_r", Joint::kHip, Side::kRight, Quantity::kAngle, Unit::kAuto, 1)
      .add("hip_flexion_l", Joint::kHip, Side::kLeft, Quantity::kAngle, Unit::kAuto, 1)
      .add("knee_angle_r", Joint::kKnee, Side::kRight, Quantity::kAngle, Unit::kAuto, knee_sign)
      .add("knee_angle_l", Joint::kKnee, Side::kLeft, Quantity::kAngle, Unit::kAuto, knee_sign)
      .add("ankle_angle_r", Joint::kAnkle, Side::kRight, Quantity::kAngle, Unit::kAuto, 1)
      .add("ankle_angle_l", Joint::kAnkle, Side::kLeft, Quantity::kAngle, Unit::kAuto, 1)
      .add("pelvis_tilt", Joint::kPelvisTilt, Side::kNone, Quantity::kAngle, Unit::kAuto, 1);
  return m;
}

}  // namespace tandem::io
