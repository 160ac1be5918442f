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

}  // namespace tandem::io
