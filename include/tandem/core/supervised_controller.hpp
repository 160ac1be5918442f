// The fallback chain: up to kMaxChain controllers (primary, fallback, ...) behind the safety
// supervisor, itself a Controller<S> (docs/safety.md, "Fallback chain").
//
// Rules:
//  - Every step, the active controller's command goes through supervise(). With hot_standby (the
//    default) every controller of the chain is stepped on every sample, so a fallback is warm (its
//    filters and phase estimates are current) and its health is known before it is needed.
//  - A controller is failing when its command carries a bit of input_fault_mask in every step for
//    longer than fallback_time (the timer restarts at the first clean step).
//  - When the active controller is failing, the chain switches to the next controller after it that
//    is healthy (hot standby: no masked bit in its last step; cold standby: the next one, reset at
//    the switch). The switch is bumpless: the torque offset between the old command and the new
//    controller's first command is added to the new one and decays to zero at transition_rate
//    (N m/s); the supervisor's torque-rate limit applies on top.
//  - No healthy controller left: the supervisor latches its safe state (cause: the masked bits,
//    logged). The chain never switches back by itself; reset() returns to the primary.
//  - The estop, the limits and every other supervisor rule apply whatever controller is active.
#pragma once

#include "tandem/core/controller.hpp"
#include "tandem/core/supervisor.hpp"

namespace tandem {

inline constexpr int kMaxChain = 4;

/// Bits of a controller's command that count as "its inputs failed" by default.
inline constexpr std::uint32_t kDefaultInputFaultMask =
    kFaultNonFiniteInput | kFaultInputOutOfRange | kFaultTimeNonMonotonic | kFaultStaleInput | kFaultHeelStrikeMissing |
    kFaultLoadCellStuck | kFaultHipJump | kFaultSafeState | kFaultNonFiniteOutput | kFaultSensorFrozen |
    kFaultSensorJump;

template <typename S>
struct FallbackParams {
  std::uint32_t input_fault_mask = kDefaultInputFaultMask;
  S fallback_time = S(0.1);      ///< s, masked bits in every step for longer than this: switch (>= 0)
  S transition_rate = S(200);    ///< N m/s, decay rate of the torque offset after a switch (> 0)
  bool hot_standby = true;       ///< step every controller on every sample
  Status validate() const {
    if (input_fault_mask == 0) return Status::fail("fallback.input_fault_mask: expected at least one bit");
    if (!(is_finite(fallback_time) && fallback_time >= S(0)))
      return Status::fail("fallback.fallback_time: expected a finite value >= 0");
    if (!(is_finite(transition_rate) && transition_rate > S(0)))
      return Status::fail("fallback.transition_rate: expected a finite value > 0");
    return Status::success();
  }
};

template <typename S>
class SupervisedController final : public Controller<S> {
 public:
  SupervisedController() = default;
  /// Validates both parameter sets and takes up to kMaxChain non-owning controller pointers (they
  /// must outlive this object). Until configure() succeeds, step() returns zero torque with
  /// kFaultSafeState. After it succeeds, the chain is reset() (disabled: call enable()).
  Status configure(const SupervisorParams<S>& sp, const FallbackParams<S>& fp, Controller<S>* const* chain, int n);

  const char* name() const override { return "supervised"; }
  /// Resets every controller of the chain and the supervisor (disabled, primary active).
  void reset() override;
  [[nodiscard]] Command<S> step(const Sample<S>& in) override;
  const FaultCounters& counters() const override { return counters_; }
  /// The gains of the active controller (before the supervisor's limits and scaling).
  JointGains<S> gains() const override { return n_ > 0 ? chain_[active_]->gains() : JointGains<S>{}; }

  /// Lifecycle: soft start / fade-out / clear a latch (see supervisor.hpp).
  void enable() { supervisor_enable(sup_); }
  void disable() { supervisor_disable(sup_); }
  void request_clear() { supervisor_request_clear(sup_); }

  int active() const { return active_; }
  int size() const { return n_; }
  const Controller<S>* controller(int i) const { return (i >= 0 && i < n_) ? chain_[i] : nullptr; }
  /// The supervisor's state (mode, diagnostics); its fault log may be drained from another thread.
  SupervisorState<S>& supervisor() { return sup_; }
  const SupervisorState<S>& supervisor() const { return sup_; }
  const SupervisorParams<S>& supervisor_params() const { return sp_; }
  /// The torque offset still being blended out after a switch (N m).
  S transition_offset() const { return offset_; }

 private:
  SupervisorParams<S> sp_;
  FallbackParams<S> fp_;
  Controller<S>* chain_[kMaxChain] = {};
  int n_ = 0;
  bool configured_ = false;
  SupervisorState<S> sup_;
  int active_ = 0;
  S fail_timer_[kMaxChain] = {};
  bool stepped_[kMaxChain] = {};
  std::uint32_t last_faults_[kMaxChain] = {};
  S offset_ = S(0);
  bool just_switched_ = false;
  S last_proposed_ = S(0);  ///< last finite torque forwarded to the supervisor (with offset)
  bool has_last_ = false;
  FaultCounters counters_;
};

extern template class SupervisedController<float>;
extern template class SupervisedController<double>;

}  // namespace tandem
