#include "tandem/fit/mlcm_fit.hpp"

#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace tandem::fit {

namespace {

[[noreturn]] void fail(const std::string& msg) { throw std::invalid_argument("fit_mlcm: " + msg); }

std::string name_of(const MlcmGroup& g, std::size_t i) {
  return "group '" + (g.label.empty() ? std::to_string(i) : g.label) + "'";
}

void check_ranges(const MlcmRanges& r) {
  if (!(std::isfinite(r.hip_min) && std::isfinite(r.hip_max) && r.hip_min < r.hip_max))
    fail("hip range: expected finite min < max");
  if (!(std::isfinite(r.knee_min) && std::isfinite(r.knee_max) && r.knee_min < r.knee_max))
    fail("knee range: expected finite min < max");
}

void check_group(const MlcmGroup& g, std::size_t i) {
  const std::string who = name_of(g, i);
  if (!(std::isfinite(g.speed_ms) && g.speed_ms > 0))
    fail(who + ": speed: expected a finite number > 0 m/s, got " + std::to_string(g.speed_ms));
  if (!(std::isfinite(g.period_s) && g.period_s > 0))
    fail(who + ": period: expected a finite number > 0 s, got " + std::to_string(g.period_s));
  if (g.hip_rad.size() != g.knee_rad.size())
    fail(who + ": hip and knee lengths differ (" + std::to_string(g.hip_rad.size()) + " vs " +
         std::to_string(g.knee_rad.size()) + ")");
  if (g.cycles < 1) fail(who + ": cycles: expected >= 1, got " + std::to_string(g.cycles));
  const Eigen::Index n = g.hip_rad.size();
  if (n % g.cycles != 0)
    fail(who + ": " + std::to_string(n) + " samples do not divide into " + std::to_string(g.cycles) + " cycles");
  if (n / g.cycles < 8) fail(who + ": too few samples per cycle (" + std::to_string(n / g.cycles) + ", need >= 8)");
  if (!g.hip_rad.allFinite()) fail(who + ": hip angle: non-finite value (NaN or Inf)");
  if (!g.knee_rad.allFinite()) fail(who + ": knee angle: non-finite value (NaN or Inf)");
  if (g.hip_rad.maxCoeff() - g.hip_rad.minCoeff() < 1e-9) fail(who + ": hip angle is constant");
  if (g.knee_rad.maxCoeff() - g.knee_rad.minCoeff() < 1e-9) fail(who + ": knee angle is constant");
}

double corr(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::VectorXd ac = a.array() - a.mean(), bc = b.array() - b.mean();
  const double d = std::sqrt(ac.squaredNorm() * bc.squaredNorm());
  return d > 0 ? ac.dot(bc) / d : 0.0;
}

Eigen::VectorXd normalise(const Eigen::VectorXd& x, double lo, double hi) {
  return ((x.array() - lo) * (2.0 / (hi - lo)) - 1.0).matrix();
}

/// What both lag searches start from: the normalised hip and knee (Eq. 2, 3), the samples per cycle
/// and the sample interval; candidate lags 0 .. T - dt/sub (T itself equals lag 0).
struct LagInput {
  Eigen::Index n, per_cycle, candidates;
  double dt;
  Eigen::VectorXd h, y;
  LagInput(const MlcmGroup& g, const MlcmRanges& r, int sub)
      : n(g.hip_rad.size()),
        per_cycle(n / g.cycles),
        candidates(per_cycle * sub),
        dt(g.period_s / static_cast<double>(per_cycle)),
        h(normalise(g.hip_rad, r.hip_min, r.hip_max)),
        y(normalise(g.knee_rad, r.knee_min, r.knee_max)) {}
};

/// Step 1 by Householder QR of (1, h, h^2) per candidate lag: the reference of search_checked.
MlcmLagSearch search_checked_qr(const MlcmGroup& g, const MlcmRanges& r, int sub) {
  const LagInput in(g, r, sub);
  const Eigen::Index n = in.n, candidates = in.candidates;
  const Eigen::VectorXd& h = in.h;
  const Eigen::VectorXd& y = in.y;
  MlcmLagSearch out;
  out.correlation_curve.resize(candidates);
  out.correlation = -2;
  Eigen::MatrixXd X(n, 3);
  X.col(0).setOnes();
  for (Eigen::Index c = 0; c < candidates; ++c) {
    const double lag = static_cast<double>(c) / static_cast<double>(sub);
    X.col(1) = lagged_cyclic(h, lag);
    X.col(2) = X.col(1).array().square().matrix();
    const Eigen::HouseholderQR<Eigen::MatrixXd> qr(X);
    const Eigen::Vector3d coef = qr.solve(y);
    const double rr = corr(X * coef, y);
    out.correlation_curve(c) = rr;
    if (rr > out.correlation) {
      out.correlation = rr;
      out.lag_samples = lag;
      out.coeffs = {coef(0), coef(1), coef(2)};
    }
  }
  out.lag_s = out.lag_samples * in.dt;
  return out;
}

/// The group's quadratic on one candidate lag from running sums. For the candidate lag q + j / sub
/// samples the lagged hip is the record g_j = (1 - j/sub) h(i) + (j/sub) h(i - 1) shifted cyclically
/// by q samples, so the means of g_j and g_j^2 and the Gram matrix of the centred columns
/// u = g_j - mean, w = g_j^2 - mean are the same for every q; only the cross terms with the centred
/// knee yc change. The least squares of yc on (u, w) (the intercept absorbs the means):
///   [Suu Suw; Suw Sww] (c1 c2)' = (a b)',  a = sum u(i-q) yc(i),  b = sum w(i-q) yc(i)
/// and, with an intercept, r(fitted, knee) = sqrt(ESS / TSS), ESS = c1 a + c2 b, TSS = sum yc^2.
/// (Exact arithmetic gives the QR solution; tests/fit/mlcm_fit_test.cpp compares the two.)
struct ShiftFit {
  double c1 = 0, c2 = 0, r = 0;
};

struct ShiftedRecord {
  Eigen::VectorXd u, w;        // centred g_j and g_j^2
  double g_mean = 0, g2_mean = 0;
  double suu = 0, suw = 0, sww = 0, det = 0;

