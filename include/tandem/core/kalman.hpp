// Kalman filter for one joint on an integrator-chain model (paper 1, Sec. II-A: "designed based on
// the model of a double integrator, and noise covariance matrices are obtained from the regression
// error of angle and angular velocity").
//
// State x = (angle, velocity) for order 2 (double integrator, white-noise acceleration), or
// (angle, velocity, acceleration) for order 3 (white-noise jerk), when the mapping also estimates
// accelerations; optionally followed by a velocity offset b (velocity_bias): the regressed velocity
// then measures v + b, with b a slow random walk that the angle measurements make observable.
// Measurement z = H x + v with v ~ N(0, R): the regressed angle and velocity (and acceleration), H
// the identity on the integrator states plus the offset on the velocity row. Continuous white noise
// of spectral density q on the highest derivative (and q_b on the offset's rate), discretised
// exactly with the sample's dt:
//     F_ij = dt^(j-i) / (j-i)!                         (j >= i, integrator states; F_bb = 1)
//     Q_ij = q dt^(2d-1-i-j) / ((d-1-i)! (d-1-j)! (2d-1-i-j)),   Q_bb = q_b dt
//
// Gating per channel. Every measured channel (angle, velocity, acceleration) has its own innovation
// gate on its marginal innovation, y_i^2 <= gate_chi2 * S_ii with S = H P H' + R (chi-square with 1
// degree of freedom: 10.828 at 99.9 %). Only the channels that pass update the state, by the exact
// Kalman update with the accepted rows of H and the accepted block of R. Why marginal gates and
// not a joint (vector) gate: a biased velocity (the CLME preset on another wearer) must not throw
// away a trustworthy angle, and each channel is judged against its own predicted spread. Why
// marginal and not conditional (sequential) gates: the innovation of channel i conditional on the
// earlier channels subtracts their (possibly outlying) innovations, so an outlying angle would make a
// good velocity fail its gate and the decision would depend on the channel order.
//
// Correlated R. The accepted subset A is updated exactly (the result of the joint update with H_A,
// R_AA) as sequential scalar updates on decorrelated measurements: R_AA = L D L' (LDL', L unit lower
// triangular), z~ = L^-1 z_A, H~ = L^-1 H_A have independent noises of variances D, processed one at a
// time. Scalar divisions only, no matrix factorisation of the innovation covariance; each scalar
// innovation variance is positive iff H_A P H_A' + R_AA is positive definite (they are the pivots of
// its congruent transform). kalman_step_generic computes the same update the textbook way (joint
// update on the accepted subset, Cholesky solve) and is the reference the fast path is tested against.
//
// Resets. Rejections of the angle channel for max_consecutive_gated samples in a row mean the
// angle estimate has diverged from its measurement: the angle restarts from its measurement (with the
// measurement's variance, uncorrelated with the rest of the state), flagged kFaultFilterReset; the
// velocity, acceleration and offset keep their estimates, which their own gates and the angle then
// correct. Rejections of the velocity or acceleration channel, however long, never reset anything:
// the angle alone keeps the integrator chain observable, and a reset would move the state onto the
// very measurement that was rejected (a biased regressed velocity is rejected for ever). A full reset
// to the measurement happens only at the first sample and on numerical failure (a non-positive
// innovation variance, a non-finite state).
//
// Bounds. The state is bounded to the joint's range after every step (kalman_bound): angle in
// [angle_min, angle_max], |velocity| and |offset| <= velocity_abs_max; at an angle bound a velocity
// pointing out of the range is set to 0 (the bounded reference does not move further out). Any
// bounding raises kFaultReferenceLimited.
//
// Hygiene (PX4-style): no explicit inverse, Joseph-form covariance updates, P exactly symmetric.
#pragma once

#include <Eigen/Core>

#include <limits>

#include "tandem/core/types.hpp"

namespace tandem {

inline constexpr int kMaxKalmanOrder = 3;                       ///< measured channels
inline constexpr int kMaxKalmanState = kMaxKalmanOrder + 1;     ///< + the velocity offset
inline constexpr int kKalmanGateMasks = 1 << kMaxKalmanOrder;   ///< accepted-channel subsets

template <typename S>
using KfMat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxKalmanState, kMaxKalmanState>;
template <typename S>
using KfVec = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kMaxKalmanState, 1>;

enum class KalmanGainMode : std::uint8_t {
  kTimeVarying = 0,  ///< full covariance propagation with each sample's dt
  kSteadyState = 1,  ///< constant gains (per accepted subset) from the DARE at the nominal dt
};

/// Default innovation gate of one channel: chi-square 99.9 % with 1 degree of freedom.
template <typename S>
constexpr S default_gate_chi2() {
  return S(10.828);
}

template <typename S>
struct KalmanParams {
  int order = 2;                 ///< 2: (angle, velocity); 3: (angle, velocity, acceleration)
  S process_noise = S(0);        ///< q, spectral density of the highest derivative's white noise (SI)
  KfMat<S> R;                    ///< measurement noise covariance (SI), order x order, SPD
  KalmanGainMode mode = KalmanGainMode::kTimeVarying;
  S nominal_dt = S(0.001);       ///< s, used for the steady-state gain and the first sample
  S gate_chi2 = default_gate_chi2<S>();  ///< per-channel gate on y_i^2 / S_ii; +inf disables
  int max_consecutive_gated = 50;  ///< angle-channel rejections in a row after which the angle restarts

