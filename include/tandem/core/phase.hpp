// Phase-based knee reference (`method: "phase"`; docs/phase.md): a continuous gait phase estimated
// from the prosthetic-side thigh alone, aligned by the load cell when there is one, and a trained
// knee function of that phase and of the thigh.
//
// Online loop per sample (all SI inside; degrees only in parameter files):
//   thigh angle theta -> causal derivative, first-order low-pass -> velocity v
//   phase portrait  x = theta - c,  y = -v / k           (c: thigh centre, k: velocity scale, trained)
//   portrait angle  psi = atan2(y, x) / 2 pi  in [0, 1)  (0 where the thigh is most flexed)
//   measurement     m = psi + offset(psi),  variance var(psi) tau_c / dt   (both Fourier maps of psi,
//                   trained against the phase from the training data's heel strikes)
//   phase observer  Kalman filter on (phase, phase rate): predict phase += rate dt; update with m
//                   (gated); with a load cell also at every heel strike (phase = heel_strike_phase)
//                   and every toe off (phase = toe_off_phase), both trained
//   output phase    phi follows the observer forward only (monotonic within a stride), at most
//                   output_rate_max cycles/s, so a correction never makes it jump
//   knee reference  q = sum_j B_j(phi) (a_j + b_j x + c_j y),  B_j the Fourier basis of phi
//                   (a trained function of phase whose coefficients depend linearly on the thigh)
//   reference velocity dq/dt = dq/dphi dphi/dt + sum_j B_j(phi) (b_j dx/dt + c_j dy/dt)
//   -> joint PD (joint_controller.hpp) -> knee torque.
//
// The portrait angle is independent of the thigh amplitude and changes little with the cadence, so
// the estimator is ready after two samples with the centre, scale and period learned in training.
// Every bad input is a fault bit with a defined behaviour (docs/phase.md, "Bad input").
#pragma once

#include <cstdint>

#include "tandem/core/controller.hpp"
#include "tandem/core/gait_estimators.hpp"
#include "tandem/core/joint_controller.hpp"
#include "tandem/core/types.hpp"

