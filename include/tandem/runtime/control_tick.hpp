// One control tick of `tandem run` (docs/runtime.md), shared by run(), the tests and the benchmarks:
//
//   backend.begin_tick(t) -> read_sample(t, seq) -> device faults? latch the supervisor's safe state
//   -> SupervisedController::step -> actuator.command_full(torque, gain scale)
//
// A device fault (Backend::device_faults(): a motor that stopped answering, an error code, bus-off)
// latches the supervisor (supervisor_latch, cause = the device's bits) before the step, so the command
// of that very tick is already the safe state's (rate limited from the previous torque, as every
// transition). The device's bits are also ORed into the command's faults (the log shows them).
// Real-time safe: no allocation.
#pragma once

#include <cstdint>

#include "tandem/core/supervised_controller.hpp"
#include "tandem/runtime/hal.hpp"

namespace tandem::runtime {

/// The actuator gain scale for a supervisor mode: 1 active, the ramp in soft start and fade-out,
/// 0 otherwise (disabled, faulted, estop).
double actuator_gain_scale(const SupervisorState<double>& s);

class ControlTicker {
 public:
  ControlTicker(Backend& backend, SupervisedController<double>& controller) : be_(backend), ctl_(controller) {}
  /// One tick at nominal time t with sequence number seq. false: the backend has no more data (the
  /// loop stops; nothing was commanded).
  bool tick(double t, std::uint32_t seq);
  const Sample<double>& sample() const { return in_; }
  const Command<double>& command() const { return c_; }
  /// The device's fault bits of the last tick (0: none).
  std::uint32_t device_faults() const { return dev_; }
  /// Ticks with a device fault so far.
  std::uint64_t device_fault_ticks() const { return dev_ticks_; }

 private:
  Backend& be_;
  SupervisedController<double>& ctl_;
  Sample<double> in_;
  Command<double> c_;
  std::uint32_t dev_ = 0;
  std::uint64_t dev_ticks_ = 0;
};

}  // namespace tandem::runtime
