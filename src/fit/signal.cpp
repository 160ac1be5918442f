#include "tandem/fit/signal.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tandem::fit {

Eigen::VectorXd derivative(const Eigen::VectorXd& t, const Eigen::VectorXd& x) {
  const Eigen::Index n = t.size();
  if (x.size() != n) throw std::invalid_argument("derivative: time and signal lengths differ");
  if (n < 2) throw std::invalid_argument("derivative: need at least 2 samples");
  for (Eigen::Index i = 1; i < n; ++i)
    if (!(t(i) > t(i - 1)))
      throw std::invalid_argument("derivative: time not increasing at sample " + std::to_string(i));
  Eigen::VectorXd d(n);
  d(0) = (x(1) - x(0)) / (t(1) - t(0));
  d(n - 1) = (x(n - 1) - x(n - 2)) / (t(n - 1) - t(n - 2));
  for (Eigen::Index i = 1; i + 1 < n; ++i) d(i) = (x(i + 1) - x(i - 1)) / (t(i + 1) - t(i - 1));
  return d;
}

double rmse(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size() || a.size() == 0) throw std::invalid_argument("rmse: sizes differ or empty");
  return std::sqrt((a - b).squaredNorm() / static_cast<double>(a.size()));
}

double correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  if (a.size() != b.size() || a.size() < 2) throw std::invalid_argument("correlation: sizes differ or < 2");
  const Eigen::VectorXd ac = a.array() - a.mean(), bc = b.array() - b.mean();
  return ac.dot(bc) / std::sqrt(ac.squaredNorm() * bc.squaredNorm());
}

std::pair<Eigen::Index, Eigen::Index> samples_within(const Eigen::VectorXd& t, double t0, double t1) {
  const double* b = t.data();
  const double* e = b + t.size();
  const double* first = std::partition_point(b, e, [t0](double x) { return x < t0; });
  const double* end = std::partition_point(first, e, [t1](double x) { return !(x > t1); });
  return {first - b, end - b};
}

double slope_within(const Eigen::VectorXd& t, const Eigen::VectorXd& x, double t0, double t1) {
  const auto [first, end] = samples_within(t, t0 - 1e-9, t1 + 1e-9);
  double st = 0, sx = 0, stt = 0, stx = 0;
  int m = 0;
  for (Eigen::Index i = first; i < end; ++i) {
    const double u = t(i) - t0, y = x(i);
    st += u;
    sx += y;
    stt += u * u;
    stx += u * y;
    ++m;
  }
  if (m < 3) return std::nan("");
  return (m * stx - st * sx) / (m * stt - st * st);
}

}  // namespace tandem::fit