namespace tandem {

/// Largest number of harmonics of a Fourier series of the phase estimator.
inline constexpr int kPhaseMaxHarmonics = 8;
inline constexpr int kPhaseMaxCoefficients = 2 * kPhaseMaxHarmonics + 1;
/// Terms of the knee model: 1, x (thigh - centre), y (-velocity / scale).
inline constexpr int kPhaseKneeTerms = 3;

/// f(p) = a0 + sum_{h=1..H} (a_h cos(2 pi h p) + b_h sin(2 pi h p)), periodic in p (cycles).
/// coef = (a0, a1, b1, a2, b2, ...), 2H + 1 values.
template <typename S>
struct PhaseFourier {
  int harmonics = 0;
  S coef[kPhaseMaxCoefficients] = {};
  Status validate(const char* field) const;
};

/// cos(2 pi h p), sin(2 pi h p) for h = 0..H (c[0] = 1, s[0] = 0), by the angle-addition recurrence
/// from one sin/cos pair.
template <typename S>
void phase_basis(S p, int harmonics, S* c, S* s);
/// The series at p from a basis computed by phase_basis.
template <typename S>
S phase_fourier_eval(const PhaseFourier<S>& f, const S* c, const S* s);
/// The series and its derivative d/dp (per cycle) at p.
template <typename S>
S phase_fourier_eval(const PhaseFourier<S>& f, S p, S* derivative = nullptr);

/// atan2(y, x) / 2 pi in [0, 1) from a polynomial atan (|error| < 1.7e-6 rad = 2.7e-7 cycles, with
/// float rounding on top); (0, 0) and NaN give 0. The portrait angle psi.
template <typename S>
S phase_portrait_angle(S y, S x);

/// The thigh's phase portrait (trained values).
template <typename S>
struct PhasePortraitParams {
  S thigh_center = deg2rad(S(4));   ///< rad, c: centre of the thigh's range of motion
  S velocity_scale = S(8);          ///< 1/s, k: thigh velocity range / angle range
  S amplitude = deg2rad(S(20));     ///< rad, typical half range of motion (walking detection)
  S velocity_cutoff = S(5);         ///< Hz, first-order low-pass on the differentiated thigh
  Status validate() const;
};

/// The Kalman filter on (phase, phase rate).
template <typename S>
struct PhaseObserverParams {
  S period_prior = S(1.0);          ///< s, stride period at start-up (training mean)
  S period_prior_sd = S(0.12);      ///< s, its spread between strides of the training data
  S period_min = S(0.6);            ///< s, accepted stride period range; the rate is clamped to it
  S period_max = S(2.0);            ///< s
  S rate_noise = S(0.01);           ///< 1/s^3, process noise of the phase rate (cycles^2/s^3)
  S correlation_time = S(0.2);      ///< s, the portrait error's correlation time (inflates its variance)
  S gate = S(3);                    ///< innovations beyond gate sigmas are rejected
  S output_rate_max = S(3);         ///< cycles/s, fastest advance of the output phase
  PhaseFourier<S> offset;           ///< psi -> phase - psi (cycles), trained
  PhaseFourier<S> variance;         ///< psi -> variance of that offset (cycles^2), trained
  S variance_floor = S(1e-4);       ///< cycles^2, lower bound of the variance map
  Status validate() const;
};

/// Heel strikes and toe offs from the load cell (the detector of gait_estimators.hpp).
template <typename S>
struct PhaseLoadParams {
  bool use = true;                  ///< false: thigh only (a device without a load cell)
  bool use_toe_off = true;          ///< align the phase at toe off as well
  HeelStrikeParams<S> detector;     ///< thresholds (defaults: Fz0 fixed at 0 N, zeroed off the ground)
  S heel_strike_phase = S(0.01);    ///< cycles, phase at a detected heel strike (trained)
  S heel_strike_sd = S(0.01);       ///< cycles
  S toe_off_phase = S(0.63);        ///< cycles, phase at a detected toe off (trained)
  S toe_off_sd = S(0.01);           ///< cycles
  S missing_cycles = S(2);          ///< cycles of walking without a heel strike: kFaultHeelStrikeMissing,
                                    ///< raised once per further missed cycle
  PhaseLoadParams() {
    detector.fz0_mode = Fz0Mode::kFixed;
    detector.fz0 = S(0);
    detector.release_time = S(0.02);
  }
  Status validate() const;
};

/// The knee as a trained function of phase: q = sum_j B_j(phi) (a_j + b_j x + c_j y).
template <typename S>
struct PhaseKneeModel {
  PhaseFourier<S> term[kPhaseKneeTerms];  ///< [0]: rad; [1], [2]: rad per rad of x, y
  S x_min = deg2rad(S(-30)), x_max = deg2rad(S(30));  ///< rad, x is clamped to the training range
  S y_min = deg2rad(S(-30)), y_max = deg2rad(S(30));  ///< rad, y too
  Status validate() const;
};

template <typename S>
struct PhaseParams {
  PhasePortraitParams<S> portrait;
  PhaseObserverParams<S> observer;
  PhaseLoadParams<S> load;
  PhaseKneeModel<S> knee;
  S control_rate = S(100);          ///< Hz, nominal (informative: dt comes from the timestamps)
  S walk_on = S(0.5);               ///< smoothed portrait radius / amplitude that starts walking
  S walk_off = S(0.25);             ///< ... and that stops it (hysteresis)
  S walk_time_constant = S(0.2);    ///< s, smoothing of the portrait radius
  S thigh_min = deg2rad(S(-60));    ///< rad, plausible thigh angle; outside: fault, sample held
  S thigh_max = deg2rad(S(90));     ///< rad
  S thigh_rate_max = deg2rad(S(1000));  ///< rad/s, faster changes are a jump: fault, sample held
  S max_dt = S(0.05);               ///< s, a larger gap between samples is stale input
  S hold_time = S(0.2);             ///< s of invalid thigh input after which the safe reference is used
  S safe_angle = S(0);              ///< rad, knee reference of the safe and start-up state
  S blend_time = S(0.1);            ///< s, ramp between the safe reference and the estimate (both ways)
  S ref_min = deg2rad(S(-5));       ///< rad, knee reference limits
  S ref_max = deg2rad(S(100));      ///< rad
  S ref_rate_max = deg2rad(S(1000));  ///< rad/s, slew limit of the reference (above the knee's own speed in gait)
  JointControllerParams<S> joint;   ///< the knee PD (defaults: MLCM's subject-1 stance gains, 50:1, 110 N m)

  PhaseParams() {
    joint.kp = S(4.5) * S(180) / kPi<S>;  // 4.5 N m/deg
    joint.kd = S(0.3) * S(180) / kPi<S>;  // 0.3 N m s/deg
    joint.torque_limit = S(110);
    joint.transmission_ratio = S(50);
  }

