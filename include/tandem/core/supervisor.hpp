// Safety supervisor: the last stage on the command path of the real-time core (docs/safety.md).
//
//     sample -> controller -> proposed command -> supervise() -> command actually sent to the motor
//
// It checks the sensor channels it relies on (timestamp, sequence number, knee encoder angle and
// velocity) and the proposed command, applies the per-joint limits (soft angle limits with a
// restoring torque, velocity, torque, torque rate, i^2 t thermal foldback), latches persistent faults
// into a configured safe state (damping, zero torque, or holding with limited stiffness), runs the
// lifecycle (disabled -> soft start -> active -> fade-out) and lets an emergency-stop input always win.
//
// Guarantees of every supervise() call, for any input (NaN, Inf, late, repeated, reversed or
// jittered time, huge torques):
//   - the command torque is finite and |torque| <= torque_limit;
//   - |torque - previous torque| <= torque_rate_limit * nominal_dt: every call is one period of the
//     control loop (nominal_dt = 1 / control rate), whatever the sample's timestamp says. The one
//     exception is the step in which an emergency stop is first seen: the torque drops to zero at
//     once (and, with EstopAction::kSafeState, the safe-state torque is then ramped in from zero at
//     the rate limit); entering the safe state after a fault is rate limited like every other step;
//   - at or beyond a hard end stop (judged on a sample the supervisor accepted) the target torque
//     never pushes further into the stop.
// The timestamps are only used to judge the samples: a gap longer than stale_periods * nominal_dt is
// stale input, and the fault and frozen-sensor timers count the gap (at least one period per call),
// so a long gap latches sooner, never later.
// Real-time safe: no heap, no exceptions, no clock (time comes with the sample). The fault log is a
// fixed-size single-producer/single-consumer ring buffer that a non-real-time thread may drain.
//
// The fallback chain (primary controller -> fallback controllers -> safe state) is SupervisedController
// in supervised_controller.hpp.
#pragma once

#include <atomic>
#include <cstdint>

#include "tandem/core/types.hpp"

namespace tandem {

/// What the joint does when a fault has latched.
enum class SafeState : std::uint8_t {
  kDamping = 0,     ///< tau = -safe_damping * dtheta (a passive, damped knee), soft limits active
  kZeroTorque = 1,  ///< tau = 0 (free swinging knee), no soft limits
  kHold = 2,        ///< tau = hold_stiffness (theta_hold - theta) - hold_damping dtheta, soft limits active
};

/// What an emergency stop does. Either way it takes effect in the same step and latches.
enum class EstopAction : std::uint8_t {
  kZeroTorque = 0,  ///< torque 0 at once and while latched
  kSafeState = 1,   ///< torque 0 at once, then the configured safe state ramped in at the rate limit
};

enum class SupervisorMode : std::uint8_t {
  kDisabled = 0,   ///< zero torque (ramped down at the rate limit), not yet enabled or faded out
  kSoftStart = 1,  ///< enabled, the proposed torque is scaled by a ramp 0 -> 1 over soft_start_time
  kActive = 2,     ///< the proposed torque passes through the limits
  kFadeOut = 3,    ///< disabled by the user, the scale ramps 1 -> 0 over fade_out_time
  kFaulted = 4,    ///< a fault latched: the safe state, until supervisor_request_clear()
  kEstop = 5,      ///< emergency stop latched: until released and supervisor_request_clear()
};
const char* to_string(SupervisorMode m);

/// Control rates the supervisor and the runtime accept at all, Hz (a parameter file declares the rate
/// or range it was designed for inside these bounds; docs/runtime.md, "Control rate").
inline constexpr double kControlRateMinHz = 10;
inline constexpr double kControlRateMaxHz = 10000;

/// Faults that make a sample unusable for the supervisor (its encoder values or time are not trusted).
inline constexpr std::uint32_t kSupervisorUnusable =
    kFaultNonFiniteInput | kFaultInputOutOfRange | kFaultTimeNonMonotonic | kFaultSensorJump | kFaultSensorFrozen;
/// Faults that latch when they persist for longer than fault_latch_time: the unusable ones, stale or
/// missing samples, and a non-finite proposed torque (kFaultNonFiniteOutput).
inline constexpr std::uint32_t kSupervisorLatching = kSupervisorUnusable | kFaultStaleInput | kFaultNonFiniteOutput;

/// Parameters of the supervisor of one joint (the knee). SI units; defaults are the MLCM hardware of
/// paper 2 (Lv et al. 2024, Sec. II-A) where the paper gives a value, and marked assumptions otherwise.
template <typename S>
struct SupervisorParams {
  // --- transmission and motor (i^2 t) -------------------------------------------------------------
  S gear_ratio = S(50);             ///< motor rad per joint rad (paper 2: harmonic drive, ratio 50)
  S torque_constant = S(0.1273);    ///< N m/A at the motor; 60/(2 pi KV), KV = 75 rpm/V (T-motor RI80 KV75; derived)
  S current_continuous = S(17.3);   ///< A; 110 N m sustained joint torque (paper 2) / (0.1273 * 50)
  S current_peak = S(35);           ///< A, assumption (about 2x continuous); check the motor/driver data sheet
  S thermal_tau = S(30);            ///< s, thermal time constant of the i^2 t estimate (assumption)
  S thermal_release = S(0.9);       ///< foldback ends below thermal_release * I_cont^2 (hysteresis), in (0, 1)

