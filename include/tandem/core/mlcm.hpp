// Motion-Lagged Coordination Mapping (Lv et al., paper 2, Sec. III; docs/mlcm.md).
//
// Online loop per sample (all SI inside; degrees and km/h only in parameter files):
//   thigh angle -> averaging filter -> delay line (the motion lag, O(1) per step)
//   load cell   -> heel-strike detector -> gait period T (Eq. 10) -> walking speed v (Eq. 11, 12)
//   (v, T) -> motion lag tau (Eq. 9 / 14), slew-limited -> delayed hip theta_hip(t - tau)
//   -> normalisation (Eq. 2) -> 2nd-order polynomial with C_m(v) = B_0m + B_1m v (Eq. 1)
//   -> knee reference (Eq. 3), reference velocity from the previous and next delayed samples
//   -> joint PD (Eq. 13, joint_controller.hpp) with stance/swing gains -> knee torque.
//
// Units of the paper's coefficients: v in km/h in Eq. 1 and 9. Inside, v is in m/s, so
// B_1m(SI) = 3.6 B_1m(km/h) and A_1(SI) = 3.6 A_1(km/h) [s/m]; A_1 v T is then A_1 x_stride (Eq. 14).
#pragma once

#include <cstdint>

#include "tandem/core/controller.hpp"
#include "tandem/core/delay_line.hpp"
#include "tandem/core/gait_estimators.hpp"
#include "tandem/core/joint_controller.hpp"
#include "tandem/core/types.hpp"

namespace tandem {

/// Largest averaging window on the hip angle, samples.
inline constexpr int kMaxHipFilterWindow = 32;

/// Eq. 1-3: the speed-dependent hip-to-knee polynomial with its normalisation ranges (SI).
template <typename S>
struct MlcmMapping {
  /// Phi = (B00 B10 B01 B11 B02 B12) of Eq. 6, stored as b0[m] = B_0m (dimensionless) and
  /// b1[m] = B_1m per m/s (s/m). Defaults: the paper's trained Phi (Sec. III-B), v converted to m/s.
  S b0[3] = {S(-0.7104), S(-0.8533), S(1.7419)};
  S b1[3] = {S(0.0124 * 3.6), S(0.0595 * 3.6), S(-0.0622 * 3.6)};
  S hip_min = deg2rad(S(-20));   ///< rad, theta_hip,min of Eq. 2 (Table II)
  S hip_max = deg2rad(S(35));    ///< rad, theta_hip,max
  S knee_min = deg2rad(S(-5));   ///< rad, theta_knee,min of Eq. 3
  S knee_max = deg2rad(S(65));   ///< rad, theta_knee,max
  Status validate() const;
};

/// Eq. 9: tau = A0 + A1 v T + A2 T (SI: v in m/s, so A1 in s/m and A1 v T = A1 x_stride, Eq. 14).
template <typename S>
struct MlcmLagParams {
  S a0 = S(0.2681);           ///< s, baseline motion lag (Table II: per subject)
  S a1 = S(-0.0310 * 3.6);    ///< s/m (paper: -0.0310 per km/h = -0.1116 per m/s)
  S a2 = S(0.1077);           ///< s/s
  S rate_max = S(0.1);        ///< s/s, bound on |d tau_used / dt| (tau itself changes stepwise)
  Status validate() const;
};

template <typename S>
struct MlcmParams {
  MlcmMapping<S> mapping;
  MlcmLagParams<S> lag;
  GaitEstimatorParams<S> gait;
  HeelStrikeParams<S> heel;

  S control_rate = S(100);         ///< Hz, nominal (paper: 100 Hz); sizes the delay line and filter
  S rate_headroom = S(2);          ///< delay line holds the largest lag at up to this x the nominal rate
  S hip_filter_window = S(0.05);   ///< s, averaging filter on the measured hip angle (Sec. II-B)
  S speed_rate_max = S(2.0 / 3.6); ///< m/s^2, bound on the rate of change of v used in C_m(v)
  S hip_abs_min = deg2rad(S(-60)); ///< rad, plausible thigh angle; outside: fault, sample held
  S hip_abs_max = deg2rad(S(90));  ///< rad
  S hip_rate_max = deg2rad(S(1000));  ///< rad/s, faster changes are a jump: fault, sample held
  S max_dt = S(0.05);              ///< s, a larger gap between samples is stale input
  S hold_time = S(0.2);            ///< s of invalid hip input after which the safe reference is used
  S safe_angle = S(0);             ///< rad, knee reference of the safe state
  S safe_tau = S(0.5);             ///< s, ramp time into and out of the safe reference
  S ref_min = deg2rad(S(-5));      ///< rad, knee reference limits (device range -5..120 deg)
  S ref_max = deg2rad(S(100));     ///< rad
  JointControllerParams<S> stance; ///< Eq. 13 gains while the load cell shows contact
  JointControllerParams<S> swing;  ///< Eq. 13 gains otherwise (equal to stance for one-pair presets)
  S gain_blend_time = S(0.05);     ///< s, linear blend between swing and stance gains

  // Derived by configure():
  int delay_capacity = 0;          ///< samples
  int filter_window = 1;           ///< samples
  S lag_min = S(0);                ///< s, range of Eq. 9 over the speed and period ranges
  S lag_max = S(0);                ///< s

