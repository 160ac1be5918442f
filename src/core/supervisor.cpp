#include "tandem/core/supervisor.hpp"

namespace tandem {

const char* to_string(SupervisorMode m) {
  switch (m) {
    case SupervisorMode::kDisabled: return "disabled";
    case SupervisorMode::kSoftStart: return "soft_start";
    case SupervisorMode::kActive: return "active";
    case SupervisorMode::kFadeOut: return "fade_out";
    case SupervisorMode::kFaulted: return "faulted";
    case SupervisorMode::kEstop: return "estop";
  }
  return "unknown";
}

const char* to_string(FaultLogKind k) {
  switch (k) {
    case FaultLogKind::kRaised: return "raised";
    case FaultLogKind::kLatched: return "latched";
    case FaultLogKind::kEstop: return "estop";
    case FaultLogKind::kCleared: return "cleared";
    case FaultLogKind::kClearRefused: return "clear_refused";
    case FaultLogKind::kFallback: return "fallback";
    case FaultLogKind::kThermal: return "thermal";
  }
  return "unknown";
}

namespace {

template <typename S>
bool pos(S x) {
  return is_finite(x) && x > S(0);
}
template <typename S>
bool nonneg(S x) {
  return is_finite(x) && x >= S(0);
}
template <typename S>
S absv(S x) {
  return x < S(0) ? -x : x;
}

}  // namespace

template <typename S>
Status SupervisorParams<S>::validate() const {
  if (!(is_finite(gear_ratio) && gear_ratio != S(0))) return Status::fail("gear_ratio: expected a finite non-zero value");
  if (!pos(torque_constant)) return Status::fail("torque_constant: expected a finite value > 0");
  if (!pos(current_continuous)) return Status::fail("current_continuous: expected a finite value > 0");
  if (!(is_finite(current_peak) && current_peak >= current_continuous))
    return Status::fail("current_peak: expected a finite value >= current_continuous");
  if (!pos(thermal_tau)) return Status::fail("thermal_tau: expected a finite value > 0");
  if (!(is_finite(thermal_release) && thermal_release > S(0) && thermal_release < S(1)))
    return Status::fail("thermal_release: expected a value in (0, 1)");
  if (!(is_finite(angle_min) && is_finite(angle_max) && angle_min < angle_max))
    return Status::fail("angle_min, angle_max: expected finite values with angle_min < angle_max");
  if (!(pos(soft_zone) && S(2) * soft_zone < angle_max - angle_min))
    return Status::fail("soft_zone: expected a value > 0 and below half the angle range");
  if (!nonneg(soft_stiffness)) return Status::fail("soft_stiffness: expected a finite value >= 0");
  if (!nonneg(soft_damping)) return Status::fail("soft_damping: expected a finite value >= 0");
  if (!pos(velocity_limit)) return Status::fail("velocity_limit: expected a finite value > 0");
  if (!nonneg(velocity_damping)) return Status::fail("velocity_damping: expected a finite value >= 0");
  if (!pos(torque_limit)) return Status::fail("torque_limit: expected a finite value > 0");
  if (!pos(torque_rate_limit)) return Status::fail("torque_rate_limit: expected a finite value > 0");
  if (!nonneg(angle_margin)) return Status::fail("angle_margin: expected a finite value >= 0");
  if (!(is_finite(velocity_plausible) && velocity_plausible >= velocity_limit))
    return Status::fail("velocity_plausible: expected a finite value >= velocity_limit");
  if (!pos(accel_plausible)) return Status::fail("accel_plausible: expected a finite value > 0");
  if (!nonneg(angle_jump_tolerance)) return Status::fail("angle_jump_tolerance: expected a finite value >= 0");
  if (!nonneg(velocity_jump_tolerance)) return Status::fail("velocity_jump_tolerance: expected a finite value >= 0");
  if (!pos(frozen_time)) return Status::fail("frozen_time: expected a finite value > 0");
  if (!pos(frozen_velocity)) return Status::fail("frozen_velocity: expected a finite value > 0");
  // the period of a control rate in [kControlRateMinHz, kControlRateMaxHz] (rounding allowed)
  if (!(pos(nominal_dt) && nominal_dt * S(kControlRateMaxHz) >= S(0.999999) &&
        nominal_dt * S(kControlRateMinHz) <= S(1.000001)))
    return Status::fail("nominal_dt: expected a control period of 1e-4 .. 0.1 s (10 .. 10000 Hz)");
  if (!(is_finite(stale_periods) && stale_periods >= S(1.5) && stale_periods <= S(100)))
    return Status::fail("stale_periods: expected a finite value in [1.5, 100] control periods");
  if (!nonneg(fault_latch_time)) return Status::fail("fault_latch_time: expected a finite value >= 0");
  if (safe_state != SafeState::kDamping && safe_state != SafeState::kZeroTorque && safe_state != SafeState::kHold)
    return Status::fail("safe_state: expected damping, zero_torque or hold");
  if (estop_action != EstopAction::kZeroTorque && estop_action != EstopAction::kSafeState)
    return Status::fail("estop_action: expected zero_torque or safe_state");
  if (!nonneg(safe_damping)) return Status::fail("safe_damping: expected a finite value >= 0");
  if (!nonneg(hold_stiffness)) return Status::fail("hold_stiffness: expected a finite value >= 0");
  if (!nonneg(hold_damping)) return Status::fail("hold_damping: expected a finite value >= 0");
  if (!(nonneg(safe_torque_limit) && safe_torque_limit <= torque_limit))
    return Status::fail("safe_torque_limit: expected a finite value in [0, torque_limit]");
  if (!nonneg(soft_start_time)) return Status::fail("soft_start_time: expected a finite value >= 0");
  if (!nonneg(fade_out_time)) return Status::fail("fade_out_time: expected a finite value >= 0");
  return Status::success();
}

namespace {

template <typename S>
void log_push(SupervisorState<S>& s, FaultLogKind kind, std::uint32_t cause, S t, std::uint32_t seq, S value) {
  FaultLogEntry<S> e;
  e.kind = kind;
  e.cause = cause;
  e.t = t;
  e.seq = seq;
  e.value = value;
  (void)s.log.push(e);  // a full log counts the drop itself
}

template <typename S>
void capture_hold_angle(const SupervisorParams<S>& p, SupervisorState<S>& s) {
  if (s.has_valid) {
    s.hold_angle = clamp(s.angle_valid, p.angle_min + p.soft_zone, p.angle_max - p.soft_zone);
    s.hold_angle_set = true;
  } else {
    s.hold_angle_set = false;  // captured at the first accepted sample
  }
}

// Soft angle limits on a target torque (in place): inside a zone the torque toward the stop is
// attenuated linearly (to zero at the hard stop and beyond) and a restoring torque is added
// (stiffness * penetration, plus damping while moving toward the stop). Returns the restoring part.
template <typename S>
S apply_soft_limits(const SupervisorParams<S>& p, S theta, S omega, S& tau, std::uint32_t& f) {
  const S lo = p.angle_min + p.soft_zone;
  const S hi = p.angle_max - p.soft_zone;
  S restoring = S(0);
  if (theta < lo) {
    const S pen = lo - theta;
    const S keep = pen >= p.soft_zone ? S(0) : S(1) - pen / p.soft_zone;
    if (tau < S(0)) tau *= keep;
    restoring = p.soft_stiffness * pen + (omega < S(0) ? -p.soft_damping * omega : S(0));
    f |= kFaultAngleLimit | kFaultLimitViolation;
  } else if (theta > hi) {
    const S pen = theta - hi;
    const S keep = pen >= p.soft_zone ? S(0) : S(1) - pen / p.soft_zone;
    if (tau > S(0)) tau *= keep;
    restoring = -p.soft_stiffness * pen - (omega > S(0) ? p.soft_damping * omega : S(0));
    f |= kFaultAngleLimit | kFaultLimitViolation;
  }
  tau += restoring;
  return restoring;
}

// Velocity limit: above the limit no torque in the direction of motion, plus braking on the excess.
template <typename S>
void apply_velocity_limit(const SupervisorParams<S>& p, S omega, S& tau, std::uint32_t& f) {
  if (omega > p.velocity_limit) {
    if (tau > S(0)) tau = S(0);
    tau -= p.velocity_damping * (omega - p.velocity_limit);
    f |= kFaultVelocityLimit | kFaultLimitViolation;
  } else if (omega < -p.velocity_limit) {
    if (tau < S(0)) tau = S(0);
    tau -= p.velocity_damping * (omega + p.velocity_limit);
    f |= kFaultVelocityLimit | kFaultLimitViolation;
  }
}

// Safe-state torque before the soft limits. `usable`: the current encoder values are trusted.
template <typename S>
S safe_torque(const SupervisorParams<S>& p, SupervisorState<S>& s, bool usable, S theta, S omega) {
  if (!usable) return S(0);  // no trusted velocity: nothing to damp against
  S tau = S(0);
  switch (p.safe_state) {
    case SafeState::kZeroTorque: return S(0);
    case SafeState::kDamping: tau = -p.safe_damping * omega; break;
    case SafeState::kHold:
      if (!s.hold_angle_set) {
        s.hold_angle = clamp(theta, p.angle_min + p.soft_zone, p.angle_max - p.soft_zone);
        s.hold_angle_set = true;
      }
      tau = p.hold_stiffness * (s.hold_angle - theta) - p.hold_damping * omega;
      break;
  }
  return clamp(tau, -p.safe_torque_limit, p.safe_torque_limit);
}

}  // namespace

template <typename S>
void supervisor_latch(const SupervisorParams<S>& p, SupervisorState<S>& s, std::uint32_t cause, S t,
                      std::uint32_t seq, S value) {
  if (s.mode == SupervisorMode::kFaulted) {
    s.latched_cause |= cause;
    return;
  }
  if (s.mode == SupervisorMode::kEstop) {  // estop wins; remember the cause for the record
    s.latched_cause |= cause;
    log_push(s, FaultLogKind::kLatched, cause, t, seq, value);
    return;
  }
  s.mode = SupervisorMode::kFaulted;
  s.latched_cause = cause;
  s.scale = S(0);
  capture_hold_angle(p, s);
  log_push(s, FaultLogKind::kLatched, cause, t, seq, value);
}

template <typename S>
Command<S> supervise(const SupervisorParams<S>& p, SupervisorState<S>& s, const Sample<S>& in,
                     const Command<S>& proposed) {
  Command<S> out = proposed;
  auto fin = [](S x) { return is_finite(x) ? x : S(0); };
  out.ref_angle = fin(out.ref_angle);
  out.ref_velocity = fin(out.ref_velocity);
  out.raw_angle = fin(out.raw_angle);
  out.raw_velocity = fin(out.raw_velocity);
  out.speed = fin(out.speed);
  out.period = fin(out.period);
  out.lag = fin(out.lag);

  std::uint32_t f = 0;
  S value = S(0);  // offending value for the log

  // A clear request while latched also forgets the time and encoder history: the clock re-anchors at
  // this sample, so a latched time fault (e.g. one garbage timestamp far in the future, after which
  // every true sample looks reversed) can be cleared.
  const bool clearing =
      s.clear_requested && (s.mode == SupervisorMode::kFaulted || s.mode == SupervisorMode::kEstop);
  if (clearing) {
    s.has_prev = false;
    s.has_valid = false;
    s.frozen_timer = S(0);
  }

  // ---- 1. time ----------------------------------------------------------------------------------------
  // Every call is one period of the control loop: dt = nominal_dt bounds every per-step change (the
  // torque rate, the lifecycle ramps), whatever the timestamp says. The timestamp only judges the
  // sample (stale, reversed) and lengthens the timers: `elapsed` is the gap, at least one period, so
  // a late sample makes a fault latch sooner, never a torque step larger.
  bool time_ok = true;
  const S dt = p.nominal_dt;
  S elapsed = dt;
  if (!is_finite(in.t)) {
    f |= kFaultNonFiniteInput;
    time_ok = false;
    value = in.t;
  } else if (s.has_prev) {
    const S d = in.t - s.t_prev;
    if (!(d > S(0))) {
      f |= kFaultTimeNonMonotonic;
      time_ok = false;
      value = d;
    } else {
      if (d > elapsed) elapsed = d;
      if (d > p.stale_periods * p.nominal_dt) {
        f |= kFaultStaleInput;
        value = d;
      }
      if (in.seq != s.seq_prev + 1u) {
        f |= kFaultStaleInput;
        value = S(static_cast<std::int32_t>(in.seq - s.seq_prev - 1u));  // samples missed (negative: repeated)
      }
    }
  }
  const S t_log = time_ok ? in.t : s.t_prev;

  // ---- 2. encoder plausibility (joint side) ------------------------------------------------------
  const S theta = in.motor_angle / p.gear_ratio;
  const S omega = in.motor_velocity / p.gear_ratio;
  bool sens_ok = true;
  if (!is_finite(theta) || !is_finite(omega)) {
    f |= kFaultNonFiniteInput;
    sens_ok = false;
    value = is_finite(theta) ? omega : theta;
  } else if (theta < p.angle_min - p.angle_margin || theta > p.angle_max + p.angle_margin ||
             absv(omega) > p.velocity_plausible) {
    f |= kFaultInputOutOfRange;
    sens_ok = false;
    value = absv(omega) > p.velocity_plausible ? omega : theta;
  } else if (time_ok && s.has_valid) {
    const S el = in.t - s.t_valid;  // > 0: t_valid <= t_prev < in.t
    const S dth = theta - s.angle_valid, dom = omega - s.velocity_valid;
    if (absv(dth) > p.velocity_plausible * el + p.angle_jump_tolerance) {
      f |= kFaultSensorJump;
      sens_ok = false;
      value = dth;
    } else if (absv(dom) > p.accel_plausible * el + p.velocity_jump_tolerance) {
      f |= kFaultSensorJump;
      sens_ok = false;
      value = dom;
    } else {
      // Frozen: one channel bit-identical while the two channels disagree about the motion by more
      // than frozen_velocity (angle stuck while the velocity says moving; velocity stuck while the
      // angle moves at another rate). A constant velocity at constant speed is not frozen.
      const bool angle_stuck = theta == s.angle_valid;
      const bool velocity_stuck = omega == s.velocity_valid;
      const bool disagree = absv(dth - omega * el) > p.frozen_velocity * el;
      if ((angle_stuck || velocity_stuck) && disagree) {
        s.frozen_timer += elapsed;
        if (s.frozen_timer > p.frozen_time) {
          f |= kFaultSensorFrozen;
          sens_ok = false;
          value = angle_stuck ? omega : dth / el;
        }
      } else {
        s.frozen_timer = S(0);
      }
    }
  }
  const bool usable = time_ok && sens_ok;
  if (usable) {
    s.angle_valid = theta;
    s.velocity_valid = omega;
    s.t_valid = in.t;
    s.has_valid = true;
    s.angle = theta;
  }
  if (time_ok) {
    s.t_prev = in.t;
    s.seq_prev = in.seq;
    s.has_prev = true;
  }

  // ---- 3. proposed command ------------------------------------------------------------------------
  const bool cmd_ok = is_finite(proposed.torque);
  if (!cmd_ok) {
    f |= kFaultNonFiniteOutput;
    value = proposed.torque;
  } else {
    s.proposed_prev = clamp(proposed.torque, -p.torque_limit, p.torque_limit);
  }

  // ---- 4. persistence, rising edges, latch -----------------------------------------------------------
  const std::uint32_t latching = f & kSupervisorLatching;
  if (latching) {
    s.fault_timer += elapsed;
    s.fault_accum |= latching;
  } else {
    s.fault_timer = S(0);
    s.fault_accum = 0;
  }
  const std::uint32_t rising = latching & ~s.prev_latching;
  s.prev_latching = latching;
  if (rising) log_push(s, FaultLogKind::kRaised, rising, t_log, in.seq, value);
  if (latching && s.fault_timer > p.fault_latch_time) supervisor_latch(p, s, s.fault_accum, t_log, in.seq, value);

  // ---- 5. clear request -------------------------------------------------------------------------------
  if (s.clear_requested) {
    s.clear_requested = false;
    if (s.mode == SupervisorMode::kFaulted || s.mode == SupervisorMode::kEstop) {
      if (!in.estop && latching == 0) {
        log_push(s, FaultLogKind::kCleared, s.latched_cause, t_log, in.seq, S(0));
        s.mode = SupervisorMode::kDisabled;
        s.latched_cause = 0;
        s.scale = S(0);
        s.fault_timer = S(0);
        s.fault_accum = 0;
      } else {
        log_push(s, FaultLogKind::kClearRefused, in.estop ? std::uint32_t(kFaultEstop) : latching, t_log, in.seq,
                 S(0));
      }
    }
  }

  // ---- 6. emergency stop: always wins, immediately, latched ----------------------------------------------
  if (in.estop) {
    f |= kFaultEstop;
    if (s.mode != SupervisorMode::kEstop) {
      s.mode = SupervisorMode::kEstop;
      s.scale = S(0);
      capture_hold_angle(p, s);
      log_push(s, FaultLogKind::kEstop, std::uint32_t(kFaultEstop), t_log, in.seq, s.torque_prev);
      s.torque_prev = S(0);  // the one allowed step: straight to zero
    }
  }

  // ---- 7. lifecycle ramps -------------------------------------------------------------------------------
  if (s.mode == SupervisorMode::kSoftStart) {
    s.scale = p.soft_start_time > S(0) ? s.scale + dt / p.soft_start_time : S(1);
    if (s.scale >= S(1)) {
      s.scale = S(1);
      s.mode = SupervisorMode::kActive;
    }
  } else if (s.mode == SupervisorMode::kFadeOut) {
    s.scale = p.fade_out_time > S(0) ? s.scale - dt / p.fade_out_time : S(0);
    if (s.scale <= S(0)) {
      s.scale = S(0);
      s.mode = SupervisorMode::kDisabled;
    }
  } else if (s.mode == SupervisorMode::kActive) {
    s.scale = S(1);
  }

  // ---- 8. target torque ---------------------------------------------------------------------------------
  S target = S(0);
  S restoring = S(0);
  switch (s.mode) {
    case SupervisorMode::kDisabled: target = S(0); break;
    case SupervisorMode::kSoftStart:
    case SupervisorMode::kActive:
    case SupervisorMode::kFadeOut:
      if (!usable) {
        target = s.torque_prev;  // transient fault: hold the last command (at most fault_latch_time)
      } else {
        // a transient command fault with a trusted encoder uses the last finite proposed torque
        target = cmd_ok ? proposed.torque : s.proposed_prev;
        apply_velocity_limit(p, omega, target, f);
        restoring = apply_soft_limits(p, theta, omega, target, f);
        target *= s.scale;
        restoring *= s.scale;
      }
      break;
    case SupervisorMode::kFaulted:
    case SupervisorMode::kEstop:
      f |= kFaultSafeState;
      if (s.mode == SupervisorMode::kEstop && p.estop_action == EstopAction::kZeroTorque) {
        target = S(0);
      } else {
        target = safe_torque(p, s, usable, theta, omega);
        if (usable && p.safe_state != SafeState::kZeroTorque) {
          apply_velocity_limit(p, omega, target, f);
          restoring = apply_soft_limits(p, theta, omega, target, f);
        }
      }
      break;
  }

  // ---- 9. torque limit with i^2 t foldback, then the rate limit -----------------------------------------
  const S kt_n = p.torque_constant * absv(p.gear_ratio);  // joint N m per motor A
  S lim = kt_n * (s.foldback ? p.current_continuous : p.current_peak);
  if (lim > p.torque_limit) lim = p.torque_limit;
  if (target > lim || target < -lim) {
    target = clamp(target, -lim, lim);
    f |= kFaultTorqueLimited;
  }
  const S max_step = p.torque_rate_limit * dt;
  S step = target - s.torque_prev;
  if (step > max_step || step < -max_step) {
    step = clamp(step, -max_step, max_step);
    f |= kFaultTorqueRateLimited | kFaultLimitViolation;
  }
  S tau = s.torque_prev + step;
  // Defensive: by construction tau is finite and within torque_limit (torque_prev is, and the
  // target is clamped); keep the guarantee even if that reasoning were wrong.
  if (!is_finite(tau)) {
    tau = S(0);
    f |= kFaultNonFiniteOutput;
  }
  tau = clamp(tau, -p.torque_limit, p.torque_limit);
  s.torque_prev = tau;
  s.target = target;
  s.soft_limit_torque = restoring;
  s.dt = dt;
  s.elapsed = elapsed;

  // ---- 10. i^2 t estimate of the motor current actually commanded -----------------------------------------
  // Conservative in time: heating counts the elapsed time (a late sample heats more), cooling only
  // the loop period (a garbage timestamp far ahead never makes a hot motor look cold).
  const S i = tau / kt_n;
  const S i2_new = i * i;
  const S a = S(1) - std::exp(-(i2_new > s.i2 ? elapsed : dt) / p.thermal_tau);
  s.i2 += (i2_new - s.i2) * a;
  const S ic2 = p.current_continuous * p.current_continuous;
  if (!s.foldback && s.i2 > ic2) {
    s.foldback = true;
    log_push(s, FaultLogKind::kThermal, std::uint32_t(kFaultThermalLimit), t_log, in.seq, s.i2);
  } else if (s.foldback && s.i2 < p.thermal_release * ic2) {
    s.foldback = false;
  }
  if (s.foldback) f |= kFaultThermalLimit | kFaultLimitViolation;

  out.torque = tau;
  out.faults = proposed.faults | f;
  s.faults = f;
  s.counters.record(f);
  return out;
}

#define TANDEM_INSTANTIATE_SUPERVISOR(S)                                                                 \
  template struct SupervisorParams<S>;                                                                    \
  template Command<S> supervise<S>(const SupervisorParams<S>&, SupervisorState<S>&, const Sample<S>&,    \
                                   const Command<S>&);                                                    \
  template void supervisor_latch<S>(const SupervisorParams<S>&, SupervisorState<S>&, std::uint32_t, S, \
                                    std::uint32_t, S);

TANDEM_INSTANTIATE_SUPERVISOR(float)
TANDEM_INSTANTIATE_SUPERVISOR(double)

}  // namespace tandem
