#include "tandem/core/fsm.hpp"

namespace tandem {

const char* fsm_phase_name(int phase) {
  switch (phase) {
    case kFsmEarlyStance: return "early_stance";
    case kFsmLateStance: return "late_stance";
    case kFsmSwingFlexion: return "swing_flexion";
    case kFsmSwingExtension: return "swing_extension";
    default: return "unknown";
  }
}

namespace {

// Static messages per phase (Status carries static strings only).
struct PhaseMessages {
  const char* stiffness;
  const char* damping;
  const char* equilibrium;
  const char* min_time;
};
constexpr PhaseMessages kPhaseMsg[kFsmPhaseCount] = {
    {"phases.early_stance.stiffness: expected a finite value >= 0",
     "phases.early_stance.damping: expected a finite value >= 0",
     "phases.early_stance.equilibrium: expected a finite angle within [limits.angle_min, limits.angle_max]",
     "transitions.min_time.early_stance: expected a finite value >= 0"},
    {"phases.late_stance.stiffness: expected a finite value >= 0",
     "phases.late_stance.damping: expected a finite value >= 0",
     "phases.late_stance.equilibrium: expected a finite angle within [limits.angle_min, limits.angle_max]",
     "transitions.min_time.late_stance: expected a finite value >= 0"},
    {"phases.swing_flexion.stiffness: expected a finite value >= 0",
     "phases.swing_flexion.damping: expected a finite value >= 0",
     "phases.swing_flexion.equilibrium: expected a finite angle within [limits.angle_min, limits.angle_max]",
     "transitions.min_time.swing_flexion: expected a finite value >= 0"},
    {"phases.swing_extension.stiffness: expected a finite value >= 0",
     "phases.swing_extension.damping: expected a finite value >= 0",
     "phases.swing_extension.equilibrium: expected a finite angle within [limits.angle_min, limits.angle_max]",
     "transitions.min_time.swing_extension: expected a finite value >= 0"},
};

template <typename S>
bool finite_ge(S x, S lo) {
  return is_finite(x) && x >= lo;
}
template <typename S>
bool finite_gt(S x, S lo) {
  return is_finite(x) && x > lo;
}

}  // namespace

template <typename S>
Status FsmParams<S>::configure() {
  // Plausibility limits first: equilibria and angle thresholds are checked against them.
  if (!(is_finite(angle_min) && is_finite(angle_max) && angle_min < angle_max))
    return Status::fail("limits.angle_min: expected finite angle_min < angle_max");
  if (!finite_gt(velocity_abs_max, S(0))) return Status::fail("limits.velocity_abs_max: expected a finite value > 0");
  if (!finite_gt(max_dt, S(0))) return Status::fail("limits.max_dt: expected a finite value > 0");

  for (int i = 0; i < kFsmPhaseCount; ++i) {
    const FsmImpedance<S>& ph = phase[i];
    if (!finite_ge(ph.stiffness, S(0))) return Status::fail(kPhaseMsg[i].stiffness);
    if (!finite_ge(ph.damping, S(0))) return Status::fail(kPhaseMsg[i].damping);
    if (!(is_finite(ph.equilibrium) && ph.equilibrium >= angle_min && ph.equilibrium <= angle_max))
      return Status::fail(kPhaseMsg[i].equilibrium);
    if (!finite_ge(min_time[i], S(0))) return Status::fail(kPhaseMsg[i].min_time);
  }

  if (!finite_gt(es_ls_load, S(0)))
    return Status::fail("transitions.early_stance_to_late_stance.load_min: expected a finite load > 0 N");
  if (!is_finite(es_ls_velocity))
    return Status::fail("transitions.early_stance_to_late_stance.velocity_max: expected a finite number");
  if (!(finite_gt(toe_off_load, S(0)) && toe_off_load < es_ls_load))
    return Status::fail(
        "transitions.late_stance_to_swing_flexion.load_max: expected a finite load > 0 N and below "
        "transitions.early_stance_to_late_stance.load_min (else stance could end under full load)");
  if (!finite_gt(heel_strike_load, S(0))) return Status::fail("transitions.heel_strike_load: expected a finite load > 0 N");
  if (!(is_finite(sf_se_angle) && sf_se_angle > angle_min && sf_se_angle < angle_max))
    return Status::fail(
        "transitions.swing_flexion_to_swing_extension.angle_min: expected a finite angle within the angle limits");
  if (!is_finite(sf_se_velocity))
    return Status::fail("transitions.swing_flexion_to_swing_extension.velocity_max: expected a finite number");
  if (!(is_finite(se_es_angle) && se_es_angle > angle_min && se_es_angle < sf_se_angle))
    return Status::fail(
        "transitions.swing_extension_to_early_stance.angle_max: expected a finite angle above limits.angle_min and "
        "below transitions.swing_flexion_to_swing_extension.angle_min (else swing extension could be skipped)");
  S min_swing = min_time[kFsmSwingFlexion] + min_time[kFsmSwingExtension];
  if (!(is_finite(swing_timeout) && swing_timeout > min_swing))
    return Status::fail(
        "transitions.swing_timeout: expected a finite time above min_time.swing_flexion + min_time.swing_extension");

  if (!is_finite(load_offset)) return Status::fail("load_cell.offset: expected a finite number");
  if (!(is_finite(load_min) && is_finite(load_max) && load_min < load_max))
    return Status::fail("load_cell.min: expected finite min < max");
  if (!(load_offset > load_min && load_offset < load_max))
    return Status::fail("load_cell.offset: expected a value inside (load_cell.min, load_cell.max)");
  if (!finite_gt(load_rate_max, S(0))) return Status::fail("load_cell.rate_max: expected a finite value > 0");
  if (!finite_ge(load_stuck_band, S(0))) return Status::fail("load_cell.stuck_band: expected a finite value >= 0");
  if (!finite_ge(load_stuck_time, S(0))) return Status::fail("load_cell.stuck_time: expected a finite value >= 0");
  if (!finite_ge(load_recover_time, S(0))) return Status::fail("load_cell.recover_time: expected a finite value >= 0");

  joint.kp = S(0);
  joint.kd = S(0);
  const Status st = joint.validate();
  if (!st.ok()) return Status::fail("controller: expected torque_limit > 0 and a non-zero transmission_ratio");
  for (int i = 0; i < kFsmPhaseCount; ++i) {
    phase_joint[i] = joint;
    phase_joint[i].kp = phase[i].stiffness;
    phase_joint[i].kd = phase[i].damping;
    damping_joint[i] = joint;
    damping_joint[i].kd = phase[i].damping;
  }
  return Status::success();
}

namespace {

// Load-cell monitor: returns true when the load may be used in this step. `dt` is the accepted time
// step (0 on a sample whose time is unusable: then only the sample's own plausibility is judged).
template <typename S>
bool monitor_load(const FsmParams<S>& p, FsmState<S>& s, S raw, S dt, bool time_ok, std::uint32_t& f) {
  bool sample_ok = true;
  if (!is_finite(raw)) {
    f |= kFaultNonFiniteInput;
    sample_ok = false;
  } else if (raw < p.load_min || raw > p.load_max) {
    sample_ok = false;
  } else if (time_ok) {
    if (s.has_load) {
      const S elapsed = s.clock - s.load_last_clock;
      const S change = raw > s.load_last ? raw - s.load_last : s.load_last - raw;
      if (elapsed > S(0) && change > p.load_rate_max * elapsed) sample_ok = false;
    }
    s.has_load = true;
    s.load_last = raw;
    s.load_last_clock = s.clock;
  }
  if (!time_ok) {
    // No time step: keep the monitor as it is; this sample is usable only if it is plausible itself.
    const bool ok = sample_ok && !s.load_latched;
    if (!ok) f |= kFaultLoadCellStuck;
    return ok;
  }
  if (!sample_ok) {
    s.load_latched = true;
    s.load_moved = false;
    s.load_ok_time = S(0);
    // Restart the stuck-band check from the implausible value (a jump to a value that then stays
    // put never counts as moving); after a non-finite value from the next plausible one.
    s.load_anchor_valid = is_finite(raw);
    s.load_anchor = s.load_anchor_valid ? raw : S(0);
    s.load_frozen_time = S(0);
  } else {
    const S d = raw > s.load_anchor ? raw - s.load_anchor : s.load_anchor - raw;
    if (!s.load_anchor_valid) {
      s.load_anchor = raw;
      s.load_anchor_valid = true;
      s.load_frozen_time = S(0);
    } else if (d > p.load_stuck_band) {
      s.load_anchor = raw;
      s.load_frozen_time = S(0);
      if (s.load_latched) s.load_moved = true;
    } else {
      s.load_frozen_time += dt;
    }
    if (p.load_stuck_time > S(0) && s.load_frozen_time >= p.load_stuck_time) {
      s.load_latched = true;
      s.load_moved = false;
      s.load_ok_time = S(0);
    } else if (s.load_latched) {
      s.load_ok_time += dt;
      if (s.load_moved && s.load_ok_time >= p.load_recover_time) s.load_latched = false;
    }
  }
  if (s.load_latched) f |= kFaultLoadCellStuck;
  return !s.load_latched;
}

template <typename S>
void enter(FsmState<S>& s, int next) {
  s.phase = next;
  s.phase_start = s.clock;
  ++s.transitions;
  if (next == kFsmSwingFlexion) {
    s.swing_start = s.clock;
    s.swing_unloaded = false;
  }
}

}  // namespace

template <typename S>
Command<S> fsm_step(const FsmParams<S>& p, FsmState<S>& s, const Sample<S>& in) {
  Command<S> c;
  std::uint32_t f = 0;

  // 1. Time: dt from timestamps, never from a clock.
  S dt = S(0);
  bool time_ok = true;
  if (!is_finite(in.t)) {
    f |= kFaultNonFiniteInput;
    time_ok = false;
  } else if (!s.has_prev) {
    s.has_prev = true;
    s.t_prev = in.t;
    s.seq_prev = in.seq;
  } else {
    const S d = in.t - s.t_prev;
    s.t_prev = in.t;  // re-anchors after a backwards jump
    const std::uint32_t seq_expected = s.seq_prev + 1u;
    s.seq_prev = in.seq;
    if (!(d > S(0))) {
      f |= kFaultTimeNonMonotonic;
      time_ok = false;
    } else {
      dt = d;
      if (d > p.max_dt) {
        f |= kFaultStaleInput;
        dt = p.max_dt;
      }
      if (in.seq != seq_expected) f |= kFaultStaleInput;
    }
  }
  s.clock += dt;

  // 2. Knee angle and velocity through the transmission.
  const JointState<S> q = joint_from_motor(p.joint, in.motor_angle, in.motor_velocity);
  bool angle_ok = true, vel_ok = true;
  if (!is_finite(q.angle)) {
    f |= kFaultNonFiniteInput;
    angle_ok = false;
  } else if (q.angle < p.angle_min || q.angle > p.angle_max) {
    f |= kFaultInputOutOfRange;
    angle_ok = false;
  }
  if (!is_finite(q.velocity)) {
    f |= kFaultNonFiniteInput;
    vel_ok = false;
  } else if (q.velocity > p.velocity_abs_max || q.velocity < -p.velocity_abs_max) {
    f |= kFaultInputOutOfRange;
    vel_ok = false;
  }

  // 3. Load relative to the off-ground calibration value.
  const bool load_ok = monitor_load(p, s, in.load_fz, dt, time_ok, f);
  const S load = load_ok ? in.load_fz - p.load_offset : S(0);

  // 4. Contact bookkeeping and the heel-strike event (diagnostic edge).
  if (time_ok && load_ok) {
    if (load < p.heel_strike_load) {
      s.unloaded = true;
      if (s.phase == kFsmSwingFlexion || s.phase == kFsmSwingExtension) s.swing_unloaded = true;
    } else if (s.unloaded) {
      s.unloaded = false;
      c.heel_strike = true;
    }
  }

  // 5. Transitions (at most one per step).
  if (time_ok) {
    const S t_in = s.clock - s.phase_start;
    const bool min_ok = t_in >= p.min_time[s.phase];
    const bool contact = load_ok && s.swing_unloaded && load >= p.heel_strike_load;
    const bool swing_timeout =
        (s.phase == kFsmSwingFlexion || s.phase == kFsmSwingExtension) && s.clock - s.swing_start >= p.swing_timeout;
    int next = s.phase;
    switch (s.phase) {
      case kFsmEarlyStance:
        if (min_ok && load_ok && load >= p.es_ls_load && vel_ok && q.velocity <= p.es_ls_velocity) next = kFsmLateStance;
        break;
      case kFsmLateStance:
        if (min_ok && load_ok && load <= p.toe_off_load) next = kFsmSwingFlexion;
        break;
      case kFsmSwingFlexion:
        if (swing_timeout) {
          f |= kFaultHeelStrikeMissing;
          next = kFsmEarlyStance;
        } else if (min_ok && contact) {
          next = kFsmEarlyStance;
        } else if (min_ok && angle_ok && vel_ok && q.angle >= p.sf_se_angle && q.velocity <= p.sf_se_velocity) {
          next = kFsmSwingExtension;
        }
        break;
      default:  // kFsmSwingExtension
        if (swing_timeout) {
          f |= kFaultHeelStrikeMissing;
          next = kFsmEarlyStance;
        } else if (min_ok && (contact || (angle_ok && q.angle <= p.se_es_angle))) {
          next = kFsmEarlyStance;
        }
        break;
    }
    if (next != s.phase) enter(s, next);
  }

  // 6. Impedance of the (new) phase through THE joint controller.
  const int ph = s.phase;
  c.phase = ph;
  c.ref_angle = p.phase[ph].equilibrium;
  c.ref_velocity = S(0);
  if (angle_ok && vel_ok) {
    c.torque = joint_torque(p.phase_joint[ph], p.phase[ph].equilibrium, S(0), q, f);
  } else if (vel_ok) {
    // Angle unusable: a pure damper, tau = -b dtheta (kp = 0, the angle does not enter).
    f |= kFaultSafeState;
    c.torque = joint_torque(p.damping_joint[ph], S(0), S(0), JointState<S>{S(0), q.velocity}, f);
  } else {
    f |= kFaultSafeState;
    c.torque = S(0);
  }
  if (!is_finite(c.torque)) {  // defensive: joint_torque never returns a non-finite value
    f |= kFaultNonFiniteOutput | kFaultSafeState;
    c.torque = S(0);
  }
  if (in.estop) {
    c.torque = S(0);
    f |= kFaultEstop;
  }
  c.faults = f;
  s.counters.record(f);
  return c;
}

#define TANDEM_INSTANTIATE_FSM(S)  \
  template struct FsmParams<S>; \
  template Command<S> fsm_step<S>(const FsmParams<S>&, FsmState<S>&, const Sample<S>&);

TANDEM_INSTANTIATE_FSM(float)
TANDEM_INSTANTIATE_FSM(double)

}  // namespace tandem
