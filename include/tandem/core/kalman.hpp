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
// Hygiene (PX4-style): no explicit inverse (Cholesky / LDL' solves), Joseph-form update, P symmetrised,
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

/// kalman_reset() from the n (1..kMaxKalmanOrder) entries at z.
template <typename S>
void kalman_reset(const KalmanParams<S>& p, KalmanState<S>& s, const S* z, Eigen::Index n) {
  s.x.resize(n);
  for (Eigen::Index i = 0; i < n; ++i) s.x(i) = z[i];
  s.P = p.R;
  s.initialised = true;
  s.consecutive_gated = 0;
}

/// Reference implementation of kalman_predict() on the generic (max-size, dynamic) matrices. Same
/// results as kalman_predict() (tests/core/kalman_fast_path_test.cpp: KalmanFastPath*); kept as the
/// definition the fixed-size path is checked against.
template <typename S>
void kalman_predict_generic(const KalmanParams<S>& p, KalmanState<S>& s, S dt) {
  const KfMat<S> F = integrator_transition<S>(p.order, dt);
  s.x = F * s.x;
  if (p.mode == KalmanGainMode::kTimeVarying) {
    s.P = F * s.P * F.transpose() + integrator_process_noise<S>(p.order, p.process_noise, dt);
    s.P = (S(0.5) * (s.P + s.P.transpose())).eval();
  }
}

