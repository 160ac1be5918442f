#include "tandem/fit/signal.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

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

TEST(Signal, FillGapsIsTheHermiteCurveOfTheOneSidedDifferencesAndExactOnALine) {
  const double nan = std::nan("");
  // 100 Hz, 40 samples; column 0 a line, column 1 a parabola
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(40, 0.0, 0.39);
  Eigen::MatrixXd x(40, 2), truth(40, 2);
  for (Eigen::Index i = 0; i < 40; ++i) truth.row(i) << 3.0 - 2.0 * t(i), 5.0 * t(i) * t(i);
  x = truth;
  x.block(10, 0, 4, 2).setConstant(nan);  // rows 10..13: 0.04 s missing
  x(20, 1) = nan;                         // one value of a row: the row is missing
  x.block(25, 0, 11, 2).setConstant(nan); // rows 25..35: 0.11 s, longer than 0.1 s
  x.block(0, 0, 2, 2).setConstant(nan);   // at the start: no row before
  x(39, 0) = nan;                         // at the end
  std::vector<RowRun> left;
  const std::vector<RowRun> filled = fill_gaps(t, x, 0.1, &left);
  ASSERT_EQ(filled.size(), 2u);
  EXPECT_EQ(filled[0].first, 10);
  EXPECT_EQ(filled[0].last, 13);
  EXPECT_EQ(filled[1].first, 20);
  EXPECT_EQ(filled[1].last, 20);
  ASSERT_EQ(left.size(), 3u);
  EXPECT_EQ(left[0].first, 0);
  EXPECT_EQ(left[0].last, 1);
  EXPECT_EQ(left[1].first, 25);
  EXPECT_EQ(left[1].last, 35);
  EXPECT_EQ(left[2].first, 39);
  EXPECT_EQ(left[2].last, 39);
  EXPECT_TRUE(x.block(25, 0, 11, 2).array().isNaN().all());  // left as it was
  EXPECT_TRUE(x.block(0, 0, 2, 2).array().isNaN().all());
  // the line exactly (its one-sided differences are its slope)
  for (Eigen::Index r = 10; r <= 13; ++r) EXPECT_NEAR(x(r, 0), truth(r, 0), 1e-12) << r;
  // the parabola 5 t^2 over rows 9..14 (a = 9, b = 14, h = 0.05 s): end tangents from the one-sided
  // differences, 5 (t9 + t8) = 0.85 and 5 (t15 + t14) = 1.45; by hand at row 11 (s = 0.4):
  // h00 = 0.648, h10 = 0.144, h01 = 0.352, h11 = -0.096
  const double x11 = 0.648 * 5 * 0.09 * 0.09 + 0.144 * 0.05 * 0.85 + 0.352 * 5 * 0.14 * 0.14 - 0.096 * 0.05 * 1.45;
  EXPECT_NEAR(x(11, 1), x11, 1e-12);
  EXPECT_NEAR(x(11, 1), truth(11, 1), 1e-3);  // the parabola itself (0.0605), within the tangents' error
  // row 20 alone: both columns replaced (column 0 was present), the line exact
  EXPECT_NEAR(x(20, 0), truth(20, 0), 1e-12);
  EXPECT_NEAR(x(20, 1), truth(20, 1), 1e-3);
  // a longest gap of 0: nothing filled; the limit is on the missing time, 4 rows = 0.04 s
  Eigen::MatrixXd y = truth;
  y.block(10, 0, 4, 2).setConstant(nan);
  EXPECT_TRUE(fill_gaps(t, y, 0.0).empty());
  EXPECT_EQ(fill_gaps(t, y, 0.0399).size(), 0u);
  EXPECT_EQ(fill_gaps(t, y, 0.04).size(), 1u);
  EXPECT_THROW(fill_gaps(t, y, -1.0), std::invalid_argument);
  EXPECT_THROW(fill_gaps(t, y, nan), std::invalid_argument);
  EXPECT_THROW(fill_gaps(t.head(39), y, 0.1), std::invalid_argument);
  Eigen::VectorXd back = t;
  back(5) = back(4);
  EXPECT_THROW(fill_gaps(back, y, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace tandem::fit
