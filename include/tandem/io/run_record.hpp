// The result of one offline replay (`tandem replay`) or one simulation (`tandem sim`), as the
// directory `tandem report` reads. One format for both, so a report can put replays and simulations
// side by side. Layout of a run directory:
//   run.json        identity and summary: kind, controller, parameter file (path, name, FNV-1a hash),
//                   input (trial file or scenario), the prosthetic side (left | right), every file the run read (role, absolute path,
//                   FNV-1a hash), the command line, notes on the data, the scalar metrics, the gait
//                   events, and the list of time-series columns with their units
//   timeseries.csv  one header line, one row per control step; column 0 is "t_s"
// Column names carry their unit as a suffix (_deg, _degps, _nm, _s, _kmh, _ms, _n; none for counts
// and fault bit masks). Recommended names (a run writes the ones it has):
//   knee_measured_deg     the recorded (replay) or simulated (sim) prosthetic-side knee
//   knee_recorded_deg     sim only: the recorded knee the scenario came from
//   ref_angle_deg, ref_velocity_degps   the controller's knee reference
//   raw_angle_deg, raw_velocity_degps   CLME: Eq. (1) output before the Kalman filter
//   torque_nm, faults, speed_kmh, period_s, lag_s, phase
// The directory is written under a temporary name beside its target and renamed into place when
// complete (io::StagedDirectory): a run directory that exists is complete, a failed write leaves
// nothing behind, and an existing directory is replaced only when asked (Overwrite::kReplace, the
// command line's --force) and only when it is a run directory (holds run.json).
#pragma once

#include <Eigen/Core>
#include <map>
#include <string>
#include <vector>

#include "tandem/io/files.hpp"
#include "tandem/io/side.hpp"

namespace tandem::io {

struct RunEvent {
  double t = 0;         ///< s
  char side = 'R';      ///< 'L' or 'R'
  std::string kind;     ///< "heel_strike" or "toe_off"
};

struct RunRecord {
  std::string kind;          ///< "replay" or "sim"
  std::string controller;    ///< "clme", "mlcm", "fsm"
  std::string params_path, params_name, params_hash;
  std::string input;         ///< trial file or scenario name
  /// The replaced (prosthetic) leg of the run, run.json field "prosthetic_side" ("left" / "right");
  /// kNone: not recorded (run directories written before the field existed read as kNone).
  Side prosthetic_side = Side::kNone;
  std::vector<UsedFile> files;  ///< every file the run read: role, absolute path, hash
  std::string command;       ///< the command line that produced the run
  std::vector<std::string> notes;              ///< where the data differ from the papers' setting, etc.
  std::map<std::string, double> metrics;       ///< scalar metrics, units in the names
  std::vector<RunEvent> events;
  std::vector<std::string> columns;            ///< time-series column names, columns[0] == "t_s"
  Eigen::MatrixXd series;                      ///< rows x columns.size()

  /// Index of a column; -1 if absent.
  Eigen::Index column_index(const std::string& name) const;
  /// A column by name; DataError naming the run and the column if absent.
  Eigen::VectorXd column(const std::string& name) const;
};

/// Writes the run directory `dir` (run.json and timeseries.csv), see the layout above. Throws
/// DataError on an inconsistent record (no columns, columns[0] != "t_s", width mismatch,
/// non-increasing time), when `dir` exists and `ow` is kRefuse (or it is not a run directory), or on
/// a failed write. Non-finite cells are written as "nan" (a fault run may legitimately contain them).
void write_run(const std::string& dir, const RunRecord& r, Overwrite ow = Overwrite::kRefuse);

/// Reads a run directory written by write_run; DataError/ParamError naming the file and the problem.
RunRecord read_run(const std::string& dir);

/// Joins argv into one shell-quoted command line (for RunRecord::command).
std::string command_line(int argc, const char* const* argv);

}  // namespace tandem::io