/// Reference implementation of kalman_step() on the generic (max-size, dynamic) matrices (see
/// kalman_predict_generic).
template <typename S>
[[nodiscard]] std::uint32_t kalman_step_generic(const KalmanParams<S>& p, KalmanState<S>& s, const KfVec<S>& z, S dt) {
  std::uint32_t faults = 0;
  if (!s.initialised) {
    kalman_reset(p, s, z);
    return faults;
  }
  kalman_predict_generic(p, s, dt);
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

namespace detail {

// Fixed-size kernels for a compile-time order D (2 or 3): the filter's vectors and matrices as
// plain arrays, loops of constant trip count that the compiler unrolls (no dynamic-size Eigen
// kernels, no max-size temporaries). Same algorithm and the same sums in the same order as the
// generic reference (kalman_*_generic: Eigen's coefficient-based small products sum over
// k = 0..D-1). The one difference: the innovation covariance is factorised square-root free
// (LDL', fixed_ldl) instead of by SmallCholesky, with the same positive-definiteness test; the
// solves agree up to rounding (tests/core/kalman_fast_path_test.cpp: KalmanFastPath* checks the two paths
// against each other over a recorded gait trial).
template <typename S, int D>
struct KfFixed {
  S x[D];
  S P[D][D];
  void load(const KalmanState<S>& s) {
    for (int i = 0; i < D; ++i) {
      x[i] = s.x(i);
      for (int j = 0; j < D; ++j) P[i][j] = s.P(i, j);
    }
  }
  void store_x(KalmanState<S>& s) const {
    for (int i = 0; i < D; ++i) s.x(i) = x[i];
  }
  void store_P(KalmanState<S>& s) const {
    for (int i = 0; i < D; ++i)
      for (int j = 0; j < D; ++j) s.P(i, j) = P[i][j];
  }
};

template <typename S, int D>
inline void fixed_product(const S (&A)[D][D], const S (&B)[D][D], S (&C)[D][D]) {
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) {
      S acc = A[i][0] * B[0][j];
      for (int k = 1; k < D; ++k) acc += A[i][k] * B[k][j];
      C[i][j] = acc;
    }
}
// C = A * B'
template <typename S, int D>
inline void fixed_product_bt(const S (&A)[D][D], const S (&B)[D][D], S (&C)[D][D]) {
  for (int i = 0; i < D; ++i)
    for (int j = 0; j < D; ++j) {
      S acc = A[i][0] * B[j][0];
      for (int k = 1; k < D; ++k) acc += A[i][k] * B[j][k];
      C[i][j] = acc;
    }
}
template <typename S, int D>
inline void fixed_symmetrise(S (&P)[D][D]) {
  for (int i = 0; i < D; ++i)
    for (int j = i + 1; j < D; ++j) P[i][j] = P[j][i] = S(0.5) * (P[i][j] + P[j][i]);
  for (int i = 0; i < D; ++i) P[i][i] = S(0.5) * (P[i][i] + P[i][i]);
}

// integrator_transition + integrator_process_noise for order D, same arithmetic.
template <typename S, int D>
inline void fixed_transition(S dt, S (&F)[D][D]) {
  for (int i = 0; i < D; ++i) {
    for (int j = 0; j < D; ++j) F[i][j] = i == j ? S(1) : S(0);
    S term = S(1);
    for (int j = i + 1; j < D; ++j) {
      term = term * dt / S(j - i);
      F[i][j] = term;
    }
  }
}
template <typename S, int D>
inline void fixed_process_noise(S q, S dt, S (&Q)[D][D]) {
  constexpr int kFact[] = {1, 1, 2, 6, 24};
  S dtp[2 * D];  // dt^k by repeated multiplication, as in integrator_process_noise
  dtp[0] = S(1);
  for (int k = 1; k < 2 * D; ++k) dtp[k] = dtp[k - 1] * dt;
  for (int i = 0; i < D; ++i)
    for (int j = i; j < D; ++j) {
      const int pw = 2 * D - 1 - i - j;
      Q[i][j] = Q[j][i] = q * dtp[pw] / (S(kFact[D - 1 - i]) * S(kFact[D - 1 - j]) * S(pw));
    }
}

template <typename S, int D>
inline void fixed_predict(const KalmanParams<S>& p, KfFixed<S, D>& f, S dt) {
  S F[D][D];
  fixed_transition<S, D>(dt, F);
  S xn[D];
  for (int i = 0; i < D; ++i) {
    S acc = F[i][0] * f.x[0];
    for (int k = 1; k < D; ++k) acc += F[i][k] * f.x[k];
    xn[i] = acc;
  }
  for (int i = 0; i < D; ++i) f.x[i] = xn[i];
  if (p.mode == KalmanGainMode::kTimeVarying) {
    S FP[D][D], FPF[D][D], Q[D][D];
    fixed_product<S, D>(F, f.P, FP);
    fixed_product_bt<S, D>(FP, F, FPF);
    fixed_process_noise<S, D>(p.process_noise, dt, Q);
    for (int i = 0; i < D; ++i)
      for (int j = 0; j < D; ++j) f.P[i][j] = FPF[i][j] + Q[i][j];
    fixed_symmetrise<S, D>(f.P);
  }
}

// Square-root-free Cholesky (LDL') A = L diag(d) L' with a unit lower-triangular L and the
// reciprocals dinv[j] = 1 / d[j] (= 1 / l_jj^2 of the Cholesky factor l). Positive definite iff
// every d[j] > 0, the same test as SmallCholesky's. Shorter dependency chain than Cholesky (no
// square roots, one division per pivot); the solves equal SmallCholesky's up to rounding.
template <typename S, int D>
inline bool fixed_ldl(const S (&A)[D][D], S (&L)[D][D], S (&dinv)[D]) {
  S dd[D];
  for (int j = 0; j < D; ++j) {
    S d = A[j][j];
    for (int k = 0; k < j; ++k) d -= L[j][k] * (L[j][k] * dd[k]);
    if (!(d > S(0))) return false;
    dd[j] = d;
    dinv[j] = S(1) / d;
    L[j][j] = S(1);
    for (int i = j + 1; i < D; ++i) {
      S v = A[i][j];
      for (int k = 0; k < j; ++k) v -= L[i][k] * (L[j][k] * dd[k]);
      L[i][j] = v * dinv[j];
    }
  }
  return true;
}
// x = A^-1 b = L'^-1 diag(dinv) L^-1 b
template <typename S, int D>
inline void fixed_ldl_solve(const S (&L)[D][D], const S (&dinv)[D], const S (&b)[D], S (&x)[D]) {
  for (int i = 0; i < D; ++i) {
    S v = b[i];
    for (int k = 0; k < i; ++k) v -= L[i][k] * x[k];
    x[i] = v;
  }
  for (int i = 0; i < D; ++i) x[i] *= dinv[i];
  for (int i = D - 1; i >= 0; --i) {
    S v = x[i];
    for (int k = i + 1; k < D; ++k) v -= L[k][i] * x[k];
    x[i] = v;
  }
}
// w = L^-1 b for a general lower-triangular L (the steady-state innovation factor)
template <typename S, int D>
inline void fixed_forward(const S (&L)[D][D], const S (&inv)[D], const S (&b)[D], S (&w)[D]) {
  for (int i = 0; i < D; ++i) {
    S v = b[i];
    for (int k = 0; k < i; ++k) v -= L[i][k] * w[k];
    w[i] = v * inv[i];
  }
}

template <typename S, int D>
inline bool fixed_all_finite(const KfFixed<S, D>& f) {
  bool ok = true;
  for (int i = 0; i < D; ++i) {
    ok = ok && is_finite(f.x[i]);
    for (int j = 0; j < D; ++j) ok = ok && is_finite(f.P[i][j]);
  }
  return ok;
}

// Order 2, time-varying gain: fixed_predict + the update of kalman_step_fixed<S, 2> written out on
// named scalars: the same operations in the same order (the constant entries of F kept as operands,
// as the unrolled loops have them), so bit-identical results (tests/core/kalman_fast_path_test.cpp:
// KalmanFastPath.Order2NamedScalarsEqualTheLoopKernelBitForBit). Why: with the loop kernel's arrays
// GCC keeps the covariance in stack slots that it writes as scalars and reads back as vectors
// (store-to-load forwarding stalls on the filter's step-to-step dependency chain); here it stays in
// registers (replay: CLME about 1.5x faster, docs/replay.md). Returns false when the innovation
// covariance is not positive definite (x and P then hold the prediction; the caller resets).
template <typename S>
inline bool order2_time_varying_update(const KalmanParams<S>& p, S (&x)[2], S (&P)[2][2], const S* z, S dt, S& d2) {
  const S F00 = S(1), F01 = S(1) * dt / S(1), F10 = S(0), F11 = S(1);
  const S x0 = F00 * x[0] + F01 * x[1], x1 = F10 * x[0] + F11 * x[1];
  const S FP00 = F00 * P[0][0] + F01 * P[1][0], FP01 = F00 * P[0][1] + F01 * P[1][1];
  const S FP10 = F10 * P[0][0] + F11 * P[1][0], FP11 = F10 * P[0][1] + F11 * P[1][1];
  const S q = p.process_noise, dt1 = S(1) * dt, dt2 = dt1 * dt, dt3 = dt2 * dt;
  const S Q00 = q * dt3 / (S(1) * S(1) * S(3)), Q01 = q * dt2 / (S(1) * S(1) * S(2)), Q11 = q * dt1 / (S(1) * S(1) * S(1));
  S a00 = (FP00 * F00 + FP01 * F01) + Q00, a01 = (FP00 * F10 + FP01 * F11) + Q01;
  S a10 = (FP10 * F00 + FP11 * F01) + Q01, a11 = (FP10 * F10 + FP11 * F11) + Q11;
  a01 = a10 = S(0.5) * (a01 + a10);
  a00 = S(0.5) * (a00 + a00);
  a11 = S(0.5) * (a11 + a11);
  x[0] = x0;
  x[1] = x1;
  P[0][0] = a00;
  P[0][1] = a01;
  P[1][0] = a10;
  P[1][1] = a11;
  const S y0 = z[0] - x0, y1 = z[1] - x1;
  const S R00 = p.R(0, 0), R01 = p.R(0, 1), R10 = p.R(1, 0), R11 = p.R(1, 1);
  const S s00 = a00 + R00, s10 = a10 + R10, s11 = a11 + R11;
  // LDL' of the innovation covariance (fixed_ldl)
  const S e0 = s00;
  if (!(e0 > S(0))) return false;
  const S dinv0 = S(1) / e0, L10 = s10 * dinv0;
  const S e1 = s11 - L10 * (L10 * e0);
  if (!(e1 > S(0))) return false;
  const S dinv1 = S(1) / e1;
  auto solve = [&](S b0, S b1, S& r0, S& r1) {  // fixed_ldl_solve
    S v0 = b0, v1 = b1 - L10 * v0;
    v0 *= dinv0;
    v1 *= dinv1;
    r1 = v1;
    r0 = v0 - L10 * v1;
  };
  S w0, w1;
  solve(y0, y1, w0, w1);
  d2 = y0 * w0 + y1 * w1;
  if (d2 <= p.gate_chi2) {
    S K00, K01, K10, K11;
    solve(a00, a10, K00, K01);
    solve(a01, a11, K10, K11);
    const S I00 = S(1) - K00, I01 = S(0) - K01, I10 = S(0) - K10, I11 = S(1) - K11;
    x[0] += K00 * y0 + K01 * y1;
    x[1] += K10 * y0 + K11 * y1;
    const S T00 = I00 * a00 + I01 * a10, T01 = I00 * a01 + I01 * a11;
    const S T10 = I10 * a00 + I11 * a10, T11 = I10 * a01 + I11 * a11;
    const S U00 = K00 * R00 + K01 * R10, U01 = K00 * R01 + K01 * R11;
    const S U10 = K10 * R00 + K11 * R10, U11 = K10 * R01 + K11 * R11;
    S b00 = (T00 * I00 + T01 * I01) + (U00 * K00 + U01 * K01);
    S b01 = (T00 * I10 + T01 * I11) + (U00 * K10 + U01 * K11);
    S b10 = (T10 * I00 + T11 * I01) + (U10 * K00 + U11 * K01);
    S b11 = (T10 * I10 + T11 * I11) + (U10 * K10 + U11 * K11);
    b01 = b10 = S(0.5) * (b01 + b10);
    P[0][0] = S(0.5) * (b00 + b00);
    P[0][1] = b01;
    P[1][0] = b10;
    P[1][1] = S(0.5) * (b11 + b11);
  }
  return true;
}

// Predict + update of kalman_step_fixed on the D x D arrays (loops of constant trip count). d2 is
// the innovation's squared Mahalanobis distance; false when the innovation covariance is not
// positive definite (the caller resets).
template <typename S, int D>
inline bool fixed_update(const KalmanParams<S>& p, KfFixed<S, D>& f, const S* z, S dt, S& d2) {
  fixed_predict<S, D>(p, f, dt);
  S y[D];
  for (int i = 0; i < D; ++i) y[i] = z[i] - f.x[i];
  if (p.mode == KalmanGainMode::kTimeVarying) {
    S R[D][D], Sm[D][D], L[D][D], dinv[D];
    for (int i = 0; i < D; ++i)
      for (int j = 0; j < D; ++j) {
        R[i][j] = p.R(i, j);
        Sm[i][j] = f.P[i][j] + R[i][j];
      }
    if (!fixed_ldl<S, D>(Sm, L, dinv)) return false;
    S w[D];
    fixed_ldl_solve<S, D>(L, dinv, y, w);
    d2 = y[0] * w[0];
    for (int i = 1; i < D; ++i) d2 += y[i] * w[i];
    if (d2 <= p.gate_chi2) {
      // K = (Sm^-1 P)' column by column: column c of Sm^-1 P is row c of K.
      S K[D][D];
      for (int c = 0; c < D; ++c) {
        S col[D], sol[D];
        for (int i = 0; i < D; ++i) col[i] = f.P[i][c];
        fixed_ldl_solve<S, D>(L, dinv, col, sol);
        for (int i = 0; i < D; ++i) K[c][i] = sol[i];
      }
      S IK[D][D];
      for (int i = 0; i < D; ++i)
        for (int j = 0; j < D; ++j) IK[i][j] = (i == j ? S(1) : S(0)) - K[i][j];
      S Ky[D];
      for (int i = 0; i < D; ++i) {
        S acc = K[i][0] * y[0];
        for (int k = 1; k < D; ++k) acc += K[i][k] * y[k];
        Ky[i] = acc;
      }
      for (int i = 0; i < D; ++i) f.x[i] += Ky[i];
      S T1[D][D], T2[D][D], T3[D][D], T4[D][D];
      fixed_product<S, D>(IK, f.P, T1);
      fixed_product_bt<S, D>(T1, IK, T2);
      fixed_product<S, D>(K, R, T3);
      fixed_product_bt<S, D>(T3, K, T4);
      for (int i = 0; i < D; ++i)
        for (int j = 0; j < D; ++j) f.P[i][j] = T2[i][j] + T4[i][j];
      fixed_symmetrise<S, D>(f.P);
    }
  } else {
    S L[D][D], inv[D], w[D];
    for (int i = 0; i < D; ++i) {
      for (int j = 0; j < D; ++j) L[i][j] = p.S_inf_llt_L(i, j);
      inv[i] = S(1) / L[i][i];  // (constant: a compiler may hoist it; the reference divides too)
    }
    fixed_forward<S, D>(L, inv, y, w);
    d2 = w[0] * w[0];
    for (int i = 1; i < D; ++i) d2 += w[i] * w[i];
    if (d2 <= p.gate_chi2) {
      S Ky[D];
      for (int i = 0; i < D; ++i) {
        S acc = p.K_inf(i, 0) * y[0];
        for (int k = 1; k < D; ++k) acc += p.K_inf(i, k) * y[k];
        Ky[i] = acc;
      }
      for (int i = 0; i < D; ++i) f.x[i] += Ky[i];
    }
  }
  return true;
}

/// kNamedOrder2: order 2 with the time-varying gain runs order2_time_varying_update (false: the
/// loop kernel, kept as its reference).
template <typename S, int D, bool kNamedOrder2 = true>
[[nodiscard]] std::uint32_t kalman_step_fixed(const KalmanParams<S>& p, KalmanState<S>& s, const S* z, S dt) {
  std::uint32_t faults = 0;
  KfFixed<S, D> f;
  f.load(s);
  S d2;
  bool ok;
  if constexpr (D == 2 && kNamedOrder2)
    ok = p.mode == KalmanGainMode::kTimeVarying ? order2_time_varying_update<S>(p, f.x, f.P, z, dt, d2)
                                                : fixed_update<S, D>(p, f, z, dt, d2);
  else
    ok = fixed_update<S, D>(p, f, z, dt, d2);
  if (!ok) {
    kalman_reset(p, s, z, D);
    return kFaultFilterReset;
  }
  f.store_x(s);
  if (p.mode == KalmanGainMode::kTimeVarying) f.store_P(s);
  bool was_reset = false;
  if (!(d2 <= p.gate_chi2)) {  // also catches a NaN distance
    faults |= kFaultInnovationGated;
    if (++s.consecutive_gated >= p.max_consecutive_gated) {
      kalman_reset(p, s, z, D);
      faults |= kFaultFilterReset;
      was_reset = true;
    }
  } else {
    s.consecutive_gated = 0;
  }
  // f holds the stored state (f.P = s.P in both modes) unless the filter was just reset
  if (was_reset ? !(s.x.allFinite() && s.P.allFinite()) : !fixed_all_finite<S, D>(f)) {
    kalman_reset(p, s, z, D);
    faults |= kFaultFilterReset | kFaultNonFiniteOutput;
  }
  return faults;
}

}  // namespace detail

