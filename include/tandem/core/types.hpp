// tandem real-time core: common types.
//
// Conventions of the whole core (see docs/architecture.md):
//  - SI units inside: rad, rad/s, rad/s^2, N, N m, s, m, m/s. Degrees and km/h only at file and display
//    boundaries (tandem::io).
//  - Every algorithm is a template on the scalar type S (float for a Cortex-M4F, double on a PC). The
//    one source is compiled for both; `tandem::Scalar` is the build's default (TANDEM_SCALAR_FLOAT).
//  - Parameters apart from state: a validated, const parameter struct and a mutable state struct;
//    `step(const Params&, State&, const Input&)` is real-time safe: no heap, no exceptions, no clock.
//  - Time is an input: every sample carries its timestamp and sequence number.
//  - Faults are data: a bitfield per step plus counters; never a NaN or an unbounded command.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>

namespace tandem {

#if defined(TANDEM_SCALAR_FLOAT)
using Scalar = float;
#else
using Scalar = double;
#endif

template <typename S>
inline constexpr S kPi = S(3.14159265358979323846264338327950288);

template <typename S>
constexpr S deg2rad(S deg) {
  return deg * (kPi<S> / S(180));
}
template <typename S>
constexpr S rad2deg(S rad) {
  return rad * (S(180) / kPi<S>);
}
/// km/h -> m/s
template <typename S>
constexpr S kmh2ms(S kmh) {
  return kmh / S(3.6);
}
/// m/s -> km/h
template <typename S>
constexpr S ms2kmh(S ms) {
  return ms * S(3.6);
}

template <typename S>
constexpr S clamp(S x, S lo, S hi) {
  return x < lo ? lo : (x > hi ? hi : x);
}

template <typename S>
inline bool is_finite(S x) {
  return std::isfinite(x);
}

/// Result of configure/validate calls inside the core (no exceptions in the core). `ok()` or a
/// static message naming the field; io turns it into an exception with file context.
struct [[nodiscard]] Status {
  const char* error = nullptr;  // nullptr: success. Static storage only.
  constexpr bool ok() const { return error == nullptr; }
  static constexpr Status success() { return {}; }
  static constexpr Status fail(const char* msg) { return Status{msg}; }
};

/// Fault bits reported by every step. A step's `faults` is the OR of the bits raised in that step;
/// FaultCounters accumulates how often each bit was raised.
enum Fault : std::uint32_t {
  kFaultNone = 0,
  kFaultNonFiniteInput = 1u << 0,     ///< NaN or Inf in an input channel
  kFaultInputOutOfRange = 1u << 1,    ///< an input outside its plausible range
  kFaultTimeNonMonotonic = 1u << 2,   ///< timestamp not increasing (repeated or reversed)
  kFaultStaleInput = 1u << 3,         ///< dt larger than the allowed gap, or a missing sequence number
  kFaultInnovationGated = 1u << 4,    ///< Kalman innovation rejected by the chi-square gate
  kFaultFilterReset = 1u << 5,        ///< estimator state reset (divergence or recovery)
  kFaultHeelStrikeMissing = 1u << 6,  ///< no heel strike within the expected time
  kFaultPeriodOutOfRange = 1u << 7,   ///< gait period outside its accepted range (not used)
  kFaultSpeedLimited = 1u << 8,       ///< speed estimate clamped to its limits
  kFaultLoadCellStuck = 1u << 9,      ///< load cell frozen, saturated or implausible
  kFaultHipJump = 1u << 10,           ///< hip angle rate of change implausible
  kFaultTorqueLimited = 1u << 11,     ///< command torque saturated
  kFaultSafeState = 1u << 12,         ///< output is the defined safe reference, not the estimate
  kFaultEstop = 1u << 13,             ///< emergency stop input active
  kFaultNonFiniteOutput = 1u << 14,   ///< an internal value went non-finite (caught, safe state)
  kFaultLimitViolation = 1u << 15,    ///< a supervisor limit (angle, velocity, rate, thermal) hit
  // Safety supervisor (supervisor.hpp). Each comes with kFaultLimitViolation where it is a limit.
  kFaultSensorFrozen = 1u << 16,      ///< encoder angle or velocity bit-identical while the other says moving
  kFaultSensorJump = 1u << 17,        ///< encoder angle or velocity changed faster than physically plausible
  kFaultAngleLimit = 1u << 18,        ///< joint inside a soft-limit zone (restoring torque applied)
  kFaultVelocityLimit = 1u << 19,     ///< joint faster than the velocity limit (braking applied)
  kFaultTorqueRateLimited = 1u << 20, ///< command torque change limited by the torque-rate limit
  kFaultThermalLimit = 1u << 21,      ///< i^2 t estimate over the continuous rating: current folded back
  kFaultFallback = 1u << 22,          ///< a fallback controller (not the primary) is driving the joint
  kFaultReferenceLimited = 1u << 23,  ///< an estimator's state or reference was bounded to the joint range
  /// Status, not a failure: the estimator has not yet seen what it needs (a lag, a period, a stride)
  /// and its reference is the defined start-up value. Evaluation excludes these samples.
  kFaultNotReady = 1u << 24,
  /// The actuator device reported a fault or stopped answering (a motor error code, over-temperature,
  /// bus-off, a lost or late reply): the runtime latches the safe state (runtime/control_tick.hpp).
  kFaultActuator = 1u << 25,
  /// Status, not a failure: the gait period and speed (and the lag made from them) are the defined
  /// start/stop values, not yet measured from two heel strikes of this wearer (MLCM after a start,
  /// a reset or a stop; paper 2, Sec. IV-B.3). The reference is the estimator's own; evaluation
  /// scores it and counts it.
  kFaultPeriodAssumed = 1u << 26,
};
inline constexpr int kFaultBitCount = 27;
static_assert(kFaultBitCount < 32, "fault bits are a std::uint32_t");

/// Human-readable name of a single fault bit (static storage), for logs and reports.
const char* fault_name(std::uint32_t single_bit);

struct FaultCounters {
  std::uint32_t count[kFaultBitCount] = {};
  std::uint64_t steps = 0;
  std::uint64_t faulty_steps = 0;
  void record(std::uint32_t faults) {
    ++steps;
    if (faults == 0) return;
    ++faulty_steps;
    // Visit only the raised bits (lowest first), not all kFaultBitCount: the same counts; most
    // faulty steps raise one or two bits.
    // (The firmware cross build is C++17: __builtin_ctz rather than C++20's std::countr_zero.)
    std::uint32_t bits = faults & ((1u << kFaultBitCount) - 1u);
    while (bits != 0) {
#if defined(__GNUC__)
      const int b = __builtin_ctz(bits);
#else
      int b = 0;
      while (!(bits & (1u << b))) ++b;
#endif
      ++count[b];
      bits &= bits - 1u;  // clear the lowest raised bit
    }
  }
  void reset() { *this = FaultCounters{}; }
};

/// Maximum number of observed human joints in one sensor sample (angles, velocities, accelerations).
inline constexpr int kMaxHumanJoints = 6;

/// One sensor sample, as the device (or a replay, or the simulator) delivers it to a controller.
/// All channels in SI units. Channels a controller does not use are ignored by it.
template <typename S>
struct Sample {
  S t = 0;                    ///< s, timestamp of this sample
  std::uint32_t seq = 0;      ///< sequence number (consecutive samples differ by 1)
  /// Observed human joints for CLME (order and count fixed by the parameter file; the paper's case:
  /// [0] sound hip, [1] sound knee). rad, rad/s, rad/s^2.
  S human_angle[kMaxHumanJoints] = {};
  S human_velocity[kMaxHumanJoints] = {};
  S human_accel[kMaxHumanJoints] = {};
  S thigh_angle = 0;          ///< rad, prosthetic-side hip angle (MLCM input; see params hip_angle_def)
  S load_fz = 0;              ///< N, axial force of the prosthesis load cell (compression positive)
  S motor_angle = 0;          ///< rad, knee motor encoder (motor side, before the transmission)
  S motor_velocity = 0;       ///< rad/s, motor side
  bool estop = false;         ///< emergency stop input (always wins)
};

/// What a controller produces each step.
template <typename S>
struct Command {
  S torque = 0;               ///< N m at the knee joint (after all limits)
  S ref_angle = 0;            ///< rad, knee reference angle
  S ref_velocity = 0;         ///< rad/s, knee reference velocity
  std::uint32_t faults = 0;   ///< Fault bits raised in this step
  // Diagnostics (NaN-free; 0 where a controller has no such quantity)
  S raw_angle = 0;            ///< rad, unfiltered mapping output (CLME regression / MLCM map)
  S raw_velocity = 0;         ///< rad/s
  S speed = 0;                ///< m/s, estimated walking speed (MLCM)
  S period = 0;               ///< s, estimated gait period (MLCM)
  S lag = 0;                  ///< s, motion lag in use (MLCM)
  int phase = -1;             ///< FSM phase, -1 when not applicable
  S gait_phase = S(-1);       ///< continuous gait phase estimate 0..1 (0 = heel strike), -1 when not applicable
  bool heel_strike = false;   ///< a heel strike was detected in this step
};

}  // namespace tandem