  /// Velocity offset state: the velocity channel measures v + b, b a random walk (file field
  /// kalman.velocity_bias). Off: the state is the integrator chain alone.
  bool velocity_bias = false;
  S bias_process_noise = S(0);   ///< q_b, spectral density of b's white-noise rate, rad^2/s^3
  S bias_initial_sd = S(0);      ///< rad/s, standard deviation of b at a (re)start (b starts at 0)
  /// rad/s, with the offset: the spread of the joint's velocity about 0 at a (re)start (file field
  /// kalman.velocity_bias.velocity_prior_sd; a walking knee's velocity sd). The start then shares the
  /// measured velocity between velocity and offset by their prior variances instead of taking it all
  /// as velocity. 0: no prior (the measured velocity starts the velocity, b = 0).
  S velocity_prior_sd = S(0);
  /// s, with the offset: after a (re)start of the filter the output angle moves linearly from the
  /// regressed (raw) angle to the filtered one over this time (file field
  /// kalman.velocity_bias.start_blend_s). The offset is identifiable only once the filter has seen
  /// about a stride (the knee's velocity averages to 0 over a stride, the offset does not), so until
  /// then the filtered angle carries the unknown offset's integral. The state itself is not changed;
  /// the output velocity stays the filtered one. 0: no blend; without the offset state it is ignored.
  S start_blend = S(0);

  /// State bounds (the joint's range), SI; infinite values: unbounded. |offset| <= velocity_abs_max too.
  S angle_min = -std::numeric_limits<S>::infinity();
  S angle_max = std::numeric_limits<S>::infinity();
  S velocity_abs_max = std::numeric_limits<S>::infinity();

  // Derived at configure() (steady-state mode only):
  KfMat<S> P_inf;                ///< a-priori steady-state covariance, every channel measured (states x states)
  S S_inf_diag[kMaxKalmanOrder] = {};  ///< diagonal of its innovation covariance (the gates)
  /// Steady-state gain for each subset of accepted channels (bit i = channel i; see kalman_configure):
  /// the columns of the rejected channels are 0. K_gate[0] (nothing accepted) is all 0.
  S K_gate[kKalmanGateMasks][kMaxKalmanState][kMaxKalmanOrder] = {};

  /// Number of state entries: the order, plus 1 with the velocity offset.
  int states() const { return order + (velocity_bias ? 1 : 0); }
};

template <typename S>
struct KalmanState {
  KfVec<S> x;
  KfMat<S> P;
  bool initialised = false;
  int consecutive_gated = 0;  ///< angle-channel rejections in a row
  S age = S(0);               ///< s of filtering since the last (re)start (KalmanParams::start_blend)
};

/// Cholesky factorisation A = L L' of a small symmetric positive definite matrix, with vector and
/// column-wise solves. Written out instead of Eigen::LLT because Eigen's dynamic-size LLT links a
/// blocked code path that can fall back to the heap; this one provably never allocates.
template <typename S>
struct SmallCholesky {
  KfMat<S> L;
  bool ok = false;

