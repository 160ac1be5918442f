// Signal tools for recorded gait (not real-time code).
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

namespace tandem::fit {

/// Time derivative by central differences on (possibly non-uniform) sample times; one-sided
/// differences at both ends. For uniform sampling this is the filter (x[i+1]-x[i-1]) / (2 dt), whose
/// gain sin(w dt)/(w dt) is 0.9 at 25 % and 0.64 at 50 % of the Nyquist frequency (docs/gait_tools.md).
/// Throws std::invalid_argument on fewer than 2 samples, size mismatch or non-increasing time.
Eigen::VectorXd derivative(const Eigen::VectorXd& t, const Eigen::VectorXd& x);

/// The samples of an increasing time vector with t0 <= t(i) <= t1, as the index range [first, end)
/// (one contiguous run), by bisection: O(log n). A NaN bound excludes nothing, like the comparisons
/// `t(i) < t0 || t(i) > t1` it replaces (first == end: no sample).
std::pair<Eigen::Index, Eigen::Index> samples_within(const Eigen::VectorXd& t, double t0, double t1);

/// The least-squares slope of x against t over the samples with t0 - 1e-9 <= t(i) <= t1 + 1e-9
/// (samples_within; times measured from t0), or NaN when fewer than 3 samples are inside. t increasing,
/// x of the same size.
double slope_within(const Eigen::VectorXd& t, const Eigen::VectorXd& x, double t0, double t1);

/// A run of consecutive rows, first..last inclusive.
struct RowRun {
  Eigen::Index first = 0, last = 0;
};

/// Gap filling of a sampled trajectory (docs/gait_tools.md, "Marker gaps"): the rows of `x` (one per
/// sample of the strictly increasing `t`) with a non-finite value are missing. Each run of missing rows
/// between two present rows a < b whose missing time, t(b) - t(a) - (t(b) - t(a)) / (b - a) (for uniform
/// sampling: the number of missing rows times the sample interval), is at most `max_gap_s` is replaced,
/// column by column, by the cubic Hermite curve from row a to row b whose end tangents are the one-sided
/// differences outside the gap (row a-1 to a, b to b+1; the chord when that row is missing or absent),
/// so a linear trajectory is filled exactly. Runs at the start or the end, and longer runs, stay as they
/// are. Returns the runs filled, in order; `unfilled` (if given) receives the missing runs left.
/// std::invalid_argument on size mismatch, non-increasing time or a negative or NaN max_gap_s.
std::vector<RowRun> fill_gaps(const Eigen::VectorXd& t, Eigen::Ref<Eigen::MatrixXd> x, double max_gap_s,
                              std::vector<RowRun>* unfilled = nullptr);

/// Root-mean-square of a - b.
double rmse(const Eigen::VectorXd& a, const Eigen::VectorXd& b);
/// Pearson correlation of a and b.
double correlation(const Eigen::VectorXd& a, const Eigen::VectorXd& b);

}  // namespace tandem::fit