  // --- angle (joint side, flexion positive) --------------------------------------------------------
  S angle_min = deg2rad(S(-5));     ///< rad, hard end stop in extension (paper 2: range -5..120 deg)
  S angle_max = deg2rad(S(120));    ///< rad, hard end stop in flexion
  S soft_zone = deg2rad(S(5));      ///< rad, width of the soft-limit zone inside each end stop, > 0
  S soft_stiffness = S(200);        ///< N m/rad, restoring torque per rad of penetration into the zone
  S soft_damping = S(2);            ///< N m s/rad, extra damping in the zone while moving toward the stop

  // --- velocity and torque ---------------------------------------------------------------------------
  S velocity_limit = S(10);         ///< rad/s joint (573 deg/s); faster: no accelerating torque, braking
  S velocity_damping = S(5);        ///< N m s/rad, braking torque per rad/s above velocity_limit
  S torque_limit = S(110);          ///< N m joint, |torque| never exceeds it (paper 2: ~110 N m sustained)
  S torque_rate_limit = S(2000);    ///< N m/s, |d torque/dt| never exceeds it (estop excepted, see above)

  // --- sensor plausibility (encoder, joint side) ------------------------------------------------------
  S angle_margin = deg2rad(S(10));  ///< rad, an angle beyond an end stop by more than this is a sensor fault
  S velocity_plausible = S(30);     ///< rad/s, |velocity| above this, or an angle change faster, is a fault
  S accel_plausible = S(5000);      ///< rad/s^2, a velocity change faster than this is a fault
  S angle_jump_tolerance = deg2rad(S(1));  ///< rad, added to velocity_plausible * dt (quantisation, jitter)
  S velocity_jump_tolerance = S(1);        ///< rad/s, added to accel_plausible * dt
  S frozen_time = S(0.05);          ///< s, a channel bit-identical this long while the other moves: frozen
  S frozen_velocity = S(0.5);       ///< rad/s, "moving" for the frozen-sensor test

  // --- time and persistence -------------------------------------------------------------------------
  S nominal_dt = S(0.01);           ///< s, control period (paper 2: 100 Hz); every call is one period
  S stale_periods = S(2.5);         ///< a gap longer than this many periods is stale input (1.5..100)
  S fault_latch_time = S(0.03);     ///< s, a latching fault persisting longer than this latches (0: at once)

  // --- safe state and lifecycle --------------------------------------------------------------------
  SafeState safe_state = SafeState::kDamping;
  EstopAction estop_action = EstopAction::kZeroTorque;
  S safe_damping = S(2);            ///< N m s/rad, SafeState::kDamping
  S hold_stiffness = S(30);         ///< N m/rad, SafeState::kHold ("limited stiffness")
  S hold_damping = S(2);            ///< N m s/rad, SafeState::kHold
  S safe_torque_limit = S(20);      ///< N m, |safe-state torque| before the soft limits, <= torque_limit
  S soft_start_time = S(1);         ///< s, ramp 0 -> 1 after enabling (0: no ramp)
  S fade_out_time = S(0.5);         ///< s, ramp 1 -> 0 after disabling (0: no ramp)

