#include "tandem/core/gait_estimators.hpp"

namespace tandem {

template <typename S>
Status HeelStrikeParams<S>::validate() const {
  if (!(is_finite(on_delta) && on_delta > S(0))) return Status::fail("heel_strike.on_delta: expected a finite value > 0");
  if (!(is_finite(off_delta) && off_delta < on_delta))
    return Status::fail("heel_strike.off_delta: expected a finite value < on_delta (hysteresis)");
  if (!(is_finite(release_time) && release_time >= S(0)))
    return Status::fail("heel_strike.release_time: expected a finite value >= 0");
  if (!(is_finite(min_interval) && min_interval > S(0)))
    return Status::fail("heel_strike.min_interval: expected a finite value > 0");
  if (!is_finite(fz0)) return Status::fail("heel_strike.fz0: expected a finite value");
  if (!(is_finite(calibration_time) && calibration_time > S(0)))
    return Status::fail("heel_strike.calibration_time: expected a finite value > 0");
  if (!(is_finite(calibration_max_spread) && calibration_max_spread > S(0)))
    return Status::fail("heel_strike.calibration_max_spread: expected a finite value > 0");
  if (!(is_finite(calibration_max_abs) && calibration_max_abs > S(0)))
    return Status::fail("heel_strike.calibration_max_abs: expected a finite value > 0");
  if (!(is_finite(fz_min) && is_finite(fz_max) && fz_min < fz_max))
    return Status::fail("heel_strike.fz_range: expected finite min < max");
  if (!(fz_min <= fz0 + off_delta && fz0 + on_delta <= fz_max))
    return Status::fail("heel_strike.fz_range: the thresholds Fz0 + off/on_delta must lie inside it");
  if (!(is_finite(stuck_time) && stuck_time > S(0)))
    return Status::fail("heel_strike.stuck_time: expected a finite value > 0");
  return Status::success();
}

template <typename S>
HeelStrikeOutput heel_strike_step(const HeelStrikeParams<S>& p, HeelStrikeState<S>& s, S t, S fz) {
  HeelStrikeOutput out;
  if (!s.started) {
    s.started = true;
    s.t_start = t;
    s.t_last_transition = t;
    if (p.fz0_mode == Fz0Mode::kFixed) {
      s.fz0 = p.fz0;
      s.calibrated = true;
      s.t_ready = t;
    }
  }
  out.contact = s.contact;
  if (!is_finite(fz)) {
    out.faults |= kFaultNonFiniteInput;
    return out;  // contact state holds
  }
  if (fz < p.fz_min || fz > p.fz_max) {
    out.faults |= kFaultInputOutOfRange;
    return out;
  }
  // A frozen reading (bit-identical for stuck_time) is not trusted: a real load cell is noisy.
  if (s.has_fz && fz == s.fz_last) {
    if (t - s.frozen_since >= p.stuck_time) {
      out.faults |= kFaultLoadCellStuck;
      return out;
    }
  } else {
    s.frozen_since = t;
  }
  s.fz_last = fz;
  s.has_fz = true;
  out.valid = true;

  if (!s.calibrated) {  // startup calibration of Fz0, foot off the ground (no detection while it lasts)
    if (s.calib_n == 0) s.calib_min = s.calib_max = fz;
    s.calib_sum += fz;
    ++s.calib_n;
    s.calib_min = fz < s.calib_min ? fz : s.calib_min;
    s.calib_max = fz > s.calib_max ? fz : s.calib_max;
    // The spread only grows: once it is over the limit the foot is evidently on the ground and the
    // calibration cannot succeed, so it ends now rather than at the end of the window (a short
    // recording would otherwise lose its first heel strike to the window). The configured Fz0 is
    // used; an unloaded phase seen during the window arms the detector, and this sample is detected
    // against the configured threshold below.
    if (s.calib_max - s.calib_min > p.calibration_max_spread) {
      s.fz0 = p.fz0;
      s.calibration_failed = true;
      out.faults |= kFaultInputOutOfRange;
      s.calibrated = true;
      s.t_ready = t;
      s.t_last_transition = t;
      if (s.calib_min < p.fz0 + p.off_delta) s.armed = true;
    } else {
      if (t - s.t_start < p.calibration_time) return out;  // still calibrating: no detection
      const S mean = s.calib_sum / S(s.calib_n);
      if (mean > p.calibration_max_abs || mean < -p.calibration_max_abs) {
        s.fz0 = p.fz0;  // a steady load: the foot was not off the ground, the configured value is used
        s.calibration_failed = true;
        out.faults |= kFaultInputOutOfRange;
      } else {
        s.fz0 = mean;
        s.armed = true;  // the foot was seen off the ground
      }
      s.calibrated = true;
      s.t_ready = t;
      s.t_last_transition = t;
      return out;
    }
  }

  const S on = s.fz0 + p.on_delta;
  const S off = s.fz0 + p.off_delta;
  if (!s.contact) {
    if (fz > on) {
      s.contact = true;
      s.below = false;
      s.t_last_transition = t;
      if (s.armed) {  // a contact after an observed unloaded phase
        if (!s.has_hs || t - s.t_last_hs >= p.min_interval) {
          out.heel_strike = true;
          s.has_hs = true;
          s.t_last_hs = t;
        } else {
          out.faults |= kFaultPeriodOutOfRange;  // the same step counted twice: rejected
        }
      }
    } else if (fz < off) {
      s.armed = true;
    }
  } else {
    if (fz < off) {
      if (!s.below) {
        s.below = true;
        s.below_since = t;
      }
      if (t - s.below_since >= p.release_time) {
        s.contact = false;
        s.armed = true;
        s.below = false;
        s.t_last_transition = t;
      }
    } else {
      s.below = false;
    }
  }
  out.contact = s.contact;
  return out;
}

template <typename S>
Status GaitEstimatorParams<S>::validate() const {
  if (!(is_finite(period_min) && period_min > S(0))) return Status::fail("gait.period_range: expected min > 0");
  if (!(is_finite(period_max) && period_max > period_min)) return Status::fail("gait.period_range: expected max > min");
  if (!(is_finite(period_fallback) && period_fallback >= period_min && period_fallback <= period_max))
    return Status::fail("gait.period_fallback: expected a value inside period_range");
  const S half_pi = kPi<S> / S(2);
  if (!(is_finite(hip_max_lo) && is_finite(hip_max_hi) && hip_max_lo < hip_max_hi && hip_max_lo >= S(0) &&
        hip_max_hi < half_pi))
    return Status::fail("gait.hip_max_range: expected 0 <= min < max < 90 deg");
  if (!(is_finite(hip_min_lo) && is_finite(hip_min_hi) && hip_min_lo < hip_min_hi && hip_min_hi <= S(0) &&
        hip_min_lo > -half_pi))
    return Status::fail("gait.hip_min_range: expected -90 deg < min < max <= 0");
  if (!(is_finite(speed_min) && is_finite(speed_max) && speed_min > S(0) && speed_min < speed_max))
    return Status::fail("gait.speed_range: expected 0 < min < max");
  if (!(is_finite(leg_length) && leg_length > S(0) && leg_length < S(3)))
    return Status::fail("gait.leg_length: expected a value in 0..3 m");
  if (!(is_finite(moving_range) && moving_range > S(0)))
    return Status::fail("gait.moving_range: expected a finite value > 0");
  return Status::success();
}

template <typename S>
GaitEstimate<S> gait_fallback(const GaitEstimatorParams<S>& p) {
  GaitEstimate<S> e;
  e.period = p.period_fallback;
  e.hip_max = p.hip_max_lo;
  e.hip_min = p.hip_min_hi;
  e.stride = stride_length(p.leg_length, e.hip_max, e.hip_min);
  e.speed = clamp(e.stride / e.period, p.speed_min, p.speed_max);
  e.walking = false;
  return e;
}

template <typename S>
GaitEstimatorOutput gait_estimator_step(const GaitEstimatorParams<S>& p, GaitEstimatorState<S>& s, S t, S hip,
                                        bool hip_valid, bool heel_strike) {
  GaitEstimatorOutput out;
  if (!s.started) {
    s.started = true;
    s.t_ref = t;
    s.est = gait_fallback(p);
  }
  hip_valid = hip_valid && is_finite(hip);
  if (hip_valid) {
    if (!s.cycle_has_hip) {
      s.cycle_max = s.cycle_min = hip;
      s.cycle_has_hip = true;
    } else {
      s.cycle_max = hip > s.cycle_max ? hip : s.cycle_max;
      s.cycle_min = hip < s.cycle_min ? hip : s.cycle_min;
    }
  }

  if (heel_strike) {
    if (s.has_hs) {
      const S dT = t - s.t_last_hs;
      if (dT <= p.period_max && s.cycle_has_hip) {
        GaitEstimate<S> e;
        e.period = dT;
        if (dT < p.period_min) {  // faster than the accepted range: limited (paper: 0.9..2.0 s)
          e.period = p.period_min;
          out.faults |= kFaultPeriodOutOfRange;
        }
        e.hip_max = clamp(s.cycle_max, p.hip_max_lo, p.hip_max_hi);
        e.hip_min = clamp(s.cycle_min, p.hip_min_lo, p.hip_min_hi);
        e.stride = stride_length(p.leg_length, e.hip_max, e.hip_min);
        const S v = e.stride / e.period;
        e.speed = clamp(v, p.speed_min, p.speed_max);
        if (e.speed != v) out.faults |= kFaultSpeedLimited;
        e.walking = true;
        s.est = e;
        out.updated = true;
        ++s.cycles;
      }
      // dT > period_max: the previous heel strike is too old to close a cycle (walking restarts
      // after a stop, or heel strikes were missed): the estimate stays at the start/stop values.
    }
    s.has_hs = true;
    s.t_last_hs = t;
    s.t_ref = t;
    s.cycle_has_hip = hip_valid;
    if (hip_valid) s.cycle_max = s.cycle_min = hip;
    s.overdue = false;
    s.moving = false;
    s.missing = false;
    return out;
  }

  if (t - s.t_ref > p.period_max) {
    if (!s.overdue) {  // walking stopped (or heel strikes are lost): the start/stop values
      s.overdue = true;
      s.win_start = t;
      s.win_has_hip = false;
      if (s.est.walking) {
        s.est = gait_fallback(p);
        out.updated = true;
      }
    }
    if (t - s.win_start > p.period_max) {  // judge each window of period_max afresh
      const bool still = !s.win_has_hip || s.win_max - s.win_min <= p.moving_range;
      if (still) s.moving = false;
      s.win_start = t;
      s.win_has_hip = false;
    }
    if (hip_valid) {
      if (!s.win_has_hip) {
        s.win_max = s.win_min = hip;
        s.win_has_hip = true;
      } else {
        s.win_max = hip > s.win_max ? hip : s.win_max;
        s.win_min = hip < s.win_min ? hip : s.win_min;
      }
      if (!s.moving && s.win_max - s.win_min > p.moving_range) {
        s.moving = true;
        s.moving_since = t;
      }
    }
    // Moving for a whole period_max without a heel strike: they are missing. (Starting to walk
    // from standing moves the hip for less than a period before the first heel strike.)
    s.missing = s.moving && t - s.moving_since > p.period_max;
    if (s.missing) out.faults |= kFaultHeelStrikeMissing;
  }
  return out;
}

#define TANDEM_INSTANTIATE_GAIT(S)                                                                             \
  template struct HeelStrikeParams<S>;                                                                         \
  template struct GaitEstimatorParams<S>;                                                                      \
  template HeelStrikeOutput heel_strike_step<S>(const HeelStrikeParams<S>&, HeelStrikeState<S>&, S, S);        \
  template GaitEstimate<S> gait_fallback<S>(const GaitEstimatorParams<S>&);                                    \
  template GaitEstimatorOutput gait_estimator_step<S>(const GaitEstimatorParams<S>&, GaitEstimatorState<S>&, S, \
                                                      S, bool, bool);

TANDEM_INSTANTIATE_GAIT(float)
TANDEM_INSTANTIATE_GAIT(double)

}  // namespace tandem
