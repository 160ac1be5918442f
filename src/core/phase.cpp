#include "tandem/core/phase.hpp"

#include <Eigen/Core>
#include <cmath>

namespace tandem {

// ---- Fourier series ------------------------------------------------------------------------

template <typename S>
Status PhaseFourier<S>::validate(const char* field) const {
  if (harmonics < 0 || harmonics > kPhaseMaxHarmonics) return Status::fail(field);
  for (int i = 0; i < 2 * harmonics + 1; ++i)
    if (!is_finite(coef[i])) return Status::fail(field);
  return Status::success();
}

template <typename S>
void phase_basis(S p, int harmonics, S* c, S* s) {
  const S a = S(2) * kPi<S> * p;
  const S c1 = std::cos(a), s1 = std::sin(a);
  c[0] = S(1);
  s[0] = S(0);
  for (int h = 1; h <= harmonics; ++h) {
    c[h] = c[h - 1] * c1 - s[h - 1] * s1;
    s[h] = s[h - 1] * c1 + c[h - 1] * s1;
  }
}

template <typename S>
S phase_fourier_eval(const PhaseFourier<S>& f, const S* c, const S* s) {
  S sum = f.coef[0];
  for (int h = 1; h <= f.harmonics; ++h) sum += f.coef[2 * h - 1] * c[h] + f.coef[2 * h] * s[h];
  return sum;
}

namespace {

// Value and derivative d/dp (per cycle) from a basis.
template <typename S>
S fourier_eval_d(const PhaseFourier<S>& f, const S* c, const S* s, S& derivative) {
  S sum = f.coef[0], d = S(0);
  for (int h = 1; h <= f.harmonics; ++h) {
    const S a = f.coef[2 * h - 1], b = f.coef[2 * h];
    sum += a * c[h] + b * s[h];
    d += S(h) * (b * c[h] - a * s[h]);
  }
  derivative = S(2) * kPi<S> * d;
  return sum;
}

}  // namespace

template <typename S>
S phase_fourier_eval(const PhaseFourier<S>& f, S p, S* derivative) {
  S c[kPhaseMaxHarmonics + 1], s[kPhaseMaxHarmonics + 1];
  phase_basis(p, f.harmonics, c, s);
  S d = S(0);
  const S v = fourier_eval_d(f, c, s, d);
  if (derivative) *derivative = d;
  return v;
}

// ---- parameters ------------------------------------------------------------------------------

template <typename S>
Status PhasePortraitParams<S>::validate() const {
  if (!(is_finite(thigh_center) && thigh_center > -kPi<S> / S(2) && thigh_center < kPi<S> / S(2)))
    return Status::fail("portrait.thigh_center: expected a finite value in (-90, 90) deg");
  if (!(is_finite(velocity_scale) && velocity_scale > S(0) && velocity_scale < S(1000)))
    return Status::fail("portrait.velocity_scale: expected a value in (0, 1000) 1/s");
  if (!(is_finite(amplitude) && amplitude > S(0) && amplitude < kPi<S>))
    return Status::fail("portrait.amplitude: expected a value in (0, 180) deg");
  if (!(is_finite(velocity_cutoff) && velocity_cutoff > S(0) && velocity_cutoff <= S(1000)))
    return Status::fail("portrait.velocity_cutoff: expected a value in (0, 1000] Hz");
  return Status::success();
}

template <typename S>
Status PhaseObserverParams<S>::validate() const {
  if (!(is_finite(period_min) && is_finite(period_max) && period_min > S(0) && period_min < period_max &&
        period_max <= S(10)))
    return Status::fail("observer.period_range: expected 0 < min < max <= 10 s");
  if (!(is_finite(period_prior) && period_prior >= period_min && period_prior <= period_max))
    return Status::fail("observer.period_prior: expected a value inside observer.period_range");
  if (!(is_finite(period_prior_sd) && period_prior_sd > S(0) && period_prior_sd < period_prior))
    return Status::fail("observer.period_prior_sd: expected a value in (0, period_prior) s");
  if (!(is_finite(rate_noise) && rate_noise >= S(0))) return Status::fail("observer.rate_noise: expected a finite value >= 0");
  if (!(is_finite(correlation_time) && correlation_time > S(0) && correlation_time < S(10)))
    return Status::fail("observer.correlation_time: expected a value in (0, 10) s");
  if (!(is_finite(gate) && gate > S(0))) return Status::fail("observer.gate: expected a finite value > 0");
  if (!(is_finite(output_rate_max) && output_rate_max * period_min > S(1)))
    return Status::fail("observer.output_rate_max: expected a finite value > 1 / period_range min");
  if (!offset.validate("").ok())
    return Status::fail("observer.offset: expected 0..8 harmonics with 2 harmonics + 1 finite coefficients");
  if (!variance.validate("").ok())
    return Status::fail("observer.variance: expected 0..8 harmonics with 2 harmonics + 1 finite coefficients");
  if (!(is_finite(variance_floor) && variance_floor > S(0) && variance_floor < S(1)))
    return Status::fail("observer.variance_floor: expected a value in (0, 1) cycles^2");
  return Status::success();
}

template <typename S>
Status PhaseLoadParams<S>::validate() const {
  const Status st = detector.validate();
  if (!st.ok()) return st;
  if (!(is_finite(heel_strike_phase) && heel_strike_phase >= S(-0.5) && heel_strike_phase <= S(0.5)))
    return Status::fail("load_cell.heel_strike_phase: expected a value in [-0.5, 0.5] cycles");
  if (!(is_finite(heel_strike_sd) && heel_strike_sd > S(0) && heel_strike_sd < S(0.5)))
    return Status::fail("load_cell.heel_strike_sd: expected a value in (0, 0.5) cycles");
  if (!(is_finite(toe_off_phase) && toe_off_phase > S(0) && toe_off_phase < S(1)))
    return Status::fail("load_cell.toe_off_phase: expected a value in (0, 1) cycles");
  if (!(is_finite(toe_off_sd) && toe_off_sd > S(0) && toe_off_sd < S(0.5)))
    return Status::fail("load_cell.toe_off_sd: expected a value in (0, 0.5) cycles");
  if (!(is_finite(missing_cycles) && missing_cycles >= S(1)))
    return Status::fail("load_cell.missing_cycles: expected a finite value >= 1");
  return Status::success();
}

template <typename S>
Status PhaseKneeModel<S>::validate() const {
  if (!term[0].validate("").ok())
    return Status::fail("knee.coef: expected 0..8 harmonics with 2 harmonics + 1 finite coefficients per term");
  for (int j = 1; j < kPhaseKneeTerms; ++j)
    if (!term[j].validate("").ok())
      return Status::fail("knee.coef: expected 0..8 harmonics with 2 harmonics + 1 finite coefficients per term");
  for (int j = 1; j < kPhaseKneeTerms; ++j)
    if (term[j].harmonics != term[0].harmonics)
      return Status::fail("knee.coef: expected the same number of harmonics in the three terms");
  if (!(is_finite(x_min) && is_finite(x_max) && x_min < x_max))
    return Status::fail("knee.thigh_range: expected finite min < max");
  if (!(is_finite(y_min) && is_finite(y_max) && y_min < y_max))
    return Status::fail("knee.velocity_range: expected finite min < max");
  return Status::success();
}

template <typename S>
Status PhaseParams<S>::configure() {
  Status st = portrait.validate();
  if (!st.ok()) return st;
  st = observer.validate();
  if (!st.ok()) return st;
  st = load.validate();
  if (!st.ok()) return st;
  st = knee.validate();
  if (!st.ok()) return st;
  if (!(is_finite(control_rate) && control_rate >= S(1) && control_rate <= S(10000)))
    return Status::fail("control_rate: expected 1..10000 Hz");
  if (!(is_finite(walk_off) && is_finite(walk_on) && walk_off > S(0) && walk_off < walk_on))
    return Status::fail("walking.radius: expected 0 < off < on");
  if (!(is_finite(walk_time_constant) && walk_time_constant > S(0)))
    return Status::fail("walking.time_constant: expected a finite value > 0");
  if (!(is_finite(thigh_min) && is_finite(thigh_max) && thigh_min < thigh_max))
    return Status::fail("limits.thigh: expected finite min < max");
  if (!(is_finite(thigh_rate_max) && thigh_rate_max > S(0)))
    return Status::fail("limits.thigh_rate_max: expected a finite value > 0");
  if (!(is_finite(max_dt) && max_dt > S(0))) return Status::fail("limits.max_dt: expected a finite value > 0");
  if (!(is_finite(ref_min) && is_finite(ref_max) && ref_min < ref_max))
    return Status::fail("limits.knee_reference: expected finite min < max");
  if (!(is_finite(ref_rate_max) && ref_rate_max > S(0)))
    return Status::fail("limits.knee_reference_rate_max: expected a finite value > 0");
  if (!(is_finite(hold_time) && hold_time >= S(0))) return Status::fail("safe.hold_time: expected a finite value >= 0");
  if (!(is_finite(safe_angle) && safe_angle >= ref_min && safe_angle <= ref_max))
    return Status::fail("safe.angle: expected a value inside limits.knee_reference");
  if (!(is_finite(blend_time) && blend_time > S(0))) return Status::fail("safe.blend_time: expected a finite value > 0");
  st = joint.validate();
  if (!st.ok()) return st;
  rate_min = S(1) / observer.period_max;
  rate_max = S(1) / observer.period_min;
  rate_prior = S(1) / observer.period_prior;
  const S sd = observer.period_prior_sd / (observer.period_prior * observer.period_prior);
  rate_prior_var = sd * sd;
  dt_nominal = S(1) / control_rate;
  velocity_lowpass = S(2) * kPi<S> * portrait.velocity_cutoff;
  inv_velocity_scale = S(1) / portrait.velocity_scale;
  inv_amplitude = S(1) / portrait.amplitude;
  inv_blend_time = S(1) / blend_time;
  gate_sq = observer.gate * observer.gate;
  heel_strike_var = load.heel_strike_sd * load.heel_strike_sd;
  toe_off_var = load.toe_off_sd * load.toe_off_sd;
  // The Fourier coefficients side by side, so that step() sums the maps (and the knee terms) of one
  // harmonic with one vector operation; zeros beyond a series' harmonics add nothing.
  const PhaseFourier<S>* maps[2] = {&observer.offset, &observer.variance};
  map_harmonics = maps[0]->harmonics > maps[1]->harmonics ? maps[0]->harmonics : maps[1]->harmonics;
  for (int h = 0; h <= kPhaseMaxHarmonics; ++h) {
    for (int j = 0; j < 2; ++j) {
      const bool in = h <= maps[j]->harmonics;
      map_cos[h][j] = !in ? S(0) : (h == 0 ? maps[j]->coef[0] : maps[j]->coef[2 * h - 1]);
      map_sin[h][j] = !in || h == 0 ? S(0) : maps[j]->coef[2 * h];
    }
    for (int j = 0; j < 4; ++j) {
      const bool in = j < kPhaseKneeTerms && h <= knee.term[0].harmonics;
      knee_cos[h][j] = !in ? S(0) : (h == 0 ? knee.term[j].coef[0] : knee.term[j].coef[2 * h - 1]);
      knee_sin[h][j] = !in || h == 0 ? S(0) : knee.term[j].coef[2 * h];
    }
  }
  return Status::success();
}

// ---- the estimator -----------------------------------------------------------------------

template <typename S>
void phase_reset(const PhaseParams<S>& p, PhaseState<S>& s) {
  s = PhaseState<S>{};
  s.rate = p.rate_prior;
  s.p11 = p.rate_prior_var;
  s.last_ref = p.safe_angle;
}

// The portrait angle is inlined into the step (a call there costs a few percent of the step).
#if defined(__GNUC__)
#define TANDEM_PHASE_INLINE __attribute__((always_inline)) inline
#else
#define TANDEM_PHASE_INLINE inline
#endif

// atan on [0, 1] is an odd polynomial of degree 11, fitted by iteratively reweighted least squares
// towards the minimax error (|error| < 1.7e-6 rad over [0, 1]), a tenth of libm's instructions.
namespace {
template <typename S>
TANDEM_PHASE_INLINE S portrait_angle(S y, S x) {
  const S ax = x < S(0) ? -x : x, ay = y < S(0) ? -y : y;
  const bool steep = ay > ax;
  const S hi = steep ? ay : ax, lo = steep ? ax : ay;
  if (!(hi > S(0))) return S(0);
  const S a = lo / hi, a2 = a * a;
  S r = a * (S(0.9999772194) +
             a2 * (S(-0.3326228299) + a2 * (S(0.1935403750) + a2 * (S(-0.1164264623) + a2 * (S(0.0526473201) + a2 * S(-0.0117191212))))));
  if (steep) r = kPi<S> / S(2) - r;
  if (x < S(0)) r = kPi<S> - r;
  S c = r * (S(0.5) / kPi<S>);
  if (y < S(0)) c = S(1) - c;
  return c < S(1) ? c : S(0);
}
}  // namespace

template <typename S>
S phase_portrait_angle(S y, S x) {
  return portrait_angle(y, x);
}

namespace {

// x - floor(x) in [0, 1). Phases stay within (-1, 2) here: those cases avoid floor() (a library
// call on x86-64 without SSE4.1); x + 1 may round to 1 for a tiny negative x, hence the check.
template <typename S>
S frac(S x) {
  if (x >= S(0) && x < S(1)) return x;
  if (x >= S(1) && x < S(2)) return x - S(1);
  if (x < S(0) && x >= S(-1)) {
    const S r = x + S(1);
    return r < S(1) ? r : S(0);
  }
  const S r = x - std::floor(x);
  return r < S(1) ? r : S(0);
}
/// x - round(x): the signed difference of two phases, in [-0.5, 0.5) (exact in these ranges).
template <typename S>
S wrap_half(S x) {
  if (x >= S(-0.5) && x < S(0.5)) return x;
  if (x >= S(0.5) && x < S(1.5)) return x - S(1);
  if (x < S(-0.5) && x >= S(-1.5)) return x + S(1);
  return x - std::floor(x + S(0.5));
}

template <typename S>
S move_towards(S x, S target, S max_step) {
  const S d = target - x;
  return d > max_step ? x + max_step : (d < -max_step ? x - max_step : target);
}

/// cos / sin of 2 pi phase_out, computed directly.
template <typename S>
void set_out_basis(PhaseState<S>& s) {
  const S a = S(2) * kPi<S> * s.phase_out;
  s.out_cos = std::cos(a);
  s.out_sin = std::sin(a);
}

/// The same after the output phase advanced by `a` = 2 pi d (0 < a <= 0.1 pi): a rotation by the
/// Taylor series of cos and sin (error below 1e-8 there), renormalised by one Newton step.
template <typename S>
void rotate_out_basis(PhaseState<S>& s, S a) {
  const S a2 = a * a, a4 = a2 * a2;  // the polynomials by Estrin's scheme: a short dependency chain
  const S ca = (S(1) - a2 * S(0.5)) + a4 * (S(1) / S(24) - a2 * (S(1) / S(720)));
  const S sa = a * ((S(1) - a2 * (S(1) / S(6))) + a4 * (S(1) / S(120) - a2 * (S(1) / S(5040))));
  const S c = s.out_cos * ca - s.out_sin * sa;
  const S sn = s.out_sin * ca + s.out_cos * sa;
  const S f = S(0.5) * (S(3) - (c * c + sn * sn));
  s.out_cos = c * f;
  s.out_sin = sn * f;
}

/// Kalman update of (phase, rate) with a phase measurement of variance r. Returns false when gated.
template <typename S>
bool observer_update(const PhaseParams<S>& p, PhaseState<S>& s, S meas, S r, bool gated) {
  const S e = wrap_half(meas - s.phase);
  const S sv = s.p00 + r;
  if (gated && e * e > p.gate_sq * sv) return false;
  const S inv_sv = S(1) / sv;
  const S k0 = s.p00 * inv_sv, k1 = s.p01 * inv_sv;
  s.phase = frac(s.phase + k0 * e);
  s.rate += k1 * e;
  const S p00 = s.p00, p01 = s.p01;
  s.p00 = p00 - k0 * p00;
  s.p01 = p01 - k0 * p01;
  s.p11 = s.p11 - k1 * p01;
  return true;
}

/// (c, s) of harmonic h -> harmonic h + 1, by angle addition with the first harmonic (c1, s1).
template <typename S>
inline void next_harmonic(S& c, S& s, S c1, S s1) {
  const S cn = c * c1 - s * s1;
  s = s * c1 + c * s1;
  c = cn;
}

/// cos / sin of h times the angle whose cos / sin are (c[1], s[1]), h = 2..4: angle addition for 2
/// and 3, doubling for 4 (two dependent steps, not three). Higher harmonics continue by addition.
template <typename S>
inline void low_harmonics(S* c, S* s) {
  c[2] = c[1] * c[1] - s[1] * s[1];
  s[2] = s[1] * c[1] + c[1] * s[1];
  c[3] = c[2] * c[1] - s[2] * s[1];
  s[3] = s[2] * c[1] + c[2] * s[1];
  c[4] = c[2] * c[2] - s[2] * s[2];
  s[4] = s[2] * c[2] + c[2] * s[2];
}

/// The offset and variance maps at the portrait angle whose cos / sin are (c1, s1): the series of
/// phase_fourier_eval(), both maps in one vector operation per harmonic (PhaseParams::map_cos,
/// map_sin), the basis computed as it is used. Harmonics 1..4 are always summed (the tables are
/// zero beyond a map's harmonics: those terms add nothing), so that part has no branch.
template <typename S>
void observer_maps(const PhaseParams<S>& p, S c1, S s1, S& off, S& var) {
  using V = Eigen::Array<S, 2, 1>;
  using M = Eigen::Map<const V>;
  S c[5] = {S(1), c1}, s[5] = {S(0), s1};
  low_harmonics(c, s);
  V sum = M(p.map_cos[0]);
  for (int h = 1; h <= 4; ++h) sum += M(p.map_cos[h]) * c[h] + M(p.map_sin[h]) * s[h];
  S ch = c[4], sh = s[4];
  for (int h = 5; h <= p.map_harmonics; ++h) {
    next_harmonic(ch, sh, c1, s1);
    sum += M(p.map_cos[h]) * ch + M(p.map_sin[h]) * sh;
  }
  off = sum[0];
  var = sum[1];
}

/// The knee's three terms side by side: four lanes (the 4th is 0) where Eigen vectorises, three on
/// a scalar FPU (the Cortex-M4F), where the 4th would be work for nothing. Lanes are independent:
/// the same values either way.
#ifdef EIGEN_VECTORIZE
template <typename S>
using KneeLanes = Eigen::Array<S, 4, 1>;
#else
template <typename S>
using KneeLanes = Eigen::Array<S, 3, 1>;
#endif

/// The knee model's three terms (v) and their derivatives d/dphi / 2 pi (d) at the output phase
/// whose cos / sin are (c1, s1): the three terms in one vector operation per harmonic
/// (PhaseParams::knee_cos, knee_sin, KneeLanes), harmonics 1..4 always (as observer_maps).
template <typename S>
void knee_terms(const PhaseParams<S>& p, S c1, S s1, KneeLanes<S>& v, KneeLanes<S>& d) {
  using V = KneeLanes<S>;
  using M = Eigen::Map<const V>;
  S c[5] = {S(1), c1}, s[5] = {S(0), s1};
  low_harmonics(c, s);
  V sum = M(p.knee_cos[0]), der = V::Zero();
  for (int h = 1; h <= 4; ++h) {
    const M a(p.knee_cos[h]), b(p.knee_sin[h]);
    sum += a * c[h] + b * s[h];
    der += S(h) * (b * c[h] - a * s[h]);
  }
  S ch = c[4], sh = s[4];
  for (int h = 5; h <= p.knee.term[0].harmonics; ++h) {
    next_harmonic(ch, sh, c1, s1);
    const M a(p.knee_cos[h]), b(p.knee_sin[h]);
    sum += a * ch + b * sh;
    der += S(h) * (b * ch - a * sh);
  }
  v = sum;
  d = der;
}

template <typename S>
Command<S> hold_command(const PhaseParams<S>& p, PhaseState<S>& s, const Sample<S>& in, std::uint32_t faults) {
  Command<S> c;
  c.ref_angle = s.last_ref;
  c.ref_velocity = S(0);
  c.torque = joint_torque(p.joint, c.ref_angle, c.ref_velocity, joint_from_motor(p.joint, in.motor_angle, in.motor_velocity),
                          faults);
  if (in.estop) {
    c.torque = S(0);
    faults |= kFaultEstop;
  }
  c.gait_phase = s.has_output ? s.phase_out : S(-1);
  c.period = S(1) / s.rate;
  c.faults = faults;
  s.counters.record(faults);
  return c;
}

}  // namespace

template <typename S>
Command<S> phase_step(const PhaseParams<S>& p, PhaseState<S>& s, const Sample<S>& in) {
  std::uint32_t faults = 0;

  // ---- time ---------------------------------------------------------------------------------
  S dt = p.dt_nominal;
  if (!is_finite(in.t)) return hold_command(p, s, in, kFaultNonFiniteInput);
  if (s.started) {
    dt = in.t - s.t_prev;
    if (!(dt > S(0))) return hold_command(p, s, in, kFaultTimeNonMonotonic);
    if (dt > p.max_dt) {
      faults |= kFaultStaleInput;
      dt = p.max_dt;  // bounds the prediction and every rate below
    }
    if (in.seq != s.seq_prev + 1u) faults |= kFaultStaleInput;
  }
  const S inv_dt = S(1) / dt;
  const bool first = !s.started;
  s.started = true;
  s.t_prev = in.t;
  s.seq_prev = in.seq;
  const S t = in.t;

  // ---- load cell: heel strikes and toe offs ---------------------------------------------------
  s.heel_strike = false;
  s.toe_off = false;
  bool load_ok = false;
  if (p.load.use) {
    const bool contact_before = s.contact, valid_before = s.load_valid;
    const HeelStrikeOutput hs = heel_strike_step(p.load.detector, s.heel, t, in.load_fz);
    faults |= hs.faults;
    load_ok = hs.valid;
    if (hs.valid) {
      s.heel_strike = hs.heel_strike;
      s.toe_off = valid_before && contact_before && !hs.contact;  // a release seen on two usable samples
      s.contact = hs.contact;
    }
    s.load_valid = hs.valid;
  }

  // ---- thigh: plausibility, jump gate, velocity ---------------------------------------------
  const S th = in.thigh_angle;
  bool th_ok = true;
  if (!is_finite(th)) {
    faults |= kFaultNonFiniteInput;
    th_ok = false;
  } else if (th < p.thigh_min || th > p.thigh_max) {
    faults |= kFaultInputOutOfRange;
    th_ok = false;
  } else if (s.has_thigh) {
    const S allowed = p.thigh_rate_max * (t - s.t_thigh_last);
    const S step = th - s.thigh_last;
    if (step > allowed || step < -allowed) {
      faults |= kFaultHipJump;
      th_ok = false;
    }
  }
  if (th_ok) {
    if (s.invalid_time > p.hold_time) {  // back after a long dropout: start the velocity and the phase afresh
      s.thigh_samples = 0;
      s.observer_ready = false;
    }
    if (s.thigh_samples >= 1) {
      const S dtt = t - s.t_thigh_last;
      const S inv_dtt = dtt == dt ? inv_dt : S(1) / dtt;  // dtt is dt unless a sample was not used
      const S vr = (th - s.thigh_last) * inv_dtt;
      if (s.thigh_samples == 1) {
        s.velocity = vr;
        s.accel = S(0);
      } else {
        const S wc = p.velocity_lowpass * dtt;
        const S dv = wc / (S(1) + wc) * (vr - s.velocity);  // backward-Euler first-order low-pass
        s.accel = dv * inv_dtt;
        s.velocity += dv;
      }
    }
    s.thigh_last = th;
    s.t_thigh_last = t;
    s.has_thigh = true;
    if (s.thigh_samples < 2) ++s.thigh_samples;
    s.invalid_time = S(0);
  } else {
    if (!first) s.invalid_time += dt;
    s.accel = S(0);  // the held thigh does not move
  }
  const bool safe = s.invalid_time > p.hold_time || !s.has_thigh;

  // ---- portrait and walking -----------------------------------------------------------------
  const bool have_portrait = s.thigh_samples >= 2 && !safe;
  S psi_c = S(1), psi_s = S(0);
  if (have_portrait) {
    s.x = s.thigh_last - p.portrait.thigh_center;
    s.y = -(th_ok ? s.velocity : S(0)) * p.inv_velocity_scale;
    s.psi = portrait_angle(s.y, s.x);
    const S rad = std::sqrt(s.x * s.x + s.y * s.y);
    if (rad > S(0)) {  // cos and sin of 2 pi psi, without trigonometry
      const S inv_rad = S(1) / rad;
      psi_c = s.x * inv_rad;
      psi_s = s.y * inv_rad;
    }
    const S r = rad * p.inv_amplitude;
    if (!s.has_radius) s.radius = r;  // first portrait sample
    else s.radius += dt / (p.walk_time_constant + dt) * (r - s.radius);
    s.has_radius = true;
    if (!s.walking && s.radius > p.walk_on) s.walking = true;
    if (s.walking && s.radius < p.walk_off) s.walking = false;
  } else if (safe) {
    s.walking = false;
    s.has_radius = false;
  }

  // ---- phase observer -----------------------------------------------------------------------
  if (have_portrait && s.walking) {
    S off = S(0), var = S(0);
    observer_maps(p, psi_c, psi_s, off, var);
    const S m = frac(s.psi + off);
    if (!(var > p.observer.variance_floor)) var = p.observer.variance_floor;
    if (!s.observer_ready) {
      s.phase = m;
      s.rate = p.rate_prior;
      s.p00 = var;
      s.p01 = S(0);
      s.p11 = p.rate_prior_var;
      s.observer_ready = true;
    } else {
      s.phase = frac(s.phase + s.rate * dt);
      s.p00 += dt * (S(2) * s.p01 + dt * s.p11);
      s.p01 += dt * s.p11;
      s.p11 += p.observer.rate_noise * dt;
      if (th_ok && !observer_update(p, s, m, var * p.observer.correlation_time * inv_dt, true))
        faults |= kFaultInnovationGated;
    }
    if (load_ok && s.heel_strike)
      (void)observer_update(p, s, p.load.heel_strike_phase, p.heel_strike_var, false);
    if (load_ok && s.toe_off && p.load.use_toe_off)
      (void)observer_update(p, s, p.load.toe_off_phase, p.toe_off_var, false);
    if (s.rate < p.rate_min || s.rate > p.rate_max) {  // implausible phase rate: bounded
      faults |= kFaultPeriodOutOfRange;
      s.rate = clamp(s.rate, p.rate_min, p.rate_max);
    }
    if (!(s.p00 > S(0)) || !(s.p11 > S(0)) || !is_finite(s.p01) || !is_finite(s.phase)) {  // numerical guard
      faults |= kFaultFilterReset;
      s.phase = m;
      s.p00 = var;
      s.p01 = S(0);
      s.p11 = p.rate_prior_var;
    }
  } else if (!s.walking) {
    s.observer_ready = false;  // standing, or no thigh: the phase starts afresh when walking resumes
  }

  // ---- output phase: forward only, bounded rate ----------------------------------------------
  s.rate_out = S(0);
  if (s.observer_ready) {
    if (!s.has_output) {
      s.phase_out = s.phase;
      s.has_output = true;
      set_out_basis(s);
    } else {
      S d = wrap_half(s.phase - s.phase_out);
      if (d < S(-0.25)) d += S(1);  // far behind: the observer restarted; catch up forwards
      if (d < S(0)) d = S(0);       // slightly behind: hold (monotonic)
      const S dmax = p.observer.output_rate_max * dt;
      if (d > dmax) d = dmax;
      const S next = s.phase_out + d;
      s.phase_out = frac(next);
      s.rate_out = d * inv_dt;
      s.cycles_since_hs += d;
      if (next >= S(1) || d > S(0.05)) {
        set_out_basis(s);  // once per stride (and on large steps): no accumulated rounding
      } else if (d > S(0)) {
        rotate_out_basis(s, S(2) * kPi<S> * d);
      }
    }
  }
  // Heel strikes missing while walking: raised once per missed cycle, not on every step; the
  // estimator runs on the thigh alone meanwhile (a supervisor need not fall back for it).
  if (s.heel_strike) s.cycles_since_hs = S(0);
  if (p.load.use && s.walking && s.cycles_since_hs > p.load.missing_cycles) {
    faults |= kFaultHeelStrikeMissing;
    s.cycles_since_hs -= S(1);
  }

  // ---- knee model ---------------------------------------------------------------------------
  S est = p.safe_angle, est_vel = S(0);
  if (s.has_output) {
    const PhaseKneeModel<S>& k = p.knee;
    // the three terms and their derivatives in one pass (configure: equal harmonics)
    KneeLanes<S> v, dv;
    knee_terms(p, s.out_cos, s.out_sin, v, dv);
    const S a = v[0], b = v[1], g = v[2];
    const S two_pi = S(2) * kPi<S>;
    const S d0 = dv[0] * two_pi, d1 = dv[1] * two_pi, d2 = dv[2] * two_pi;
    const bool x_in = s.x >= k.x_min && s.x <= k.x_max, y_in = s.y >= k.y_min && s.y <= k.y_max;
    const S xc = clamp(s.x, k.x_min, k.x_max), yc = clamp(s.y, k.y_min, k.y_max);
    const S dx = x_in && th_ok ? s.velocity : S(0);
    const S dy = y_in && th_ok ? -s.accel * p.inv_velocity_scale : S(0);
    est = a + b * xc + g * yc;
    est_vel = (d0 + d1 * xc + d2 * yc) * s.rate_out + b * dx + g * dy;
  }

  // ---- start-up, standing and safe state: blend with the safe reference ----------------------
  const bool ready = s.has_output && s.walking && !safe;
  const S w_old = s.est_weight;
  s.est_weight = move_towards(s.est_weight, ready ? S(1) : S(0), dt * p.inv_blend_time);
  if (first) s.est_weight = S(0);
  const S w = s.est_weight;
  S ref = w * est + (S(1) - w) * p.safe_angle;
  S ref_vel = w * est_vel + (w - w_old) * inv_dt * (est - p.safe_angle);
  if (safe) faults |= kFaultSafeState;
  else if (!ready || w_old < S(1)) faults |= kFaultNotReady;  // the blend still moved this step
  // Never a jump: the reference moves at most ref_rate_max per second (a thigh back after a dropout,
  // a phase correction), then it is bounded to the joint range (a projection: no jump either).
  const S max_step = p.ref_rate_max * dt;
  if (!first && (ref > s.last_ref + max_step || ref < s.last_ref - max_step)) {
    faults |= kFaultReferenceLimited;
    ref = clamp(ref, s.last_ref - max_step, s.last_ref + max_step);
    ref_vel = (ref - s.last_ref) * inv_dt;
  }
  if (ref < p.ref_min || ref > p.ref_max) {
    faults |= kFaultReferenceLimited;
    ref = clamp(ref, p.ref_min, p.ref_max);
    ref_vel = S(0);
  }
  if (!is_finite(ref) || !is_finite(ref_vel)) {  // defensive: not reachable with validated parameters
    faults |= kFaultNonFiniteOutput | kFaultSafeState;
    ref = p.safe_angle;
    ref_vel = S(0);
    est = p.safe_angle;
    est_vel = S(0);
  }

  Command<S> c;
  c.torque = joint_torque(p.joint, ref, ref_vel, joint_from_motor(p.joint, in.motor_angle, in.motor_velocity), faults);
  if (in.estop) {
    c.torque = S(0);
    faults |= kFaultEstop;
  }
  c.ref_angle = ref;
  c.ref_velocity = ref_vel;
  c.raw_angle = clamp(est, p.ref_min, p.ref_max);
  c.raw_velocity = est_vel;
  c.period = S(1) / s.rate;
  c.gait_phase = s.has_output ? s.phase_out : S(-1);
  c.heel_strike = s.heel_strike;
  c.faults = faults;
  s.last_ref = ref;
  s.last_ref_vel = ref_vel;
  s.counters.record(faults);
  return c;
}

template <typename S>
Command<S> PhaseController<S>::step(const Sample<S>& in) {
  return phase_step(params_, state_, in);
}

#define TANDEM_INSTANTIATE_PHASE(S)                                                            \
  template struct PhaseFourier<S>;                                                             \
  template struct PhasePortraitParams<S>;                                                      \
  template struct PhaseObserverParams<S>;                                                      \
  template struct PhaseLoadParams<S>;                                                          \
  template struct PhaseKneeModel<S>;                                                           \
  template struct PhaseParams<S>;                                                              \
  template void phase_basis<S>(S, int, S*, S*);                                                \
  template S phase_portrait_angle<S>(S, S);                                                    \
  template S phase_fourier_eval<S>(const PhaseFourier<S>&, const S*, const S*);                \
  template S phase_fourier_eval<S>(const PhaseFourier<S>&, S, S*);                             \
  template void phase_reset<S>(const PhaseParams<S>&, PhaseState<S>&);                         \
  template Command<S> phase_step<S>(const PhaseParams<S>&, PhaseState<S>&, const Sample<S>&); \
  template class PhaseController<S>;

TANDEM_INSTANTIATE_PHASE(float)
TANDEM_INSTANTIATE_PHASE(double)

}  // namespace tandem
