// Parameter files (JSON, one schema for every method; docs/parameter_files.md).
//
// Files are in the units their "units" block names (the papers' degrees, deg/s, N m/deg, km/h);
// loading converts to SI and validates every field. Any problem is a ParamError whose message names
// the file and the field: missing, wrong shape, non-finite, negative variance, non-positive-definite
// covariance, unknown method, unknown unit.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "tandem/core/clme.hpp"
#include "tandem/core/controller.hpp"
#include "tandem/io/errors.hpp"
#include "tandem/io/side.hpp"

namespace tandem::io {

enum class AngleUnit { kDeg, kRad };
enum class SpeedUnit { kKmh, kMs };
/// Which "hip angle" a mapping expects (DESIGN.md, conventions): the hip joint angle (thigh relative
/// to pelvis, motion capture, goniometer) or the thigh inclination to the vertical (thigh IMU).
enum class HipAngleDef { kHipJoint, kThighInclination };

double angle_to_rad(AngleUnit u);   ///< factor: value_in_unit * factor = rad
double speed_to_ms(SpeedUnit u);    ///< factor: value_in_unit * factor = m/s
AngleUnit parse_angle_unit(const std::string& s, const std::string& where);  ///< "deg" | "rad"
SpeedUnit parse_speed_unit(const std::string& s, const std::string& where);  ///< "km/h" | "m/s"
HipAngleDef parse_hip_angle_def(const std::string& s, const std::string& where);
const char* to_string(HipAngleDef d);

/// What every parameter file says about itself.
struct ParamInfo {
  std::string path;
  std::string method;        ///< "clme", "mlcm", "fsm"
  std::string name;
  std::string source;        ///< provenance (paper and table, or the fit command)
  std::string activity;      ///< "level", "stair_ascent", "stair_descent", ... (may be empty)
  HipAngleDef hip_angle_def = HipAngleDef::kHipJoint;
  std::string hash;          ///< FNV-1a 64 of the file bytes, hex: the file's identity in reports
  /// Hz, the control rate the parameters were designed for (field control_rate, every method): the
  /// default rate of `tandem run` and `tandem sim`.
  double control_rate = 0;
  /// Hz, the rates the file accepts (field control_rate_range [min, max]; without it, control_rate
  /// alone). The runtime, the C ABI and the commands refuse any other rate.
  double control_rate_min = 0, control_rate_max = 0;
  /// The leg the file is for (optional field prosthetic_side: "left", "right", or "any" for a file
  /// fitted on both legs): kNone when absent or "any" (the paper presets), then it suits either side.
  Side prosthetic_side = Side::kNone;
};

/// Reads only the common header (method, name, ..., control rate) of a parameter file.
ParamInfo read_param_info(const std::string& path);

/// Checks a control rate: finite and within [kControlRateMinHz, kControlRateMaxHz] (else
/// std::invalid_argument "<what>: expected a finite rate in 10..10000 Hz, got X"), and within the
/// file's declared range (else ParamError naming the file, the rate and the range). `what` names
/// where the rate came from (e.g. "--rate", "tandem_create: rate_hz").
void check_control_rate(const ParamInfo& info, double rate_hz, const std::string& what = "rate");

/// Refuses a parameter file recorded for the other leg: a ParamError "<file>: field prosthetic_side:
/// the file is for the <recorded> prosthetic side, not the <requested> one (<what>)". A file that
/// records no side (info.prosthetic_side kNone) suits either; `requested` kNone checks nothing. `what`
/// names where the requested side came from ("--prosthetic-side right", "tandem_create_for_side").
void check_prosthetic_side(const ParamInfo& info, Side requested, const std::string& what);

template <typename S>
struct LoadedClme {
  ClmeParams<S> params;      ///< configured (validated, Kalman steady state derived), SI
  ParamInfo info;
  std::vector<std::string> inputs;   ///< labels of the observed human joints, in order
  std::vector<std::string> outputs;  ///< labels of the prosthetic joints, in order
};

template <typename S>
LoadedClme<S> load_clme(const std::string& path);

/// Loads any method's parameter file into its controller behind the common interface.
template <typename S>
std::unique_ptr<Controller<S>> load_controller(const std::string& path);

/// What save_clme writes besides the parameters.
struct ClmeFileMeta {
  std::string name;
  std::string source;
  std::string activity = "level";
  HipAngleDef hip_angle_def = HipAngleDef::kHipJoint;
  std::vector<std::string> inputs;
  std::vector<std::string> outputs;
  AngleUnit unit = AngleUnit::kDeg;
  /// Written as the field prosthetic_side: "left" / "right" (a fit on one leg: the regression is
  /// side-specific), kNone: "any" (a fit on both legs).
  Side prosthetic_side = Side::kNone;
  bool write_prosthetic_side = false;  ///< false: no prosthetic_side field (a preset's layout)
};

/// Writes a CLME parameter file (atomically) that load_clme reads back to the same values.
void save_clme(const std::string& path, const ClmeParams<double>& p, const ClmeFileMeta& meta);

/// FNV-1a 64-bit hash of a file's bytes, as 16 hex digits.
std::string file_hash(const std::string& path);

}  // namespace tandem::io
