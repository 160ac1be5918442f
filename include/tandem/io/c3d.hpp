// C3D reader (docs/data_formats.md): header, parameter section, 3D point and analog data, in the
// processor formats Intel, DEC (VAX) and MIPS (SGI, big-endian), integer or floating-point storage,
// with POINT:SCALE and the ANALOG offsets and scales applied; EVENT group (labels, contexts, times);
// numeric PROCESSING values (leg length etc.).
//
// The parameter section is read by its own structure (entry after entry until a terminator, bounded
// by the data section or the end of the file); its block count is only a hint, wrong in several
// writers' files. Every count and pointer is checked against the file size before anything is
// allocated, and counts stored as floats are range-checked before they are converted.
//
// Every structural problem is a DataError "<file>: <place> (byte offset): <problem>": a file shorter
// than its header or its data section, a wrong header key byte, a parameter-section pointer outside
// the file, an unknown processor byte, a parameter entry that runs out of its section, counts that
// disagree between the header and the parameters (frames, points, analog samples), a frame rate
// that is not positive, a data pointer inside the parameters, a count that is not a whole number in
// range. Never a crash, never a silently shorter trial.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "tandem/io/csv_reader.hpp"
#include "tandem/io/trial.hpp"

namespace tandem::io {

enum class C3dProcessor { kIntel = 1, kDec = 2, kMips = 3 };

/// One parameter of the parameter section, decoded.
struct C3dParameter {
  std::string group;                   ///< upper case
  std::string name;                    ///< as in the file (look-ups ignore case)
  int type = 0;                        ///< -1 char, 1 byte, 2 int16, 4 float
  std::vector<int> dims;
  std::vector<double> numbers;         ///< types 1, 2, 4 (int16 as signed; see unsigned16())
  std::vector<std::string> strings;    ///< type -1: one string per column of the first dimension, right-trimmed
  std::size_t offset = 0;              ///< byte offset of the entry in the file, for messages
  /// int16 values read as unsigned (counts above 32767 such as POINT:FRAMES).
  std::vector<double> unsigned16() const;
};

struct C3dFile {
  std::string path;
  C3dProcessor processor = C3dProcessor::kIntel;
  bool float_storage = false;          ///< POINT:SCALE < 0
  double point_scale = 1;              ///< |POINT:SCALE|
  double point_rate = 0;               ///< Hz
  double analog_rate = 0;              ///< Hz (0 without analog channels)
  long first_frame = 1;                ///< 1-based frame number of the first stored frame
  long frames = 0;
  int analog_per_frame = 0;            ///< analog samples per channel per 3D frame
  std::map<std::string, C3dParameter> parameters;   ///< key "GROUP:NAME" (upper case)

  std::vector<std::string> point_labels;
  /// frames x (3 * points): X, Y, Z of every point in POINT:UNITS (angle points in ANGLE_UNITS);
  /// NaN where the point is invalid in that frame (residual word < 0).
  Eigen::MatrixXd points;
  Eigen::MatrixXd residuals;           ///< frames x points (NaN where invalid)
  std::vector<std::string> analog_labels, analog_units;
  Eigen::MatrixXd analog;              ///< (frames * analog_per_frame) x channels, scaled
  std::vector<Event> events;           ///< from the EVENT group, sorted by time
  /// Where the file deviates from the format and the reader chose a documented default (e.g. a
  /// missing ANALOG:OFFSET read as 0): empty for a conforming file.
  std::vector<std::string> warnings;

  const C3dParameter* find(const std::string& group, const std::string& name) const;
  /// The parameter, or a DataError naming the file and GROUP:NAME.
  const C3dParameter& get(const std::string& group, const std::string& name) const;
  /// Index of a point label, or -1.
  int point_index(const std::string& label) const;
  /// Time of frame i (0-based) in s, on the clock of the EVENT times: (first_frame - 1 + i) / rate.
  double frame_time(long i) const { return static_cast<double>(first_frame - 1 + i) / point_rate; }
};

/// Reads the whole file (see the header comment for the errors).
C3dFile read_c3d(const std::string& path);

/// Builds a trial from a C3D file: columns of the map are "<point label>.X" (or .Y / .Z); the unit
/// "auto" takes POINT:ANGLE_UNITS for points listed in POINT:ANGLES (an explicit unit that contradicts
/// it is an error). Events and leg length (PROCESSING LLegLength / RLegLength, mm -> metadata
/// "leg_length_left_m" / "leg_length_right_m") are copied; every numeric PROCESSING value is kept as
/// metadata "PROCESSING:<name>"; analog channels go to Trial::analog. A mapped point that is invalid
/// in any frame is a DataError naming the point and the frame (never a silent gap).
Trial c3d_to_trial(const C3dFile& f, const ColumnMap& map);
Trial read_c3d_trial(const std::string& path, const ColumnMap& map);

/// Built-in map for Vicon Plug-in-Gait model outputs: the X (sagittal) component of
/// L/R HipAngles, KneeAngles, AnkleAngles, sign +1 (PiG: flexion / dorsiflexion positive), unit auto.
/// `suffix` is appended to every label (e.g. "V" for LHipAnglesV). With `pelvis`, LPelvisAngles.X is
/// mapped as pelvis_tilt with sign -1 (PiG pelvic tilt is anterior positive, tandem's is posterior).
ColumnMap plugin_gait_map(const std::string& suffix = "", bool pelvis = false);

/// The label suffix of a Plug-in-Gait file's angle points: "" when it has LHipAngles, else "V"
/// (e.g. LHipAnglesV in data/btk_plugingait/PiG_Motion3_FF.c3d).
std::string plugin_gait_suffix(const C3dFile& f);

}  // namespace tandem::io
