#include "tandem/core/supervised_controller.hpp"

namespace tandem {

template <typename S>
Status SupervisedController<S>::configure(const SupervisorParams<S>& sp, const FallbackParams<S>& fp,
                                          Controller<S>* const* chain, int n) {
  configured_ = false;
  Status st = sp.validate();
  if (!st.ok()) return st;
  st = fp.validate();
  if (!st.ok()) return st;
  if (chain == nullptr || n < 1 || n > kMaxChain) return Status::fail("chain: expected 1..4 controllers");
  for (int i = 0; i < n; ++i) {
    if (chain[i] == nullptr) return Status::fail("chain: null controller");
    if (chain[i] == this) return Status::fail("chain: a supervised controller cannot contain itself");
    for (int j = 0; j < i; ++j)
      if (chain[j] == chain[i]) return Status::fail("chain: the same controller appears twice");
  }
  sp_ = sp;
  fp_ = fp;
  n_ = n;
  for (int i = 0; i < kMaxChain; ++i) chain_[i] = i < n ? chain[i] : nullptr;
  configured_ = true;
  reset();
  return Status::success();
}

template <typename S>
void SupervisedController<S>::reset() {
  for (int i = 0; i < n_; ++i) chain_[i]->reset();
  supervisor_reset(sup_);
  active_ = 0;
  for (int i = 0; i < kMaxChain; ++i) {
    fail_timer_[i] = S(0);
    stepped_[i] = false;
    last_faults_[i] = 0;
  }
  offset_ = S(0);
  just_switched_ = false;
  last_proposed_ = S(0);
  has_last_ = false;
  counters_.reset();
}

template <typename S>
Command<S> SupervisedController<S>::step(const Sample<S>& in) {
  if (!configured_) {
    Command<S> c;
    c.faults = kFaultSafeState;
    counters_.record(c.faults);
    return c;
  }
  Command<S> cmds[kMaxChain];
  for (int i = 0; i < n_; ++i) {
    stepped_[i] = fp_.hot_standby || i == active_;
    if (stepped_[i]) cmds[i] = chain_[i]->step(in);
  }

  Command<S> proposed = cmds[active_];
  if (just_switched_) {
    just_switched_ = false;
    offset_ = (has_last_ && is_finite(proposed.torque)) ? last_proposed_ - proposed.torque : S(0);
    if (!is_finite(offset_)) offset_ = S(0);
  }
  if (is_finite(proposed.torque)) {
    proposed.torque += offset_;
    last_proposed_ = proposed.torque;
    has_last_ = true;
  }
  Command<S> out = supervise(sp_, sup_, in, proposed);
  const S dt = sup_.dt;            // one loop period: the offset decays per step
  const S elapsed = sup_.elapsed;  // the gap, at least one period: the health timers

  // bumpless transition: the offset decays linearly at transition_rate
  const S dec = fp_.transition_rate * dt;
  if (offset_ > dec)
    offset_ -= dec;
  else if (offset_ < -dec)
    offset_ += dec;
  else
    offset_ = S(0);

  // health of every stepped controller
  for (int i = 0; i < n_; ++i) {
    if (!stepped_[i]) continue;
    last_faults_[i] = cmds[i].faults & fp_.input_fault_mask;
    fail_timer_[i] = last_faults_[i] ? fail_timer_[i] + elapsed : S(0);
  }
  if (last_faults_[active_] && fail_timer_[active_] > fp_.fallback_time) {
    int next = -1;
    for (int j = active_ + 1; j < n_; ++j) {
      if (!fp_.hot_standby || last_faults_[j] == 0) {
        next = j;
        break;
      }
    }
    const S t_log = is_finite(in.t) ? in.t : sup_.t_prev;
    if (next >= 0) {
      FaultLogEntry<S> e;
      e.kind = FaultLogKind::kFallback;
      e.cause = last_faults_[active_];
      e.t = t_log;
      e.seq = in.seq;
      e.value = S(next);
      (void)sup_.log.push(e);
      if (!fp_.hot_standby) chain_[next]->reset();
      active_ = next;
      fail_timer_[next] = S(0);
      just_switched_ = true;
    } else {
      supervisor_latch(sp_, sup_, last_faults_[active_] | std::uint32_t(kFaultFallback), t_log, in.seq, S(active_));
    }
  }
  if (active_ > 0) out.faults |= kFaultFallback;
  counters_.record(out.faults);
  return out;
}

template class SupervisedController<float>;
template class SupervisedController<double>;

}  // namespace tandem
