// Sagittal-plane joint angles from skin-marker trajectories (docs/training.md, "MLCM from markers").
// The computation only: the trajectories come in as plain arrays; io::sagittal_from_markers
// (io/markers.hpp) pulls the named markers, their unit and the events out of a C3D file.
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
// when the distal end is ahead). Then, in tandem's convention (io/trial.hpp):
//   thigh inclination = inclination(hip -> knee)                (kThigh)
//   knee flexion      = thigh inclination - inclination(knee -> ankle)   (kKnee)
//   pelvis tilt       = atan2((ASIS - PSIS) . up, (ASIS - PSIS) . forward)  (kPelvisTilt, posterior
//                       positive; the ASIS-PSIS line, so it carries the subject's anatomical offset of
//                       roughly -10 deg, unlike a model's pelvis_tilt)
//   hip joint angle   = thigh inclination - pelvis tilt          (kHip)
// These are marker-line angles: they differ from a fitted model's joint angles by a few degrees of
// offset (the markers are not on the bones' axes); tests/fit/markers_test.cpp measures it against
// the OpenSim IK of the same trial.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "tandem/io/trial.hpp"

namespace tandem::fit {

/// One marker's trajectory: a row (x, y, z) per frame, in the unit of SagittalMarkers::unit_m.
struct MarkerTrajectory {
  std::string label;  ///< names the channels' sources
  Eigen::Matrix<double, Eigen::Dynamic, 3> position;
};

/// The markers of one trial, every position finite, every trajectory one row per entry of `time`.
struct SagittalMarkers {
  std::string source;                   ///< the file they came from (messages, Trial::source)
  Eigen::VectorXd time;                 ///< s, strictly increasing, at least 3 frames
  double unit_m = 1e-3;                 ///< metres per position unit (C3D POINT:UNITS mm: 1e-3)
  std::array<MarkerTrajectory, 2> hip, knee, ankle;  ///< [0] left, [1] right
  std::vector<MarkerTrajectory> pelvis_anterior;     ///< averaged (both ASIS)
  std::vector<MarkerTrajectory> pelvis_posterior;    ///< averaged (both PSIS)
  std::vector<std::string> notes;                    ///< what the reading did to the data (gaps filled)
};

struct SagittalKinematics {
  /// kThigh, kKnee, kHip of both sides and kPelvisTilt (side kNone), rad, on the markers' time.
  /// io::sagittal_from_markers adds the file's events (numbered labels such as "Foot Strike1" made
  /// canonical) and the metadata "marker_frames_trimmed_start" / "_end".
  io::Trial trial;
  Eigen::VectorXd progression_m;   ///< pelvis centre along `forward`, m, on trial.time
  Eigen::Vector3d up = Eigen::Vector3d::Zero(), forward = Eigen::Vector3d::Zero();  ///< lab frame unit vectors
  std::vector<std::string> notes;  ///< SagittalMarkers::notes (gaps filled by the reading)
};

/// The angles of every frame. std::invalid_argument on inconsistent sizes, non-finite positions,
/// fewer than 3 frames or a unit <= 0; io::DataError naming `m.source` when the pelvis moves less
/// than 0.2 m horizontally (no progression).
SagittalKinematics sagittal_from_markers(const SagittalMarkers& m);

/// Mean forward speed over [t0, t1], m/s: the least-squares slope of the progression against time
/// over the samples in the interval (io::DataError if fewer than 3 samples).
double progression_speed(const SagittalKinematics& k, double t0, double t1);

}  // namespace tandem::fit