  explicit SmallCholesky(const KfMat<S>& A) : L(KfMat<S>::Zero(A.rows(), A.cols())) {
    const Eigen::Index n = A.rows();
    ok = (A.cols() == n);
    for (Eigen::Index j = 0; ok && j < n; ++j) {
      S d = A(j, j);
      for (Eigen::Index k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
      if (!(d > S(0))) {
        ok = false;
        break;
      }
      L(j, j) = std::sqrt(d);
      for (Eigen::Index i = j + 1; i < n; ++i) {
        S v = A(i, j);
        for (Eigen::Index k = 0; k < j; ++k) v -= L(i, k) * L(j, k);
        L(i, j) = v / L(j, j);
      }
    }
  }
  /// w = L^-1 b (forward substitution) for any lower-triangular L
  static KfVec<S> forward(const KfMat<S>& Lo, const KfVec<S>& b) {
    KfVec<S> w(b.size());
    for (Eigen::Index i = 0; i < b.size(); ++i) {
      S v = b(i);
      for (Eigen::Index k = 0; k < i; ++k) v -= Lo(i, k) * w(k);
      w(i) = v / Lo(i, i);
    }
    return w;
  }
  /// x = A^-1 b
  KfVec<S> solve(const KfVec<S>& b) const {
    KfVec<S> x = forward(L, b);
    for (Eigen::Index i = x.size() - 1; i >= 0; --i) {
      S v = x(i);
      for (Eigen::Index k = i + 1; k < x.size(); ++k) v -= L(k, i) * x(k);
      x(i) = v / L(i, i);
    }
    return x;
  }
  /// X = A^-1 B, column by column
  KfMat<S> solve(const KfMat<S>& B) const {
    KfMat<S> X(B.rows(), B.cols());
    for (Eigen::Index c = 0; c < B.cols(); ++c) X.col(c) = solve(KfVec<S>(B.col(c)));
    return X;
  }
};

/// Transition matrix of the integrator chain of the given order for a step dt.
template <typename S>
KfMat<S> integrator_transition(int order, S dt) {
  KfMat<S> F = KfMat<S>::Identity(order, order);
  for (int i = 0; i < order; ++i) {
    S term = S(1);
    for (int j = i + 1; j < order; ++j) {
      term = term * dt / S(j - i);
      F(i, j) = term;
    }
  }
  return F;
}

/// Exact discretisation of continuous white noise (density q) on the highest derivative.
template <typename S>
KfMat<S> integrator_process_noise(int order, S q, S dt) {
  KfMat<S> Q(order, order);
  auto fact = [](int n) {
    S f = S(1);
    for (int k = 2; k <= n; ++k) f *= S(k);
    return f;
  };
  for (int i = 0; i < order; ++i) {
    for (int j = 0; j < order; ++j) {
      const int p = 2 * order - 1 - i - j;
      S dtp = S(1);
      for (int k = 0; k < p; ++k) dtp *= dt;
      Q(i, j) = q * dtp / (fact(order - 1 - i) * fact(order - 1 - j) * S(p));
    }
  }
  return Q;
}

/// The filter's transition matrix (states x states): the integrator chain, the offset constant.
template <typename S>
KfMat<S> kalman_transition(const KalmanParams<S>& p, S dt) {
  const int n = p.states();
  KfMat<S> F = KfMat<S>::Identity(n, n);
  F.topLeftCorner(p.order, p.order) = integrator_transition<S>(p.order, dt);
  return F;
}

/// The filter's process noise (states x states): the integrator chain's, q_b dt on the offset.
template <typename S>
KfMat<S> kalman_process_noise(const KalmanParams<S>& p, S dt) {
  const int n = p.states();
  KfMat<S> Q = KfMat<S>::Zero(n, n);
  Q.topLeftCorner(p.order, p.order) = integrator_process_noise<S>(p.order, p.process_noise, dt);
  if (p.velocity_bias) Q(n - 1, n - 1) = p.bias_process_noise * dt;
  return Q;
}

/// The measurement matrix H (order x states): the identity on the integrator states, plus the
/// offset on the velocity row.
template <typename S>
KfMat<S> kalman_measurement_matrix(const KalmanParams<S>& p) {
  const int n = p.states();
  KfMat<S> H = KfMat<S>::Zero(p.order, n);
  for (int i = 0; i < p.order; ++i) H(i, i) = S(1);
  if (p.velocity_bias) H(1, n - 1) = S(1);
  return H;
}

/// With the offset, how a start splits the measured velocity z_v = v + b + noise: the velocity starts
/// at kv z_v and the offset at kb z_v, and another channel i (flat prior) at z_i - R_iv kn z_v (its
/// noise correlates with the velocity's, which z_v reveals). With a velocity prior v ~ N(0, sv^2) and
/// b ~ N(0, sd^2) these are the posterior means' gains, kv = sv^2 / s, kb = sd^2 / s, kn = 1 / s,
/// s = sv^2 + sd^2 + R_vv; without a prior (sv = 0 in the file: infinite) kv = 1, kb = kn = 0.
template <typename S>
void kalman_start_shares(const KalmanParams<S>& p, S& kv, S& kb, S& kn) {
  kv = S(1);
  kb = S(0);
  kn = S(0);
  if (!p.velocity_bias || !(p.velocity_prior_sd > S(0)) || p.R.rows() < 2) return;
  const S sv2 = p.velocity_prior_sd * p.velocity_prior_sd, sb2 = p.bias_initial_sd * p.bias_initial_sd;
  const S s = sv2 + sb2 + p.R(1, 1);
  kv = sv2 / s;
  kb = sb2 / s;
  kn = S(1) / s;
}

/// The covariance of a state started from a measurement z: R on the integrator states (x = z);
/// with the offset b ~ N(0, sd^2) and no velocity prior (x_v = z_v, b = 0): the velocity error is
/// b + noise and the offset's is -b, so P_vv = R_vv + sd^2, P_vb = -sd^2, P_bb = sd^2 (the predicted
/// measurement v + b = z_v keeps R_vv). With the velocity prior v ~ N(0, sv^2) the posterior given
/// z (kalman_start_shares): P_vv = sv^2 (sd^2 + R_vv) / s, P_bb = sd^2 (sv^2 + R_vv) / s,
/// P_vb = -sv^2 sd^2 / s; the other channels i, j: P_ij = R_ij - R_iv R_jv / s, P_iv = kv R_iv,
/// P_ib = kb R_iv. The prior-free formulas are this one's limit sv -> infinity.
template <typename S>
KfMat<S> kalman_initial_covariance(const KalmanParams<S>& p) {
  const int n = p.states();
  KfMat<S> P = KfMat<S>::Zero(n, n);
  P.topLeftCorner(p.order, p.order) = p.R;
  if (p.velocity_bias) {
    const int b = n - 1;
    const S v = p.bias_initial_sd * p.bias_initial_sd;
    S kv, kb, kn;
    kalman_start_shares(p, kv, kb, kn);
    if (kn == S(0)) {
      P(1, 1) += v;
      P(1, b) = P(b, 1) = -v;
      P(b, b) = v;
    } else {
      const S sv2 = p.velocity_prior_sd * p.velocity_prior_sd, r = p.R(1, 1);
      for (int i = 0; i < p.order; ++i) {
        if (i == 1) continue;
        for (int j = 0; j < p.order; ++j)
          if (j != 1) P(i, j) = p.R(i, j) - p.R(i, 1) * p.R(j, 1) * kn;
        P(i, 1) = P(1, i) = kv * p.R(i, 1);
        P(i, b) = P(b, i) = kb * p.R(i, 1);
      }
      P(1, 1) = sv2 * (v + r) * kn;
      P(b, b) = v * (sv2 + r) * kn;
      P(1, b) = P(b, 1) = -sv2 * v * kn;
    }
  }
  return P;
}

namespace detail {

/// The steady state P of the a-priori covariance of the filter `p` (double) measuring the channels
/// of `mask`: P = F (P - P H_A' (H_A P H_A' + R_AA)^-1 H_A P) F' + Q, iterated from the initial
/// covariance until the largest change is below 1e-14 of the largest entry. Needs an observable
/// regime (the mask holds the angle; with the offset also the velocity).
inline Status steady_state_prior(const KalmanParams<double>& p, int mask, double dt, KfMat<double>& P) {
  using Md = KfMat<double>;
  const int d = p.order, n = p.states();
  const Md F = kalman_transition<double>(p, dt);
  const Md Q = kalman_process_noise<double>(p, dt);
  const Md H = kalman_measurement_matrix<double>(p);
  int rows[kMaxKalmanOrder], k = 0;
  for (int c = 0; c < d; ++c)
    if (mask & (1 << c)) rows[k++] = c;
  Md HA(k, n), RA(k, k);
  for (int a = 0; a < k; ++a) {
    HA.row(a) = H.row(rows[a]);
    for (int b = 0; b < k; ++b) RA(a, b) = p.R(rows[a], rows[b]);
  }
  const Md I = Md::Identity(n, n);
  P = kalman_initial_covariance<double>(p);
  for (int it = 0; it < 1000000; ++it) {
    const SmallCholesky<double> s_llt(Md(HA * P * HA.transpose() + RA));
    if (!s_llt.ok) return Status::fail("kalman: Riccati iteration lost positive definiteness");
    const Md K = s_llt.solve(Md(HA * P)).transpose();  // K = P H' S^-1 (P, S symmetric)
    const Md IK = I - K * HA;
    const Md Pp = IK * P * IK.transpose() + K * RA * K.transpose();
    Md Pn = F * Pp * F.transpose() + Q;
    Pn = (0.5 * (Pn + Pn.transpose())).eval();
    const double change = (Pn - P).cwiseAbs().maxCoeff();
    const double scale = Pn.cwiseAbs().maxCoeff();
    P = Pn;
    if (!(scale > 0.0) || !P.allFinite()) return Status::fail("kalman: Riccati iteration diverged");
    if (change <= 1e-14 * scale) return Status::success();
  }
  return Status::fail("kalman: Riccati iteration did not converge");
}

}  // namespace detail

/// Validates; in steady-state mode derives P_inf, the gates and the per-subset gains. Not real-time
/// (iterates the Riccati equation).
template <typename S>
Status kalman_configure(KalmanParams<S>& p) {
  if (p.order != 2 && p.order != 3) return Status::fail("kalman.order: expected 2 or 3");
  if (!(is_finite(p.process_noise) && p.process_noise > S(0)))
    return Status::fail("process_noise: expected a finite value > 0");
  if (!(is_finite(p.nominal_dt) && p.nominal_dt > S(0))) return Status::fail("nominal_dt: expected a finite value > 0");
  if (!(p.gate_chi2 > S(0))) return Status::fail("gate_chi2: expected a value > 0");
  if (p.max_consecutive_gated < 1) return Status::fail("max_consecutive_gated: expected >= 1");
  if (p.R.rows() != p.order || p.R.cols() != p.order)
    return Status::fail("measurement_noise: expected an order x order matrix");
  if (!p.R.allFinite()) return Status::fail("measurement_noise: non-finite entry");
  if (((p.R - p.R.transpose()).cwiseAbs().maxCoeff()) > S(1e-6) * (S(1) + p.R.cwiseAbs().maxCoeff()))
    return Status::fail("measurement_noise: expected a symmetric matrix");
  for (int i = 0; i < p.order; ++i)
    if (!(p.R(i, i) > S(0))) return Status::fail("measurement_noise: negative or zero variance");
  if (!SmallCholesky<S>(p.R).ok) return Status::fail("measurement_noise: not positive definite");
  if (p.velocity_bias) {
    if (!(is_finite(p.bias_process_noise) && p.bias_process_noise > S(0)))
      return Status::fail("velocity_bias.process_noise: expected a finite value > 0");
    if (!(is_finite(p.bias_initial_sd) && p.bias_initial_sd > S(0)))
      return Status::fail("velocity_bias.initial_sd: expected a finite value > 0");
    if (!(is_finite(p.velocity_prior_sd) && p.velocity_prior_sd >= S(0)))
      return Status::fail("velocity_bias.velocity_prior_sd: expected a finite value >= 0");
  }
  if (!(is_finite(p.start_blend) && p.start_blend >= S(0) && p.start_blend <= S(10)))
    return Status::fail("velocity_bias.start_blend_s: expected a finite value in 0..10 s");
  if (!(p.angle_min < p.angle_max)) return Status::fail("state bounds: expected angle_min < angle_max");
  if (!(p.velocity_abs_max > S(0))) return Status::fail("state bounds: expected velocity_abs_max > 0");
  if (p.mode != KalmanGainMode::kSteadyState) return Status::success();

  // Steady state of the a-priori covariance of the nominal regime (every channel accepted), P_inf,
  // and of each regime in which a subset of the channels that contains the angle is measured; the
  // gain of a subset is its own regime's steady-state gain. A subset without the angle leaves the
  // angle unobservable (no steady state; such a subset is a transient, see the resets): its gain is
  // the nominal prior's, P_inf H_A' (H_A P_inf H_A' + R_AA)^-1. With the offset and no velocity channel
  // the offset is unobservable and decoupled: its gain is 0, the rest is solved without it. Gates use
  // the nominal regime's innovation variances. Computed in double whatever S is (configure time only),
  // so a float build gets the same gains to float precision.
  const int d = p.order;
  using Md = KfMat<double>;
  KalmanParams<double> pd;
  pd.order = d;
  pd.process_noise = double(p.process_noise);
  pd.R = p.R.template cast<double>();
  pd.velocity_bias = p.velocity_bias;
  pd.bias_process_noise = double(p.bias_process_noise);
  pd.bias_initial_sd = double(p.bias_initial_sd);
  Md P_nominal;
  const Status st = detail::steady_state_prior(pd, (1 << d) - 1, double(p.nominal_dt), P_nominal);
  if (!st.ok()) return st;
  p.P_inf = P_nominal.template cast<S>();
  const Md H = kalman_measurement_matrix<double>(pd);
  const Md Sm = H * P_nominal * H.transpose() + pd.R;
  for (int i = 0; i < kMaxKalmanOrder; ++i) p.S_inf_diag[i] = i < d ? S(Sm(i, i)) : S(0);
  for (int mask = 0; mask < kKalmanGateMasks; ++mask) {
    for (int i = 0; i < kMaxKalmanState; ++i)
      for (int c = 0; c < kMaxKalmanOrder; ++c) p.K_gate[mask][i][c] = S(0);
    if (mask == 0 || mask >= (1 << d)) continue;
    KalmanParams<double> pm = pd;  // the regime's model: without the offset when it is unobservable
    if (pd.velocity_bias && !(mask & 2)) pm.velocity_bias = false;
    Md Pm = P_nominal;
    if (mask & 1) {
      const Status sm = detail::steady_state_prior(pm, mask, double(p.nominal_dt), Pm);
      if (!sm.ok()) return sm;
    } else {
      pm = pd;
    }
    const Md Hm = kalman_measurement_matrix<double>(pm);
    int rows[kMaxKalmanOrder], k = 0;
    for (int c = 0; c < d; ++c)
      if (mask & (1 << c)) rows[k++] = c;
    const int nm = pm.states();
    Md HA(k, nm), RA(k, k);
    for (int a = 0; a < k; ++a) {
      HA.row(a) = Hm.row(rows[a]);
      for (int b = 0; b < k; ++b) RA(a, b) = pd.R(rows[a], rows[b]);
    }
    const SmallCholesky<double> llt(Md(HA * Pm * HA.transpose() + RA));
    if (!llt.ok) return Status::fail("kalman: steady-state innovation covariance not positive definite");
    const Md KA = llt.solve(Md(HA * Pm)).transpose();  // nm x k
    for (int i = 0; i < nm; ++i)
      for (int a = 0; a < k; ++a) p.K_gate[mask][i][rows[a]] = S(KA(i, a));
  }
  return Status::success();
}

/// Starts the state from the n (1..kMaxKalmanOrder, normally the order) measured entries at z: the
/// integrator states = z, the offset 0 (with a velocity prior the measured velocity is shared between
/// velocity and offset and corrects the channels correlated with it, kalman_start_shares),
/// P = kalman_initial_covariance().
template <typename S>
void kalman_reset(const KalmanParams<S>& p, KalmanState<S>& s, const S* z, Eigen::Index n) {
  if (n == p.order && p.R.rows() == n && p.R.cols() == n) {
    const int ns = p.states();
    s.x = KfVec<S>::Zero(ns);
    s.P = kalman_initial_covariance(p);
  } else {  // a measurement that does not match the configuration: the entries given, no offset
    s.x = KfVec<S>::Zero(n);
    s.P = KfMat<S>::Identity(n, n);
  }
  for (Eigen::Index i = 0; i < n; ++i) s.x(i) = z[i];
  if (p.velocity_bias && n == p.order && n >= 2 && s.x.size() == n + 1) {
    S kv, kb, kn;
    kalman_start_shares(p, kv, kb, kn);
    for (Eigen::Index i = 0; i < n; ++i)
      if (i != 1) s.x(i) -= p.R(i, 1) * kn * z[1];
    s.x(n) = kb * z[1];
    s.x(1) = kv * z[1];
  }
  s.initialised = true;
  s.consecutive_gated = 0;
  s.age = S(0);
}

template <typename S>
void kalman_reset(const KalmanParams<S>& p, KalmanState<S>& s, const KfVec<S>& z) {
  kalman_reset(p, s, z.data(), z.size());
}

/// The angle restarts from its measurement z0 (the reset after a run of angle rejections): x_0 = z0,
/// P's row and column 0 = (R_00, 0, ...); the other states keep their estimates.
template <typename S>
void kalman_restart_angle(const KalmanParams<S>& p, KalmanState<S>& s, S z0) {
  s.x(0) = z0;
  for (Eigen::Index i = 0; i < s.P.rows(); ++i) s.P(0, i) = s.P(i, 0) = S(0);
  s.P(0, 0) = p.R(0, 0);
  s.consecutive_gated = 0;
}

/// Bounds the state to the joint's range (see the file comment). Returns kFaultReferenceLimited when
/// anything was bounded. NaN entries are left alone (the non-finite checks catch them).
template <typename S>
std::uint32_t kalman_bound(const KalmanParams<S>& p, KalmanState<S>& s) {
  if (s.x.size() < 2) return 0;
  bool limited = false;
  S& a = s.x(0);
  S& v = s.x(1);
  if (v > p.velocity_abs_max) {
    v = p.velocity_abs_max;
    limited = true;
  } else if (v < -p.velocity_abs_max) {
    v = -p.velocity_abs_max;
    limited = true;
  }
  if (a > p.angle_max) {
    a = p.angle_max;
    if (v > S(0)) v = S(0);
    limited = true;
  } else if (a < p.angle_min) {
    a = p.angle_min;
    if (v < S(0)) v = S(0);
    limited = true;
  }
  if (p.velocity_bias && s.x.size() == p.order + 1) {
    S& b = s.x(p.order);
    if (b > p.velocity_abs_max) {
      b = p.velocity_abs_max;
      limited = true;
    } else if (b < -p.velocity_abs_max) {
      b = -p.velocity_abs_max;
      limited = true;
    }
  }
  return limited ? std::uint32_t(kFaultReferenceLimited) : 0u;
}

/// Reference implementation of kalman_predict() on the generic (max-size, dynamic) matrices; the
/// definition the fixed-size path is checked against (tests/core/kalman_fast_path_test.cpp).
template <typename S>
void kalman_predict_generic(const KalmanParams<S>& p, KalmanState<S>& s, S dt) {
  const KfMat<S> F = kalman_transition<S>(p, dt);
  s.x = F * s.x;
  if (p.mode == KalmanGainMode::kTimeVarying) {
    s.P = F * s.P * F.transpose() + kalman_process_noise<S>(p, dt);
    s.P = (S(0.5) * (s.P + s.P.transpose())).eval();
  }
}

/// Reference implementation of kalman_step() on the generic (max-size, dynamic) matrices: marginal
/// gates, then the textbook joint update with the accepted rows (Cholesky solve, Joseph form); in
/// steady-state mode the accepted subset's stored gain.
template <typename S>
[[nodiscard]] std::uint32_t kalman_step_generic(const KalmanParams<S>& p, KalmanState<S>& s, const KfVec<S>& z, S dt) {
  const int d = p.order, n = p.states();
  if (z.size() != d || (d != 2 && d != 3)) {
    KfVec<S> zz = KfVec<S>::Zero(d < 1 ? 1 : (d > kMaxKalmanOrder ? kMaxKalmanOrder : d));
    for (Eigen::Index i = 0; i < zz.size() && i < z.size(); ++i) zz(i) = z(i);
    kalman_reset(p, s, zz);
    return kFaultFilterReset | kalman_bound(p, s);
  }
  if (!s.initialised) {
    kalman_reset(p, s, z);
    return kalman_bound(p, s);
  }
  if (s.x.size() != n || s.P.rows() != n || s.P.cols() != n) {
    kalman_reset(p, s, z);
    return kFaultFilterReset | kalman_bound(p, s);
  }
  std::uint32_t faults = 0;
  kalman_predict_generic(p, s, dt);
  const KfMat<S> H = kalman_measurement_matrix(p);
  const KfVec<S> y = z - H * s.x;
  const bool tv = p.mode == KalmanGainMode::kTimeVarying;
  const KfMat<S> Sm = H * (tv ? s.P : p.P_inf) * H.transpose() + p.R;
  int mask = 0;
  bool cov_ok = true;
  for (int i = 0; i < d; ++i) {
    if (!(Sm(i, i) > S(0))) cov_ok = false;
    if (y(i) * y(i) <= p.gate_chi2 * Sm(i, i)) mask |= 1 << i;
  }
  if (!cov_ok) {
    kalman_reset(p, s, z);
    return kFaultFilterReset | kalman_bound(p, s);
  }
  if (mask != 0) {
    int rows[kMaxKalmanOrder], k = 0;
    for (int c = 0; c < d; ++c)
      if (mask & (1 << c)) rows[k++] = c;
    KfMat<S> HA(k, n), RA(k, k);
    KfVec<S> yA(k);
    for (int a = 0; a < k; ++a) {
      HA.row(a) = H.row(rows[a]);
      yA(a) = y(rows[a]);
      for (int b = 0; b < k; ++b) RA(a, b) = p.R(rows[a], rows[b]);
    }
    if (tv) {
      const SmallCholesky<S> llt(KfMat<S>(HA * s.P * HA.transpose() + RA));
      if (!llt.ok) {
        kalman_reset(p, s, z);
        return kFaultFilterReset | kalman_bound(p, s);
      }
      const KfMat<S> K = llt.solve(KfMat<S>(HA * s.P)).transpose();  // n x k
      s.x += K * yA;
      const KfMat<S> IK = KfMat<S>::Identity(n, n) - K * HA;
      s.P = IK * s.P * IK.transpose() + K * RA * K.transpose();
      s.P = (S(0.5) * (s.P + s.P.transpose())).eval();
    } else {  // the subset's steady-state gain (kalman_configure; checked against the DARE in tests)
      KfMat<S> K(n, k);
      for (int i = 0; i < n; ++i)
        for (int a = 0; a < k; ++a) K(i, a) = p.K_gate[mask][i][rows[a]];
      s.x += K * yA;
    }
  }
  if (mask != (1 << d) - 1) faults |= kFaultInnovationGated;
  if (mask & 1) {
    s.consecutive_gated = 0;
  } else if (++s.consecutive_gated >= p.max_consecutive_gated) {
    kalman_restart_angle(p, s, z(0));
    faults |= kFaultFilterReset;
  }
  if (!s.x.allFinite() || !s.P.allFinite()) {
    kalman_reset(p, s, z);
    faults |= kFaultFilterReset | kFaultNonFiniteOutput;
  }
  return faults | kalman_bound(p, s);
}

namespace detail {

// Fixed-size kernels for a compile-time order D (2 or 3) and state size N (D, or D + 1 with the
// velocity offset at index D): the filter's vectors and matrices as plain arrays, loops of constant
// trip count that the compiler unrolls, the structure of F and H written into the loops (no products
// with their constant zeros). The same filter as kalman_step_generic, computed differently (sequential
// scalar updates, see the file comment): tests/core/kalman_fast_path_test.cpp checks the two against
// each other over recorded gait (same fault bits at every sample, state and covariance equal to
// rounding).
template <typename S, int N>
struct KfFixed {
  S x[N];
  S P[N][N];
  void load(const KalmanState<S>& s) {
    for (int i = 0; i < N; ++i) {
      x[i] = s.x(i);
      for (int j = 0; j < N; ++j) P[i][j] = s.P(i, j);
    }
  }
  void store_x(KalmanState<S>& s) const {
    for (int i = 0; i < N; ++i) s.x(i) = x[i];
  }
  void store_P(KalmanState<S>& s) const {
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) s.P(i, j) = P[i][j];
  }
};

// x = F x; time-varying: P = F P F' + Q (the upper triangle, mirrored: exactly symmetric).
template <typename S, int D, int N>
inline void fixed_predict(const KalmanParams<S>& p, KfFixed<S, N>& f, S dt) {
  // c[k] = dt^k / k!, F_ij = c[j - i] on the integrator states
  S c[D];
  c[0] = S(1);
  for (int k = 1; k < D; ++k) c[k] = c[k - 1] * dt / S(k);
  for (int i = 0; i < D; ++i) {
    S acc = f.x[i];
    for (int j = i + 1; j < D; ++j) acc += c[j - i] * f.x[j];
    f.x[i] = acc;
  }
  if (p.mode != KalmanGainMode::kTimeVarying) return;
  S FP[N][N];  // F P
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) {
      S acc = f.P[i][j];
      if (i < D)
        for (int k = i + 1; k < D; ++k) acc += c[k - i] * f.P[k][j];
      FP[i][j] = acc;
    }
  constexpr int kFact[] = {1, 1, 2, 6, 24};
  S dtp[2 * D];  // dt^k
  dtp[0] = S(1);
  for (int k = 1; k < 2 * D; ++k) dtp[k] = dtp[k - 1] * dt;
  const S q = p.process_noise;
  for (int i = 0; i < N; ++i)
    for (int j = i; j < N; ++j) {
      S acc = FP[i][j];  // (F P F')_ij = sum_k FP_ik F_jk
      if (j < D)
        for (int k = j + 1; k < D; ++k) acc += FP[i][k] * c[k - j];
      if (i < D && j < D) {
        const int pw = 2 * D - 1 - i - j;
        acc += q * dtp[pw] / (S(kFact[D - 1 - i]) * S(kFact[D - 1 - j]) * S(pw));
      } else if (i == D && j == D) {
        acc += p.bias_process_noise * dt;
      }
      f.P[i][j] = f.P[j][i] = acc;
    }
}

// The Kalman update with the accepted channels `mask` (bit i = channel i), exactly, as sequential
// scalar updates on the decorrelated accepted measurements (the file comment). Each scalar update
// uses the Joseph form written out for one measurement row h with noise variance r and innovation
// variance s = h P h' + r, gain k = P h' / s:
//     P <- (I - k h) P (I - k h)' + r k k' = P - k (P h')' - (P h') k' + s k k'
// computed on the upper triangle and mirrored. Returns false when an innovation variance is not
// positive (the caller resets).
template <typename S, int D, int N>
inline bool fixed_sequential_update(const KalmanParams<S>& p, KfFixed<S, N>& f, const S* z, unsigned mask) {
  constexpr bool kBias = N == D + 1;
  S ht[D][N];  // decorrelated rows of the accepted channels processed so far
  S zt[D];     // their decorrelated measurements
  S dd[D];     // their noise variances (D of the LDL')
  S L[D][D];   // the LDL' factor of R_AA (rows and columns of accepted channels)
  for (int k = 0; k < D; ++k) {
    if (!(mask & (1u << k))) continue;
    S h[N];
    for (int c = 0; c < N; ++c) h[c] = c == k ? S(1) : S(0);
    if (kBias && k == 1) h[D] = S(1);
    S zk = z[k], dk = p.R(k, k);
    for (int j = 0; j < k; ++j) {
      if (!(mask & (1u << j))) continue;
      S l = p.R(k, j);
      for (int m = 0; m < j; ++m)
        if (mask & (1u << m)) l -= L[k][m] * L[j][m] * dd[m];
      l /= dd[j];
      L[k][j] = l;
      dk -= l * l * dd[j];
      zk -= l * zt[j];
      for (int c = 0; c < N; ++c) h[c] -= l * ht[j][c];
    }
    for (int c = 0; c < N; ++c) ht[k][c] = h[c];
    zt[k] = zk;
    dd[k] = dk;
    // scalar update with (h, zk, dk)
    S ph[N];
    for (int i = 0; i < N; ++i) {
      S acc = f.P[i][0] * h[0];
      for (int c = 1; c < N; ++c) acc += f.P[i][c] * h[c];
      ph[i] = acc;
    }
    S s = dk;
    for (int c = 0; c < N; ++c) s += h[c] * ph[c];
    if (!(s > S(0))) return false;
    S e = zk;
    for (int c = 0; c < N; ++c) e -= h[c] * f.x[c];
    const S inv = S(1) / s;
    S kg[N];
    for (int i = 0; i < N; ++i) kg[i] = ph[i] * inv;
    for (int i = 0; i < N; ++i) f.x[i] += kg[i] * e;
    for (int i = 0; i < N; ++i)
      for (int j = i; j < N; ++j) f.P[i][j] = f.P[j][i] = f.P[i][j] - kg[i] * ph[j] - ph[i] * kg[j] + s * kg[i] * kg[j];
  }
  return true;
}

template <typename S, int N>
inline bool fixed_all_finite(const KfFixed<S, N>& f) {
  bool ok = true;
  for (int i = 0; i < N; ++i) {
    ok = ok && is_finite(f.x[i]);
    for (int j = 0; j < N; ++j) ok = ok && is_finite(f.P[i][j]);
  }
  return ok;
}

/// One predict + update on the fixed-size arrays (the state must be initialised, of size N).
template <typename S, int D, int N>
[[nodiscard]] std::uint32_t kalman_step_fixed(const KalmanParams<S>& p, KalmanState<S>& s, const S* z, S dt) {
  static_assert(N == D || N == D + 1, "state: the integrator chain, optionally + the velocity offset");
  constexpr bool kBias = N == D + 1;
  const bool tv = p.mode == KalmanGainMode::kTimeVarying;
  KfFixed<S, N> f;
  f.load(s);
  fixed_predict<S, D, N>(p, f, dt);
  // marginal innovations and their variances (S = H P H' + R, its diagonal)
  S y[D], sd[D];
  for (int i = 0; i < D; ++i) y[i] = z[i] - f.x[i];
  if (kBias) y[1] -= f.x[N - 1];
  if (tv) {
    for (int i = 0; i < D; ++i) sd[i] = f.P[i][i] + p.R(i, i);
    if (kBias) sd[1] = ((f.P[1][1] + f.P[N - 1][1]) + (f.P[1][N - 1] + f.P[N - 1][N - 1])) + p.R(1, 1);
  } else {
    for (int i = 0; i < D; ++i) sd[i] = p.S_inf_diag[i];
  }
  unsigned mask = 0;
  bool cov_ok = true;
  for (int i = 0; i < D; ++i) {
    cov_ok = cov_ok && sd[i] > S(0);
    if (y[i] * y[i] <= p.gate_chi2 * sd[i]) mask |= 1u << i;
  }
  bool ok = cov_ok;
  if (ok && mask != 0) {
    if (tv) {
      ok = fixed_sequential_update<S, D, N>(p, f, z, mask);
    } else {
      const S (&K)[kMaxKalmanState][kMaxKalmanOrder] = p.K_gate[mask];
      S Ky[N];
      for (int i = 0; i < N; ++i) {
        S acc = S(0);
        for (int k = 0; k < D; ++k)
          if (mask & (1u << k)) acc += K[i][k] * y[k];
        Ky[i] = acc;
      }
      for (int i = 0; i < N; ++i) f.x[i] += Ky[i];
    }
  }
  if (!ok) {
    kalman_reset(p, s, z, D);
    return kFaultFilterReset | kalman_bound(p, s);
  }
  std::uint32_t faults = 0;
  const bool finite = fixed_all_finite<S, N>(f);
  f.store_x(s);
  if (tv) f.store_P(s);
  if (mask != (1u << D) - 1u) faults |= kFaultInnovationGated;
  if (mask & 1u) {
    s.consecutive_gated = 0;
  } else if (++s.consecutive_gated >= p.max_consecutive_gated) {
    kalman_restart_angle(p, s, z[0]);
    faults |= kFaultFilterReset;
  }
  if (!finite || !(is_finite(s.x(0)) && is_finite(s.P(0, 0)))) {
    kalman_reset(p, s, z, D);
    faults |= kFaultFilterReset | kFaultNonFiniteOutput;
  }
  return faults | kalman_bound(p, s);
}

template <typename S, int D, int N>
inline void kalman_predict_fixed(const KalmanParams<S>& p, KalmanState<S>& s, S dt) {
  KfFixed<S, N> f;
  f.load(s);
  fixed_predict<S, D, N>(p, f, dt);
  f.store_x(s);
  if (p.mode == KalmanGainMode::kTimeVarying) f.store_P(s);
}

}  // namespace detail

