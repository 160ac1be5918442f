// Sagittal-plane joint angles from the skin markers of a C3D file (docs/training.md, "MLCM from
// markers"): the reading. This pulls the named markers, their unit and the events out of the file;
// the angles are computed by tandem::fit (fit/markers.hpp, which documents the lab frame and the
// angle definitions).
#pragma once

#include <string>
#include <vector>

#include "tandem/fit/markers.hpp"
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
  /// Gaps inside the record of at most this many seconds of missing frames are filled
  /// (fit::fill_gaps: cubic Hermite from the frames around the gap) and listed in the notes; longer
  /// ones are refused. 0: every gap inside the record is refused.
  double max_gap_s = 0.1;
};

/// The set's marker trajectories of every frame in which all of them are valid, in the file's
/// POINT:UNITS (mm, cm or m: SagittalMarkers::unit_m), on the file's clock (C3dFile::frame_time).
/// A marker is missing in a frame when it is NaN (residual < 0 in the file) or exactly (0, 0, 0).
/// A label is the exact POINT label, else the one label equal to it without a "Subject:" prefix,
/// surrounding blanks and case (none or several: a DataError naming them).
/// Frames at the start or end where a marker is missing are trimmed (their numbers are returned in
/// `trimmed_start` / `trimmed_end` when given); a gap inside the record of at most m.max_gap_s is
/// filled (fit::fill_gaps) and named in the result's `notes`; a longer one is a DataError naming the
/// file, the marker, the frames and their times, as is a missing label, a marker missing in every
/// frame, another POINT:UNITS or fewer than 3 frames with every marker (std::invalid_argument for a
/// max_gap_s < 0 or NaN).
fit::SagittalMarkers read_sagittal_markers(const C3dFile& f, const SagittalMarkerSet& m = {},
                                           long* trimmed_start = nullptr, long* trimmed_end = nullptr);

/// read_sagittal_markers, then fit::sagittal_from_markers, plus the file's events (numbered labels
/// such as "Foot Strike1" made canonical by canonical_event_labels) and the metadata
/// "marker_frames_trimmed_start" / "_end" (which the caller must report); the trial is validated.
fit::SagittalKinematics sagittal_from_markers(const C3dFile& f, const SagittalMarkerSet& m = {});

/// What the reading of `k` (sagittal_from_markers) did to the file's data, one line each, every line
/// starting with `file`: the leading and trailing frames left out, the gaps filled. Empty when the
/// file was used as it is.
std::vector<std::string> marker_reading_notes(const fit::SagittalKinematics& k, const std::string& file);

}  // namespace tandem::io