  // Derived by configure() (so that step() divides only by what changes every sample):
  S rate_min = S(0), rate_max = S(0);  ///< cycles/s, from the period range
  S rate_prior = S(0), rate_prior_var = S(0);
  S dt_nominal = S(0);              ///< s, 1 / control_rate (the first sample's dt)
  S velocity_lowpass = S(0);        ///< rad/s, 2 pi portrait.velocity_cutoff
  S inv_velocity_scale = S(0);      ///< s, 1 / portrait.velocity_scale
  S inv_amplitude = S(0);           ///< 1/rad, 1 / portrait.amplitude
  S inv_blend_time = S(0);          ///< 1/s, 1 / blend_time
  S gate_sq = S(0);                 ///< observer.gate^2
  S heel_strike_var = S(0), toe_off_var = S(0);  ///< cycles^2, load.heel_strike_sd^2, load.toe_off_sd^2
  /// observer.offset and observer.variance side by side, zero beyond each one's harmonics:
  /// map_cos[h] = (a_h of offset, a_h of variance), map_sin[h] = (b_h, b_h); h = 0: the constants, 0.
  int map_harmonics = 0;            ///< the larger of the two maps' harmonics
  S map_cos[kPhaseMaxHarmonics + 1][2] = {}, map_sin[kPhaseMaxHarmonics + 1][2] = {};
  /// The knee's three terms side by side (4th lane 0): knee_cos[h][j] = a_h of knee.term[j], knee_sin b_h.
  S knee_cos[kPhaseMaxHarmonics + 1][4] = {}, knee_sin[kPhaseMaxHarmonics + 1][4] = {};

  /// Validates everything and derives the fields above. Call once before use (again after a change).
  Status configure();
};

template <typename S>
struct PhaseState {
  bool started = false;
  S t_prev = S(0);
  std::uint32_t seq_prev = 0;
  // thigh and its velocity
  bool has_thigh = false;
  int thigh_samples = 0;            ///< valid samples since reset (velocity needs two)
  S thigh_last = S(0), t_thigh_last = S(0);
  S velocity = S(0);                ///< rad/s, filtered
  S accel = S(0);                   ///< rad/s^2, rate of the filtered velocity
  S invalid_time = S(0);            ///< s of continuous invalid thigh input
  // portrait
  S x = S(0), y = S(0), psi = S(0);
  bool has_radius = false;
  S radius = S(0);                  ///< smoothed portrait radius / amplitude
  bool walking = false;
  // observer
  bool observer_ready = false;
  S phase = S(0);                   ///< cycles in [0, 1): the observer's phase
  S rate = S(1);                    ///< cycles/s
  S p00 = S(0), p01 = S(0), p11 = S(0);
  // output
  bool has_output = false;
  S phase_out = S(0);               ///< cycles in [0, 1)
  S out_cos = S(1), out_sin = S(0);  ///< cos and sin of 2 pi phase_out (kept by rotation)
  S rate_out = S(0);                ///< cycles/s, actual advance of the output phase
  S cycles_since_hs = S(0);         ///< output cycles since the last heel strike (or the start)
  // load cell
  HeelStrikeState<S> heel;
  bool contact = false;
  bool load_valid = false;          ///< the last load sample was usable
  bool heel_strike = false, toe_off = false;  ///< events of the last step (for training and logs)
  // reference
  S est_weight = S(0);              ///< 0..1: blend of the safe reference (0) and the estimate (1)
  S last_ref = S(0), last_ref_vel = S(0);
  FaultCounters counters;
};

/// Back to the initial state (activation). Real-time safe.
template <typename S>
void phase_reset(const PhaseParams<S>& p, PhaseState<S>& s);
/// One control step. Real-time safe: no heap, no exceptions, no clock.
template <typename S>
[[nodiscard]] Command<S> phase_step(const PhaseParams<S>& p, PhaseState<S>& s, const Sample<S>& in);

/// The phase estimator behind the common controller interface.
template <typename S>
class PhaseController final : public Controller<S> {
 public:
  /// `configured` must have passed PhaseParams::configure().
  explicit PhaseController(const PhaseParams<S>& configured) : params_(configured) { phase_reset(params_, state_); }
  const char* name() const override { return "phase"; }
  void reset() override { phase_reset(params_, state_); }
  Command<S> step(const Sample<S>& in) override;
  const FaultCounters& counters() const override { return state_.counters; }
  JointGains<S> gains() const override { return gains_of(params_.joint); }  ///< the knee PD of every step
  const PhaseParams<S>& params() const { return params_; }
  const PhaseState<S>& state() const { return state_; }

 private:
  PhaseParams<S> params_;
  PhaseState<S> state_;
};

extern template struct PhaseFourier<float>;
extern template struct PhaseFourier<double>;
extern template struct PhaseParams<float>;
extern template struct PhaseParams<double>;
extern template class PhaseController<float>;
extern template class PhaseController<double>;

}  // namespace tandem
