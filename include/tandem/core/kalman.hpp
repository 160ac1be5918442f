// Kalman filter for one joint on an integrator-chain model (paper 1, Sec. II-A: "designed based on
// the model of a double integrator, and noise covariance matrices are obtained from the regression
// error of angle and angular velocity").
//
// State x = (angle, velocity) for order 2 (double integrator, white-noise acceleration), or
// (angle, velocity, acceleration) for order 3 (white-noise jerk), when the mapping also estimates
// accelerations. Measurement z = x + v with v ~ N(0, R): the regressed angle and velocity (and
// acceleration). Continuous white noise of spectral density q on the highest derivative, discretised
// exactly with the sample's dt:
//     F_ij = dt^(j-i) / (j-i)!                         (j >= i)
//     Q_ij = q dt^(2d-1-i-j) / ((d-1-i)! (d-1-j)! (2d-1-i-j))
// Hygiene (PX4-style): no explicit inverse (Cholesky solves), Joseph-form update, P symmetrised,
// innovations gated by their Mahalanobis distance, reset after a run of rejected innovations.
#pragma once

#include <Eigen/Core>

#include "tandem/core/types.hpp"

namespace tandem {

inline constexpr int kMaxKalmanOrder = 3;

template <typename S>
using KfMat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxKalmanOrder, kMaxKalmanOrder>;
template <typename S>
using KfVec = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kMaxKalmanOrder, 1>;

enum class KalmanGainMode : std::uint8_t {
  kTimeVarying = 0,  ///< full covariance propagation with each sample's dt
  kSteadyState = 1,  ///< constant gain from the discrete algebraic Riccati equation at the nominal dt
};

/// Default chi-square gates (99.9 %) for 2 and 3 degrees of freedom.
template <typename S>
constexpr S default_gate_chi2(int order) {
  return order == 3 ? S(16.266) : S(13.816);
}

template <typename S>
struct KalmanParams {
  int order = 2;                 ///< 2: (angle, velocity); 3: (angle, velocity, acceleration)
  S process_noise = S(0);        ///< q, spectral density of the highest derivative's white noise (SI)
  KfMat<S> R;                    ///< measurement noise covariance (SI), order x order, SPD
  KalmanGainMode mode = KalmanGainMode::kTimeVarying;
  S nominal_dt = S(0.001);       ///< s, used for the steady-state gain and the first sample
  S gate_chi2 = S(13.816);       ///< innovation gate (squared Mahalanobis distance); +inf disables
  int max_consecutive_gated = 50;  ///< after this many rejections in a row the filter resets to z

  // Derived at configure() (steady-state mode only):
  KfMat<S> P_inf;                ///< a-priori steady-state covariance
  KfMat<S> K_inf;                ///< steady-state gain
  KfMat<S> S_inf_llt_L;          ///< Cholesky factor of the steady-state innovation covariance
};

template <typename S>
struct KalmanState {
  KfVec<S> x;
  KfMat<S> P;
  bool initialised = false;
  int consecutive_gated = 0;
};

/// Cholesky factorisation A = L L' of a small (<= 3x3) symmetric positive definite matrix, with
/// vector and column-wise solves. Written out instead of Eigen::LLT because Eigen's dynamic-size LLT
/// links a blocked code path that can fall back to the heap; this one provably never allocates.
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

/// Validates and derives the steady-state quantities. Not real-time (iterates the Riccati equation).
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

