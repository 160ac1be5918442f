#include "tandem/io/mlcm_groups.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>
#include <sstream>

#include "tandem/io/table.hpp"

namespace tandem::io {

namespace {
std::string fmt(double x) {
  std::ostringstream s;
  s << x;
  return s.str();
}
}  // namespace

std::vector<fit::MlcmGroup> read_mlcm_groups(const std::string& path, const MlcmGroupColumns& c) {
  auto fail = [&](const std::string& msg) -> void { throw DataError(path + ": " + msg); };
  if (c.group.empty()) fail("no group column given");
  if (c.speed.empty() == c.froude.empty()) fail("give exactly one of a speed column and a Froude column");
  if (!c.froude.empty() && !(c.leg_length > 0)) fail("Froude speeds need a leg length > 0 m");
  if (!c.speed.empty() && !(c.speed_factor > 0)) fail("speed unit factor must be > 0");
  const int period_sources = (c.period.empty() ? 0 : 1) + (c.period_table.empty() ? 0 : 1) + (c.period_fixed > 0 ? 1 : 0);
  if (period_sources != 1) fail("give exactly one of a period column, a period table and a fixed period");
  if (c.phase.empty() || c.hip_deg.empty() || c.knee_deg.empty()) fail("phase, hip and knee columns are required");

  const Table t = read_table(path);
  const Eigen::VectorXd gcol = t.column(c.group);
  const Eigen::VectorXd scol = t.column(c.speed.empty() ? c.froude : c.speed);
  const Eigen::VectorXd phase = t.column(c.phase);
  const Eigen::VectorXd hip = t.column(c.hip_deg);
  const Eigen::VectorXd knee = t.column(c.knee_deg);
  Eigen::VectorXd pcol;
  if (!c.period.empty()) pcol = t.column(c.period);

  std::map<double, std::vector<Eigen::Index>> rows;
  for (Eigen::Index i = 0; i < t.rows(); ++i) rows[gcol(i)].push_back(i);
  if (!c.period_table.empty() && c.period_table.size() != rows.size())
    fail("period table has " + std::to_string(c.period_table.size()) + " values for " + std::to_string(rows.size()) +
         " groups");

  std::vector<fit::MlcmGroup> out;
  std::size_t gi = 0;
  for (auto& [key, idx] : rows) {
    const std::string who = "group " + c.group + " = " + fmt(key);
    std::stable_sort(idx.begin(), idx.end(), [&](Eigen::Index a, Eigen::Index b) { return phase(a) < phase(b); });
    for (std::size_t k = 1; k < idx.size(); ++k)
      if (!(phase(idx[k]) > phase(idx[k - 1]))) fail(who + ": column " + c.phase + ": repeated value " + fmt(phase(idx[k])));
    const double sp = scol(idx.front());
    for (Eigen::Index r : idx)
      if (scol(r) != sp) fail(who + ": speed column varies within the group");
    fit::MlcmGroup g;
    g.label = fmt(key);
    g.speed_ms = c.speed.empty() ? sp * std::sqrt(9.80665 * c.leg_length) : sp * c.speed_factor;
    if (!c.period.empty()) {
      g.period_s = pcol(idx.front());
      for (Eigen::Index r : idx)
        if (pcol(r) != g.period_s) fail(who + ": period column varies within the group");
    } else {
      g.period_s = c.period_table.empty() ? c.period_fixed : c.period_table[gi];
    }
    // One cycle 0..100 %: uniform phase steps; drop a closing 100 % sample that repeats 0 %.
    std::size_t n = idx.size();
    if (n >= 2 && phase(idx.front()) == 0 && phase(idx.back()) == 100) --n;
    if (n < 8) fail(who + ": " + std::to_string(n) + " samples, need >= 8");
    if (phase(idx.front()) != 0) fail(who + ": column " + c.phase + ": the cycle must start at 0 %");
    const double step = 100.0 / static_cast<double>(n);
    for (std::size_t k = 0; k < n; ++k)
      if (std::abs(phase(idx[k]) - step * static_cast<double>(k)) > 1e-6 * 100)
        fail(who + ": column " + c.phase + ": not uniformly sampled over 0..100 % (row value " + fmt(phase(idx[k])) + ")");
    g.hip_rad.resize(static_cast<Eigen::Index>(n));
    g.knee_rad.resize(static_cast<Eigen::Index>(n));
    for (std::size_t k = 0; k < n; ++k) {
      g.hip_rad(static_cast<Eigen::Index>(k)) = deg2rad(c.hip_sign * hip(idx[k]));
      g.knee_rad(static_cast<Eigen::Index>(k)) = deg2rad(c.knee_sign * knee(idx[k]));
    }
    out.push_back(std::move(g));
    ++gi;
  }
  return out;
}

}  // namespace tandem::io