  void set(const Eigen::VectorXd& h, double f) {
    const Eigen::Index n = h.size();
    u.resize(n);
    w.resize(n);
    for (Eigen::Index i = 0; i < n; ++i) u(i) = f == 0 ? h(i) : (1 - f) * h(i) + f * h(i == 0 ? n - 1 : i - 1);
    w = u.array().square().matrix();
    g_mean = u.mean();
    g2_mean = w.mean();
    u.array() -= g_mean;
    w.array() -= g2_mean;
    suu = u.squaredNorm();
    suw = u.dot(w);
    sww = w.squaredNorm();
    det = suu * sww - suw * suw;
  }

  /// sum x(i - q) yc(i), cyclic, without a modulo per sample.
  static double shifted_dot(const Eigen::VectorXd& x, const Eigen::VectorXd& yc, Eigen::Index q) {
    const Eigen::Index n = x.size();
    return x.head(n - q).dot(yc.tail(n - q)) + (q > 0 ? x.tail(q).dot(yc.head(q)) : 0.0);
  }

  ShiftFit fit(const Eigen::VectorXd& yc, double tss, Eigen::Index q) const {
    ShiftFit s;
    const double a = shifted_dot(u, yc, q), b = shifted_dot(w, yc, q);
    if (!(suu > 0)) return s;  // the lagged hip is constant: nothing to fit
    if (det > 1e-14 * suu * sww) {
      s.c1 = (sww * a - suw * b) / det;
      s.c2 = (suu * b - suw * a) / det;
    } else {  // g^2 is affine in g (two distinct values): the line alone
      s.c1 = a / suu;
    }
    const double ess = s.c1 * a + s.c2 * b;
    s.r = ess > 0 ? std::sqrt(std::min(1.0, ess / tss)) : 0.0;
    return s;
  }
};

MlcmLagSearch search_checked(const MlcmGroup& g, const MlcmRanges& r, int sub) {
  const LagInput in(g, r, sub);
  const Eigen::Index per_cycle = in.per_cycle, candidates = in.candidates;
  const Eigen::VectorXd& h = in.h;
  const Eigen::VectorXd& y = in.y;
  const double y_mean = y.mean();
  const Eigen::VectorXd yc = (y.array() - y_mean).matrix();
  const double tss = yc.squaredNorm();
  MlcmLagSearch out;
  out.correlation_curve.resize(candidates);
  ShiftedRecord rec;
  for (int j = 0; j < sub; ++j) {
    rec.set(h, static_cast<double>(j) / static_cast<double>(sub));
    for (Eigen::Index q = 0; q < per_cycle; ++q) out.correlation_curve(q * sub + j) = rec.fit(yc, tss, q).r;
  }
  // The first best candidate in lag order (as the QR search keeps it), then its coefficients.
  Eigen::Index best = 0;
  for (Eigen::Index c = 1; c < candidates; ++c)
    if (out.correlation_curve(c) > out.correlation_curve(best)) best = c;
  const int j = static_cast<int>(best % sub);
  const Eigen::Index q = best / sub;
  rec.set(h, static_cast<double>(j) / static_cast<double>(sub));
  const ShiftFit s = rec.fit(yc, tss, q);
  out.correlation = s.r;
  out.lag_samples = static_cast<double>(best) / static_cast<double>(sub);
  out.lag_s = out.lag_samples * in.dt;
  out.coeffs = {y_mean - s.c1 * rec.g_mean - s.c2 * rec.g2_mean, s.c1, s.c2};
  return out;
}

/// The arguments of search_lag / search_lag_qr.
void check_search(const MlcmGroup& g, const MlcmRanges& ranges, int lag_subdivisions) {
  check_ranges(ranges);
  check_group(g, 0);
  if (lag_subdivisions < 1 || lag_subdivisions > 100)
    fail("lag_subdivisions: expected 1..100, got " + std::to_string(lag_subdivisions));
}

/// options.lag_searches' entry for group i, checked against the group and the lag step.
const MlcmLagSearch& given_search(const MlcmFitOptions& o, const MlcmGroup& g, std::size_t i) {
  const MlcmLagSearch& s = (*o.lag_searches)[i];
  const Eigen::Index candidates = g.hip_rad.size() / g.cycles * o.lag_subdivisions;
  if (s.correlation_curve.size() != candidates)
    fail(name_of(g, i) + ": the given lag search has " + std::to_string(s.correlation_curve.size()) +
         " candidate lags, expected " + std::to_string(candidates) + " (search_lag with the same lag_subdivisions)");
  return s;
}

}  // namespace

