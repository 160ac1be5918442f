#include "tandem/io/markers.hpp"

#include <string>

namespace tandem::io {

namespace {

double point_unit_to_m(const C3dFile& f) {
  const C3dParameter* u = f.find("POINT", "UNITS");
  const std::string unit = (u && !u->strings.empty()) ? u->strings[0] : "";
  if (unit == "mm") return 1e-3;
  if (unit == "cm") return 1e-2;
  if (unit == "m") return 1.0;
  throw DataError(f.path + ": POINT:UNITS is \"" + unit + "\"; marker angles need mm, cm or m");
}

bool valid(const C3dFile& f, int point, long frame) { return f.points.block<1, 3>(frame, 3 * point).allFinite(); }

}  // namespace

fit::SagittalMarkers read_sagittal_markers(const C3dFile& f, const SagittalMarkerSet& set, long* trimmed_start,
                                           long* trimmed_end) {
  struct Marker {
    std::string label;
    int index = -1;
    fit::MarkerTrajectory* out = nullptr;
  };
  fit::SagittalMarkers m;
  m.source = f.path;
  m.unit_m = point_unit_to_m(f);
  auto find = [&](const std::string& label, fit::MarkerTrajectory* out) {
    const int i = f.point_index(label);
    if (i < 0) throw DataError(f.path + ": no marker \"" + label + "\" among the POINT labels");
    out->label = label;
    return Marker{label, i, out};
  };
  std::vector<Marker> legs, all;  // all: the pelvis markers, then the legs' (the order of the gap check)
  for (int s = 0; s < 2; ++s) {
    const std::string& p = s == 0 ? set.left_prefix : set.right_prefix;
    legs.push_back(find(p + set.hip, &m.hip[s]));
    legs.push_back(find(p + set.knee, &m.knee[s]));
    legs.push_back(find(p + set.ankle, &m.ankle[s]));
  }
  if (set.pelvis_anterior.empty() || set.pelvis_posterior.empty())
    throw DataError(f.path + ": the marker set needs anterior and posterior pelvis markers");
  m.pelvis_anterior.resize(set.pelvis_anterior.size());
  m.pelvis_posterior.resize(set.pelvis_posterior.size());
  for (std::size_t i = 0; i < set.pelvis_anterior.size(); ++i) all.push_back(find(set.pelvis_anterior[i], &m.pelvis_anterior[i]));
  for (std::size_t i = 0; i < set.pelvis_posterior.size(); ++i)
    all.push_back(find(set.pelvis_posterior[i], &m.pelvis_posterior[i]));
  all.insert(all.end(), legs.begin(), legs.end());

  // Frames where every marker is valid: leading and trailing gaps are trimmed, inner ones refused.
  const long n = f.frames;
  auto frame_ok = [&](long i) {
    for (const Marker& k : all)
      if (!valid(f, k.index, i)) return false;
    return true;
  };
  long first = 0, last = n - 1;
  while (first < n && !frame_ok(first)) ++first;
  while (last > first && !frame_ok(last)) --last;
  if (last - first + 1 < 3) throw DataError(f.path + ": fewer than 3 frames with every leg and pelvis marker valid");
  for (long i = first; i <= last; ++i)
    for (const Marker& k : all)
      if (!valid(f, k.index, i))
        throw DataError(f.path + ": marker \"" + k.label + "\" is missing in frame " + std::to_string(f.first_frame + i) +
                        " (inside the record; gaps are not interpolated)");
  const long frames = last - first + 1;
  m.time.resize(frames);
  for (long i = first; i <= last; ++i) m.time(i - first) = f.frame_time(i);
  for (const Marker& k : all) k.out->position = f.points.block(first, 3 * k.index, frames, 3);
  if (trimmed_start) *trimmed_start = first;
  if (trimmed_end) *trimmed_end = n - 1 - last;
  return m;
}

fit::SagittalKinematics sagittal_from_markers(const C3dFile& f, const SagittalMarkerSet& set) {
  long a = 0, b = 0;
  fit::SagittalKinematics out = fit::sagittal_from_markers(read_sagittal_markers(f, set, &a, &b));
  Trial& t = out.trial;
  t.events = f.events;
  canonical_event_labels(t.events);
  t.metadata["marker_frames_trimmed_start"] = static_cast<double>(a);
  t.metadata["marker_frames_trimmed_end"] = static_cast<double>(b);
  validate(t);
  return out;
}

}  // namespace tandem::io
