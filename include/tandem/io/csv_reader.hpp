// Column maps and the CSV reader (docs/data_formats.md).
//
// A column map says, for every column the trial needs, which joint and side it is, which quantity,
// its unit and its sign convention. Readers never guess from a column name: a column that is not in
// the map is ignored, a column of the map that is missing from the file is an error.
//
// JSON form (a file or a string):
//   { "time": {"column": "time_s", "unit": "s"},            // unit s | ms | frame (then "rate" Hz
//                                                           //  and "first_frame", default 1)
//     "columns": {
//       "hip_flexion_l_deg":  {"joint": "hip",  "side": "left", "quantity": "angle", "unit": "deg", "sign": 1},
//       "knee_angle_r":       {"joint": "knee", "side": "right", "unit": "deg", "sign": -1},
//       "ground_force_2_vy":  {"joint": "grf",  "side": "right", "quantity": "force", "unit": "N"} } }
// joint: hip | knee | ankle | pelvis_tilt | thigh | grf; side: left | right (none for pelvis_tilt);
// quantity: angle | velocity | force (default angle; force for grf); unit: deg | rad | deg/s | rad/s
// | N, or "auto" in .mot/.sto files (taken from the header's inDegrees); sign: +1 | -1 (required).
#pragma once

#include <string>
#include <vector>

#include "tandem/io/table.hpp"
#include "tandem/io/trial.hpp"

namespace tandem::io {

enum class Unit { kAuto, kDeg, kRad, kDegPerS, kRadPerS, kNewton };
enum class TimeUnit { kSecond, kMillisecond, kFrame };

struct ColumnSpec {
  std::string column;          ///< exact column name in the file (for C3D: "<point label>.X|Y|Z")
  Joint joint = Joint::kHip;
  Side side = Side::kNone;
  Quantity quantity = Quantity::kAngle;
  Unit unit = Unit::kAuto;
  double sign = 1;             ///< +1 or -1: multiplies the value so that tandem's convention holds
};

struct ColumnMap {
  std::string time_column = "time";
  TimeUnit time_unit = TimeUnit::kSecond;
  double frame_rate = 0;       ///< Hz, for TimeUnit::kFrame
  double first_frame = 1;      ///< frame number of t = 0, for TimeUnit::kFrame
  std::vector<ColumnSpec> columns;
  std::string origin;          ///< where the map came from (file name or "built-in ..."), for messages

  /// Adds an entry; returns *this so that maps can be built in code.
  ColumnMap& add(const std::string& column, Joint j, Side s, Quantity q, Unit u, double sign);
  /// ParamError (naming `origin`) on a duplicated column, a duplicated (joint, side, quantity), a
  /// unit that does not fit the quantity, a sign other than +-1, or a missing side for a leg channel.
  void validate() const;
};

/// Parses a column map from JSON text (`origin` names it in messages) or from a file. ParamError
/// "<origin>: field columns.<name>.<key>: expected ..., got ...".
ColumnMap parse_column_map(const std::string& json_text, const std::string& origin);
ColumnMap load_column_map(const std::string& path);

/// Factor that converts a value in `u` to SI (deg -> rad, deg/s -> rad/s, others 1). kAuto: invalid.
double to_si(Unit u);
const char* to_string(Unit u);

/// Builds a trial from a table with a map: time converted to s; each mapped column scaled to SI and
/// multiplied by its sign. DataError "<file>:<line>: ..." on a missing column, a non-finite cell of a
/// mapped column, non-monotonic or duplicated time. `auto_angle_unit` resolves Unit::kAuto for angles
/// and velocities (kDeg or kRad; kAuto itself: error if the map uses "auto").
Trial table_to_trial(const Table& table, const ColumnMap& map, Unit auto_angle_unit = Unit::kAuto);

/// Reads a delimited text file with one header line (comma, tab or semicolon) through a column map.
/// Cells of unmapped columns may be anything numeric or NaN; mapped cells must be finite.
Trial read_csv(const std::string& path, const ColumnMap& map);

/// Gait events from a CSV with columns time_s, side (Left/Right), event ("Foot Strike"/"Foot Off"),
/// as in data/btk_plugingait/*_events.csv. DataError with file:line on a bad row.
std::vector<Event> read_events_csv(const std::string& path);

/// An event vocabulary file: {"foot_strike": ["IC", ...], "foot_off": ["FC", ...]} (either key may be
/// absent; unknown keys are errors). The labels are added to the built-in ones
/// (EventVocabulary::builtin()). ParamError naming the file and the field.
EventVocabulary load_event_vocabulary(const std::string& path);

}  // namespace tandem::io
