// Synthetic gait for the MLCM tests: a thigh inclination of mean + amp cos(2 pi phase) (maximum
// flexion at heel strike, phase 0) and a load cell that carries `load` N during the first
// `stance` fraction of each cycle, with a small deterministic ripple (a real cell is never
// bit-identical from sample to sample).
#pragma once

#include <cmath>
#include <cstdint>

#include "tandem/core/types.hpp"

namespace tandem::test {

struct GaitSim {
  double period = 1.1;       // s
  double hip_mean = 5;       // deg
  double hip_amp = 20;       // deg (extremes 25 / -15)
  double stance = 0.6;       // fraction of the cycle on the ground
  double load = 700;         // N
  double fz_offset = 0;      // N, load cell reading off the ground
  double t0 = 0;             // s, time of the first heel strike
  double phase(double t) const {
    const double p = (t - t0) / period;
    return p - std::floor(p);
  }
  double hip_deg(double t) const { return hip_mean + hip_amp * std::cos(2 * M_PI * phase(t)); }
  double fz(double t, std::uint32_t k) const {
    const double ripple = 1.5 * std::sin(0.7 * k) + 0.5 * std::cos(2.3 * k);
    return fz_offset + ripple + (t >= t0 && phase(t) < stance ? load : 0.0);
  }
};

/// Load-cell ripple for a standing or unloaded phase (same as GaitSim's).
inline double ripple(std::uint32_t k) { return 1.5 * std::sin(0.7 * k) + 0.5 * std::cos(2.3 * k); }

template <typename S>
Sample<S> make_sample(double t, std::uint32_t k, double hip_deg, double fz, double knee_deg = 0) {
  Sample<S> in;
  in.t = S(t);
  in.seq = k;
  in.thigh_angle = deg2rad(S(hip_deg));
  in.load_fz = S(fz);
  in.motor_angle = S(50) * deg2rad(S(knee_deg));
  return in;
}

}  // namespace tandem::test
