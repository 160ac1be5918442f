// Training math of the phase estimator (`method: "phase"`, docs/phase.md): Fourier series of the
// gait phase by least squares, and the phase of recorded samples from their heel strikes. Plain
// vectors in, coefficients out; the pipeline that runs the real-time estimator over trials to
// produce these vectors is eval/phase_training.hpp.
// Not real-time code: allocates, throws std::invalid_argument naming the problem.
#pragma once

#include <array>
#include <vector>

#include "tandem/core/phase.hpp"

namespace tandem::fit {

/// Least-squares Fourier series y(p) = a0 + sum_h a_h cos(2 pi h p) + b_h sin(2 pi h p) of the
/// samples (p_i, y_i), p in cycles, with a ridge penalty `ridge` x n on every coefficient but a0
/// (0: plain least squares). Solved by LDLT of the normal equations (2H+1 unknowns).
/// std::invalid_argument if sizes differ, a value is not finite, harmonics is outside 0..8, or there
/// are fewer samples than coefficients.
PhaseFourier<double> fit_phase_fourier(const std::vector<double>& p, const std::vector<double>& y, int harmonics,
                                       double ridge = 0);

/// The knee model q = sum_j B_j(p) (a_j + b_j x + c_j y) of PhaseKneeModel by least squares: one
/// system of 3 (2H+1) unknowns, ridge as above (not on the constant of a). Returns the three series
/// a, b, c (the model's term[0..2]); the clamp ranges are the caller's.
std::array<PhaseFourier<double>, kPhaseKneeTerms> fit_phase_knee(const std::vector<double>& p,
                                                                 const std::vector<double>& x,
                                                                 const std::vector<double>& y,
                                                                 const std::vector<double>& knee, int harmonics,
                                                                 double ridge = 0);

/// The gait phase (cycles, 0 at a heel strike) of each time t from the sorted heel-strike times of
/// one side: (t - hs_k) / (hs_{k+1} - hs_k) inside a whole stride, -1 outside every whole stride.
std::vector<double> phase_from_heel_strikes(const std::vector<double>& t, const std::vector<double>& heel_strikes);

/// x - round(x): the signed difference of two phases (cycles), in [-0.5, 0.5].
double wrap_phase(double x);

/// Circular mean of phases (cycles), in [0, 1); std::invalid_argument if empty.
double circular_mean(const std::vector<double>& phases);

}  // namespace tandem::fit