  /// Validates everything and derives the sizes. Call once before use.
  Status configure();
};

template <typename S>
struct MlcmState {
  DelayLine<S> delay;               ///< filtered hip angle history (allocated by mlcm_init)
  S filt_buf[kMaxHipFilterWindow] = {};
  int filt_head = 0;
  int filt_count = 0;
  HeelStrikeState<S> heel;
  GaitEstimatorState<S> gait;
  bool ready = false;               ///< mlcm_init succeeded
  bool started = false;
  S t_prev = S(0);
  std::uint32_t seq_prev = 0;
  S dt_est = S(0.01);               ///< s, smoothed sample interval
  bool has_hip = false;
  S hip_last = S(0);                ///< rad, last accepted raw hip angle
  S t_hip_last = S(0);
  S hip_filtered = S(0);            ///< rad
  S invalid_time = S(0);            ///< s of continuous invalid hip input
  int invalid_count = 0;            ///< samples of continuous invalid hip input
  S flush_time = S(0);              ///< s, after a safe state: held samples still in the delay line
  S lag = S(0);                     ///< s, motion lag in use (slew-limited)
  S lag_target = S(0);              ///< s, Eq. 9 of the current estimates
  S speed = S(0);                   ///< m/s, speed in use in C_m(v) (slew-limited)
  S safe_weight = S(0);             ///< 0..1, blend towards the safe reference
  S stance_weight = S(1);           ///< 0..1, blend of stance (1) and swing (0) gains
  S last_ref = S(0), last_ref_vel = S(0);
  FaultCounters counters;
};

/// Eq. 2 / 3: x in [lo, hi] -> 2 (x - lo) / (hi - lo) - 1 in [-1, 1].
template <typename S>
constexpr S mlcm_normalise(S x, S lo, S hi) {
  return S(2) * (x - lo) / (hi - lo) - S(1);
}
/// Inverse of Eq. 3.
template <typename S>
constexpr S mlcm_denormalise(S y, S lo, S hi) {
  return lo + (y + S(1)) * S(0.5) * (hi - lo);
}
/// Eq. 1 on a normalised hip angle h with v in m/s: the normalised knee angle.
template <typename S>
S mlcm_poly(const MlcmMapping<S>& m, S h, S v) {
  const S c0 = m.b0[0] + m.b1[0] * v, c1 = m.b0[1] + m.b1[1] * v, c2 = m.b0[2] + m.b1[2] * v;
  return c0 + h * (c1 + h * c2);
}
/// Eq. 1-3: desired knee angle (rad) for a (lagged) hip angle (rad) at speed v (m/s).
template <typename S>
S mlcm_map(const MlcmMapping<S>& m, S hip, S v) {
  return mlcm_denormalise(mlcm_poly(m, mlcm_normalise(hip, m.hip_min, m.hip_max), v), m.knee_min, m.knee_max);
}
/// Eq. 9 (SI): tau = A0 + A1 v T + A2 T, v in m/s, T in s.
template <typename S>
S mlcm_lag(const MlcmLagParams<S>& p, S v, S period) {
  return p.a0 + p.a1 * v * period + p.a2 * period;
}
/// Eq. 14: tau = A0 + A1 x_stride + A2 T, x in m.
template <typename S>
S mlcm_lag_stride(const MlcmLagParams<S>& p, S stride, S period) {
  return p.a0 + p.a1 * stride + p.a2 * period;
}

/// Allocates the delay line for configured parameters and resets the state. Not real-time.
template <typename S>
Status mlcm_init(const MlcmParams<S>& p, MlcmState<S>& s);
/// Back to the initial state (activation); keeps the delay line storage. Real-time safe.
template <typename S>
void mlcm_reset(const MlcmParams<S>& p, MlcmState<S>& s);
/// One control step. Real-time safe: no heap, no exceptions, no clock.
template <typename S>
[[nodiscard]] Command<S> mlcm_step(const MlcmParams<S>& p, MlcmState<S>& s, const Sample<S>& in);

/// The Eq. 13 gains in use: stance and swing gains blended by the state's stance weight. Real-time safe.
template <typename S>
JointControllerParams<S> mlcm_joint(const MlcmParams<S>& p, const MlcmState<S>& s);

/// MLCM behind the common controller interface.
template <typename S>
class MlcmController final : public Controller<S> {
 public:
  /// `configured` must have passed MlcmParams::configure(). Allocates the delay line (here only).
  explicit MlcmController(const MlcmParams<S>& configured) : params_(configured) {
    init_status_ = mlcm_init(params_, state_);
  }
  const char* name() const override { return "mlcm"; }
  void reset() override { mlcm_reset(params_, state_); }
  Command<S> step(const Sample<S>& in) override;
  const FaultCounters& counters() const override { return state_.counters; }
  JointGains<S> gains() const override { return gains_of(mlcm_joint(params_, state_)); }
  const MlcmParams<S>& params() const { return params_; }
  const MlcmState<S>& state() const { return state_; }
  /// ok() unless the delay line could not be set up (then every step commands zero torque).
  Status init_status() const { return init_status_; }

 private:
  MlcmParams<S> params_;
  MlcmState<S> state_;
  Status init_status_;
};

extern template struct MlcmMapping<float>;
extern template struct MlcmMapping<double>;
extern template struct MlcmLagParams<float>;
extern template struct MlcmLagParams<double>;
extern template struct MlcmParams<float>;
extern template struct MlcmParams<double>;
extern template class MlcmController<float>;
extern template class MlcmController<double>;

}  // namespace tandem
