// Training math of the phase estimator (fit/phase_fit.hpp): least-squares Fourier series recover
// known coefficients, the three-term knee model recovers known terms, the phase of samples from heel
// strikes and the circular mean against hand values, and malformed input is an error.
#include "tandem/fit/phase_fit.hpp"

#include <cmath>
#include <limits>
#include <random>
#include <stdexcept>

#include "test_util.hpp"

namespace tandem::fit {
namespace {

constexpr double kPiD = 3.14159265358979323846;

double series(const double* c, int h, double p) {
  double v = c[0];
  for (int k = 1; k <= h; ++k) v += c[2 * k - 1] * std::cos(2 * kPiD * k * p) + c[2 * k] * std::sin(2 * kPiD * k * p);
  return v;
}

TEST(PhaseFit, FourierSeriesRecoversKnownCoefficients) {
  const double c[5] = {20.0, -15.0, 7.5, 3.0, -1.25};
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> p, y;
  for (int i = 0; i < 500; ++i) {
    p.push_back(u(rng));
    y.push_back(series(c, 2, p.back()));
  }
  const PhaseFourier<double> f = fit_phase_fourier(p, y, 2);
  ASSERT_EQ(f.harmonics, 2);
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(f.coef[i], c[i], 1e-9) << i;
  // more harmonics than the data: the extra ones come out zero
  const PhaseFourier<double> g = fit_phase_fourier(p, y, 4);
  for (int i = 5; i < 9; ++i) EXPECT_NEAR(g.coef[i], 0.0, 1e-9) << i;
  // a ridge shrinks the non-constant coefficients, not the constant
  const PhaseFourier<double> r = fit_phase_fourier(p, y, 2, 1.0);
  EXPECT_LT(std::abs(r.coef[1]), std::abs(c[1]));
  EXPECT_NEAR(r.coef[0], c[0], 0.5);
}

TEST(PhaseFit, KneeModelRecoversThreeKnownTerms) {
  const double a[3] = {0.5, -0.3, 0.2}, b[3] = {0.9, 0.1, -0.2}, g[3] = {-0.3, 0.4, 0.05};
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(0, 1), w(-0.4, 0.4);
  std::vector<double> p, x, y, q;
  for (int i = 0; i < 800; ++i) {
    p.push_back(u(rng));
    x.push_back(w(rng));
    y.push_back(w(rng));
    q.push_back(series(a, 1, p.back()) + series(b, 1, p.back()) * x.back() + series(g, 1, p.back()) * y.back());
  }
  const auto m = fit_phase_knee(p, x, y, q, 1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(m[0].coef[i], a[i], 1e-9);
    EXPECT_NEAR(m[1].coef[i], b[i], 1e-9);
    EXPECT_NEAR(m[2].coef[i], g[i], 1e-9);
  }
}

TEST(PhaseFit, MalformedInputIsAnError) {
  const std::vector<double> p = {0.1, 0.2, 0.3}, y = {1, 2, 3};
  EXPECT_THROW(fit_phase_fourier(p, {1, 2}, 1), std::invalid_argument);                    // sizes
  EXPECT_THROW(fit_phase_fourier(p, y, 2), std::invalid_argument);                         // 3 samples, 5 unknowns
  EXPECT_THROW(fit_phase_fourier(p, y, 9), std::invalid_argument);                         // harmonics
  EXPECT_THROW(fit_phase_fourier({0.1, std::nan(""), 0.3}, y, 1), std::invalid_argument);  // NaN
  EXPECT_THROW(fit_phase_fourier({0.2, 0.2, 0.2}, y, 1), std::invalid_argument);           // one phase only
  EXPECT_THROW(fit_phase_knee(p, y, y, {1, 2}, 0), std::invalid_argument);
  EXPECT_THROW(phase_from_heel_strikes({0, 1}, {1.0, 0.5}), std::invalid_argument);
  EXPECT_THROW(circular_mean({}), std::invalid_argument);
}

TEST(PhaseFit, PhaseFromHeelStrikesAndCircularMeanByHand) {
  const std::vector<double> t = {0.0, 0.5, 1.0, 1.25, 2.0, 2.9, 3.0, 3.5};
  const std::vector<double> ph = phase_from_heel_strikes(t, {0.5, 1.5, 3.0});
  const std::vector<double> want = {-1, 0.0, 0.5, 0.75, 0.5 / 1.5, 1.4 / 1.5, -1, -1};
  ASSERT_EQ(ph.size(), want.size());
  for (std::size_t i = 0; i < ph.size(); ++i) EXPECT_NEAR(ph[i], want[i], 1e-12) << i;
  EXPECT_NEAR(wrap_phase(circular_mean({0.95, 0.05})), 0.0, 1e-12);
  EXPECT_NEAR(circular_mean({0.6, 0.62, 0.64}), 0.62, 1e-4);
  EXPECT_NEAR(wrap_phase(0.9), -0.1, 1e-12);
  EXPECT_NEAR(wrap_phase(-0.7), 0.3, 1e-12);
}

}  // namespace
}  // namespace tandem::fit