/// Predict only (no measurement). dt in s, >= 0. Fixed-size path for the configured order (the
/// result of kalman_predict_generic). A state that does not match the configuration (not
/// initialised) has nothing to predict and is left alone.
template <typename S>
void kalman_predict(const KalmanParams<S>& p, KalmanState<S>& s, S dt) {
  const int n = p.states();
  if (s.x.size() != n || s.P.rows() != n || s.P.cols() != n) return;
  if (p.order == 2) {
    if (p.velocity_bias)
      detail::kalman_predict_fixed<S, 2, 3>(p, s, dt);
    else
      detail::kalman_predict_fixed<S, 2, 2>(p, s, dt);
  } else if (p.order == 3) {
    if (p.velocity_bias)
      detail::kalman_predict_fixed<S, 3, 4>(p, s, dt);
    else
      detail::kalman_predict_fixed<S, 3, 3>(p, s, dt);
  }
}

/// One predict + update. Returns the fault bits raised (gated innovation, reset, non-finite, state
/// bounded). Fixed-size path for the configured order (the result of kalman_step_generic). A
/// measurement whose size is not the configured order (2 or 3), or a state whose size does not match,
/// resets the filter to the measurement's first entries, zero-padded, with kFaultFilterReset. The
/// measurement is the nz (0..kMaxKalmanOrder) entries at z.
template <typename S>
[[nodiscard]] std::uint32_t kalman_step(const KalmanParams<S>& p, KalmanState<S>& s, const S* z, Eigen::Index nz, S dt) {
  const Eigen::Index d = p.order;
  if (nz != d || (d != 2 && d != 3)) {
    S zz[kMaxKalmanOrder] = {};
    const Eigen::Index nzz = d < 1 ? 1 : (d > kMaxKalmanOrder ? kMaxKalmanOrder : d);
    for (Eigen::Index i = 0; i < nzz && i < nz; ++i) zz[i] = z[i];
    kalman_reset(p, s, zz, nzz);
    return kFaultFilterReset | kalman_bound(p, s);
  }
  if (!s.initialised) {
    kalman_reset(p, s, z, d);
    return kalman_bound(p, s);
  }
  const int n = p.states();
  if (s.x.size() != n || s.P.rows() != n || s.P.cols() != n) {  // a corrupted state
    kalman_reset(p, s, z, d);
    return kFaultFilterReset | kalman_bound(p, s);
  }
  if (d == 2)
    return p.velocity_bias ? detail::kalman_step_fixed<S, 2, 3>(p, s, z, dt) : detail::kalman_step_fixed<S, 2, 2>(p, s, z, dt);
  return p.velocity_bias ? detail::kalman_step_fixed<S, 3, 4>(p, s, z, dt) : detail::kalman_step_fixed<S, 3, 3>(p, s, z, dt);
}

/// kalman_step() with the measurement as a vector.
template <typename S>
[[nodiscard]] std::uint32_t kalman_step(const KalmanParams<S>& p, KalmanState<S>& s, const KfVec<S>& z, S dt) {
  return kalman_step(p, s, z.data(), z.size(), dt);
}

}  // namespace tandem
