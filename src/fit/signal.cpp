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

std::vector<RowRun> fill_gaps(const Eigen::VectorXd& t, Eigen::Ref<Eigen::MatrixXd> x, double max_gap_s,
                              std::vector<RowRun>* unfilled) {
  const Eigen::Index n = t.size();
  if (x.rows() != n) throw std::invalid_argument("fill_gaps: " + std::to_string(x.rows()) + " rows for " + std::to_string(n) + " times");
  if (!(max_gap_s >= 0)) throw std::invalid_argument("fill_gaps: the longest gap must be >= 0 s");
  for (Eigen::Index i = 1; i < n; ++i)
    if (!(t(i) > t(i - 1))) throw std::invalid_argument("fill_gaps: time is not strictly increasing at sample " + std::to_string(i));
  auto present = [&](Eigen::Index i) { return x.row(i).allFinite(); };
  std::vector<RowRun> filled;
  for (Eigen::Index i = 0; i < n;) {
    if (present(i)) {
      ++i;
      continue;
    }
    Eigen::Index j = i;
    while (j + 1 < n && !present(j + 1)) ++j;
    const RowRun run{i, j};
    i = j + 1;
    const Eigen::Index a = run.first - 1, b = run.last + 1;
    const bool inner = a >= 0 && b < n;
    const double span = inner ? t(b) - t(a) : 0.0;
    if (!inner || span - span / static_cast<double>(b - a) > max_gap_s * (1 + 1e-9)) {
      if (unfilled) unfilled->push_back(run);
      continue;
    }
    for (Eigen::Index c = 0; c < x.cols(); ++c) {
      const double xa = x(a, c), xb = x(b, c), chord = (xb - xa) / span;
      const double ma = a >= 1 && present(a - 1) ? (xa - x(a - 1, c)) / (t(a) - t(a - 1)) : chord;
      const double mb = b + 1 < n && present(b + 1) ? (x(b + 1, c) - xb) / (t(b + 1) - t(b)) : chord;
      for (Eigen::Index r = run.first; r <= run.last; ++r) {
        const double s = (t(r) - t(a)) / span, s2 = s * s, s3 = s2 * s;
        x(r, c) = (2 * s3 - 3 * s2 + 1) * xa + (s3 - 2 * s2 + s) * span * ma + (-2 * s3 + 3 * s2) * xb + (s3 - s2) * span * mb;
      }
    }
    filled.push_back(run);
  }
  return filled;
}

}  // namespace tandem::fit
