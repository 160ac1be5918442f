#include "tandem/io/markers.hpp"

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "tandem/fit/signal.hpp"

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

// A marker is there in a frame when its coordinates are finite (the reader makes a negative residual
// word NaN) and not exactly (0, 0, 0): several writers mark an occluded marker only by zero
// coordinates, and a skin marker exactly at the lab origin does not happen.
bool valid(const C3dFile& f, int point, long frame) {
  const auto p = f.points.block<1, 3>(frame, 3 * point);
  return p.allFinite() && !(p.array() == 0.0).all();
}

// A label as compared when there is no exact match: without surrounding blanks, without a
// "Subject:" namespace (Vicon Nexus writes "Subj:LASI" for a named subject), upper case.
std::string bare_label(const std::string& s) {
  std::string x = s;
  if (const auto c = x.rfind(':'); c != std::string::npos) x = x.substr(c + 1);
  const auto b = x.find_first_not_of(" \t"), e = x.find_last_not_of(" \t");
  x = b == std::string::npos ? std::string() : x.substr(b, e - b + 1);
  std::transform(x.begin(), x.end(), x.begin(), [](unsigned char ch) { return static_cast<char>(std::toupper(ch)); });
  return x;
}

// The point of a marker: the exact label, else the one label that equals it without namespace,
// blanks and case; none or several such labels are errors naming the file and the labels.
int find_marker(const C3dFile& f, const std::string& label) {
  if (const int i = f.point_index(label); i >= 0) return i;
  const std::string want = bare_label(label);
  std::vector<int> hits;
  for (std::size_t i = 0; i < f.point_labels.size(); ++i)
    if (!want.empty() && bare_label(f.point_labels[i]) == want) hits.push_back(static_cast<int>(i));
  if (hits.size() == 1) return hits[0];
  if (hits.size() > 1) {
    std::string names;
    for (int i : hits) names += (names.empty() ? "\"" : ", \"") + f.point_labels[static_cast<std::size_t>(i)] + "\"";
    throw DataError(f.path + ": marker \"" + label + "\" matches " + std::to_string(hits.size()) +
                    " POINT labels (" + names + "): ambiguous, name one exactly");
  }
  std::string some;
  const std::size_t n = std::min<std::size_t>(f.point_labels.size(), 12);
  for (std::size_t i = 0; i < n; ++i) some += (i ? ", " : "") + f.point_labels[i];
  if (n < f.point_labels.size()) some += ", ...";
  throw DataError(f.path + ": no marker \"" + label + "\" among the " + std::to_string(f.point_labels.size()) +
                  " POINT labels (" + some + "; compared also without a \"Subject:\" prefix, blanks and case)");
}

std::string seconds(double t) {
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", t);
  return b;
}

}  // namespace

fit::SagittalMarkers read_sagittal_markers(const C3dFile& f, const SagittalMarkerSet& set, long* trimmed_start,
                                           long* trimmed_end) {
  struct Marker {
    std::string label;
    int index = -1;
    fit::MarkerTrajectory* out = nullptr;
  };
  if (!(set.max_gap_s >= 0)) throw std::invalid_argument("read_sagittal_markers: the longest marker gap to fill must be >= 0 s");
  fit::SagittalMarkers m;
  m.source = f.path;
  m.unit_m = point_unit_to_m(f);
  auto find = [&](const std::string& label, fit::MarkerTrajectory* out) {
    const int i = find_marker(f, label);
    out->label = f.point_labels[static_cast<std::size_t>(i)];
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
  for (const Marker& k : all) {
    long seen = 0;
    for (long i = 0; i < n && seen == 0; ++i) seen += valid(f, k.index, i) ? 1 : 0;
    if (seen == 0)
      throw DataError(f.path + ": marker \"" + f.point_labels[static_cast<std::size_t>(k.index)] + "\" is missing in all " +
                      std::to_string(n) + " frames (residual < 0 or coordinates 0, 0, 0)");
  }
  long first = 0, last = n - 1;
  while (first < n && !frame_ok(first)) ++first;
  while (last > first && !frame_ok(last)) --last;
  if (last - first + 1 < 3) throw DataError(f.path + ": fewer than 3 frames with every leg and pelvis marker valid");
  const long frames = last - first + 1;
  m.time.resize(frames);
  for (long i = first; i <= last; ++i) m.time(i - first) = f.frame_time(i);
  for (const Marker& k : all) {
    // the gaps inside the record: missing frames are NaN, those of a short gap are filled
    Eigen::Matrix<double, Eigen::Dynamic, 3>& p = k.out->position;
    p = f.points.block(first, 3 * k.index, frames, 3);
    for (long i = 0; i < frames; ++i)
      if (!valid(f, k.index, first + i)) p.row(i).setConstant(std::numeric_limits<double>::quiet_NaN());
    std::vector<fit::RowRun> left;
    const std::vector<fit::RowRun> runs = fit::fill_gaps(m.time, p, set.max_gap_s, &left);
    const std::string label = f.point_labels[static_cast<std::size_t>(k.index)];
    auto where = [&](const fit::RowRun& r) {
      const long a = first + static_cast<long>(r.first), b = first + static_cast<long>(r.last);
      return "frame " + std::to_string(f.first_frame + a) +
             (b > a ? " to frame " + std::to_string(f.first_frame + b) + " (" + std::to_string(b - a + 1) + " frames" : " (1 frame") +
             ", t = " + seconds(f.frame_time(a)) + (b > a ? ".." + seconds(f.frame_time(b)) : "") + " s";
    };
    if (!left.empty())
      throw DataError(f.path + ": marker \"" + label + "\" is missing in " + where(left.front()) +
                      "; residual < 0 or coordinates 0, 0, 0) inside the record: gaps of more than " + seconds(set.max_gap_s) +
                      " s are not filled, only leading and trailing frames are left out");
    for (const fit::RowRun& r : runs) {
      m.notes.push_back("marker \"" + label + "\" missing in " + where(r) + "), filled by cubic interpolation");
    }
  }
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

std::vector<std::string> marker_reading_notes(const fit::SagittalKinematics& k, const std::string& file) {
  std::vector<std::string> out;
  auto count = [&](const char* key) {
    const auto it = k.trial.metadata.find(key);
    return it == k.trial.metadata.end() ? 0L : static_cast<long>(it->second);
  };
  const long a = count("marker_frames_trimmed_start"), b = count("marker_frames_trimmed_end");
  if (a > 0 || b > 0)
    out.push_back(file + ": " + std::to_string(a) + " leading and " + std::to_string(b) +
                  " trailing frames without every marker left out");
  for (const std::string& n : k.notes) out.push_back(file + ": " + n);
  return out;
}

}  // namespace tandem::io
