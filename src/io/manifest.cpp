#include "tandem/io/manifest.hpp"

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <filesystem>

#include "json_fields.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/opensim.hpp"

namespace tandem::io {

namespace {

using detail::Field;
namespace fs = std::filesystem;

void allowed_keys(const Field& f, std::initializer_list<const char*> keys) {
  if (!f.value().is_object()) f.fail("an object");
  for (auto it = f.value().begin(); it != f.value().end(); ++it)
    if (std::none_of(keys.begin(), keys.end(), [&](const char* k) { return it.key() == k; }))
      f[it.key()].fail_msg("unknown key");
}

constexpr const char* kBuiltin = "builtin:";

bool is_builtin(const std::string& s) { return s.rfind(kBuiltin, 0) == 0; }

std::string relative_to(const fs::path& dir, const std::string& p) {
  if (p.empty() || is_builtin(p) || fs::path(p).is_absolute()) return p;
  return (dir / p).lexically_normal().string();
}

std::string lower_ext(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

}  // namespace

TrialManifest read_trial_manifest(const std::string& path, const std::string& base_override) {
  const detail::json j = detail::parse_json_file(path);
  const Field root(j, path, "");
  allowed_keys(root, {"tandem_manifest", "activity", "prosthetic_side", "map", "trials", "notes", "base"});
  if (root.has("tandem_manifest") &&
      !(root["tandem_manifest"].value().is_number_integer() && root["tandem_manifest"].value().get<std::int64_t>() == 1))
    root["tandem_manifest"].fail("1 (the only manifest version)");
  TrialManifest m;
  m.path = path;
  const fs::path dir = fs::path(path).parent_path();
  // the folder of the trial files: --manifest-base, else "base" (relative to the manifest), else the manifest's folder
  fs::path files_dir = dir;
  if (!base_override.empty()) {
    files_dir = fs::path(base_override);
    if (!fs::is_directory(files_dir))
      throw DataError(base_override + ": no such folder (given as the base of the trial files of " + path + ")");
  } else if (root.has("base")) {
    const std::string b = root["base"].str();
    if (b.empty()) root["base"].fail("a folder");
    files_dir = fs::path(relative_to(dir, b));
    if (!fs::is_directory(files_dir))
      throw DataError(path + ": field base: the folder " + files_dir.string() +
                      " does not exist (get the data set it names, then give its folder with --manifest-base DIR)");
  }
  m.base = files_dir.string();
  m.activity = root.str_or("activity", "");
  m.prosthetic_side = root.str_or("prosthetic_side", "");
  if (!m.prosthetic_side.empty() && m.prosthetic_side != "left" && m.prosthetic_side != "right" &&
      m.prosthetic_side != "both")
    root["prosthetic_side"].fail("\"left\", \"right\" or \"both\"");
  const std::string default_map = root.str_or("map", "");
  const Field trials = root["trials"];
  if (trials.size() == 0) trials.fail("at least one trial");
  for (std::size_t i = 0; i < trials.size(); ++i) {
    const Field t = trials.at(i);
    allowed_keys(t, {"subject", "file", "map", "name"});
    TrialSpec s;
    s.file = relative_to(files_dir, t["file"].str());
    if (s.file.empty()) t["file"].fail("a file name");
    // an integer id as written (dump(): no wrap-around of ids beyond int, which would merge subjects)
    s.subject = t["subject"].value().is_number_integer() ? t["subject"].value().dump() : t["subject"].str();
    if (s.subject.empty()) t["subject"].fail("a non-empty subject id");
    const std::string mp = t.has("map") ? t["map"].str() : default_map;
    if (mp.empty()) t.fail_msg("no column map (give \"map\" here or at the top level)");
    s.map = relative_to(dir, mp);
    s.name = t.str_or("name", fs::path(s.file).filename().string());
    m.trials.push_back(std::move(s));
  }
  return m;
}

ColumnMap resolve_column_map(const std::string& spec) {
  if (!is_builtin(spec)) return load_column_map(spec);
  const std::string b = spec.substr(std::string(kBuiltin).size());
  if (b == "opensim_ik:+1" || b == "opensim_ik:1") return opensim_ik_map(+1);
  if (b == "opensim_ik:-1") return opensim_ik_map(-1);
  if (b == "plugin_gait") return plugin_gait_map("");
  if (b.rfind("plugin_gait:", 0) == 0) return plugin_gait_map(b.substr(12));
  throw ParamError("column map \"" + spec +
                   "\": unknown built-in map (expected builtin:opensim_ik:+1, builtin:opensim_ik:-1, "
                   "builtin:plugin_gait or builtin:plugin_gait:<suffix>)");
}

Trial read_gait_trial(const std::string& path, const ColumnMap& map) {
  if (!fs::exists(path)) throw DataError(path + ": no such file");
  const std::string e = lower_ext(path);
  if (e == ".c3d") return read_c3d_trial(path, map);
  if (e == ".mot" || e == ".sto") return read_opensim(path, map);
  return read_csv(path, map);
}

}  // namespace tandem::io
