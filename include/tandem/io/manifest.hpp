// Trial manifests and format-independent trial loading (docs/training.md, docs/data_formats.md).
//
// A manifest lists the recorded trials of a training set, each with its subject and its column map:
//   { "tandem_manifest": 1,
//     "activity": "level",                     // optional: activity label of the whole set
//     "prosthetic_side": "right",              // optional: left | right | both
//     "map": "builtin:opensim_ik:+1",          // optional: default column map of every trial
//     "trials": [
//       {"subject": "2014001", "file": "2014001_C4_05_ik.mot"},
//       {"subject": "S2", "file": "walk2.csv", "map": "walk_map.json", "name": "S2 walk 2"} ] }
// Relative file and map paths are relative to the manifest's folder, never to the current
// directory, so a manifest works from anywhere. A manifest of data kept elsewhere (a data set a user
// downloads, not shipped with tandem) names its folder with "base": trial files are then relative to
// base, base itself is relative to the manifest's folder, and the caller may override it
// (`--manifest-base DIR` on the command line: a path relative to the current directory). Column
// maps stay relative to the manifest. A map is a column-map JSON file (csv_reader.hpp) or a built-in map:
//   builtin:opensim_ik:+1   OpenSim IK, knee flexion positive (Rajagopal-based, Schreiber 2019)
//   builtin:opensim_ik:-1   OpenSim IK, knee flexion negative (Gait2354 / Gait2392 / Gait10dof18musc)
//   builtin:plugin_gait     Vicon Plug-in-Gait angle points L/RHipAngles.X, ... (C3D)
//   builtin:plugin_gait:V   the same with a label suffix (LHipAnglesV, ...)
// Unknown keys are errors (a typo must not silently drop a trial's subject). ParamError
// "<manifest>: field trials[2].subject: missing".
#pragma once

#include <string>
#include <vector>

#include "tandem/io/csv_reader.hpp"
#include "tandem/io/trial.hpp"

namespace tandem::io {

struct TrialSpec {
  std::string file;     ///< resolved path
  std::string subject;  ///< non-empty
  std::string map;      ///< resolved map spec (path or builtin:...)
  std::string name;     ///< for reports; default: the file name
};

struct TrialManifest {
  std::string path;
  std::string base;              ///< resolved folder of the trial files (the manifest's folder without "base")
  std::string activity;          ///< "" when absent
  std::string prosthetic_side;   ///< "" when absent, else left | right | both
  std::vector<TrialSpec> trials; ///< at least one
};

/// Reads and checks a manifest. `base_override`, when not empty, replaces the manifest's "base" (and
/// the manifest's folder) as the folder of relative trial files; a missing folder is a DataError
/// naming it and where it came from.
TrialManifest read_trial_manifest(const std::string& path, const std::string& base_override = "");

/// A column map from a spec: "builtin:..." (above) or a column-map JSON file.
ColumnMap resolve_column_map(const std::string& spec);

/// Reads a trial by its extension: .c3d (read_c3d_trial), .mot / .sto (read_opensim), anything else
/// as a delimited text table (read_csv). DataError naming the file on any problem.
Trial read_gait_trial(const std::string& path, const ColumnMap& map);

}  // namespace tandem::io
