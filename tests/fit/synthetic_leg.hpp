// Test fixture of the marker-angle tests (tests/fit/markers_test.cpp, tests/io/markers_test.cpp): a
// planar two-leg walker drawn with the Schreiber 2019 marker names, in mm, progressing along -X with
// Z up (the layout of the real files), at speed v. Thigh inclination, knee flexion and pelvis tilt
// are known functions of time. The same drawing as marker arrays (fit) and as a C3D file (io).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>

#include "tandem/fit/markers.hpp"
#include "tandem/io/c3d.hpp"

namespace tandem::test {

struct SyntheticLeg {
  static constexpr double kPi = 3.14159265358979323846;
  double rate = 100, v = 1.25, period = 1.0;
  long frames = 250;
  double thigh(int side, double t) const { return 0.35 * std::sin(2 * kPi * t / period + side * kPi) + 0.05; }
  double knee(int side, double t) const {
    return 0.55 + 0.5 * std::sin(2 * kPi * t / period + side * kPi + 1.3);  // 0.05..1.05 rad
  }
  double tilt(double t) const { return -0.17 + 0.03 * std::sin(4 * kPi * t / period); }
  double time(long frame) const { return static_cast<double>(frame) / rate; }  // first frame 1: t = 0

  /// Calls put(label, frame, position_mm) for every marker and frame.
  template <typename Put>
  void draw(Put put) const {
    const Eigen::Vector3d fwd(-1, 0, 0), up(0, 0, 1);
    for (long i = 0; i < frames; ++i) {
      const double t = time(i);
      const Eigen::Vector3d hip_c(3000 - 1000 * v * t, 0, 900 + 20 * std::sin(4 * kPi * t / period));
      const double a = tilt(t);
      const Eigen::Vector3d half = 70 * (fwd * std::cos(a) + up * std::sin(a));  // ASIS - PSIS = 140 mm
      for (int s = 0; s < 2; ++s) {
        const Eigen::Vector3d lat(0, s == 0 ? 120 : -120, 0);
        put(s == 0 ? "L_IAS" : "R_IAS", i, hip_c + half + 0.9 * lat + Eigen::Vector3d(0, 0, 80));
        put(s == 0 ? "L_IPS" : "R_IPS", i, hip_c - half + 0.4 * lat + Eigen::Vector3d(0, 0, 80));
        const double th = thigh(s, t), sh = thigh(s, t) - knee(s, t);
        const Eigen::Vector3d h = hip_c + lat;
        const Eigen::Vector3d k = h + 420 * (fwd * std::sin(th) - up * std::cos(th));
        const Eigen::Vector3d an = k + 410 * (fwd * std::sin(sh) - up * std::cos(sh));
        const std::string p = s == 0 ? "L_" : "R_";
        put(p + "FTC", i, h);
        put(p + "FLE", i, k);
        put(p + "FAL", i, an);
      }
    }
  }

  /// The marker arrays (fit::sagittal_from_markers' input), mm.
  fit::SagittalMarkers markers() const {
    fit::SagittalMarkers m;
    m.source = "synthetic.c3d";
    m.unit_m = 1e-3;
    m.time.resize(frames);
    for (long i = 0; i < frames; ++i) m.time(i) = time(i);
    auto traj = [&](const std::string& label) {
      fit::MarkerTrajectory t;
      t.label = label;
      t.position.resize(frames, 3);
      return t;
    };
    for (int s = 0; s < 2; ++s) {
      const std::string p = s == 0 ? "L_" : "R_";
      m.hip[s] = traj(p + "FTC");
      m.knee[s] = traj(p + "FLE");
      m.ankle[s] = traj(p + "FAL");
    }
    m.pelvis_anterior = {traj("L_IAS"), traj("R_IAS")};
    m.pelvis_posterior = {traj("L_IPS"), traj("R_IPS")};
    draw([&](const std::string& label, long i, const Eigen::Vector3d& p) {
      for (fit::MarkerTrajectory* t : {&m.hip[0], &m.knee[0], &m.ankle[0], &m.hip[1], &m.knee[1], &m.ankle[1],
                                       &m.pelvis_anterior[0], &m.pelvis_anterior[1], &m.pelvis_posterior[0],
                                       &m.pelvis_posterior[1]})
        if (t->label == label) t->position.row(i) = p.transpose();
    });
    return m;
  }

  /// Its strides: right 0.20 -> 1.20 -> 2.20 s, left 0.70 -> 1.70 s, one toe off inside each, with
  /// the numbered labels of the Schreiber files.
  std::vector<io::Event> events() const {
    std::vector<io::Event> ev;
    for (double ts : {0.20, 1.20, 2.20}) ev.push_back({ts, io::Side::kRight, "Foot Strike1"});
    for (double ts : {0.80, 1.80}) ev.push_back({ts, io::Side::kRight, "Foot Off"});
    for (double ts : {0.70, 1.70}) ev.push_back({ts, io::Side::kLeft, "Foot Strike2"});
    ev.push_back({1.30, io::Side::kLeft, "Foot Off"});
    io::sort_events(ev);
    return ev;
  }

  /// The same as a C3D file (mm, first frame 1).
  io::C3dFile make() const {
    io::C3dFile f;
    f.path = "synthetic.c3d";
    f.point_rate = rate;
    f.first_frame = 1;
    f.frames = frames;
    f.point_labels = {"L_IAS", "R_IAS", "L_IPS", "R_IPS", "L_FTC", "L_FLE", "L_FAL", "R_FTC", "R_FLE", "R_FAL"};
    io::C3dParameter units;
    units.group = "POINT";
    units.name = "UNITS";
    units.type = -1;
    units.strings = {"mm"};
    f.parameters["POINT:UNITS"] = units;
    f.points.setZero(frames, 3 * static_cast<Eigen::Index>(f.point_labels.size()));
    draw([&](const std::string& label, long i, const Eigen::Vector3d& p) {
      f.points.block<1, 3>(i, 3 * f.point_index(label)) = p.transpose();
    });
    f.events = events();
    return f;
  }
};

}  // namespace tandem::test
