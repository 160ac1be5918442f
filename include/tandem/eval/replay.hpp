// Offline replay (`tandem replay`, docs/replay.md): any controller behind the common Controller<S>
// interface, driven sample by sample by a recorded trial through its real step() (the device's code
// path, dt from the samples' timestamps), and the metrics of both papers on the result.
//
// Three layers, so that tests and the benchmark can use each alone:
//   1. ReplayInputs: a recorded trial prepared in SI (replay_trial.hpp reads files into it).
//   2. make_samples<S>() builds one Sample<S> per recorded sample; replay_samples<S>() is the hot
//      loop (reset, then step() per sample; no allocation, no I/O). One code path for every controller:
//      every Sample carries all channels and each controller reads the ones it uses:
//        human_angle/velocity/accel[0, 1] = sound-side hip and knee (CLME, Eq. 1)
//        thigh_angle = prosthetic-side hip (MLCM), load_fz = prosthetic-side load (MLCM, FSM)
//        motor_angle/velocity = the recorded prosthetic-side knee x transmission ratio
//      The replay is open loop: the recorded knee, not the prosthesis, moves; the torque is what the
//      controller would command to a knee that is where the person's knee was.
//   3. replay() runs 2 and makes an io::RunRecord (time series + metrics); add_run_metrics() computes
//      the metrics from a record's columns, so a simulation run can be scored the same way.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "tandem/core/controller.hpp"
#include "tandem/eval/metrics.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/run_record.hpp"

namespace tandem::eval {

/// A recorded trial prepared for replay, SI units, one entry per sample.
struct ReplayInputs {
  std::string source;                 ///< trial file(s)
  Eigen::VectorXd t;                  ///< s, strictly increasing
  char prosthetic_side = 'L';         ///< 'L' or 'R': the replaced leg (its knee is the ground truth)
  Eigen::VectorXd sound_hip, sound_knee;                    ///< rad (CLME inputs)
  Eigen::VectorXd sound_hip_velocity, sound_knee_velocity;  ///< rad/s
  Eigen::VectorXd sound_hip_accel, sound_knee_accel;        ///< rad/s^2 (CLME input order 3)
  Eigen::VectorXd thigh;              ///< rad, prosthetic-side hip angle given to MLCM (see notes)
  Eigen::VectorXd load;               ///< N, prosthetic-side axial load (GRF or synthesised)
  Eigen::VectorXd knee, knee_velocity;  ///< rad, rad/s: the measured prosthetic-side knee
  Eigen::VectorXd progression;        ///< m, forward position of the pelvis; empty if unknown
  double reference_speed = std::nan("");  ///< m/s, walking speed of the trial; NaN if unknown
  /// m, the prosthetic side's leg length from the trial's metadata (C3D PROCESSING LLegLength /
  /// RLegLength); NaN if the file does not give it.
  double leg_length = std::nan("");
  std::vector<GaitEvent> events;      ///< heel strikes and toe offs, both sides when known
  std::vector<std::string> notes;     ///< where the data or their preparation differ from a device
  /// What the user must know about the data (ignored events, no progression, doubtful units): also
  /// in the run's notes as "warning: ...", and printed by tandem replay on stderr.
  std::vector<std::string> warnings;
  /// The files read, with their role ("trial", "map", "events", "grf", "grf_map"), as given or found.
  std::vector<std::pair<std::string, std::string>> files;
  /// std::invalid_argument naming the field: sizes, non-finite values, non-increasing time, side.
  void validate() const;
};

/// One Sample<S> per recorded sample (seq = index). `transmission_ratio` converts the recorded knee
/// to the motor side (Sample::motor_angle = knee * ratio).
template <typename S>
std::vector<Sample<S>> make_samples(const ReplayInputs& in, double transmission_ratio);

/// The replay loop: c.reset(), then out[i] = c.step(in[i]). `out` must have in.size() entries
/// (allocated by the caller; the loop itself does not allocate).
template <typename S>
void replay_samples(Controller<S>& c, const std::vector<Sample<S>>& in, std::vector<Command<S>>& out);

/// A controller loaded from a parameter file, with what the replay needs to know about it.
template <typename S>
struct ReplayController {
  std::unique_ptr<Controller<S>> controller;
  io::ParamInfo info;
  double transmission_ratio = 1;   ///< motor rad per joint rad of the knee drive
  int clme_input_order = 2;        ///< CLME only
};
/// Loads any method's parameter file (io::load_controller's dispatch on "method"). `expected`:
/// "clme", "mlcm", "fsm", "phase" or "" (any); a different method is a ParamError.
template <typename S>
ReplayController<S> load_replay_controller(const std::string& params_path, const std::string& expected = "");

struct ReplayMeta {
  std::string params_path, params_name, params_hash;
  std::string command;             ///< the command line, for the run record
  double transmission_ratio = 1;
  std::vector<std::string> notes;  ///< added to the inputs' notes
};

/// Runs the controller over the inputs and returns the run record: the time series (columns by
/// controller, see docs/replay.md), the events, the notes and the metrics of add_run_metrics().
template <typename S>
io::RunRecord replay(Controller<S>& c, const ReplayInputs& in, const ReplayMeta& meta);

/// Metrics of a run from its columns (docs/replay.md lists them):
///  - knee_* against knee_measured_deg: ref_angle_deg (RMSE, r, max), ref_velocity_degps, and the
///    raw mapping output (raw_angle_deg / raw_velocity_degps) when present;
///  - peak swing flexion error and timing error (% cycle), per-cycle RMSE mean and sd, over the cycles
///    of the prosthetic side (RunRecord::prosthetic_side, else the metric "prosthetic_side_left": 1 left, 0 right; else the side with more
///    heel strikes);
///  - stance/swing ratio and stance % per side from the events;
///  - stride length from the column progression_m, when present;
///  - speed error (paper 2, Table III) when the metric reference_speed_ms and a speed_kmh column exist:
///    the estimate at every heel strike (column heel_strike) after the first two, which still hold
///    the start-up values.
/// Existing metrics of the same name are overwritten.
void add_run_metrics(io::RunRecord& r);

/// The run's events (kind "heel_strike", else a toe off) as the metrics' GaitEvent list.
std::vector<GaitEvent> gait_events(const io::RunRecord& r);

}  // namespace tandem::eval
