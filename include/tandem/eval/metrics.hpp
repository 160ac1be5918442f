// Gait metrics that both papers report (not real-time code). Inputs in SI (rad, s, m, m/s) unless a
// name says otherwise. Every function checks its inputs and throws std::invalid_argument on
// mismatched sizes, too few samples or non-increasing times.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

namespace tandem::eval {

/// Root-mean-square error and Pearson correlation of an estimate against a measurement.
struct TrackingError {
  double rmse = 0;
  double correlation = 0;
  double max_abs = 0;
};
TrackingError tracking_error(const Eigen::VectorXd& estimate, const Eigen::VectorXd& measured);

/// A gait event: time (s) and side ('L' or 'R').
struct GaitEvent {
  double t = 0;
  char side = 'R';
  enum Kind { kHeelStrike, kToeOff } kind = kHeelStrike;
};

/// Cycle boundaries (heel strike to next heel strike of the same side) within [t0, t1].
std::vector<std::pair<double, double>> gait_cycles(const std::vector<GaitEvent>& events, char side);

/// Per-cycle peak swing flexion: the maximum of the knee angle within each cycle, its value and its
/// timing in % of the cycle; the error of an estimate against the measured knee. Each cycle's samples
/// (t0 <= t <= t1) are found by bisection: O(cycles log n + the samples inside the cycles).
struct PeakFlexionError {
  int cycles = 0;
  double mean_peak_error = 0;      ///< rad, estimate peak - measured peak, mean over cycles
  double mean_abs_peak_error = 0;  ///< rad
  double mean_timing_error = 0;    ///< % of the cycle, estimate - measured, mean over cycles
  double mean_abs_timing_error = 0;
  std::vector<double> peak_error;    ///< per cycle, rad
  std::vector<double> timing_error;  ///< per cycle, %
};
PeakFlexionError peak_flexion_error(const Eigen::VectorXd& t, const Eigen::VectorXd& estimate,
                                    const Eigen::VectorXd& measured,
                                    const std::vector<std::pair<double, double>>& cycles);

/// Stance and swing from heel strikes and toe offs of one side (paper 1, Sec. III; paper 2, Fig. 8):
/// per complete cycle, stance = toe off - heel strike, swing = next heel strike - toe off.
struct StanceSwing {
  int cycles = 0;
  double stance_to_swing = 0;       ///< mean of per-cycle stance / swing
  double stance_to_swing_sd = 0;
  double stance_percent = 0;        ///< mean of per-cycle 100 * stance / cycle
  double stance_percent_sd = 0;
  std::vector<double> per_cycle_ratio;
  std::vector<double> per_cycle_stance_percent;
};
StanceSwing stance_swing(const std::vector<GaitEvent>& events, char side);

/// Stride length per cycle from the progression of a point (e.g. pelvis or heel marker, m) sampled
/// at times t: the displacement between successive heel strikes of the same side.
std::vector<double> stride_lengths(const Eigen::VectorXd& t, const Eigen::VectorXd& progression,
                                   const std::vector<std::pair<double, double>>& cycles);

/// Walking speed estimation error (paper 2, Table III): mean and standard deviation of
/// |estimated - actual| over the given estimates (m/s).
struct SpeedError {
  double mean_abs = 0;
  double sd_abs = 0;
  double mean_signed = 0;
  int n = 0;
};
SpeedError speed_error(const std::vector<double>& estimated, double actual);

/// Tracking error of an estimate within each cycle (the samples with t0 <= t <= t1, found by
/// bisection as for peak_flexion_error); cycles without at least 2 samples are skipped. Mean and
/// sample sd over cycles.
struct CycleTracking {
  int cycles = 0;
  double rmse_mean = 0, rmse_sd = 0;
  double correlation_mean = 0;
  std::vector<double> rmse, correlation;  ///< per cycle
};
CycleTracking per_cycle_tracking(const Eigen::VectorXd& t, const Eigen::VectorXd& estimate,
                                 const Eigen::VectorXd& measured,
                                 const std::vector<std::pair<double, double>>& cycles);

/// A signal normalised to the gait cycle: each cycle (t0, t1) resampled at n points 0..100 % by
/// linear interpolation, then mean and sample sd over cycles at every point (the papers' plots).
/// Cycles not covered by t are skipped. n >= 2.
struct CycleProfile {
  int cycles = 0;
  Eigen::VectorXd percent;  ///< n points 0..100
  Eigen::VectorXd mean, sd;
  Eigen::MatrixXd rows;     ///< cycles x n
};
CycleProfile cycle_profile(const Eigen::VectorXd& t, const Eigen::VectorXd& x,
                           const std::vector<std::pair<double, double>>& cycles, int n = 101);

/// Linear interpolation of (t, x) at time q (clamped to the ends).
double interpolate(const Eigen::VectorXd& t, const Eigen::VectorXd& x, double q);

}  // namespace tandem::eval
