#include "tandem/fit/phase_fit.hpp"

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tandem::fit {

namespace {

void basis_row(double p, int harmonics, double* row) {
  double c[kPhaseMaxHarmonics + 1], s[kPhaseMaxHarmonics + 1];
  phase_basis(p, harmonics, c, s);
  row[0] = 1;
  for (int h = 1; h <= harmonics; ++h) {
    row[2 * h - 1] = c[h];
    row[2 * h] = s[h];
  }
}

void check_harmonics(int harmonics, const char* what) {
  if (harmonics < 0 || harmonics > kPhaseMaxHarmonics)
    throw std::invalid_argument(std::string(what) + ": harmonics must be 0.." + std::to_string(kPhaseMaxHarmonics) +
                                ", got " + std::to_string(harmonics));
}

void check_finite(const std::vector<double>& v, const char* what, const char* name) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i]))
      throw std::invalid_argument(std::string(what) + ": " + name + "[" + std::to_string(i) + "] is not finite");
}

// Solves (A^T A + ridge n D) c = A^T b from the accumulated normal equations; D is the identity except
// at the `unpenalised` indices (0 there).
Eigen::VectorXd solve_normal(Eigen::MatrixXd G, const Eigen::VectorXd& rhs, double ridge, std::size_t n,
                             const std::vector<int>& unpenalised, const char* what) {
  if (ridge < 0 || !std::isfinite(ridge)) throw std::invalid_argument(std::string(what) + ": ridge must be >= 0");
  for (Eigen::Index i = 0; i < G.rows(); ++i) {
    bool pen = true;
    for (int u : unpenalised) pen = pen && u != i;
    if (pen) G(i, i) += ridge * static_cast<double>(n);
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(G);
  const Eigen::VectorXd d = ldlt.vectorD();
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive() || !(d.minCoeff() > 1e-12 * d.cwiseAbs().maxCoeff()))
    throw std::invalid_argument(std::string(what) + ": the samples do not determine the coefficients (too few phases)");
  const Eigen::VectorXd c = ldlt.solve(rhs);
  if (!c.allFinite()) throw std::invalid_argument(std::string(what) + ": the solve gave non-finite coefficients");
  return c;
}

}  // namespace

PhaseFourier<double> fit_phase_fourier(const std::vector<double>& p, const std::vector<double>& y, int harmonics,
                                       double ridge) {
  const char* what = "fit_phase_fourier";
  check_harmonics(harmonics, what);
  if (p.size() != y.size()) throw std::invalid_argument("fit_phase_fourier: phase and value counts differ");
  const int m = 2 * harmonics + 1;
  if (p.size() < static_cast<std::size_t>(m))
    throw std::invalid_argument("fit_phase_fourier: " + std::to_string(p.size()) + " samples for " + std::to_string(m) +
                                " coefficients");
  check_finite(p, what, "phase");
  check_finite(y, what, "value");
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(m, m);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(m);
  Eigen::VectorXd row(m);
  for (std::size_t i = 0; i < p.size(); ++i) {
    basis_row(p[i], harmonics, row.data());
    G.selfadjointView<Eigen::Lower>().rankUpdate(row);
    rhs += y[i] * row;
  }
  G = G.selfadjointView<Eigen::Lower>();
  const Eigen::VectorXd c = solve_normal(G, rhs, ridge, p.size(), {0}, what);
  PhaseFourier<double> f;
  f.harmonics = harmonics;
  for (int i = 0; i < m; ++i) f.coef[i] = c(i);
  return f;
}

std::array<PhaseFourier<double>, kPhaseKneeTerms> fit_phase_knee(const std::vector<double>& p,
                                                                 const std::vector<double>& x,
                                                                 const std::vector<double>& y,
                                                                 const std::vector<double>& knee, int harmonics,
                                                                 double ridge) {
  const char* what = "fit_phase_knee";
  check_harmonics(harmonics, what);
  const std::size_t n = p.size();
  if (x.size() != n || y.size() != n || knee.size() != n)
    throw std::invalid_argument("fit_phase_knee: phase, x, y and knee counts differ");
  const int m = 2 * harmonics + 1, mt = kPhaseKneeTerms * m;
  if (n < static_cast<std::size_t>(mt))
    throw std::invalid_argument("fit_phase_knee: " + std::to_string(n) + " samples for " + std::to_string(mt) +
                                " coefficients");
  check_finite(p, what, "phase");
  check_finite(x, what, "x");
  check_finite(y, what, "y");
  check_finite(knee, what, "knee");
  Eigen::MatrixXd G = Eigen::MatrixXd::Zero(mt, mt);
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(mt);
  Eigen::VectorXd b(m), row(mt);
  for (std::size_t i = 0; i < n; ++i) {
    basis_row(p[i], harmonics, b.data());
    row.segment(0, m) = b;
    row.segment(m, m) = x[i] * b;
    row.segment(2 * m, m) = y[i] * b;
    G.selfadjointView<Eigen::Lower>().rankUpdate(row);
    rhs += knee[i] * row;
  }
  G = G.selfadjointView<Eigen::Lower>();
  const Eigen::VectorXd c = solve_normal(G, rhs, ridge, n, {0}, what);
  std::array<PhaseFourier<double>, kPhaseKneeTerms> out;
  for (int j = 0; j < kPhaseKneeTerms; ++j) {
    out[static_cast<std::size_t>(j)].harmonics = harmonics;
    for (int i = 0; i < m; ++i) out[static_cast<std::size_t>(j)].coef[i] = c(j * m + i);
  }
  return out;
}

std::vector<double> phase_from_heel_strikes(const std::vector<double>& t, const std::vector<double>& hs) {
  for (std::size_t k = 1; k < hs.size(); ++k)
    if (!(hs[k] > hs[k - 1])) throw std::invalid_argument("phase_from_heel_strikes: heel strikes must increase");
  std::vector<double> out(t.size(), -1.0);
  std::size_t k = 0;
  for (std::size_t i = 0; i < t.size(); ++i) {
    while (k + 1 < hs.size() && t[i] >= hs[k + 1]) ++k;
    if (k + 1 < hs.size() && t[i] >= hs[k]) out[i] = (t[i] - hs[k]) / (hs[k + 1] - hs[k]);
  }
  return out;
}

double wrap_phase(double x) { return x - std::floor(x + 0.5); }

double circular_mean(const std::vector<double>& phases) {
  if (phases.empty()) throw std::invalid_argument("circular_mean: no phases");
  double c = 0, s = 0;
  for (double p : phases) {
    c += std::cos(2 * kPi<double> * p);
    s += std::sin(2 * kPi<double> * p);
  }
  const double m = std::atan2(s, c) / (2 * kPi<double>);
  return m - std::floor(m);
}

}  // namespace tandem::fit
