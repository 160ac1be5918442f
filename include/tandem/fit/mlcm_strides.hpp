// MLCM training groups from whole strides of sagittal kinematics (docs/training.md, "MLCM from
// markers"): the stride segmentation, speed and resampling behind `tandem fit mlcm --c3d`.
#pragma once

#include <string>
#include <vector>

#include "tandem/fit/gait.hpp"
#include "tandem/fit/markers.hpp"
#include "tandem/fit/mlcm_fit.hpp"

namespace tandem::fit {

struct MlcmStrideOptions {
  io::Joint hip = io::Joint::kThigh;  ///< kThigh (thigh inclination) or kHip (hip joint angle)
  int samples_per_cycle = 100;        ///< uniform samples per stride, heel strike included, next one not
  CycleLimits limits{};               ///< which strides count (duration, one toe off)
};

/// One MLCM group per complete stride of either side in marker kinematics (sagittal_from_markers):
/// from a Foot Strike to the next Foot Strike of the same side (the trial's events), both inside the
/// marker record; period = that duration, speed = progression_speed over it, hip and knee resampled
/// to `samples_per_cycle` points (linear interpolation). Labels "<file stem>:<L|R><n>". Strides
/// refused by the limits or not covered by the markers are described in `rejected` (if given).
/// io::DataError naming the file for a hip input other than kThigh / kHip, fewer than 10 samples per
/// stride or a missing channel.
std::vector<MlcmGroup> mlcm_groups_from_strides(const SagittalKinematics& k, const MlcmStrideOptions& o = {},
                                                std::vector<std::string>* rejected = nullptr);

}  // namespace tandem::fit
