// Scenario library of the level-1 simulation (docs/simulation.md, "Scenarios"): what the thigh, the
// observed (sound) joints and the ground do over a run, built from the bundled recordings.
//
//  - recorded: one bundled trial as it was recorded (BTK Plug-in-Gait angles, 100 Hz, ~3 strides),
//    the vertical load synthesised from its events (the angle CSVs carry no forces).
//  - steady:   the trial's mean gait cycle (a periodic Fourier series of the cycles between heel
//    strikes of the prosthetic side) repeated for N strides at the recorded speed.
//  - ramp:     speed 0 -> v_max -> 0 at a constant rate (MLCM paper, Sec. IV: 0.1 km/h per second),
//    built from the same cycle: cadence from a constant walk ratio (step length / step rate, Murakami &
//    Otaka 2017, J Phys Ther Sci 29:722) anchored at the recording, hip excursion proportional to the
//    stride length (Eq. 11 of the MLCM paper is that geometry), knee excursion proportional to the
//    square root of the hip excursion (the ratio of knee to hip range over Froude speeds 0.1-0.8 in the
//    Moissenet 2019 speed regression, which is not bundled: see docs/simulation.md).
//  - start_stop: standing, gait initiation within 1 s, N strides, a sudden stop within 0.5 s, standing.
// Every generated scenario begins with an off-ground pre-roll (the MLCM paper holds the prosthesis
// off the ground before each trial to zero the IMU and the load cell; the supervisor soft-starts in it).
//
// The thigh channel is the prosthetic-side hip joint angle of the recording standing in for the
// thigh inclination (the BTK angle files carry no pelvis tilt). Loads: 1.25 BW (sin(pi s) +
// 0.3 sin(3 pi s)) over stance fraction s (peaks ~1.15 BW, valley ~0.9 BW), BW/2 when standing; the
// plant applies it along the foot-hip line at the recorded knee angle (knee_load_moment()).
#pragma once

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "tandem/io/trial.hpp"
#include "tandem/eval/replay.hpp"
#include "tandem/sim/closed_loop.hpp"

