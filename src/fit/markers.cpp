#include "tandem/fit/markers.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "tandem/fit/signal.hpp"

namespace tandem::fit {

namespace {

[[noreturn]] void bad(const std::string& msg) { throw std::invalid_argument("sagittal_from_markers: " + msg); }

Eigen::Vector3d position(const MarkerTrajectory& m, Eigen::Index frame) { return m.position.row(frame).transpose(); }

Eigen::Vector3d mean_of(const std::vector<MarkerTrajectory>& ms, Eigen::Index frame) {
  Eigen::Vector3d s = Eigen::Vector3d::Zero();
  for (const MarkerTrajectory& m : ms) s += position(m, frame);
  return s / static_cast<double>(ms.size());
}

void check(const SagittalMarkers& m) {
  const Eigen::Index n = m.time.size();
  if (n < 3) bad(m.source + ": fewer than 3 frames");
  if (!m.time.allFinite()) bad(m.source + ": non-finite time");
  for (Eigen::Index i = 1; i < n; ++i)
    if (!(m.time(i) > m.time(i - 1))) bad(m.source + ": time not increasing at frame " + std::to_string(i));
  if (!(std::isfinite(m.unit_m) && m.unit_m > 0)) bad(m.source + ": unit_m must be finite and > 0");
  if (m.pelvis_anterior.empty() || m.pelvis_posterior.empty())
    bad(m.source + ": anterior and posterior pelvis markers are needed");
  auto one = [&](const MarkerTrajectory& t) {
    if (t.position.rows() != n)
      bad(m.source + ": marker \"" + t.label + "\" has " + std::to_string(t.position.rows()) + " frames, time has " +
          std::to_string(n));
    if (!t.position.allFinite()) bad(m.source + ": marker \"" + t.label + "\" has a non-finite position");
  };
  for (int s = 0; s < 2; ++s)
    for (const MarkerTrajectory* t : {&m.hip[s], &m.knee[s], &m.ankle[s]}) one(*t);
  for (const auto& t : m.pelvis_anterior) one(t);
  for (const auto& t : m.pelvis_posterior) one(t);
}

}  // namespace

SagittalKinematics sagittal_from_markers(const SagittalMarkers& m) {
  check(m);
  const double to_m = m.unit_m;
  const Eigen::Index frames = m.time.size(), last = frames - 1;
  const auto& front = m.pelvis_anterior;
  const auto& back = m.pelvis_posterior;

  // Lab frame from the data.
  Eigen::Vector3d pelvis_mean = Eigen::Vector3d::Zero(), ankle_mean = Eigen::Vector3d::Zero();
  for (Eigen::Index i = 0; i < frames; ++i) {
    pelvis_mean += mean_of(front, i) + mean_of(back, i);
    ankle_mean += position(m.ankle[0], i) + position(m.ankle[1], i);
  }
  const Eigen::Vector3d height = (pelvis_mean - ankle_mean) / (2.0 * static_cast<double>(frames));
  Eigen::Index axis = 0;
  height.cwiseAbs().maxCoeff(&axis);
  SagittalKinematics out;
  out.notes = m.notes;
  out.up = Eigen::Vector3d::Zero();
  out.up(axis) = height(axis) > 0 ? 1.0 : -1.0;
  auto pelvis_centre = [&](Eigen::Index i) -> Eigen::Vector3d { return 0.5 * (mean_of(front, i) + mean_of(back, i)); };
  Eigen::Vector3d travel = pelvis_centre(last) - pelvis_centre(0);
  travel -= travel.dot(out.up) * out.up;
  if (!(travel.norm() * to_m >= 0.2))
    throw io::DataError(m.source + ": the pelvis moves " + std::to_string(travel.norm() * to_m) +
                        " m horizontally over the record; marker angles need overground walking (>= 0.2 m)");
  out.forward = travel.normalized();

  io::Trial& t = out.trial;
  t.source = m.source;
  t.time = m.time;
  out.progression_m.resize(frames);
  Eigen::VectorXd thigh[2], knee[2], hip[2], tilt(frames);
  for (int s = 0; s < 2; ++s) {
    thigh[s].resize(frames);
    knee[s].resize(frames);
  }
  auto inclination = [&](const Eigen::Vector3d& d) { return std::atan2(d.dot(out.forward), -d.dot(out.up)); };
  const Eigen::Vector3d origin = pelvis_centre(0);
  for (Eigen::Index r = 0; r < frames; ++r) {
    const Eigen::Vector3d asis = mean_of(front, r), psis = mean_of(back, r);
    out.progression_m(r) = (0.5 * (asis + psis) - origin).dot(out.forward) * to_m;
    const Eigen::Vector3d asis_psis = asis - psis;
    tilt(r) = std::atan2(asis_psis.dot(out.up), asis_psis.dot(out.forward));
    for (int s = 0; s < 2; ++s) {
      const Eigen::Vector3d h = position(m.hip[s], r), k = position(m.knee[s], r), a = position(m.ankle[s], r);
      thigh[s](r) = inclination(k - h);
      knee[s](r) = thigh[s](r) - inclination(a - k);
    }
  }
  const io::Side sides[2] = {io::Side::kLeft, io::Side::kRight};
  for (int s = 0; s < 2; ++s) {
    hip[s] = thigh[s] - tilt;
    const std::string src = m.hip[s].label + "-" + m.knee[s].label + "-" + m.ankle[s].label;
    t.channels.push_back(
        {io::Joint::kThigh, sides[s], io::Quantity::kAngle, m.hip[s].label + "-" + m.knee[s].label, thigh[s]});
    t.channels.push_back({io::Joint::kKnee, sides[s], io::Quantity::kAngle, src, knee[s]});
    t.channels.push_back({io::Joint::kHip, sides[s], io::Quantity::kAngle, src + " and pelvis", hip[s]});
  }
  t.channels.push_back({io::Joint::kPelvisTilt, io::Side::kNone, io::Quantity::kAngle, "ASIS-PSIS", tilt});
  return out;
}

double progression_speed(const SagittalKinematics& k, double t0, double t1) {
  const double v = slope_within(k.trial.time, k.progression_m, t0, t1);
  if (std::isnan(v))
    throw io::DataError(k.trial.source + ": fewer than 3 marker frames in [" + std::to_string(t0) + ", " +
                        std::to_string(t1) + "] s for a speed");
  return v;
}

}  // namespace tandem::fit