/// Predict only (no measurement): used while inputs are invalid. dt in s, >= 0. Fixed-size path
/// for the configured order (the result of kalman_predict_generic). A state that does not match the
/// order (not initialised) has nothing to predict and is left alone.
template <typename S>
void kalman_predict(const KalmanParams<S>& p, KalmanState<S>& s, S dt) {
  if (s.x.size() != p.order || s.P.rows() != p.order || s.P.cols() != p.order) return;
  if (p.order == 2) {
    detail::KfFixed<S, 2> f;
    f.load(s);
    detail::fixed_predict<S, 2>(p, f, dt);
    f.store_x(s);
    if (p.mode == KalmanGainMode::kTimeVarying) f.store_P(s);
  } else if (p.order == 3) {
    detail::KfFixed<S, 3> f;
    f.load(s);
    detail::fixed_predict<S, 3>(p, f, dt);
    f.store_x(s);
    if (p.mode == KalmanGainMode::kTimeVarying) f.store_P(s);
  }
}

/// One predict + update. Returns the fault bits raised (gated innovation, reset, non-finite).
/// Fixed-size path for the configured order (the result of kalman_step_generic). A measurement or
/// a state whose size is not the configured order (2 or 3) resets the filter to the measurement's
/// first entries, zero-padded, with kFaultFilterReset (the generic code's behaviour there was
/// undefined: Eigen dimension mismatch). The measurement is the nz (0..kMaxKalmanOrder) entries at z.
template <typename S>
[[nodiscard]] std::uint32_t kalman_step(const KalmanParams<S>& p, KalmanState<S>& s, const S* z, Eigen::Index nz, S dt) {
  const Eigen::Index d = p.order;
  if (nz != d || (d != 2 && d != 3)) {
    S zz[kMaxKalmanOrder] = {};
    const Eigen::Index nzz = d < 1 ? 1 : (d > kMaxKalmanOrder ? kMaxKalmanOrder : d);
    for (Eigen::Index i = 0; i < nzz && i < nz; ++i) zz[i] = z[i];
    kalman_reset(p, s, zz, nzz);
    return kFaultFilterReset;
  }
  if (!s.initialised) {
    kalman_reset(p, s, z, d);
    return 0;
  }
  if (s.x.size() != d || s.P.rows() != d || s.P.cols() != d) {  // a corrupted state
    kalman_reset(p, s, z, d);
    return kFaultFilterReset;
  }
  if (d == 2) return detail::kalman_step_fixed<S, 2>(p, s, z, dt);
  return detail::kalman_step_fixed<S, 3>(p, s, z, dt);
}

/// kalman_step() with the measurement as a vector.
template <typename S>
[[nodiscard]] std::uint32_t kalman_step(const KalmanParams<S>& p, KalmanState<S>& s, const KfVec<S>& z, S dt) {
  return kalman_step(p, s, z.data(), z.size(), dt);
}

}  // namespace tandem
