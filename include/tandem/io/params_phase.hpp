// Parameter files of the phase estimator ("method": "phase"; docs/phase.md, docs/parameter_files.md,
// params/phase/).
//
// Angles in the unit of "units.angle" (deg or rad): the thigh centre and amplitude, the knee model's
// constant term and its clamp ranges, the limits, the safe angle; angular velocities in that unit per
// s; the knee model's thigh terms are angle per angle (unitless); phases in cycles (0..1, 0 = heel
// strike), their variances in cycles^2; time in s, rates in 1/s, force in N, torque in N m, Kp in
// N m per angle unit, Kd in N m s per angle unit. Loading converts to SI and validates every field; a
// problem is a ParamError naming the file and the field.
#pragma once

#include <string>

#include "tandem/core/phase.hpp"
#include "tandem/io/params.hpp"

namespace tandem::io {

template <typename S>
struct LoadedPhase {
  PhaseParams<S> params;  ///< configured, SI
  ParamInfo info;  ///< info.prosthetic_side: the side the file was trained on (kNone: "any", both legs)
};

template <typename S>
LoadedPhase<S> load_phase(const std::string& path);

/// What save_phase writes besides the parameters.
struct PhaseFileMeta {
  std::string name;
  std::string source;
  std::string activity = "level";
  HipAngleDef hip_angle_def = HipAngleDef::kThighInclination;
  Side prosthetic_side = Side::kNone;  ///< written as "left", "right", or "any" for kNone (both legs)
  AngleUnit unit = AngleUnit::kDeg;
};

/// Writes every field of `p` (SI) in `meta.unit`. The parameters are validated (configure) first,
/// the file is written atomically and read back by load_phase<double> and load_phase<float>; on any
/// error (ParamError) an existing file is left as it was.
void save_phase(const std::string& path, const PhaseParams<double>& p, const PhaseFileMeta& meta);

}  // namespace tandem::io