Eigen::VectorXd lagged_cyclic(const Eigen::VectorXd& hip, double lag_samples) {
  const Eigen::Index n = hip.size();
  if (n == 0) return hip;
  const double nd = static_cast<double>(n);
  double lag = std::fmod(lag_samples, nd);
  if (lag < 0) lag += nd;
  const auto k = static_cast<Eigen::Index>(std::floor(lag));
  const double f = lag - static_cast<double>(k);
  Eigen::VectorXd out(n);
  for (Eigen::Index i = 0; i < n; ++i) {
    // t_i - lag dt lies between samples i - k - 1 and i - k.
    const Eigen::Index a = ((i - k) % n + n) % n;
    const Eigen::Index b = ((i - k - 1) % n + n) % n;
    out(i) = f == 0 ? hip(a) : (1 - f) * hip(a) + f * hip(b);
  }
  return out;
}

MlcmLagSearch search_lag(const MlcmGroup& g, const MlcmRanges& ranges, int lag_subdivisions) {
  check_search(g, ranges, lag_subdivisions);
  return search_checked(g, ranges, lag_subdivisions);
}

MlcmLagSearch search_lag_qr(const MlcmGroup& g, const MlcmRanges& ranges, int lag_subdivisions) {
  check_search(g, ranges, lag_subdivisions);
  return search_checked_qr(g, ranges, lag_subdivisions);
}

