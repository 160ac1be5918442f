#include "tandem/core/mlcm.hpp"

#include <cmath>

namespace tandem {

template <typename S>
Status MlcmMapping<S>::validate() const {
  for (int m = 0; m < 3; ++m)
    if (!is_finite(b0[m]) || !is_finite(b1[m])) return Status::fail("mapping.phi: expected finite coefficients");
  if (!(is_finite(hip_min) && is_finite(hip_max) && hip_min < hip_max))
    return Status::fail("mapping.hip_range: expected finite min < max");
  if (!(is_finite(knee_min) && is_finite(knee_max) && knee_min < knee_max))
    return Status::fail("mapping.knee_range: expected finite min < max");
  return Status::success();
}

template <typename S>
Status MlcmLagParams<S>::validate() const {
  if (!is_finite(a0) || !is_finite(a1) || !is_finite(a2)) return Status::fail("lag: expected finite A0, A1, A2");
  if (!(is_finite(rate_max) && rate_max > S(0) && rate_max < S(1)))
    return Status::fail("lag.rate_max: expected a value in (0, 1) s/s");
  return Status::success();
}

template <typename S>
Status MlcmParams<S>::configure() {
  Status st = mapping.validate();
  if (!st.ok()) return st;
  st = lag.validate();
  if (!st.ok()) return st;
  st = gait.validate();
  if (!st.ok()) return st;
  st = heel.validate();
  if (!st.ok()) return st;
  if (!(is_finite(control_rate) && control_rate >= S(1) && control_rate <= S(10000)))
    return Status::fail("control_rate: expected 1..10000 Hz");
  if (!(is_finite(rate_headroom) && rate_headroom >= S(1) && rate_headroom <= S(10)))
    return Status::fail("delay.rate_headroom: expected 1..10");
  if (!(is_finite(hip_filter_window) && hip_filter_window >= S(0)))
    return Status::fail("hip_filter.window: expected a finite value >= 0");
  if (!(is_finite(speed_rate_max) && speed_rate_max > S(0)))
    return Status::fail("speed_rate_max: expected a finite value > 0");
  if (!(is_finite(hip_abs_min) && is_finite(hip_abs_max) && hip_abs_min < hip_abs_max))
    return Status::fail("limits.hip: expected finite min < max");
  if (!(is_finite(hip_rate_max) && hip_rate_max > S(0)))
    return Status::fail("limits.hip_rate_max: expected a finite value > 0");
  if (!(is_finite(max_dt) && max_dt > S(0))) return Status::fail("limits.max_dt: expected a finite value > 0");
  if (!(is_finite(hold_time) && hold_time >= S(0))) return Status::fail("safe.hold_time: expected a finite value >= 0");
  if (!(is_finite(safe_tau) && safe_tau > S(0))) return Status::fail("safe.tau: expected a finite value > 0");
  if (!(is_finite(ref_min) && is_finite(ref_max) && ref_min < ref_max))
    return Status::fail("limits.knee_reference: expected finite min < max");
  if (!(is_finite(safe_angle) && safe_angle >= ref_min && safe_angle <= ref_max))
    return Status::fail("safe.angle: expected a value inside limits.knee_reference");
  st = stance.validate();
  if (!st.ok()) return st;
  st = swing.validate();
  if (!st.ok()) return st;
  if (stance.transmission_ratio != swing.transmission_ratio)
    return Status::fail("controller.transmission_ratio: stance and swing must use the same transmission");
  if (!(is_finite(gain_blend_time) && gain_blend_time >= S(0)))
    return Status::fail("controller.gain_blend_time: expected a finite value >= 0");

  // Eq. 9 is bilinear in (v, T): its extremes over the accepted ranges lie on the corners.
  const S vs[2] = {gait.speed_min, gait.speed_max};
  const S ts[2] = {gait.period_min, gait.period_max};
  lag_min = lag_max = mlcm_lag(lag, vs[0], ts[0]);
  for (S v : vs)
    for (S T : ts) {
      const S tau = mlcm_lag(lag, v, T);
      lag_min = tau < lag_min ? tau : lag_min;
      lag_max = tau > lag_max ? tau : lag_max;
    }
  if (!(lag_min > S(0))) return Status::fail("lag: Eq. 9 gives a lag <= 0 inside the speed and period ranges");
  if (!(lag_max < S(5))) return Status::fail("lag: Eq. 9 gives a lag >= 5 s inside the speed and period ranges");

  filter_window = static_cast<int>(std::lround(hip_filter_window * control_rate));
  if (filter_window < 1) filter_window = 1;
  if (filter_window > kMaxHipFilterWindow)
    return Status::fail("hip_filter.window: expected at most 32 samples at the control rate");
  const double cap = std::ceil(double(lag_max) * double(control_rate) * double(rate_headroom)) + 3.0;
  if (cap > double(kMaxDelayLineCapacity))
    return Status::fail("delay: max lag x control rate x rate_headroom exceeds the delay line's 1024 samples");
  delay_capacity = static_cast<int>(cap);
  return Status::success();
}

template <typename S>
Status mlcm_init(const MlcmParams<S>& p, MlcmState<S>& s) {
  s.ready = false;
  if (p.delay_capacity < 2) return Status::fail("mlcm: parameters not configured (call configure())");
  const Status st = s.delay.configure(p.delay_capacity);
  if (!st.ok()) return st;
  s.ready = true;
  mlcm_reset(p, s);
  return Status::success();
}

template <typename S>
void mlcm_reset(const MlcmParams<S>& p, MlcmState<S>& s) {
  s.delay.reset();
  for (S& x : s.filt_buf) x = S(0);
  s.filt_head = 0;
  s.filt_count = 0;
  s.heel = HeelStrikeState<S>{};
  gait_estimator_reset(p.gait, s.gait);
  s.started = false;
  s.t_prev = S(0);
  s.seq_prev = 0;
  s.dt_est = S(1) / p.control_rate;
  s.has_hip = false;
  s.hip_last = S(0);
  s.t_hip_last = S(0);
  s.hip_filtered = S(0);
  s.invalid_time = S(0);
  s.invalid_count = 0;
  s.flush_time = S(0);
  s.lag_target = clamp(mlcm_lag(p.lag, s.gait.est.speed, s.gait.est.period), p.lag_min, p.lag_max);
  s.lag = s.lag_target;
  s.speed = s.gait.est.speed;
  s.safe_weight = S(0);
  s.stance_weight = S(1);
  s.last_ref = p.safe_angle;
  s.last_ref_vel = S(0);
  s.counters.reset();
}

namespace {

template <typename S>
S move_towards(S x, S target, S max_step) {
  const S d = target - x;
  return d > max_step ? x + max_step : (d < -max_step ? x - max_step : target);
}

// Averaging filter over the last filter_window hip samples (fewer right after reset).
template <typename S>
S hip_filter_push(const MlcmParams<S>& p, MlcmState<S>& s, S x) {
  const int n = p.filter_window;
  s.filt_buf[s.filt_head] = x;
  s.filt_head = s.filt_head + 1 == n ? 0 : s.filt_head + 1;
  if (s.filt_count < n) ++s.filt_count;
  S sum = S(0);
  for (int i = 0; i < s.filt_count; ++i) sum += s.filt_buf[i];
  return sum / S(s.filt_count);
}

// A short hip dropout (<= hold_time) has put `gap` held samples into the averaging filter and the
// delay line. Now that the hip is back (`hip`), replace them by the straight line from the last
// valid sample to this one, so the delayed hip (read a lag later) shows no step. O(gap), bounded by
// hold_time x rate; runs once per dropout. Returns the filtered value of this sample.
template <typename S>
S patch_dropout(const MlcmParams<S>& p, MlcmState<S>& s, S hip, int gap) {
  const S a = s.hip_last, d = hip - s.hip_last, inv = S(1) / S(gap + 1);
  const S f_before = s.delay.back(gap);  // filtered value of the last valid sample
  const int n = p.filter_window;
  const int in_filter = gap < s.filt_count ? gap : s.filt_count;
  for (int j = 0; j < in_filter; ++j) {  // j = 0: the most recent held sample
    int pos = s.filt_head - 1 - j;
    if (pos < 0) pos += n;
    s.filt_buf[pos] = a + d * S(gap - j) * inv;
  }
  const S f_now = hip_filter_push(p, s, hip);
  for (int k = 0; k < gap; ++k) s.delay.set_back(k, f_before + (f_now - f_before) * S(gap - k) * inv);
  return f_now;
}

template <typename S>
S joint_command(const MlcmParams<S>& p, MlcmState<S>& s, const Sample<S>& in, S ref, S ref_vel, std::uint32_t& faults) {
  const JointControllerParams<S> g = mlcm_joint(p, s);
  const JointState<S> q = joint_from_motor(g, in.motor_angle, in.motor_velocity);
  return joint_torque(g, ref, ref_vel, q, faults);
}

}  // namespace

template <typename S>
Command<S> mlcm_step(const MlcmParams<S>& p, MlcmState<S>& s, const Sample<S>& in) {
  Command<S> c;
  std::uint32_t faults = 0;
  if (!s.ready) {  // never configured: no motion
    c.faults = kFaultSafeState;
    c.ref_angle = p.safe_angle;
    s.counters.record(c.faults);
    return c;
  }

  // ---- time: dt from the timestamps ------------------------------------------------------
  S dt = s.dt_est;
  bool time_ok = true;
  if (!is_finite(in.t)) {
    faults |= kFaultNonFiniteInput;
    time_ok = false;
  } else if (s.started) {
    dt = in.t - s.t_prev;
    if (!(dt > S(0))) {
      faults |= kFaultTimeNonMonotonic;
      time_ok = false;
    } else {
      if (dt > p.max_dt) {
        faults |= kFaultStaleInput;
        dt = p.max_dt;  // bounds every rate limit below; the delay line gets one sample
      } else {
        s.dt_est += S(0.02) * (dt - s.dt_est);
      }
      if (in.seq != s.seq_prev + 1u) faults |= kFaultStaleInput;
    }
  }
  if (!time_ok) {  // the sample cannot be placed in time: hold the last reference
    c.ref_angle = s.last_ref;
    c.ref_velocity = S(0);
    c.torque = joint_command(p, s, in, c.ref_angle, c.ref_velocity, faults);
    if (in.estop) {
      c.torque = S(0);
      faults |= kFaultEstop;
    }
    c.faults = faults;
    c.lag = s.lag;
    c.speed = s.gait.est.speed;
    c.period = s.gait.est.period;
    s.counters.record(faults);
    return c;
  }
  const bool first = !s.started;
  s.started = true;
  s.t_prev = in.t;
  s.seq_prev = in.seq;
  const S t = in.t;

  // ---- load cell -> heel strikes ---------------------------------------------------------
  const HeelStrikeOutput hs = heel_strike_step(p.heel, s.heel, t, in.load_fz);
  faults |= hs.faults;

  // ---- hip angle: plausibility, jump gate, averaging filter ---------------------------------
  const S hip = in.thigh_angle;
  bool hip_ok = true;
  if (!is_finite(hip)) {
    faults |= kFaultNonFiniteInput;
    hip_ok = false;
  } else if (hip < p.hip_abs_min || hip > p.hip_abs_max) {
    faults |= kFaultInputOutOfRange;
    hip_ok = false;
  } else if (s.has_hip) {
    const S step = hip - s.hip_last;
    const S allowed = p.hip_rate_max * (t - s.t_hip_last);
    if (step > allowed || step < -allowed) {
      faults |= kFaultHipJump;
      hip_ok = false;
    }
  }
  if (hip_ok) {
    const int gap = s.invalid_count;
    if (gap > 0 && s.has_hip && s.invalid_time <= p.hold_time && gap < s.delay.size()) {
      s.hip_filtered = patch_dropout(p, s, hip, gap);  // short dropout: bridged
    } else {
      if (s.invalid_time > p.hold_time) s.flush_time = s.lag + S(p.filter_window + 1) * s.dt_est;
      s.hip_filtered = hip_filter_push(p, s, hip);
    }
    s.hip_last = hip;
    s.t_hip_last = t;
    s.has_hip = true;
    s.invalid_time = S(0);
    s.invalid_count = 0;
  } else {
    s.invalid_time += dt;
    if (s.invalid_count < kMaxDelayLineCapacity) ++s.invalid_count;
    s.hip_filtered = hip_filter_push(p, s, s.hip_last);  // held: the last valid sample
  }
  s.delay.push(s.hip_filtered);

  // ---- gait estimators -> lag and speed targets --------------------------------------------
  const GaitEstimatorOutput ge = gait_estimator_step(p.gait, s.gait, t, s.hip_filtered, hip_ok, hs.heel_strike);
  faults |= ge.faults;
  if (ge.faults & kFaultHeelStrikeMissing) {
    // the leg moves, but the contact state has not changed for a whole period: the cell is stuck
    if (t - s.heel.t_last_transition > p.gait.period_max) faults |= kFaultLoadCellStuck;
  }
  const GaitEstimate<S>& est = s.gait.est;
  s.lag_target = clamp(mlcm_lag(p.lag, est.speed, est.period), p.lag_min, p.lag_max);
  if (first) {
    s.lag = s.lag_target;
    s.speed = est.speed;
  } else {
    s.lag = move_towards(s.lag, s.lag_target, p.lag.rate_max * dt);
    s.speed = move_towards(s.speed, est.speed, p.speed_rate_max * dt);
  }

  // ---- delayed hip -> mapping -> reference and its velocity --------------------------------
  // The averaging filter already delays the hip by (N-1)/2 samples; that part of tau is not
  // delayed again (paper Sec. V-A). One sample is kept for the "next" sample of the difference.
  const S dts = s.dt_est;
  S lag_samples = s.lag / dts - S(p.filter_window - 1) * S(0.5);
  const S lag_cap = S(s.delay.capacity() - 2);
  if (!(lag_samples >= S(1))) lag_samples = S(1);
  if (lag_samples > lag_cap) {  // the rate is far above nominal x rate_headroom
    lag_samples = lag_cap;
    faults |= kFaultLimitViolation;
  }
  // Until the delay line holds the lag (the first lag after a start or reset) the delayed hip
  // would be its oldest sample, a constant: the reference is the mapping of that sample, flagged
  // not ready (evaluation does not score it).
  if (S(s.delay.max_lag()) < lag_samples + S(1)) faults |= kFaultNotReady;
  // Until a gait period has been measured between two heel strikes (after a start, a reset or a
  // stop) the lag and the speed come from the start/stop values, not from the wearer: a status.
  if (!est.walking) faults |= kFaultPeriodAssumed;
  const S h_prev = s.delay.at(lag_samples + S(1));
  const S h_now = s.delay.at(lag_samples);
  const S h_next = s.delay.at(lag_samples - S(1));
  // Eq. 1-3 for the three delayed samples with one set of C_m(v) (same as mlcm_map)
  const MlcmMapping<S>& m = p.mapping;
  const S c0 = m.b0[0] + m.b1[0] * s.speed, c1 = m.b0[1] + m.b1[1] * s.speed, c2 = m.b0[2] + m.b1[2] * s.speed;
  const S hs_scale = S(2) / (m.hip_max - m.hip_min), ks_scale = S(0.5) * (m.knee_max - m.knee_min);
  // The normalised hip is held inside [-1, 1] (the normalisation range, Eq. 2): the quadratic is
  // never extrapolated (a thigh of -33 deg with the paper's -20..35 deg range would be h = -1.47 and
  // a knee of 131 deg before the reference limit).
  auto map3 = [&](S hip_angle) {
    const S h = clamp((hip_angle - m.hip_min) * hs_scale - S(1), S(-1), S(1));
    return clamp(m.knee_min + (c0 + h * (c1 + h * c2) + S(1)) * ks_scale, p.ref_min, p.ref_max);
  };
  const S r_prev = map3(h_prev);
  const S r_now = map3(h_now);
  const S r_next = map3(h_next);
  S ref = r_now;
  S ref_vel = (r_next - r_prev) / (S(2) * dts);
  c.raw_angle = ref;
  c.raw_velocity = ref_vel;

  // ---- safe state after hold_time of invalid hip input (linear blend, both ways) -----------
  // After a safe state the held samples must leave the delay line before the mapping returns.
  const S w_target = s.invalid_time > p.hold_time || s.flush_time > S(0) ? S(1) : S(0);
  s.flush_time = s.flush_time > dt ? s.flush_time - dt : S(0);
  const S w_old = s.safe_weight;
  s.safe_weight = move_towards(s.safe_weight, w_target, dt / p.safe_tau);
  if (s.safe_weight > S(0)) {
    const S w = s.safe_weight, dw = (s.safe_weight - w_old) / dt;
    ref_vel = (S(1) - w) * ref_vel + dw * (p.safe_angle - ref);
    ref = (S(1) - w) * ref + w * p.safe_angle;
    faults |= kFaultSafeState;
  }
  if (!is_finite(ref) || !is_finite(ref_vel)) {  // defensive: not reachable with validated parameters
    faults |= kFaultNonFiniteOutput | kFaultSafeState;
    ref = p.safe_angle;
    ref_vel = S(0);
    c.raw_angle = ref;
    c.raw_velocity = S(0);
  }

  // ---- joint PD (Eq. 13) with stance/swing gains --------------------------------------------
  // No usable load cell: the stiffer stance gains (the leg may carry weight).
  const bool stance = !hs.valid || hs.contact || (faults & kFaultLoadCellStuck);
  const S gain_step = p.gain_blend_time > S(0) ? dt / p.gain_blend_time : S(1);
  s.stance_weight = move_towards(s.stance_weight, stance ? S(1) : S(0), gain_step);
  c.torque = joint_command(p, s, in, ref, ref_vel, faults);
  if (in.estop) {
    c.torque = S(0);
    faults |= kFaultEstop;
  }

  c.ref_angle = ref;
  c.ref_velocity = ref_vel;
  c.faults = faults;
  c.speed = est.speed;
  c.period = est.period;
  c.lag = s.lag;
  c.heel_strike = hs.heel_strike;
  s.last_ref = ref;
  s.last_ref_vel = ref_vel;
  s.counters.record(faults);
  return c;
}

template <typename S>
JointControllerParams<S> mlcm_joint(const MlcmParams<S>& p, const MlcmState<S>& s) {
  const S w = s.stance_weight, u = S(1) - w;
  JointControllerParams<S> g = p.stance;
  g.kp = w * p.stance.kp + u * p.swing.kp;
  g.kd = w * p.stance.kd + u * p.swing.kd;
  g.torque_limit = w * p.stance.torque_limit + u * p.swing.torque_limit;
  return g;
}

template <typename S>
Command<S> MlcmController<S>::step(const Sample<S>& in) {
  return mlcm_step(params_, state_, in);
}

#define TANDEM_INSTANTIATE_MLCM(S)                                                          \
  template struct MlcmMapping<S>;                                                           \
  template struct MlcmLagParams<S>;                                                         \
  template struct MlcmParams<S>;                                                            \
  template Status mlcm_init<S>(const MlcmParams<S>&, MlcmState<S>&);                        \
  template void mlcm_reset<S>(const MlcmParams<S>&, MlcmState<S>&);                         \
  template Command<S> mlcm_step<S>(const MlcmParams<S>&, MlcmState<S>&, const Sample<S>&); \
  template JointControllerParams<S> mlcm_joint<S>(const MlcmParams<S>&, const MlcmState<S>&); \
  template class MlcmController<S>;

TANDEM_INSTANTIATE_MLCM(float)
TANDEM_INSTANTIATE_MLCM(double)

}  // namespace tandem
