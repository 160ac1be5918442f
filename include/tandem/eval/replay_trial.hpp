// Recorded trials -> eval::ReplayInputs (docs/replay.md, "Inputs"). Not real-time code: reads files,
// allocates, throws io::DataError / io::ParamError / std::invalid_argument with the file and problem.
#pragma once

#include <cmath>
#include <string>

#include "tandem/eval/replay.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/trial.hpp"

namespace tandem::eval {

/// Where the angles of a C3D trial come from.
enum class C3dAngles {
  kAuto,         ///< Plug-in-Gait angle points when the file has them, else the leg and pelvis markers
  kAnglePoints,  ///< the model's angle points (Plug-in-Gait L/RHipAngles, ..., or the column map)
  kMarkers,      ///< sagittal angles computed from the markers (io::sagittal_from_markers)
};

struct ReplayTrialOptions {
  std::string trial;        ///< .csv (angles), .mot / .sto (OpenSim IK), .c3d (angle points or markers)
  /// Column map (JSON file) of the trial. Default: .csv: time_s, hip_flexion_<l|r>_deg,
  /// knee_flexion_<l|r>_deg (data/btk_plugingait); .mot: opensim_ik_map(+1) (Rajagopal sign);
  /// .c3d: plugin_gait_map with suffix "" or "V" and the pelvis tilt when present.
  std::string map;
  /// Events: a CSV (time_s, side, event) or a C3D file. Default: the trial's own (C3D), else
  /// "<stem>_events.csv" beside an "<stem>_angles.csv", else "<id>.c3d" beside an "<id>_ik.mot",
  /// else detected on the GRF.
  std::string events;
  /// Vertical GRF (.mot) and its column map. Default: "<id>_grf.mot" and "<id>_grf_map.json" beside
  /// an "<id>_ik.mot" (data/schreiber2019_subset). Without GRF the load is synthesised from events.
  std::string grf, grf_map;
  char sound_side = 'R';    ///< 'L' or 'R'; the other leg is the prosthetic side
  /// What the controller's "hip angle" is (parameter file hip_angle_def): with kThighInclination the
  /// prosthetic-side thigh inclination is hip + pelvis_tilt when the trial has the pelvis tilt.
  io::HipAngleDef hip_angle_def = io::HipAngleDef::kHipJoint;
  double velocity_cutoff_hz = 0;   ///< low-pass before differentiation (0: plain central difference)
  double synth_load_n = 700;       ///< N, stance load of a synthesised load signal
  double reference_speed = std::nan("");  ///< m/s; overrides the slope of pelvis_tx
  C3dAngles c3d_angles = C3dAngles::kAuto;
  /// Which event labels are heel strikes and toe offs (io::load_event_vocabulary for a lab's own).
  /// Events with other labels are ignored and named in a warning, never dropped silently.
  io::EventVocabulary event_vocabulary = io::EventVocabulary::builtin();
  /// A C3D's force plates give the load and, without events, nothing else (heel strikes come from
  /// the events they are matched to); false: synthesise the load from the events as for other files.
  bool use_force_plates = true;
  /// Below this |slope| (m/s) of the progression the data has no forward progression (a treadmill, a
  /// fixed pelvis): no stride length and no speed error, and a warning says so.
  double min_progression_speed = 0.2;
  io::SagittalMarkerSet markers;  ///< marker names for C3dAngles::kMarkers (the defaults of `fit mlcm --c3d`)
};

/// The inputs of a trial that is already read (any reader; joint channels in SI, events on the
/// trial's clock). Uses o.sound_side, o.hip_angle_def, o.velocity_cutoff_hz, o.synth_load_n and
/// o.reference_speed; `progression` (m, on tr.time; may be empty) gives the stride length and the
/// reference speed. The load is synthesised from the prosthetic side's events.
ReplayInputs replay_inputs_from_trial(const io::Trial& tr, const ReplayTrialOptions& o,
                                      const Eigen::VectorXd& progression = Eigen::VectorXd());

/// A vertical GRF of both feet (kGrf channels, left and right) and where it came from.
struct GrfSource {
  bool present = false;
  io::Trial trial;                     ///< time and the two kGrf channels
  std::string what;                    ///< for the notes: the file, or the C3D's force plates
  std::vector<std::string> warnings;   ///< e.g. plate contacts no heel strike explains
};

/// The vertical GRF of both feet from a C3D's force plates (FORCE_PLATFORM types 1-4): each plate's
/// vertical force (fit::compressive), its contacts (50 / 20 N hysteresis) given to the foot whose heel
/// strike in the file's events (o.event_vocabulary) is nearest their start (fit::assign_plate_contacts).
/// Not present (with a warning) when the file has plates but no contact can be given to a foot.
GrfSource grf_from_c3d_plates(const io::C3dFile& f, const ReplayTrialOptions& o);

/// The inputs of a marker trial (io::sagittal_from_markers): thigh inclination, knee and hip joint
/// angles of both legs, the pelvis progression, the file's events; the load from `grf` when present.
ReplayInputs replay_inputs_from_markers(const fit::SagittalKinematics& k, const ReplayTrialOptions& o);
ReplayInputs replay_inputs_from_markers(const fit::SagittalKinematics& k, const ReplayTrialOptions& o, const GrfSource& grf);

/// A C3D marker trial as `tandem replay`, `tandem eval --c3d` and `tandem fit phase --c3d` all read
/// it: `k` = io::sagittal_from_markers(f, ...), the load from the file's force plates
/// (grf_from_c3d_plates, when o.use_force_plates) where they show the prosthetic foot, else
/// synthesised from its events.
ReplayInputs replay_inputs_from_c3d_markers(const io::C3dFile& f, const fit::SagittalKinematics& k,
                                            const ReplayTrialOptions& o);

/// Reads the trial (and its events / GRF) and prepares the inputs: angles in rad, velocities by
/// fit::angular_velocity, accelerations by differentiating those, the load, the progression, the
/// reference speed (option, else the least-squares slope of pelvis_tx), and notes saying what was
/// synthesised or substituted.
ReplayInputs load_replay_trial(const ReplayTrialOptions& o);

/// A load signal (N) from events of one side: `amplitude` from each heel strike to the next toe off
/// with 40 ms linear ramps, 0 in swing, plus a deterministic ripple of about 2 N (a real load cell is
/// never bit-identical from sample to sample; frozen-cell checks would fire otherwise). Before the
/// side's first event and after its last the contact state is inferred from that event.
Eigen::VectorXd synthesise_load(const Eigen::VectorXd& t, const std::vector<GaitEvent>& events, char side,
                                double amplitude);

/// Least-squares slope of x(t) (m/s for a position in m).
double slope(const Eigen::VectorXd& t, const Eigen::VectorXd& x);

}  // namespace tandem::eval
