// MLCM training, paper 2 (Lv et al. 2024), Sec. III-A.1 (Eq. 1-8, Fig. 4), Eq. 9 and Sec. III-B;
// docs/training.md.
//
//  1. Per group (one speed, one stride mode): the motion lag. The hip angle is shifted backward
//     cyclically by each candidate lag from 0 to one gait period (step: the sample interval, or a
//     fraction of it with linear interpolation); the group's own quadratic knee(h) = c0 + c1 h + c2 h^2
//     (Eq. 1 at fixed v) is fitted by least squares; the lag whose mapped knee correlates best with
//     the measured knee is kept (Fig. 4). The Gram matrix of (1, h, h^2) does not change under a
//     cyclic shift of h, only its cross terms with the knee do, so each candidate is solved from
//     running sums in O(n) without allocation (search_lag_qr keeps a Householder QR per candidate as
//     the reference; the two give the same lag and agree to 1e-13 in r and 1e-12 in the coefficients,
//     tests/fit/mlcm_fit_test.cpp).
//  2. Over all groups: Phi = (B00 B10 B01 B11 B02 B12) of Eq. 6 from y = x Phi (Eq. 7) by a
//     column-pivoting Householder QR solve (no explicit inverse as in Eq. 8), with the rows of x
//     (1, v, h, v h, h^2, v h^2), h the normalised lagged hip angle (Eq. 2), y the normalised knee
//     angle (Eq. 3). Typo in the paper's Eq. 4: its last row, "theta_v1^2 ... v_K theta_vK^2", merges
//     the h^2 row and the v h^2 row; the latter is v_i theta_vi^2 with each group's own speed v_i
//     (C_2(v) = B_02 + B_12 v multiplies h^2 in Eq. 1), and both rows are needed (six coefficients).
//  3. Over all groups: (A0, A1, A2) of Eq. 9, tau = A0 + A1 v T + A2 T, by least squares (QR) on the
//     groups' (v, T, tau).
// SI inside: v in m/s (so B_1m and A1 are per m/s; the parameter file in km/h divides them by 3.6).
// Not real-time code: allocates, throws std::invalid_argument naming the problem.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstddef>
#include <functional>
#include <string>
#include <vector>

#include "tandem/core/mlcm.hpp"

namespace tandem::fit {

/// One training group: a gait cycle (or several whole cycles) at one speed and stride mode,
/// uniformly sampled from heel strike up to (not including) the next heel strike, so that the record
/// is periodic (a 0..100 % table must drop its 100 % row, which repeats 0 %).
struct MlcmGroup {
  double speed_ms = 0;        ///< m/s, walking speed of the group
  double period_s = 0;        ///< s, gait period T (one cycle)
  Eigen::VectorXd hip_rad;    ///< rad, hip (thigh) angle, flexion positive
  Eigen::VectorXd knee_rad;   ///< rad, knee angle, flexion positive, same samples as hip_rad
  int cycles = 1;             ///< whole gait cycles in the record (its length must divide by this)
  double leg_length_m = std::nan("");  ///< m, the subject's leg length (Eq. 11) if known, else NaN
  std::string label;          ///< for messages and the report
};

/// Normalisation ranges of Eq. 2 and 3, rad (Table II: hip -20..35 deg, knee -5..65 deg).
struct MlcmRanges {
  double hip_min = deg2rad(-20.0), hip_max = deg2rad(35.0);
  double knee_min = deg2rad(-5.0), knee_max = deg2rad(65.0);
};

struct MlcmLagSearch;

struct MlcmFitOptions {
  /// Candidate lags per sample interval: 1 = every sample (the paper), k > 1 = steps of dt / k with
  /// linear interpolation of the hip angle between samples. 1..100.
  int lag_subdivisions = 1;
  /// Fit A0, A1, A2 of Eq. 9. Needs at least 3 groups whose (v T, T) are not collinear (two or more
  /// periods). Otherwise set false: `lag_template` is returned and reported against.
  bool fit_lag_model = true;
  MlcmLagParams<double> lag_template{};
  /// Called after each group's lag search with (groups done, groups total); may be empty.
  std::function<void(std::size_t, std::size_t)> progress;
  /// Step 1 already done: one search_lag() result per group, in the groups' order, made with the
  /// same ranges and lag_subdivisions; the fit uses them instead of searching again (a group's lag
  /// depends on that group only, so cross_validate_mlcm searches each group once for all its folds).
  /// Null: search. A count or a curve length that does not fit the groups is std::invalid_argument.
  const std::vector<MlcmLagSearch>* lag_searches = nullptr;
};

/// The lag search on one group (step 1).
struct MlcmLagSearch {
  double lag_samples = 0;              ///< lag in samples (a multiple of 1 / lag_subdivisions)
  double lag_s = 0;                    ///< s
  double correlation = 0;              ///< r(mapped, measured knee) of the group's own quadratic
  std::array<double, 3> coeffs{};      ///< c0, c1, c2 of the group's quadratic (normalised angles)
  Eigen::VectorXd correlation_curve;   ///< r for every candidate lag (index = lag x subdivisions)
};

struct MlcmGroupResult {
  std::string label;
  double speed_ms = 0, period_s = 0;
  MlcmLagSearch search;
  double rmse_deg = 0;           ///< knee RMSE of the global mapping (Phi) at the found lag, deg
  double correlation_phi = 0;    ///< r(knee of the global mapping, measured knee)
  double lag_model_s = 0;        ///< Eq. 9 with the fitted (or template) A at this (v, T)
  Eigen::Index samples = 0;
};

struct MlcmFitResult {
  std::vector<MlcmGroupResult> groups;
  Eigen::Matrix<double, 6, 1> phi;   ///< (B00 B10 B01 B11 B02 B12), B1m per m/s (SI)
  MlcmMapping<double> mapping;       ///< phi and the ranges, as the core uses them
  MlcmLagParams<double> lag;         ///< A0 (s), A1 (s/m), A2 (fitted, or the template's)
  bool lag_fitted = false;
  Eigen::VectorXd residuals;         ///< normalised knee residuals x Phi - y, groups stacked
  double rmse_deg = 0;               ///< knee RMSE of the global mapping over all samples, deg
  double lag_rmse_s = 0;             ///< RMSE of Eq. 9 against the searched lags, s
};

/// Step 1 on one group (validates the group like fit_mlcm). O(candidates x n).
MlcmLagSearch search_lag(const MlcmGroup& g, const MlcmRanges& ranges, int lag_subdivisions = 1);
/// The same search with a Householder QR of (1, h, h^2) per candidate lag: the reference of
/// search_lag (allocates per candidate, several times slower).
MlcmLagSearch search_lag_qr(const MlcmGroup& g, const MlcmRanges& ranges, int lag_subdivisions = 1);

/// Steps 1-3. At least 3 groups, at least 2 distinct speeds.
MlcmFitResult fit_mlcm(const std::vector<MlcmGroup>& groups, const MlcmRanges& ranges,
                       const MlcmFitOptions& options = {});

/// The hip record shifted backward by `lag_samples` (fractional: linear interpolation), cyclically:
/// out[i] = hip(t_i - lag dt), wrapping around the record.
Eigen::VectorXd lagged_cyclic(const Eigen::VectorXd& hip, double lag_samples);

}  // namespace tandem::fit
