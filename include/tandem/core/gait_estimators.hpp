// Gait estimators of MLCM (paper 2, Sec. III-A.2 and III-A.3): heel strikes from the prosthesis
// load cell, the gait period from successive heel strikes (Eq. 10), and the walking speed from the
// inverted-pendulum stride of the previous cycle's extreme hip angles (Eq. 11, 12).
//
// All SI: rad, s, m, m/s, N. Real-time safe (no heap, no exceptions, no clock): time comes in with
// each sample. Faults are returned as bits (types.hpp); every output is always finite.
//
// Start and stop (paper Sec. IV-B.3): before the first valid cycle and whenever no heel strike has
// come for longer than period_max, the estimates are the paper's limit values: hip maximum at its
// lower limit (20 deg), hip minimum at its upper limit (-10 deg), gait period at period_fallback
// (0.9 s), speed from these through Eq. 11, 12. docs/mlcm.md describes every case.
#pragma once

#include <cstdint>

#include "tandem/core/types.hpp"

namespace tandem {

// ---------------------------------------------------------------------------------------------
// Heel-strike detector
// ---------------------------------------------------------------------------------------------

enum class Fz0Mode {
  kFixed,    ///< Fz0 = fz0 (e.g. a load cell zeroed off the ground, as in the paper's set-up)
  kStartup,  ///< Fz0 = mean of the first calibration_time of samples (the foot held off the ground)
};

template <typename S>
struct HeelStrikeParams {
  S on_delta = S(50);             ///< N, contact when Fz > Fz0 + on_delta (paper: +50 N)
  S off_delta = S(20);            ///< N, release when Fz < Fz0 + off_delta (hysteresis) ...
  S release_time = S(0.03);       ///< s ... for at least this long (debounce of dropouts in stance)
  S min_interval = S(0.45);       ///< s, a contact sooner than this after a heel strike is the same step
  Fz0Mode fz0_mode = Fz0Mode::kStartup;
  S fz0 = S(0);                   ///< N, Fz0 in kFixed mode; the fallback if startup calibration fails
  S calibration_time = S(1.0);    ///< s, startup calibration window (paper: 5 s held off the ground)
  S calibration_max_spread = S(40);  ///< N, max - min allowed during calibration (else: foot not off)
  S calibration_max_abs = S(200);    ///< N, |Fz0| allowed from calibration (else: foot loaded)
  S fz_min = S(-1000);            ///< N, plausible range of the load cell; outside: fault, ignored
  S fz_max = S(5000);             ///< N
  S stuck_time = S(1.0);          ///< s, a bit-identical reading for this long is a frozen load cell

  Status validate() const;
};

template <typename S>
struct HeelStrikeState {
  bool calibrated = false;        ///< Fz0 known (kFixed: always after the first sample)
  bool calibration_failed = false;
  bool armed = false;             ///< an unloaded phase was seen (a heel strike needs a swing before it)
  bool contact = false;           ///< debounced contact state
  bool started = false;
  S fz0 = S(0);                   ///< N, in use
  S t_start = S(0);               ///< s, first sample
  S t_ready = S(0);               ///< s, end of calibration
  S calib_sum = S(0), calib_min = S(0), calib_max = S(0);
  int calib_n = 0;
  S below_since = S(0);           ///< s, start of the current below-release run
  bool below = false;
  bool has_hs = false;
  S t_last_hs = S(0);             ///< s, last accepted heel strike
  S t_last_transition = S(0);     ///< s, last change of the contact state (or the start)
  S fz_last = S(0);
  S frozen_since = S(0);
  bool has_fz = false;
};

struct HeelStrikeOutput {
  bool heel_strike = false;   ///< an accepted heel strike at this sample
  bool contact = false;       ///< debounced contact state after this sample
  bool valid = false;         ///< this sample's Fz was usable (finite, in range, not frozen)
  std::uint32_t faults = 0;
};

/// One load-cell sample at time t (s). Real-time safe.
template <typename S>
[[nodiscard]] HeelStrikeOutput heel_strike_step(const HeelStrikeParams<S>& p, HeelStrikeState<S>& s, S t, S fz);

/// The detector as one object (parameters + state); the MLCM controller runs the same
/// heel_strike_step() on its own state.
template <typename S>
class HeelStrikeDetector {
 public:
  explicit HeelStrikeDetector(const HeelStrikeParams<S>& validated) : p_(validated) {}
  [[nodiscard]] HeelStrikeOutput step(S t, S fz) { return heel_strike_step(p_, s_, t, fz); }
  void reset() { s_ = HeelStrikeState<S>{}; }
  const HeelStrikeParams<S>& params() const { return p_; }
  const HeelStrikeState<S>& state() const { return s_; }

