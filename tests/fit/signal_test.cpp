#include "tandem/fit/signal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace tandem::fit {
namespace {

// samples_within bisects; the definition is the scan `t0 <= t(i) <= t1` over every sample. Compared
// on an irregular increasing clock (with repeated-looking close samples) for 3,000 intervals: random
// bounds, bounds exactly on sample times, empty, reversed, outside the record and NaN bounds.
TEST(Signal, SamplesWithinEqualsTheScanOfEverySample) {
  std::mt19937 rng(3);
  auto u = [&rng] { return static_cast<double>(rng()) / 4294967296.0; };
  Eigen::VectorXd t(500);
  t(0) = 0.25;
  for (Eigen::Index i = 1; i < t.size(); ++i) t(i) = t(i - 1) + (i % 7 == 0 ? 1e-12 : 0.001 + 0.01 * u());
  const double nan = std::nan("");
  const double lo = t(0) - 0.1, span = t(t.size() - 1) - t(0) + 0.2;
  int nonempty = 0;
  for (int k = 0; k < 3000; ++k) {
    double t0 = lo + span * u(), t1 = t0 + 0.3 * span * (u() - 0.1);
    if (k % 5 == 1) t0 = t(static_cast<Eigen::Index>(rng() % 500));
    if (k % 5 == 2) t1 = t(static_cast<Eigen::Index>(rng() % 500));
    if (k % 97 == 3) t0 = nan;
    if (k % 89 == 4) t1 = nan;
    Eigen::Index first = -1, last = -1, count = 0;
    for (Eigen::Index i = 0; i < t.size(); ++i) {
      if (t(i) < t0 || t(i) > t1) continue;
      if (first < 0) first = i;
      last = i;
      ++count;
    }
    const auto [a, b] = samples_within(t, t0, t1);
    if (count == 0) {
      EXPECT_EQ(a, b) << t0 << " " << t1;
    } else {
      EXPECT_EQ(a, first) << t0 << " " << t1;
      EXPECT_EQ(b, last + 1) << t0 << " " << t1;
      EXPECT_EQ(b - a, count);  // one contiguous run
      ++nonempty;
    }
  }
  EXPECT_GT(nonempty, 1500);
}

TEST(Signal, SlopeWithinIsTheLeastSquaresSlopeOfTheSamplesInside) {
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(301, 0.0, 3.0), x(301);
  for (Eigen::Index i = 0; i < t.size(); ++i) x(i) = t(i) < 1 ? -5 * t(i) : 2.5 * t(i) - 7 + (i % 2 ? 0.02 : -0.02);
  // hand: the 101 samples 1.0 ... 2.0 s (bounds on sample times count, within 1e-9)
  double st = 0, sx = 0, stt = 0, stx = 0;
  for (int i = 100; i <= 200; ++i) {
    const double v = t(i) - 1.0;
    st += v, sx += x(i), stt += v * v, stx += v * x(i);
  }
  EXPECT_EQ(slope_within(t, x, 1.0, 2.0), (101 * stx - st * sx) / (101 * stt - st * st));
  EXPECT_NEAR(slope_within(t, x, 1.0, 2.0), 2.5, 1e-3);
  EXPECT_NEAR(slope_within(t, x, 0.0, 0.9), -5.0, 1e-12);  // an exact line
  EXPECT_TRUE(std::isnan(slope_within(t, x, 1.001, 1.019)));  // 1 sample
  EXPECT_TRUE(std::isnan(slope_within(t, x, 4.0, 5.0)));      // none
  EXPECT_FALSE(std::isnan(slope_within(t, x, 1.0, 1.02)));    // 3 samples
}

}  // namespace
}  // namespace tandem::fit
