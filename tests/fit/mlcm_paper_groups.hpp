// Test fixture shared by the MLCM training tests: the paper's Phi and A (paper 2, Sec. III-B; B1m and
// A1 per m/s) and groups generated from them with an exactly known Eq. 9 lag.
#pragma once

#include <cmath>
#include <string>

#include "tandem/core/mlcm.hpp"
#include "tandem/fit/mlcm_fit.hpp"
#include "tandem/io/mlcm_groups.hpp"

namespace tandem::test {

inline constexpr double kPaperPi = 3.14159265358979323846;
inline constexpr double kPaperPhi[6] = {-0.7104, 0.0124 * 3.6, -0.8533, 0.0595 * 3.6, 1.7419, -0.0622 * 3.6};
inline constexpr double kPaperA0 = 0.2681, kPaperA1 = -0.0310 * 3.6, kPaperA2 = 0.1077;

/// How ../shared/data/moissenet2019_speed_patterns/speed_patterns.csv is read (optional tests): groups by
/// Froude speed (leg length 0.88 m), periods the JSON's last 15 "Duration" values (pairing assumed,
/// docs/training.md).
inline io::MlcmGroupColumns moissenet_columns() {
  io::MlcmGroupColumns c;
  c.group = "froude_speed";
  c.froude = "froude_speed";
  c.leg_length = 0.88;
  c.phase = "cycle_percent";
  c.hip_deg = "hip_flexion_r_deg";
  c.knee_deg = "knee_flexion_r_deg";
  c.period_table = {1.544500103, 1.478656341, 1.41281258,  1.346968819, 1.281125057,
                    1.215281296, 1.149437535, 1.083593773, 1.017750012, 0.9519062507,
                    0.8860624893, 0.820218728, 0.7543749667, 0.6885312053, 0.622687444};
  return c;
}

inline MlcmMapping<double> paper_mapping() {
  MlcmMapping<double> m;
  for (int k = 0; k < 3; ++k) {
    m.b0[k] = kPaperPhi[2 * k];
    m.b1[k] = kPaperPhi[2 * k + 1];
  }
  return m;
}

/// A thigh-like cycle (two harmonics, so no half-cycle symmetry), phase in cycles.
inline double hip_cycle_rad(double phase, double v) {
  return deg2rad(8 + (18 + 6 * v) * std::cos(2 * kPaperPi * phase) + 4 * std::sin(4 * kPaperPi * phase + 0.5));
}

/// A group at speed v whose Eq. 9 lag is exactly `k` of `n` samples: T follows from
/// k/n T = A0 + A1 v T + A2 T. Knee = Eq. 1-3 of the paper's Phi on hip(t - tau).
inline fit::MlcmGroup make_group(double v, int k, int n, const std::string& label) {
  fit::MlcmGroup g;
  g.speed_ms = v;
  g.period_s = kPaperA0 / (static_cast<double>(k) / n - kPaperA1 * v - kPaperA2);
  g.label = label;
  g.hip_rad.resize(n);
  g.knee_rad.resize(n);
  const MlcmMapping<double> m = paper_mapping();
  for (int i = 0; i < n; ++i) {
    const double ph = static_cast<double>(i) / n;
    g.hip_rad(i) = hip_cycle_rad(ph, v);
    g.knee_rad(i) = mlcm_map(m, hip_cycle_rad(ph - static_cast<double>(k) / n, v), v);
  }
  return g;
}

}  // namespace tandem::test