namespace tandem::sim {

/// One gait cycle (prosthetic-side heel strike to the next) of four channels as periodic Fourier
/// series in the cycle phase p in [0, 1): 0 thigh (prosthetic hip), 1 sound hip, 2 sound knee,
/// 3 prosthetic knee (rad).
struct GaitCycle {
  static constexpr int kChannels = 4;
  std::string source;
  double period = 1.0;           ///< s, mean recorded cycle time
  double stance_fraction = 0.6;  ///< prosthetic toe off, fraction of the cycle
  double sound_hs = 0.5;         ///< sound-side heel strike, fraction of the cycle
  double sound_to = 0.1;         ///< sound-side toe off, fraction of the cycle
  double leg_length = 0.92;      ///< m (Eq. 11 of the MLCM paper)
  int cycles = 0;                ///< recorded cycles averaged
  Eigen::MatrixXd a, b;          ///< kChannels x (harmonics + 1): cos and sin coefficients
  double value(int channel, double phase) const;
  /// Eq. 11 stride of the thigh channel's extremes (m) and the cycle's speed stride/period (m/s).
  double stride() const;
  double speed() const { return stride() / period; }
};

/// The mean cycle of a bundled angle CSV (time_s, hip/knee_flexion_{l,r}_deg) with its events CSV.
/// prosthetic_side 'R' or 'L' (the other side is the observed sound side). Throws io::DataError if
/// the trial has fewer than one complete cycle of the prosthetic side.
GaitCycle mean_cycle_from_csv(const std::string& angles_csv, const std::string& events_csv, char prosthetic_side = 'R',
                              int harmonics = 10, double leg_length = 0.92);

/// The speed-cadence-amplitude model of generated scenarios (see the file comment).
struct GaitScaling {
  double walk_ratio = 0;          ///< m per (steps/min), from the anchor cycle
  double anchor_speed = 1;        ///< m/s
  double anchor_stride = 1;       ///< m
  double period_max = 2.0;        ///< s, slowest cycle (MLCM accepted period range 0.9..2.0 s)
  double knee_exponent = 0.5;     ///< knee excursion factor = hip factor ^ this
  explicit GaitScaling(const GaitCycle& anchor);
  GaitScaling() = default;
  double period(double v) const;  ///< s, cycle time at speed v (m/s); v <= 0: period_max
  double hip_factor(double v) const { return v > 0 ? v * period(v) / anchor_stride : 0.0; }
};

struct ScenarioOptions {
  double preroll = 2.0;          ///< s off the ground before walking (thigh still, no load)
  double body_mass = 75;         ///< kg (paper 2's design subject), scales the synthesised load
  double dt = 0.001;             ///< s, sampling of generated scenarios
  double stand_hip = 0.0;        ///< rad, hip angle when standing
  double stand_knee = 0.0872664626;  ///< rad (5 deg), knee angle when standing
  double walk_load_amplitude = 0.3;  ///< hip factor at and above which stance/swing loads are full
  /// The simulated (prosthetic) leg, 'L' or 'R': make_scenario takes that leg's thigh and recorded
  /// knee and the other leg's hip and knee as the sound side; generated scenarios name their events so.
  char prosthetic_side = 'R';
};

/// A speed profile v(t) (m/s, t from the end of the pre-roll) turned into a scenario of `duration` s
/// (after the pre-roll) from a cycle with the scaling model.
Scenario scenario_from_speed(const std::string& name, const GaitCycle& cycle, const GaitScaling& scaling,
                             const std::function<double(double)>& speed, double duration, const ScenarioOptions& o);

/// One bundled trial as recorded (plus pre-roll and the synthesised load).
Scenario scenario_recorded(const std::string& angles_csv, const std::string& events_csv, char prosthetic_side,
                           const ScenarioOptions& o);
/// Any recording as `tandem replay` reads it (eval::load_replay_trial: an OpenSim .mot/.sto, a C3D with
/// model angles or markers only, force plates or the load synthesised from the events), run as
/// recorded: the prosthetic side's thigh (the replay's MLCM hip input) and knee, the sound side's hip and
/// knee with their velocities, the replay's load, both sides' events, plus the off-ground pre-roll.
/// io::DataError when the recording is not uniformly sampled (within 1 % of its mean interval).
Scenario scenario_from_recording(const eval::ReplayInputs& in, const ScenarioOptions& o);
/// The mean cycle repeated: 1 s speed-up, then `strides` cycles at the recorded speed.
Scenario scenario_steady(const GaitCycle& c, int strides, const ScenarioOptions& o);
/// 0 -> v_max -> 0 at `rate` (m/s per s).
Scenario scenario_speed_ramp(const GaitCycle& c, double v_max, double rate, const ScenarioOptions& o);
/// Standing `stand_before` s, start within 1 s, `strides` strides, stop within 0.5 s, stand `stand_after` s.
Scenario scenario_start_stop(const GaitCycle& c, double stand_before, int strides, double stand_after,
                             const ScenarioOptions& o);

/// Named scenarios of the library: "steady", "recorded", "ramp", "start_stop" (the bundled BTK trial
/// PiG_Motion3_FF, prosthetic side o.prosthetic_side), a path to an angle CSV (its events in
/// <stem minus _angles>_events.csv beside it), or a path to a .c3d, .mot or .sto recording
/// (scenario_from_recording with load_replay_trial's defaults), run as recorded. `resource` maps a repository-relative
/// path to a real one. Throws std::invalid_argument on an unknown name, io::DataError on bad files.
Scenario make_scenario(const std::string& name_or_path, const ScenarioOptions& o,
                       const std::function<std::string(const std::string&)>& resource);
/// The names make_scenario knows, with a one-line description each.
std::vector<std::pair<std::string, std::string>> scenario_names();

/// Vertical load of one foot in stance at stance fraction s in [0, 1] (N).
double stance_load(double s, double body_mass);

/// The vertical load (N) of the `side` foot ('L' or 'R') at the times `t`, synthesised from its gait
/// events (io::kFootStrike / io::kFootOff, any order): stance_load() over each stance from a heel
/// strike to the next toe off, 0 in swing. A stance still open at the end lasts 0.6 s past the last
/// time; a toe off before the first heel strike closes a stance that began 0.4 s before t(0). The one
/// load model of recorded trials: `tandem sim` (scenario_recorded) and `tandem run`'s sim backend.
Eigen::VectorXd stance_load_from_events(const Eigen::VectorXd& t, const std::vector<io::Event>& events, char side,
                                        double body_mass);

}  // namespace tandem::sim
