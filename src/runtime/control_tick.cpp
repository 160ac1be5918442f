#include "tandem/runtime/control_tick.hpp"

namespace tandem::runtime {

double actuator_gain_scale(const SupervisorState<double>& s) {
  switch (s.mode) {
    case SupervisorMode::kActive: return 1.0;
    case SupervisorMode::kSoftStart:
    case SupervisorMode::kFadeOut: return s.scale < 0 ? 0.0 : (s.scale > 1 ? 1.0 : s.scale);
    default: return 0.0;
  }
}

bool ControlTicker::tick(double t, std::uint32_t seq) {
  if (!be_.begin_tick(t)) return false;
  in_ = be_.read_sample(t, seq);
  double value = 0;
  const std::uint32_t dev = be_.device_faults(value);
  SupervisorState<double>& s = ctl_.supervisor();
  // latch on the rising edge, and again whenever the supervisor left the latch (a clear granted while
  // the device is still faulty); never repeatedly while latched (an estop logs every latch call)
  if (dev != 0 && (dev_ == 0 || (s.mode != SupervisorMode::kFaulted && s.mode != SupervisorMode::kEstop)))
    supervisor_latch(ctl_.supervisor_params(), s, dev, in_.t, in_.seq, value);
  dev_ = dev;
  if (dev) ++dev_ticks_;
  c_ = ctl_.step(in_);
  c_.faults |= dev;
  be_.actuator().command_full({c_.torque, actuator_gain_scale(ctl_.supervisor())});
  return true;
}

}  // namespace tandem::runtime
