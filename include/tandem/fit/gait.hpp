// Gait tools for recorded trials (not real-time code; docs/gait_tools.md): resampling to a common
// rate, zero-phase low-pass filtering, angular velocity by differentiation, heel strike / toe off
// from the vertical ground reaction force (hysteresis) or from the file's events, segmentation into
// gait cycles (heel strike to the next heel strike of the same leg), normalisation to 0..100 %, and
// the explicit conversion between the hip joint angle and the thigh inclination.
//
// Errors: std::invalid_argument for bad arguments (sizes, rates, thresholds), io::DataError naming
// the trial's file when the data cannot give what is asked (missing channel, cycle outside the data).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "tandem/io/trial.hpp"

namespace tandem::fit {

// ---- resampling and filtering -------------------------------------------------------------

/// Linear interpolation of (t, x) at the times tq (t strictly increasing; every tq within
/// [t(0), t(end)], else std::invalid_argument).
Eigen::VectorXd interpolate(const Eigen::VectorXd& t, const Eigen::VectorXd& x, const Eigen::VectorXd& tq);

/// Uniform grid t0, t0 + 1/rate, ... up to t1 (inclusive within 1e-9 s).
Eigen::VectorXd uniform_grid(double t0, double t1, double rate);

/// True when the sampling is uniform: every step within `rel_tol` of the mean step.
bool is_uniform(const Eigen::VectorXd& t, double rel_tol = 1e-3);

/// Zero-phase low-pass: a 2nd-order Butterworth (bilinear transform, pre-warped) run forwards and
/// backwards, the ends extended by point reflection and the filter started in its steady state.
/// Net gain 1 / (1 + (tan(pi f / fs) / tan(pi fc / fs))^4): 0.5 (-6 dB) at fc, no phase shift.
/// Needs uniform sampling; fc must be below 0.5 fs.
Eigen::VectorXd lowpass(const Eigen::VectorXd& x, double sample_rate_hz, double cutoff_hz);

struct ResampleOptions {
  double rate_hz = 100;     ///< the common rate
  /// When the trial is sampled faster than rate_hz, low-pass each channel at 0.4 x rate_hz before
  /// interpolating (otherwise content above the new Nyquist frequency would alias).
  bool antialias = true;
};

/// The trial's channels on a uniform grid from its first to its last sample (linear interpolation).
/// Events, analog channels and metadata are kept unchanged (events are times, not samples).
io::Trial resample(const io::Trial& trial, const ResampleOptions& opt);

// ---- angular velocity ---------------------------------------------------------------------

/// d(angle)/dt: optional zero-phase low-pass at `cutoff_hz` (0: none), then the central difference
/// of signal.hpp (one-sided at the ends). Velocity gain at frequency f (uniform dt):
///   [1 / (1 + (tan(pi f dt) / tan(pi fc dt))^4)] * sin(2 pi f dt) / (2 pi f dt).
Eigen::VectorXd angular_velocity(const Eigen::VectorXd& t, const Eigen::VectorXd& angle, double cutoff_hz);

/// Adds a velocity channel (rad/s) for every angle channel that has none. Returns how many it added.
int add_velocities(io::Trial& trial, double cutoff_hz);

// ---- events -------------------------------------------------------------------------------

/// Contact detection on a vertical ground reaction force with hysteresis: a contact starts when the
/// force rises above `on_n` and ends when it falls below `off_n` (off_n < on_n). The heel strike is
/// reported where the force last rose through `off_n` before reaching `on_n`, the toe off where it
/// falls through `off_n`, both linearly interpolated between samples. A contact in progress at the
/// start (or end) of the record gives no heel strike (toe off). Contacts shorter than
/// `min_contact_s` are dropped; a swing shorter than `min_swing_s` joins its two contacts.
struct ContactParams {
  double on_n = 150;            ///< N
  double off_n = 30;            ///< N
  double min_contact_s = 0.1;   ///< s
  double min_swing_s = 0.1;     ///< s
  double smooth_hz = 0;         ///< optional zero-phase low-pass of the force before detection (0: none)
};

/// Foot Strike / Foot Off events of one side from its force, sorted by time.
std::vector<io::Event> detect_contacts(const Eigen::VectorXd& t, const Eigen::VectorXd& fz, io::Side side,
                                       const ContactParams& p);
/// Both sides' events from the trial's kGrf channels (DataError if the trial has none).
std::vector<io::Event> events_from_grf(const io::Trial& trial, const ContactParams& p);

// ---- force plates -----------------------------------------------------------------------------

/// A plate's vertical force made compressive-positive: a plate's z axis may point up or down, but a
/// foot only ever pushes on it, so the sign is the one that makes the largest |value| positive.
Eigen::VectorXd compressive(const Eigen::VectorXd& fz);

/// One foot's contact with a force plate.
struct PlateContact {
  int plate = 0;                ///< index into the plates' forces
  double on = 0, off = 0;       ///< s
  io::Side side = io::Side::kNone;  ///< kNone: no heel strike of the events explains it
};

/// The contacts on each plate's (compressive) vertical force (detect_contacts), each given to the side
/// of the events' heel strike (io::kFootStrike with a side) nearest its start within `tol` s.
std::vector<PlateContact> assign_plate_contacts(const Eigen::VectorXd& t, const std::vector<Eigen::VectorXd>& fz,
                                                const std::vector<io::Event>& events, const ContactParams& p,
                                                double tol = 0.15);

/// The vertical load of one side on the plates' time: the force of the plate of each of its contacts
/// inside that contact, 0 elsewhere (off the plates the load is unknown: 0, even in stance).
Eigen::VectorXd side_load_from_plates(const Eigen::VectorXd& t, const std::vector<Eigen::VectorXd>& fz,
                                      const std::vector<PlateContact>& contacts, io::Side side);

// ---- cycles and normalisation -------------------------------------------------------------

struct GaitCycle {
  io::Side side = io::Side::kNone;
  double start = 0;             ///< s, heel strike
  double end = 0;               ///< s, next heel strike of the same side
  double toe_off = -1;          ///< s, the side's first Foot Off inside the cycle; < 0 if none
  double duration() const { return end - start; }
  /// Stance fraction 0..1 (toe off), or -1 without a toe off.
  double stance() const { return toe_off >= start ? (toe_off - start) / (end - start) : -1.0; }
};

struct CycleLimits {
  double min_s = 0.4;           ///< shorter cycles are rejected (double-counted strikes)
  double max_s = 3.0;           ///< longer ones too (a missed strike, a pause)
  bool require_toe_off = true;  ///< a cycle must contain exactly one toe off of its side
};

/// Gait cycles of one side from events labelled io::kFootStrike / io::kFootOff (from a file or from
/// detect_contacts). Rejected candidates are described in `rejected` (if given), never dropped silently.
std::vector<GaitCycle> gait_cycles(const std::vector<io::Event>& events, io::Side side, const CycleLimits& lim = {},
                                   std::vector<std::string>* rejected = nullptr);

/// x over one cycle at n equally spaced points 0, 100/(n-1), ..., 100 % (linear interpolation).
/// std::invalid_argument if the cycle is not inside [t(0), t(end)] or n < 2.
Eigen::VectorXd normalise_cycle(const Eigen::VectorXd& t, const Eigen::VectorXd& x, const GaitCycle& c, int n = 101);
/// One row per cycle.
Eigen::MatrixXd normalise_cycles(const Eigen::VectorXd& t, const Eigen::VectorXd& x, const std::vector<GaitCycle>& cycles,
                                 int n = 101);

// ---- hip joint angle vs thigh inclination --------------------------------------------------

/// Sagittal-plane convention (trial.hpp): hip joint angle = thigh relative to the pelvis, flexion
/// positive; pelvis_tilt positive in the same rotational sense (posterior tilt, OpenSim); thigh
/// inclination = thigh relative to the vertical, flexion (knee forward) positive. Then
///   thigh = hip + pelvis_tilt,   hip = thigh - pelvis_tilt.
/// With Plug-in-Gait's anterior-positive pelvic tilt, map it with sign -1 first.
Eigen::VectorXd thigh_inclination(const Eigen::VectorXd& hip_joint, const Eigen::VectorXd& pelvis_tilt);
Eigen::VectorXd hip_joint_from_thigh(const Eigen::VectorXd& thigh, const Eigen::VectorXd& pelvis_tilt);
/// Adds the kThigh angle channel of `side` from its hip angle and the pelvis tilt; DataError naming
/// the file if either is missing (a thigh inclination is never made up without the pelvis tilt).
void add_thigh_inclination(io::Trial& trial, io::Side side);

}  // namespace tandem::fit
