#include "tandem/core/clme.hpp"

namespace tandem {

template <typename S>
Status ClmeMapping<S>::validate() const {
  if (n_human < 1 || n_human > kMaxHumanJoints) return Status::fail("mapping.inputs: expected 1..6 human joints");
  if (n_prosthetic < 1 || n_prosthetic > kMaxProstheticJoints)
    return Status::fail("mapping.outputs: expected 1..2 prosthetic joints");
  if (input_order != 2 && input_order != 3) return Status::fail("mapping.input_order: expected 2 or 3");
  if (output_order != 2 && output_order != 3) return Status::fail("mapping.output_order: expected 2 or 3");
  if (K.rows() != outputs() || K.cols() != inputs()) return Status::fail("mapping.K: wrong shape");
  if (k.size() != outputs()) return Status::fail("mapping.k: wrong length");
  if (!K.allFinite()) return Status::fail("mapping.K: non-finite entry");
  if (!k.allFinite()) return Status::fail("mapping.k: non-finite entry");
  return Status::success();
}

template <typename S>
Status ClmeParams<S>::configure() {
  Status st = mapping.validate();
  if (!st.ok()) return st;
  for (int j = 0; j < mapping.n_prosthetic; ++j) {
    if (kalman[j].order != mapping.output_order)
      return Status::fail("kalman.order: must equal the mapping's output order");
    st = kalman_configure(kalman[j]);
    if (!st.ok()) return st;
  }
  for (int i = 0; i < mapping.n_human; ++i) {
    if (!(is_finite(angle_min[i]) && is_finite(angle_max[i]) && angle_min[i] < angle_max[i]))
      return Status::fail("limits.angle: expected finite min < max for every input joint");
  }
  if (!(is_finite(velocity_abs_max) && velocity_abs_max > S(0)))
    return Status::fail("limits.velocity_abs_max: expected a finite value > 0");
  if (!(is_finite(accel_abs_max) && accel_abs_max > S(0)))
    return Status::fail("limits.accel_abs_max: expected a finite value > 0");
  if (!(is_finite(max_dt) && max_dt > S(0))) return Status::fail("limits.max_dt: expected a finite value > 0");
  if (!(is_finite(velocity_hold_tau) && velocity_hold_tau > S(0)))
    return Status::fail("safe.velocity_hold_tau: expected a finite value > 0");
  if (!(is_finite(hold_time) && hold_time >= S(0))) return Status::fail("safe.hold_time: expected a finite value >= 0");
  if (!(is_finite(safe_tau) && safe_tau > S(0))) return Status::fail("safe.tau: expected a finite value > 0");
  for (int j = 0; j < mapping.n_prosthetic; ++j) {
    const KalmanParams<S>& k = kalman[j];
    if (!(is_finite(k.angle_min) && is_finite(k.angle_max) && k.angle_min < k.angle_max))
      return Status::fail("limits.output_angle: expected finite min < max for every prosthetic joint");
    if (!(is_finite(k.velocity_abs_max) && k.velocity_abs_max > S(0)))
      return Status::fail("limits.output_velocity_abs_max: expected a finite value > 0");
    if (!is_finite(safe_angle[j])) return Status::fail("safe.angle: expected finite values");
    if (safe_angle[j] < k.angle_min || safe_angle[j] > k.angle_max)
      return Status::fail("safe.angle: expected a value inside limits.output_angle_min..max");
  }
  return joint.validate();
}

namespace {

// y = K u + k as plain loops over the used sizes (Eigen's dynamic GEMV kernel costs more than the
// arithmetic at these sizes). Same sums in the same order (k = 0..cols-1) as y.noalias() = K * u.
// K column-major with outer stride `rows`. Inline: with compile-time sizes the loops unroll.
template <typename S>
inline void regress_kernel(const S* K, const S* k, Eigen::Index rows, Eigen::Index cols, const S* x, S* y) {
  for (Eigen::Index i = 0; i < rows; ++i) {
    S acc = cols > 0 ? K[i] * x[0] : S(0);
    for (Eigen::Index c = 1; c < cols; ++c) acc += K[i + c * rows] * x[c];
    y[i] = acc + k[i];
  }
}

}  // namespace

template <typename S>
void clme_regress(const ClmeMapping<S>& m, const RegInVec<S>& u, RegOutVec<S>& y) {
  const Eigen::Index rows = m.K.rows(), cols = m.K.cols();
  y.resize(rows);
  regress_kernel(m.K.data(), m.k.data(), rows, cols, u.data(), y.data());
}

namespace {

// Checks one sample's CLME channels for n observed joints of input order io; returns fault bits
// (0 = usable).
template <typename S>
inline std::uint32_t check_inputs(const ClmeParams<S>& p, const Sample<S>& in, int n, int io) {
  std::uint32_t f = 0;
  for (int i = 0; i < n; ++i) {
    const S a = in.human_angle[i], v = in.human_velocity[i];
    if (!is_finite(a) || !is_finite(v)) {
      f |= kFaultNonFiniteInput;
      continue;
    }
    if (a < p.angle_min[i] || a > p.angle_max[i] || v > p.velocity_abs_max || v < -p.velocity_abs_max)
      f |= kFaultInputOutOfRange;
    if (io == 3) {
      const S acc = in.human_accel[i];
      if (!is_finite(acc))
        f |= kFaultNonFiniteInput;
      else if (acc > p.accel_abs_max || acc < -p.accel_abs_max)
        f |= kFaultInputOutOfRange;
    }
  }
  return f;
}

// Invalid input: the velocity decays to zero, the angle integrates it; after hold_time the angle
// approaches the safe angle with time constant safe_tau. Covariance grows as in a prediction so
// the filter trusts measurements again when they return. The velocity offset (if any) is kept; the
// state stays inside the joint's range (kalman_bound).
template <typename S>
void hold_or_decay(const ClmeParams<S>& p, ClmeState<S>& s, S dt, std::uint32_t& faults) {
  s.invalid_time += dt;
  const bool safe = s.invalid_time > p.hold_time;
  if (safe) faults |= kFaultSafeState;
  for (int j = 0; j < p.mapping.n_prosthetic; ++j) {
    KalmanState<S>& kf = s.kf[j];
    const KalmanParams<S>& kp = p.kalman[j];
    if (!kf.initialised) {
      kf.x = KfVec<S>::Zero(kp.states());
      kf.x(0) = p.safe_angle[j];
      kf.P = kalman_initial_covariance(kp);
      kf.initialised = true;
      continue;
    }
    if (safe) {
      const S a = std::exp(-dt / p.safe_tau);
      const S err = (kf.x(0) - p.safe_angle[j]) * a;
      kf.x(0) = p.safe_angle[j] + err;
      kf.x(1) = -err / p.safe_tau;
    } else {
      const S a = std::exp(-dt / p.velocity_hold_tau);
      // exact integral of v0 exp(-t/tau) over dt
      kf.x(0) += kf.x(1) * p.velocity_hold_tau * (S(1) - a);
      kf.x(1) *= a;
    }
    if (kp.order == 3) kf.x(2) = S(0);
    if (kp.mode == KalmanGainMode::kTimeVarying) kf.P += kalman_process_noise<S>(kp, dt);
    faults |= kalman_bound(kp, kf);
  }
}

}  // namespace

namespace {

// clme_estimate for a mapping shape: kN observed human joints, input order kIO, output order kOO,
// kNP prosthetic joints, each 0 for "read from the mapping at run time". One source for the generic
// shape <0, 0, 0, 0> and the compile-time shape of the paper's case <2, 2, 2, 1> (all presets),
// whose loops the compiler unrolls; the same operations in the same order either way.
template <typename S, int kN, int kIO, int kOO, int kNP>
ClmeEstimate<S> estimate_impl(const ClmeParams<S>& p, ClmeState<S>& s, const Sample<S>& in) {
  ClmeEstimate<S> out;
  std::uint32_t faults = 0;
  const ClmeMapping<S>& m = p.mapping;
  const int n = kN ? kN : m.n_human;
  const int io = kIO ? kIO : m.input_order;
  const int oo = kOO ? kOO : m.output_order;
  const int np = kNP ? kNP : m.n_prosthetic;

  // Time handling: dt from timestamps; first sample uses the nominal dt.
  S dt = p.kalman[0].nominal_dt;
  bool time_ok = true;
  if (!is_finite(in.t)) {
    faults |= kFaultNonFiniteInput;
    time_ok = false;
    dt = S(0);
  } else if (s.has_prev) {
    dt = in.t - s.t_prev;
    if (!(dt > S(0))) {
      faults |= kFaultTimeNonMonotonic;
      time_ok = false;
      dt = S(0);
    } else {
      if (dt > p.max_dt) {
        faults |= kFaultStaleInput;
        dt = clamp(dt, S(0), S(1));
      }
      if (in.seq != s.seq_prev + 1u) faults |= kFaultStaleInput;
    }
  }
  if (time_ok) {
    s.t_prev = in.t;
    s.seq_prev = in.seq;
    s.has_prev = true;
  }

  const std::uint32_t input_faults = check_inputs(p, in, n, io);
  faults |= input_faults;

  if (time_ok && input_faults == 0) {
    S u[kMaxRegInputs];  // (phi_h, dphi_h, [ddphi_h]), io * n entries
    for (int i = 0; i < n; ++i) {
      u[i] = in.human_angle[i];
      u[n + i] = in.human_velocity[i];
      if (io == 3) u[2 * n + i] = in.human_accel[i];
    }
    S y[kMaxRegOutputs];  // (phi_p, dphi_p, [ddphi_p]), K.rows() = oo * np entries
    const Eigen::Index rows = kOO && kNP ? Eigen::Index(kOO * kNP) : m.K.rows();
    const Eigen::Index cols = kIO && kN ? Eigen::Index(kIO * kN) : m.K.cols();
    regress_kernel(m.K.data(), m.k.data(), rows, cols, u, y);
    s.invalid_time = S(0);  // recovery: the filter simply continues from its held state
    for (int j = 0; j < np; ++j) {
      S z[kMaxKalmanOrder];
      for (int d = 0; d < oo; ++d) z[d] = y[d * np + j];
      out.raw_angle[j] = z[0];
      out.raw_velocity[j] = z[1];
      faults |= kalman_step(p.kalman[j], s.kf[j], z, oo, dt);
    }
  } else {
    hold_or_decay(p, s, dt, faults);
  }
  const bool stepped = time_ok && input_faults == 0;

  for (int j = 0; j < np; ++j) {
    const KalmanParams<S>& kp = p.kalman[j];
    KalmanState<S>& kf = s.kf[j];
    out.angle[j] = kf.x(0);
    out.velocity[j] = kf.x(1);
    if (stepped && kp.velocity_bias && kp.start_blend > S(0) && kf.age < kp.start_blend) {
      // the start blend: raw -> filtered over start_blend seconds after a (re)start (age 0 at the
      // reset's sample), bounded like the state
      const S w = kf.age / kp.start_blend;
      out.angle[j] = clamp(out.raw_angle[j] + w * (kf.x(0) - out.raw_angle[j]), kp.angle_min, kp.angle_max);
    }
    if (stepped) kf.age += dt;
    if (!is_finite(out.angle[j]) || !is_finite(out.velocity[j])) {  // defensive: never reached by design
      faults |= kFaultNonFiniteOutput | kFaultSafeState;
      s.kf[j].initialised = false;
      out.angle[j] = p.safe_angle[j];
      out.velocity[j] = S(0);
    }
  }
  out.faults = faults;
  return out;
}

}  // namespace

template <typename S>
ClmeEstimate<S> clme_estimate(const ClmeParams<S>& p, ClmeState<S>& s, const Sample<S>& in) {
  const ClmeMapping<S>& m = p.mapping;
  if (m.n_human == 2 && m.input_order == 2 && m.output_order == 2 && m.n_prosthetic == 1 && m.K.rows() == 2 &&
      m.K.cols() == 4 && m.k.size() == 2)
    return estimate_impl<S, 2, 2, 2, 1>(p, s, in);
  return estimate_impl<S, 0, 0, 0, 0>(p, s, in);
}

template <typename S>
Command<S> clme_step(const ClmeParams<S>& p, ClmeState<S>& s, const Sample<S>& in) {
  const ClmeEstimate<S> e = clme_estimate(p, s, in);
  Command<S> c;
  c.faults = e.faults;
  c.ref_angle = e.angle[0];
  c.ref_velocity = e.velocity[0];
  c.raw_angle = e.raw_angle[0];
  c.raw_velocity = e.raw_velocity[0];
  const JointState<S> q = joint_from_motor(p.joint, in.motor_angle, in.motor_velocity);
  c.torque = joint_torque(p.joint, c.ref_angle, c.ref_velocity, q, c.faults);
  if (in.estop) {
    c.torque = S(0);
    c.faults |= kFaultEstop;
  }
  s.counters.record(c.faults);
  return c;
}

#define TANDEM_INSTANTIATE_CLME(S)                                                                  \
  template struct ClmeMapping<S>;                                                                   \
  template struct ClmeParams<S>;                                                                    \
  template void clme_regress<S>(const ClmeMapping<S>&, const RegInVec<S>&, RegOutVec<S>&);          \
  template ClmeEstimate<S> clme_estimate<S>(const ClmeParams<S>&, ClmeState<S>&, const Sample<S>&); \
  template Command<S> clme_step<S>(const ClmeParams<S>&, ClmeState<S>&, const Sample<S>&);

TANDEM_INSTANTIATE_CLME(float)
TANDEM_INSTANTIATE_CLME(double)

}  // namespace tandem
