// OpenSim Storage files (.mot, .sto): a text header ending at the line `endheader`, then a
// tab-separated table with a header line (docs/data_formats.md). Written by OpenSim IK (joint
// coordinates, inDegrees=yes) and for ground reaction forces (ground_force_*_v[xyz]).
#pragma once

#include <map>
#include <string>

#include "tandem/io/csv_reader.hpp"

namespace tandem::io {

struct StorageFile {
  std::string path;
  std::string name;                              ///< first header line (e.g. "Coordinates")
  std::map<std::string, std::string> header;     ///< key=value lines of the header (version, nRows, ...)
  bool has_in_degrees = false;
  bool in_degrees = false;                       ///< inDegrees=yes
  Table table;                                   ///< the numeric table (time is the first column)
  std::size_t header_lines = 0;                  ///< lines up to and including `endheader`
};

/// Reads the header and the table. DataError "<file>:<line>: ..." when `endheader` is missing, a
/// row's cell count differs from the column header, a cell is not a number, nRows / nColumns (when
/// present) disagree with the table, inDegrees is neither yes nor no, or the first column is not time.
/// NaN cells are allowed here (checked for mapped columns by storage_to_trial / read_opensim).
StorageFile read_storage(const std::string& path);

/// Applies a column map to a storage file. Angle / velocity columns with unit "auto" take the unit
/// from inDegrees (error if the file has no inDegrees line); an explicit deg/rad that contradicts
/// inDegrees is an error (the file says one thing, the map another).
Trial storage_to_trial(const StorageFile& f, const ColumnMap& map);
Trial read_opensim(const std::string& path, const ColumnMap& map);

/// Built-in maps for OpenSim IK coordinates (hip_flexion_r/l, knee_angle_r/l, ankle_angle_r/l,
/// pelvis_tilt, unit auto). `knee_sign`: -1 for the Gait2354 / Gait2392 / Gait10dof18musc models
/// (knee flexion negative), +1 for Rajagopal-based IK such as the Schreiber 2019 subset.
ColumnMap opensim_ik_map(double knee_sign);

}  // namespace tandem::io
