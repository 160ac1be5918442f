// Fault injection of the level-1 simulation (docs/simulation.md, "Faults"): applied to the sample
// between the sensor models and the controller, so the controller and the supervisor see exactly
// what a faulty device would deliver.
//
// Spec syntax (one fault; `tandem sim --fault` may be repeated):
//     KIND[:CHANNEL]@T0-T1[=VALUE]       times in s from the start of the run
// Kinds and their VALUE (display units, like the parameter files):
//     dropout      the channel repeats its last reading (stale, bit-identical)          -
//     missing      whole samples are lost: the controller is not stepped; the motor      -
//                  driver holds the last torque for driver_timeout, then 0 (channel: all)
//     nan          the channel reads NaN                                                 -
//     stuck        the channel is frozen at VALUE (default: its reading at T0)           deg | N
//     bias         VALUE added to the channel                                            deg | N
//     delay        the channel is VALUE s late                                           s
//     missed_heel_strike  the load cell reads the off-ground value (the stance pulse     -
//                  is removed; channel: load)
//     saturation   the load cell clips at VALUE N (default 400; channel: load)           N
// Channels: knee (motor encoder angle and velocity), thigh (IMU), load (load cell), human (every
// observed sound-side joint, CLME's inputs), all.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "tandem/core/types.hpp"

namespace tandem::sim {

enum class FaultKind { kDropout, kMissing, kNan, kStuck, kBias, kDelay, kMissedHeelStrike, kSaturation };
enum class FaultChannel { kKnee, kThigh, kLoad, kHuman, kAll };

const char* to_string(FaultKind k);
const char* to_string(FaultChannel c);

struct FaultSpec {
  FaultKind kind = FaultKind::kNan;
  FaultChannel channel = FaultChannel::kAll;
  double t0 = 0, t1 = 0;   ///< s, active for t0 <= t < t1
  double value = 0;        ///< SI (rad, N, s)
  bool has_value = false;
  std::string text;        ///< the spec as given (for reports)
  bool active(double t) const { return t >= t0 && t < t1; }
};

/// Parses one spec (see the file comment). Throws std::invalid_argument naming the problem.
FaultSpec parse_fault(const std::string& spec);

/// Applies a list of faults to samples in time order. Keeps the history a delay or a stale channel
/// needs (sized at construction; not real-time code).
class FaultInjector {
 public:
  /// transmission_ratio: motor rad per joint rad (knee-channel values are joint angles).
  FaultInjector(std::vector<FaultSpec> faults, double control_dt, double transmission_ratio);
  /// Modifies `in` (the sensor models' sample at in.t) in place. Returns false when the sample is
  /// missing (the controller must not be stepped). `load_signal` is the part of in.load_fz that
  /// the ground reaction causes (removed by missed_heel_strike; noise and offset stay).
  bool apply(Sample<double>& in, double load_signal);
  /// Bit i set: fault i is active at time t.
  std::uint32_t active_mask(double t) const;
  const std::vector<FaultSpec>& faults() const { return faults_; }

 private:
  struct Slot {
    bool was_active = false;
    Sample<double> held;  ///< dropout / stuck: the reading at the start
  };
  void apply_one(const FaultSpec& f, Slot& s, Sample<double>& in, const Sample<double>& clean, double load_signal);
  std::vector<FaultSpec> faults_;
  std::vector<Slot> slots_;
  std::vector<Sample<double>> history_;  ///< ring buffer of clean samples (delay)
  std::size_t head_ = 0, filled_ = 0;
  double dt_;
  double ratio_;
};

}  // namespace tandem::sim