  /// Checks every field (finite, signs, orderings). Call once before use; supervise() assumes it passed.
  Status validate() const;
};

/// What a fault-log entry records.
enum class FaultLogKind : std::uint8_t {
  kRaised = 0,        ///< a latching-class fault bit rose (not yet latched; transient until fault_latch_time)
  kLatched = 1,       ///< a fault latched: the joint is in the safe state
  kEstop = 2,         ///< emergency stop seen and latched
  kCleared = 3,       ///< latch cleared on request (mode -> disabled)
  kClearRefused = 4,  ///< clear requested while the estop was active or the sample not usable
  kFallback = 5,      ///< SupervisedController switched to the next controller (value: its index)
  kThermal = 6,       ///< i^2 t foldback started (value: the estimate, A^2)
};
const char* to_string(FaultLogKind k);

template <typename S>
struct FaultLogEntry {
  std::uint32_t cause = 0;  ///< Fault bits
  FaultLogKind kind = FaultLogKind::kRaised;
  std::uint32_t seq = 0;    ///< sequence number of the sample
  S t = S(0);               ///< s, timestamp of the sample (the last valid one when it was not finite)
  S value = S(0);           ///< the offending value (SI; may be NaN/Inf: it is a record, not a command)
};

/// Fixed-size single-producer (the control thread) / single-consumer (a logging thread) ring buffer.
/// Never blocks, never allocates. When full, the new entry is dropped and counted in dropped().
template <typename S, int N = 64>
class FaultLog {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "capacity must be a power of two");

 public:
  static constexpr int capacity() { return N; }
  /// Producer side (control thread). false (and dropped() + 1) when full.
  bool push(const FaultLogEntry<S>& e) {
    const std::uint32_t h = head_.load(std::memory_order_relaxed);
    const std::uint32_t t = tail_.load(std::memory_order_acquire);
    if (h - t >= static_cast<std::uint32_t>(N)) {
      dropped_.fetch_add(1, std::memory_order_relaxed);
      return false;
    }
    buf_[h & (N - 1)] = e;
    head_.store(h + 1, std::memory_order_release);
    return true;
  }
  /// Consumer side (any one other thread). false when empty.
  bool pop(FaultLogEntry<S>& out) {
    const std::uint32_t t = tail_.load(std::memory_order_relaxed);
    const std::uint32_t h = head_.load(std::memory_order_acquire);
    if (t == h) return false;
    out = buf_[t & (N - 1)];
    tail_.store(t + 1, std::memory_order_release);
    return true;
  }
  std::uint32_t size() const {
    return head_.load(std::memory_order_acquire) - tail_.load(std::memory_order_acquire);
  }
  std::uint32_t dropped() const { return dropped_.load(std::memory_order_relaxed); }
  std::uint32_t pushed() const { return head_.load(std::memory_order_relaxed); }

 private:
  FaultLogEntry<S> buf_[N] = {};
  std::atomic<std::uint32_t> head_{0};
  std::atomic<std::uint32_t> tail_{0};
  std::atomic<std::uint32_t> dropped_{0};
};