MlcmFitResult fit_mlcm(const std::vector<MlcmGroup>& groups, const MlcmRanges& ranges, const MlcmFitOptions& o) {
  check_ranges(ranges);
  if (groups.size() < 3) fail("expected at least 3 groups (speeds x stride modes), got " + std::to_string(groups.size()));
  if (o.lag_subdivisions < 1 || o.lag_subdivisions > 100)
    fail("lag_subdivisions: expected 1..100, got " + std::to_string(o.lag_subdivisions));
  Eigen::Index total = 0;
  bool two_speeds = false;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    check_group(groups[i], i);
    total += groups[i].hip_rad.size();
    if (std::abs(groups[i].speed_ms - groups[0].speed_ms) > 1e-9) two_speeds = true;
  }
  if (!two_speeds) fail("all groups have the same speed: B_1m of Eq. 1 cannot be identified (need >= 2 speeds)");
  if (o.lag_searches && o.lag_searches->size() != groups.size())
    fail(std::to_string(o.lag_searches->size()) + " lag searches for " + std::to_string(groups.size()) + " groups");

  MlcmFitResult res;
  res.groups.resize(groups.size());
  // Step 1: the lag per group (Fig. 4); Step 2: stack x and y (Eq. 4, 5).
  Eigen::MatrixXd X(total, 6);
  Eigen::VectorXd y(total);
  Eigen::Index row = 0;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    const MlcmGroup& g = groups[i];
    MlcmGroupResult& gr = res.groups[i];
    gr.label = g.label.empty() ? std::to_string(i) : g.label;
    gr.speed_ms = g.speed_ms;
    gr.period_s = g.period_s;
    gr.samples = g.hip_rad.size();
    gr.search = o.lag_searches ? given_search(o, g, i) : search_checked(g, ranges, o.lag_subdivisions);
    if (o.progress) o.progress(i + 1, groups.size());
    const Eigen::VectorXd h = lagged_cyclic(normalise(g.hip_rad, ranges.hip_min, ranges.hip_max), gr.search.lag_samples);
    const Eigen::Index n = h.size();
    const double v = g.speed_ms;
    auto blk = X.middleRows(row, n);
    blk.col(0).setOnes();
    blk.col(1).setConstant(v);
    blk.col(2) = h;
    blk.col(3) = v * h;
    blk.col(4) = h.array().square().matrix();
    blk.col(5) = v * h.array().square().matrix();  // v_i h^2 (Eq. 4 prints v_K: a typo)
    y.segment(row, n) = normalise(g.knee_rad, ranges.knee_min, ranges.knee_max);
    row += n;
  }
  // Eq. 7 solved by QR (Eq. 8 without the inverse).
  const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(X);
  if (qr.rank() < 6) fail("the stacked regression matrix x of Eq. 4 is rank deficient (" + std::to_string(qr.rank()) + " of 6)");
  res.phi = qr.solve(y);
  res.residuals = X * res.phi - y;
  MlcmMapping<double>& m = res.mapping;
  for (int k = 0; k < 3; ++k) {
    m.b0[k] = res.phi(2 * k);
    m.b1[k] = res.phi(2 * k + 1);
  }
  m.hip_min = ranges.hip_min;
  m.hip_max = ranges.hip_max;
  m.knee_min = ranges.knee_min;
  m.knee_max = ranges.knee_max;
  const double knee_scale_deg = rad2deg(0.5 * (ranges.knee_max - ranges.knee_min));  // normalised -> deg
  res.rmse_deg = std::sqrt(res.residuals.squaredNorm() / static_cast<double>(total)) * knee_scale_deg;
  row = 0;
  for (std::size_t i = 0; i < groups.size(); ++i) {
    MlcmGroupResult& gr = res.groups[i];
    const Eigen::Index n = gr.samples;
    const Eigen::VectorXd e = res.residuals.segment(row, n);
    gr.rmse_deg = std::sqrt(e.squaredNorm() / static_cast<double>(n)) * knee_scale_deg;
    gr.correlation_phi = corr(y.segment(row, n) + e, y.segment(row, n));
    row += n;
  }

  // Step 3: Eq. 9 on the groups' (v, T, tau).
  const auto K = static_cast<Eigen::Index>(groups.size());
  if (o.fit_lag_model) {
    Eigen::MatrixXd L(K, 3);
    Eigen::VectorXd tau(K);
    for (Eigen::Index i = 0; i < K; ++i) {
      const MlcmGroupResult& gr = res.groups[static_cast<std::size_t>(i)];
      L(i, 0) = 1;
      L(i, 1) = gr.speed_ms * gr.period_s;
      L(i, 2) = gr.period_s;
      tau(i) = gr.search.lag_s;
    }
    const Eigen::ColPivHouseholderQR<Eigen::MatrixXd> lqr(L);
    if (lqr.rank() < 3)
      fail("Eq. 9 lag model: (1, v T, T) of the groups are linearly dependent (all periods equal, or v T and T "
           "proportional): give groups with different speeds and periods, or do not fit the lag model");
    const Eigen::Vector3d a = lqr.solve(tau);
    res.lag = o.lag_template;
    res.lag.a0 = a(0);
    res.lag.a1 = a(1);
    res.lag.a2 = a(2);
    res.lag_fitted = true;
  } else {
    res.lag = o.lag_template;
  }
  double se = 0;
  for (auto& gr : res.groups) {
    gr.lag_model_s = mlcm_lag(res.lag, gr.speed_ms, gr.period_s);
    se += (gr.lag_model_s - gr.search.lag_s) * (gr.lag_model_s - gr.search.lag_s);
  }
  res.lag_rmse_s = std::sqrt(se / static_cast<double>(K));
  return res;
}

}  // namespace tandem::fit