  // Steady state of the a-priori covariance: P = F (P - P (P+R)^-1 P) F' + Q, iterated (the Riccati
  // recursion converges for this observable, controllable pair). Computed in double whatever S is
  // (configure time only), so a float build gets the same gain to float precision.
  const int d = p.order;
  using Md = KfMat<double>;
  const Md F = integrator_transition<double>(d, double(p.nominal_dt));
  const Md Q = integrator_process_noise<double>(d, double(p.process_noise), double(p.nominal_dt));
  const Md R = p.R.template cast<double>();
  const Md I = Md::Identity(d, d);
  Md P = R;
  bool converged = false;
  for (int it = 0; it < 1000000; ++it) {
    const SmallCholesky<double> s_llt(P + R);
    if (!s_llt.ok) return Status::fail("kalman: Riccati iteration lost positive definiteness");
    const Md K = s_llt.solve(P).transpose();  // K = P (P+R)^-1 (P, P+R symmetric)
    const Md Pp = (I - K) * P * (I - K).transpose() + K * R * K.transpose();
    Md Pn = F * Pp * F.transpose() + Q;
    Pn = (0.5 * (Pn + Pn.transpose())).eval();
    const double change = (Pn - P).cwiseAbs().maxCoeff();
    const double scale = Pn.cwiseAbs().maxCoeff();
    P = Pn;
    if (!(scale > 0.0) || !P.allFinite()) return Status::fail("kalman: Riccati iteration diverged");
    if (change <= 1e-14 * scale) {
      converged = true;
      break;
    }
  }
  if (!converged) return Status::fail("kalman: Riccati iteration did not converge");
  const SmallCholesky<double> s_llt(P + R);
  if (!s_llt.ok) return Status::fail("kalman: steady-state innovation covariance not positive definite");
  p.P_inf = P.template cast<S>();
  p.K_inf = s_llt.solve(P).transpose().template cast<S>();
  p.S_inf_llt_L = s_llt.L.template cast<S>();
  return Status::success();
}

template <typename S>
void kalman_reset(const KalmanParams<S>& p, KalmanState<S>& s, const KfVec<S>& z) {
  s.x = z;
  s.P = p.R;
  s.initialised = true;
  s.consecutive_gated = 0;
}

/// Predict only (no measurement): used while inputs are invalid. dt in s, >= 0.
template <typename S>
void kalman_predict(const KalmanParams<S>& p, KalmanState<S>& s, S dt) {
  const KfMat<S> F = integrator_transition<S>(p.order, dt);
  s.x = F * s.x;
  if (p.mode == KalmanGainMode::kTimeVarying) {
    s.P = F * s.P * F.transpose() + integrator_process_noise<S>(p.order, p.process_noise, dt);
    s.P = (S(0.5) * (s.P + s.P.transpose())).eval();
  }
}

/// One predict + update. Returns the fault bits raised (gated innovation, reset, non-finite).
template <typename S>
[[nodiscard]] std::uint32_t kalman_step(const KalmanParams<S>& p, KalmanState<S>& s, const KfVec<S>& z, S dt) {
  std::uint32_t faults = 0;
  if (!s.initialised) {
    kalman_reset(p, s, z);
    return faults;
  }
  kalman_predict(p, s, dt);
  const KfVec<S> y = z - s.x;
  const int d = p.order;
  S d2;
  if (p.mode == KalmanGainMode::kTimeVarying) {
    const KfMat<S> Sm = s.P + p.R;
    const SmallCholesky<S> llt(Sm);
    if (!llt.ok) {
      kalman_reset(p, s, z);
      return kFaultFilterReset;
    }
    d2 = y.dot(llt.solve(y));
    if (d2 <= p.gate_chi2) {
      const KfMat<S> K = llt.solve(s.P).transpose();
      const KfMat<S> IK = KfMat<S>::Identity(d, d) - K;
      s.x += K * y;
      s.P = IK * s.P * IK.transpose() + K * p.R * K.transpose();
      s.P = (S(0.5) * (s.P + s.P.transpose())).eval();
    }
  } else {
    d2 = SmallCholesky<S>::forward(p.S_inf_llt_L, y).squaredNorm();
    if (d2 <= p.gate_chi2) s.x += p.K_inf * y;
  }
  if (!(d2 <= p.gate_chi2)) {  // also catches a NaN distance
    faults |= kFaultInnovationGated;
    if (++s.consecutive_gated >= p.max_consecutive_gated) {
      kalman_reset(p, s, z);
      faults |= kFaultFilterReset;
    }
  } else {
    s.consecutive_gated = 0;
  }
  if (!s.x.allFinite() || !s.P.allFinite()) {
    kalman_reset(p, s, z);
    faults |= kFaultFilterReset | kFaultNonFiniteOutput;
  }
  return faults;
}

}  // namespace tandem
