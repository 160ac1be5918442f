// MLCM parameter files ("method": "mlcm"; docs/mlcm.md, params/mlcm/).
//
// Files are in the paper's units, named in their "units" block: angles in deg (or rad), speed in
// km/h (or m/s), time in s, length in m, force in N, Kp in N m per angle unit, Kd in N m s per angle
// unit. Loading converts to SI (v in m/s: B_1m and A1 are multiplied by 3.6 for km/h files) and
// validates every field; a problem is a ParamError naming the file and the field.
#pragma once

#include <string>

#include "tandem/core/mlcm.hpp"
#include "tandem/io/params.hpp"

namespace tandem::io {

template <typename S>
struct LoadedMlcm {
  MlcmParams<S> params;  ///< configured (validated, sizes derived), SI
  ParamInfo info;
  bool stance_swing_gains = false;  ///< the file gave two Kp/Kd values ([stance, swing])
};

template <typename S>
LoadedMlcm<S> load_mlcm(const std::string& path);

/// Writes an MLCM parameter file with a trained mapping (Phi and the Eq. 2/3 ranges) and lag model
/// (A0, A1, A2), all SI, taking every other field (units, gains, leg length, estimator limits, safety
/// limits, ...) from the parameter file `template_path`, in the template's units (km/h: B_1m and A1
/// are divided by 3.6). The result is validated like load_mlcm() before anything is written, and
/// written atomically: on any error (ParamError) no file is created or changed. `hip_angle_def`
/// ("hip_joint" | "thigh_inclination") states what the training hip angle was; empty keeps the
/// template's.
void save_mlcm(const std::string& path, const MlcmMapping<double>& mapping, const MlcmLagParams<double>& lag,
               const std::string& template_path, const std::string& name, const std::string& source,
               const std::string& hip_angle_def = "");
/// The same with a whole trained parameter set (eval::train_mlcm): its mapping, lag model and, when
/// they differ from the template's, its speed range (gait.speed_range, the training speeds) and leg
/// length (gait.leg_length).
void save_mlcm(const std::string& path, const MlcmParams<double>& trained, const std::string& template_path,
               const std::string& name, const std::string& source, const std::string& hip_angle_def = "");

}  // namespace tandem::io