 private:
  HeelStrikeParams<S> p_;
  HeelStrikeState<S> s_;
};

// ---------------------------------------------------------------------------------------------
// Gait period and walking speed
// ---------------------------------------------------------------------------------------------

template <typename S>
struct GaitEstimatorParams {
  S period_min = S(0.9);                 ///< s, accepted gait period range (paper: 0.9..2.0 s)
  S period_max = S(2.0);                 ///< s; no heel strike for longer: walking has stopped
  S period_fallback = S(0.9);            ///< s, period at start/stop (paper Sec. IV-B.3: 0.9 s)
  S hip_max_lo = deg2rad(S(20));         ///< rad, theta_max^h limited to 20..35 deg (Sec. III-A.3)
  S hip_max_hi = deg2rad(S(35));
  S hip_min_lo = deg2rad(S(-25));        ///< rad, theta_min^h limited to -25..-10 deg
  S hip_min_hi = deg2rad(S(-10));
  S speed_min = kmh2ms(S(1.5));          ///< m/s, v_est limited to 1.5..4.5 km/h (Sec. III-A.3)
  S speed_max = kmh2ms(S(4.5));
  S leg_length = S(1.0);                 ///< m, l_leg of Eq. 11
  S moving_range = deg2rad(S(10));       ///< rad, hip range within period_max that means "moving";
                                         ///< moving for period_max without a heel strike while
                                         ///< overdue: kFaultHeelStrikeMissing
  Status validate() const;
};

template <typename S>
struct GaitEstimate {
  S period = S(0);    ///< s, T
  S hip_max = S(0);   ///< rad, theta_max^h of the previous cycle (limited)
  S hip_min = S(0);   ///< rad, theta_min^h of the previous cycle (limited)
  S stride = S(0);    ///< m, x_stride (Eq. 11)
  S speed = S(0);     ///< m/s, v_est (Eq. 12, limited)
  bool walking = false;  ///< false: the values are the start/stop limit values
};

template <typename S>
struct GaitEstimatorState {
  GaitEstimate<S> est;
  bool started = false;
  bool has_hs = false;
  S t_last_hs = S(0);
  S cycle_max = S(0), cycle_min = S(0);  ///< extremes of the current cycle (valid hip samples)
  bool cycle_has_hip = false;
  S t_ref = S(0);          ///< s, start of the overdue check (last heel strike or the first sample)
  S win_start = S(0);      ///< s, window of the moving-while-overdue check
  S win_max = S(0), win_min = S(0);
  bool win_has_hip = false;
  bool overdue = false;    ///< no heel strike for longer than period_max
  bool moving = false;     ///< overdue and the hip moves (range > moving_range in a window)
  S moving_since = S(0);
  bool missing = false;    ///< moving for longer than period_max: heel strikes are missing
  std::uint32_t cycles = 0;  ///< accepted cycles since reset
};

struct GaitEstimatorOutput {
  bool updated = false;    ///< the estimate changed at this sample (new cycle or fallback)
  std::uint32_t faults = 0;
};

/// Eq. 11: x_stride = 2 l_leg (sin(theta_max) + sin|theta_min|). SI.
template <typename S>
S stride_length(S leg_length, S hip_max, S hip_min) {
  return S(2) * leg_length * (std::sin(hip_max) + std::sin(hip_min < S(0) ? -hip_min : hip_min));
}

/// The start/stop estimate: limit values of the hip extremes and period_fallback (Sec. IV-B.3).
template <typename S>
GaitEstimate<S> gait_fallback(const GaitEstimatorParams<S>& p);

/// One sample: hip (rad, filtered thigh angle; used only when hip_valid) and the detector's heel
/// strike flag. Real-time safe.
template <typename S>
[[nodiscard]] GaitEstimatorOutput gait_estimator_step(const GaitEstimatorParams<S>& p, GaitEstimatorState<S>& s, S t,
                                                      S hip, bool hip_valid, bool heel_strike);

template <typename S>
void gait_estimator_reset(const GaitEstimatorParams<S>& p, GaitEstimatorState<S>& s) {
  s = GaitEstimatorState<S>{};
  s.est = gait_fallback(p);
}

extern template struct HeelStrikeParams<float>;
extern template struct HeelStrikeParams<double>;
extern template struct GaitEstimatorParams<float>;
extern template struct GaitEstimatorParams<double>;

}  // namespace tandem
