// Sagittal-plane joint angles from skin markers of a C3D file (docs/training.md, "MLCM from markers").
//
// For data sets whose processed angles do not cover whole strides (the OpenSim IK windows of
// Schreiber & Moissenet 2019 are half a stride each) while the marker trajectories do. Per side,
// three lateral markers span the leg: hip (greater trochanter), knee (lateral femoral epicondyle),
// ankle (lateral malleolus); the pelvis is given by its anterior and posterior superior iliac spines.
//
// The lab frame is found from the data, never assumed: "up" is the coordinate axis along which the
// pelvis sits highest above the ankle markers; "forward" is the horizontal direction of the pelvis
// centre's displacement from the first to the last frame (at least 0.2 m, so a treadmill trial or a
// standing trial is refused). A segment from its proximal marker P to its distal marker D has the
// sagittal inclination  atan2((D - P) . forward, -(D - P) . up)  (0 hanging vertically, positive
// when the distal end is ahead). Then, in tandem's convention (trial.hpp):
//   thigh inclination = inclination(hip -> knee)                (kThigh)
//   knee flexion      = thigh inclination - inclination(knee -> ankle)   (kKnee)
//   pelvis tilt       = atan2((ASIS - PSIS) . up, (ASIS - PSIS) . forward)  (kPelvisTilt, posterior
//                       positive; the ASIS-PSIS line, so it carries the subject's anatomical offset of
//                       roughly -10 deg, unlike a model's pelvis_tilt)
//   hip joint angle   = thigh inclination - pelvis tilt          (kHip)
// These are marker-line angles: they differ from a fitted model's joint angles by a few degrees of
// offset (the markers are not on the bones' axes); tests/io/markers_test.cpp measures it against
// the OpenSim IK of the same trial.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tandem/io/c3d.hpp"
#include "tandem/io/trial.hpp"

namespace tandem::io {

struct SagittalMarkerSet {
  std::string left_prefix = "L_", right_prefix = "R_";  ///< side prefix of the leg markers
  std::string hip = "FTC";    ///< greater trochanter (ISB / Schreiber 2019 names)
  std::string knee = "FLE";   ///< lateral femoral epicondyle
  std::string ankle = "FAL";  ///< lateral malleolus
  std::vector<std::string> pelvis_anterior = {"L_IAS", "R_IAS"};   ///< averaged
  std::vector<std::string> pelvis_posterior = {"L_IPS", "R_IPS"};  ///< averaged
};

struct SagittalKinematics {
  /// kThigh, kKnee, kHip of both sides and kPelvisTilt (side kNone), rad; the file's events (numbered
  /// labels such as "Foot Strike1" made canonical by canonical_event_labels);
  /// metadata "marker_frames_trimmed_start" / "_end" (see sagittal_from_markers).
  Trial trial;
  Eigen::VectorXd progression_m;   ///< pelvis centre along `forward`, m, on trial.time
  Eigen::Vector3d up = Eigen::Vector3d::Zero(), forward = Eigen::Vector3d::Zero();  ///< lab frame unit vectors
};

/// The angles of every frame in which all the set's markers are valid. Frames at the start or end
/// where a marker is missing are trimmed (their number is kept in the metadata and must be reported
/// by the caller); a missing marker inside the record is a DataError naming the file, the marker and
/// the frame, as is a missing label, a POINT:UNITS other than mm / cm / m, or no progression.
SagittalKinematics sagittal_from_markers(const C3dFile& f, const SagittalMarkerSet& m = {});

/// Mean forward speed over [t0, t1], m/s: the least-squares slope of the progression against time
/// over the samples in the interval (DataError if fewer than 3 samples).
double progression_speed(const SagittalKinematics& k, double t0, double t1);

}  // namespace tandem::io