/// Everything of the supervisor's state except the fault log (copyable, reset by assignment).
template <typename S>
struct SupervisorVars {
  SupervisorMode mode = SupervisorMode::kDisabled;
  S scale = S(0);               ///< soft-start / fade-out factor 0..1
  S torque_prev = S(0);         ///< N m, the last command sent
  S proposed_prev = S(0);       ///< N m, the last finite proposed torque (clamped to torque_limit)
  S dt = S(0);                  ///< s, the period of the last step: nominal_dt (bounds every per-step change)
  S elapsed = S(0);             ///< s, time the timers counted in the last step: the gap, at least nominal_dt
  // time
  bool has_prev = false;
  S t_prev = S(0);              ///< s, last increasing finite timestamp
  std::uint32_t seq_prev = 0;
  // last accepted encoder sample (joint side)
  bool has_valid = false;
  S t_valid = S(0);
  S angle_valid = S(0);         ///< rad
  S velocity_valid = S(0);      ///< rad/s
  S frozen_timer = S(0);        ///< s
  // faults
  S fault_timer = S(0);         ///< s of consecutive steps with latching-class faults
  std::uint32_t fault_accum = 0;    ///< latching-class bits seen since fault_timer started
  std::uint32_t prev_latching = 0;  ///< latching-class bits of the previous step (for rising edges)
  std::uint32_t latched_cause = 0;  ///< what latched (0 when not latched)
  bool clear_requested = false;
  bool hold_angle_set = false;
  S hold_angle = S(0);          ///< rad, SafeState::kHold target (captured at the latch)
  // thermal
  S i2 = S(0);                  ///< A^2, low-pass of the squared motor current (i^2 t estimate)
  bool foldback = false;        ///< current limited to current_continuous
  // diagnostics of the last step
  S target = S(0);              ///< N m, torque before the rate limit
  S soft_limit_torque = S(0);   ///< N m, restoring component of the soft angle limits (0 outside the zones)
  S angle = S(0);               ///< rad, joint angle of the last accepted sample
  std::uint32_t faults = 0;     ///< the supervisor's own bits of the last step
  FaultCounters counters;       ///< the supervisor's own bits
};

template <typename S>
struct SupervisorState : SupervisorVars<S> {
  FaultLog<S> log;
};

/// One supervised step: the command actually sent for `proposed` given sample `in`. Command fields
/// other than torque are copied from `proposed` (non-finite ones set to 0); faults = proposed.faults
/// | the supervisor's bits (kFaultSafeState while faulted or in estop). Real-time safe.
template <typename S>
[[nodiscard]] Command<S> supervise(const SupervisorParams<S>& p, SupervisorState<S>& s, const Sample<S>& in,
                                   const Command<S>& proposed);

/// Back to the initial state (disabled, nothing latched, counters zero, time history forgotten).
/// Kept on purpose: a latched emergency stop (mode kEstop and its cause: only the release and
/// supervisor_request_clear() end it, never a reset), the last command torque (so the torque still
/// ramps down at the rate limit, never steps, if the motor was driven) and the i^2 t estimate with
/// its foldback (a reset must not make a hot motor look cold). The fault log keeps its entries (a
/// consumer may be reading it). Call from the control thread.
template <typename S>
void supervisor_reset(SupervisorState<S>& s) {
  const S torque = s.torque_prev, i2 = s.i2;
  const bool foldback = s.foldback;
  const bool estop = s.mode == SupervisorMode::kEstop;
  const std::uint32_t cause = s.latched_cause;
  static_cast<SupervisorVars<S>&>(s) = SupervisorVars<S>{};
  s.torque_prev = torque;
  s.i2 = i2;
  s.foldback = foldback;
  if (estop) {
    s.mode = SupervisorMode::kEstop;
    s.latched_cause = cause;
  }
}
/// Disabled or fading out -> soft start (from the current scale: bumpless). No effect when latched.
template <typename S>
void supervisor_enable(SupervisorState<S>& s) {
  if (s.mode == SupervisorMode::kDisabled || s.mode == SupervisorMode::kFadeOut) s.mode = SupervisorMode::kSoftStart;
}
/// Soft start or active -> fade-out. No effect when latched.
template <typename S>
void supervisor_disable(SupervisorState<S>& s) {
  if (s.mode == SupervisorMode::kSoftStart || s.mode == SupervisorMode::kActive) s.mode = SupervisorMode::kFadeOut;
}
/// Asks to clear a latched fault or estop at the next supervise(): that sample is judged without
/// history (the clock and the encoder checks re-anchor at it, as for a first sample); the clear is
/// granted (mode -> disabled, logged kCleared) only if the sample has no estop and no latching-class
/// fault, otherwise refused (logged kClearRefused). The request is consumed either way.
template <typename S>
void supervisor_request_clear(SupervisorState<S>& s) {
  s.clear_requested = true;
}
/// Latches a fault from outside (e.g. the fallback chain has no controller left). Real-time safe.
template <typename S>
void supervisor_latch(const SupervisorParams<S>& p, SupervisorState<S>& s, std::uint32_t cause, S t,
                      std::uint32_t seq, S value);

extern template struct SupervisorParams<float>;
extern template struct SupervisorParams<double>;

}  // namespace tandem
