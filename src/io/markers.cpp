#include "tandem/io/markers.hpp"

#include <cmath>
#include <string>

namespace tandem::io {

namespace {

struct Marker {
  std::string label;
  int index = -1;
};

double point_unit_to_m(const C3dFile& f) {
  const C3dParameter* u = f.find("POINT", "UNITS");
  const std::string unit = (u && !u->strings.empty()) ? u->strings[0] : "";
  if (unit == "mm") return 1e-3;
  if (unit == "cm") return 1e-2;
  if (unit == "m") return 1.0;
  throw DataError(f.path + ": POINT:UNITS is \"" + unit + "\"; marker angles need mm, cm or m");
}

Eigen::Vector3d position(const C3dFile& f, int point, long frame) {
  return f.points.block<1, 3>(frame, 3 * point).transpose();
}

bool valid(const C3dFile& f, int point, long frame) { return position(f, point, frame).allFinite(); }

Eigen::Vector3d mean_of(const C3dFile& f, const std::vector<Marker>& ms, long frame) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const Marker& m : ms) s += position(f, m.index, frame);
  return s / static_cast<double>(ms.size());
}

}  // namespace

SagittalKinematics sagittal_from_markers(const C3dFile& f, const SagittalMarkerSet& set) {
  const double to_m = point_unit_to_m(f);
  auto find = [&](const std::string& label) {
    const int i = f.point_index(label);
    if (i < 0) throw DataError(f.path + ": no marker \"" + label + "\" among the POINT labels");
    return Marker{label, i};
  };
  const Side sides[2] = {Side::kLeft, Side::kRight};
  Marker leg[2][3];
  for (int s = 0; s < 2; ++s) {
    const std::string& p = s == 0 ? set.left_prefix : set.right_prefix;
    leg[s][0] = find(p + set.hip);
    leg[s][1] = find(p + set.knee);
    leg[s][2] = find(p + set.ankle);
  }
  if (set.pelvis_anterior.empty() || set.pelvis_posterior.empty())
    throw DataError(f.path + ": the marker set needs anterior and posterior pelvis markers");
  std::vector<Marker> front, back, all;
  for (const auto& l : set.pelvis_anterior) front.push_back(find(l));
  for (const auto& l : set.pelvis_posterior) back.push_back(find(l));
  all = front;
  all.insert(all.end(), back.begin(), back.end());
  for (auto& s : leg) all.insert(all.end(), s, s + 3);

  // Frames where every marker is valid: leading and trailing gaps are trimmed, inner ones refused.
  const long n = f.frames;
  auto frame_ok = [&](long i) {
    for (const Marker& m : all)
      if (!valid(f, m.index, i)) return false;
    return true;
  };
  long first = 0, last = n - 1;
  while (first < n && !frame_ok(first)) ++first;
  while (last > first && !frame_ok(last)) --last;
  if (last - first + 1 < 3) throw DataError(f.path + ": fewer than 3 frames with every leg and pelvis marker valid");
  for (long i = first; i <= last; ++i)
    for (const Marker& m : all)
      if (!valid(f, m.index, i))
        throw DataError(f.path + ": marker \"" + m.label + "\" is missing in frame " + std::to_string(f.first_frame + i) +
                        " (inside the record; gaps are not interpolated)");
  const long frames = last - first + 1;

  // Lab frame from the data.
  Eigen::Vector3d pelvis_mean = Eigen::Vector3d::Zero(), ankle_mean = Eigen::Vector3d::Zero();
  for (long i = first; i <= last; ++i) {
    pelvis_mean += mean_of(f, front, i) + mean_of(f, back, i);
    ankle_mean += position(f, leg[0][2].index, i) + position(f, leg[1][2].index, i);
  }
  const Eigen::Vector3d height = (pelvis_mean - ankle_mean) / (2.0 * static_cast<double>(frames));
  Eigen::Index axis = 0;
  height.cwiseAbs().maxCoeff(&axis);
  SagittalKinematics out;
  out.up = Eigen::Vector3d::Zero();
  out.up(axis) = height(axis) > 0 ? 1.0 : -1.0;
  auto pelvis_centre = [&](long i) -> Eigen::Vector3d { return 0.5 * (mean_of(f, front, i) + mean_of(f, back, i)); };
  Eigen::Vector3d travel = pelvis_centre(last) - pelvis_centre(first);
  travel -= travel.dot(out.up) * out.up;
  if (!(travel.norm() * to_m >= 0.2))
    throw DataError(f.path + ": the pelvis moves " + std::to_string(travel.norm() * to_m) +
                    " m horizontally over the record; marker angles need overground walking (>= 0.2 m)");
  out.forward = travel.normalized();

  Trial& t = out.trial;
  t.source = f.path;
  t.time.resize(frames);
  out.progression_m.resize(frames);
  Eigen::VectorXd thigh[2], knee[2], hip[2], tilt(frames);
  for (int s = 0; s < 2; ++s) {
    thigh[s].resize(frames);
    knee[s].resize(frames);
  }
  auto inclination = [&](const Eigen::Vector3d& d) { return std::atan2(d.dot(out.forward), -d.dot(out.up)); };
  const Eigen::Vector3d origin = pelvis_centre(first);
  for (long i = first; i <= last; ++i) {
    const long r = i - first;
    t.time(r) = f.frame_time(i);
    const Eigen::Vector3d asis = mean_of(f, front, i), psis = mean_of(f, back, i);
    out.progression_m(r) = (0.5 * (asis + psis) - origin).dot(out.forward) * to_m;
    const Eigen::Vector3d asis_psis = asis - psis;
    tilt(r) = std::atan2(asis_psis.dot(out.up), asis_psis.dot(out.forward));
    for (int s = 0; s < 2; ++s) {
      const Eigen::Vector3d h = position(f, leg[s][0].index, i), k = position(f, leg[s][1].index, i),
                            a = position(f, leg[s][2].index, i);
      thigh[s](r) = inclination(k - h);
      knee[s](r) = thigh[s](r) - inclination(a - k);
    }
  }
  for (int s = 0; s < 2; ++s) {
    hip[s] = thigh[s] - tilt;
    const std::string src = leg[s][0].label + "-" + leg[s][1].label + "-" + leg[s][2].label;
    t.channels.push_back({Joint::kThigh, sides[s], Quantity::kAngle, leg[s][0].label + "-" + leg[s][1].label, thigh[s]});
    t.channels.push_back({Joint::kKnee, sides[s], Quantity::kAngle, src, knee[s]});
    t.channels.push_back({Joint::kHip, sides[s], Quantity::kAngle, src + " and pelvis", hip[s]});
  }
  t.channels.push_back({Joint::kPelvisTilt, Side::kNone, Quantity::kAngle, "ASIS-PSIS", tilt});
  t.events = f.events;
  canonical_event_labels(t.events);
  t.metadata["marker_frames_trimmed_start"] = static_cast<double>(first);
  t.metadata["marker_frames_trimmed_end"] = static_cast<double>(n - 1 - last);
  validate(t);
  return out;
}

double progression_speed(const SagittalKinematics& k, double t0, double t1) {
  const Eigen::VectorXd& t = k.trial.time;
  double st = 0, sp = 0, stt = 0, stp = 0;
  int m = 0;
  for (Eigen::Index i = 0; i < t.size(); ++i) {
    if (t(i) < t0 - 1e-9 || t(i) > t1 + 1e-9) continue;
    const double x = t(i) - t0, y = k.progression_m(i);
    st += x;
    sp += y;
    stt += x * x;
    stp += x * y;
    ++m;
  }
  if (m < 3)
    throw DataError(k.trial.source + ": fewer than 3 marker frames in [" + std::to_string(t0) + ", " + std::to_string(t1) +
                    "] s for a speed");
  const double den = m * stt - st * st;
  return (m * stp - st * sp) / den;
}

}  // namespace tandem::io
