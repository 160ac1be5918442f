// `tandem eval` (docs/evaluation.md): the leave-one-subject-out benchmark of every knee estimator on
// the same folds and the same scoring.
//
//   trials (manifests of CSV/.mot/C3D trials, marker C3D trials) -> EvalTrial: one per trial and
//   prosthetic side (able-bodied data: each trial twice), the replay inputs and the whole strides of
//   the prosthetic side
//   -> for every subject s (a fold): every method is trained on the trials of the other subjects
//      (EvalMethod::train), then estimates the knee of each trial of s (replayed sample by sample
//      through the real step() for the controllers: make_samples / replay_samples, replay.hpp)
//   -> scores over whole strides only (heel strike to the next heel strike of the prosthetic side,
//      from the file's events): knee angle RMSE, Pearson r, peak swing flexion error and its timing
//      (% cycle), knee velocity RMSE; samples the estimator flags kFaultNotReady are excluded and
//      counted; per subject, then mean and sd over subjects and pooled over every scored sample.
//
// Methods (standard_methods): the training mean knee curve at the gait phase (an oracle bound that
// knows the scored stride's heel strikes, and the causal version: last heel strike and previous
// period), CLME (one BLUE fit per fold, eval/clme_training.hpp; outputs Eq. 1 raw and Kalman), MLCM
// (fit::fit_mlcm on the training strides, eval/mlcm_training.hpp), the phase estimator
// (eval::fit_phase on the training trials, eval/phase_training.hpp), and fixed parameter files
// (fixed_params_method) scored on every subject without fitting. A new estimator is one more
// EvalMethod.
// Not real-time code: allocates and throws (std::invalid_argument, io::DataError, io::ParamError).
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tandem/core/clme.hpp"
#include "tandem/core/mlcm.hpp"
#include "tandem/core/phase.hpp"
#include "tandem/eval/replay.hpp"
#include "tandem/fit/gait.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/params.hpp"

namespace tandem::eval {

// ---- trials ------------------------------------------------------------------------------------

/// One recorded trial with one prosthetic side: what every method is trained on and scored on.
struct EvalTrial {
  std::string subject;       ///< the unit of leave-one-subject-out
  std::string name;          ///< "<file name> <L|R>" (the prosthetic side)
  std::string file;
  ReplayInputs inputs;       ///< inputs.thigh: the MLCM hip input of the benchmark's hip_angle_def
  /// The prosthetic-side hip input of each definition, indexed by io::HipAngleDef (for parameter
  /// files that expect the other one); inputs.thigh is one of them.
  Eigen::VectorXd hip_input[2];
  std::vector<fit::GaitCycle> strides;  ///< whole strides of the prosthetic side: the scored samples
  std::vector<std::string> notes;       ///< strides refused, frames trimmed, stand-ins
  /// The inputs with the hip input of `def` (a copy).
  ReplayInputs inputs_for(io::HipAngleDef def) const;
};

/// An EvalTrial from inputs prepared elsewhere (tests, other readers): strides = whole_strides(in,
/// limits); both hip inputs are in.thigh unless given.
EvalTrial make_eval_trial(const std::string& subject, const std::string& name, ReplayInputs in,
                          const fit::CycleLimits& limits = {});

struct EvalInputOptions {
  std::vector<std::string> manifests;  ///< trial manifests (io/manifest.hpp); paths relative to each manifest
  std::string manifest_base;           ///< "" or the folder of the manifests' trial files (overrides "base")
  std::vector<std::string> c3d;        ///< marker trials; subject = file name up to the first '_'
  io::SagittalMarkerSet markers;       ///< marker names of the C3D trials
  /// "left", "right" or "both" (each trial twice: prosthetic left with the right leg as the sound
  /// side, and the reverse); "" = a manifest's "prosthetic_side", else both.
  std::string prosthetic_side;
  io::HipAngleDef hip_angle_def = io::HipAngleDef::kThighInclination;  ///< the MLCM hip input
  double velocity_cutoff_hz = 0;       ///< low-pass before differentiating (0: central differences)
  fit::CycleLimits stride_limits{};    ///< which strides count
  std::function<void(std::size_t, std::size_t)> progress;  ///< per file read (may be empty)
};

/// Reads every trial (manifest trials through io::read_gait_trial and replay_inputs_from_trial,
/// marker trials through io::sagittal_from_markers and replay_inputs_from_c3d_markers: the load from
/// the file's force plates, as tandem replay reads it). DataError naming the file on any problem.
std::vector<EvalTrial> load_eval_trials(const EvalInputOptions& o);

/// Distinct subjects in order of first appearance.
std::vector<std::string> eval_subjects(const std::vector<EvalTrial>& trials);

// ---- estimates and scores ----------------------------------------------------------------------

/// An estimator's knee on one trial, one entry per sample of the trial's inputs.
struct KneeEstimate {
  Eigen::VectorXd angle, velocity;     ///< rad, rad/s
  std::vector<std::uint32_t> faults;   ///< fault bits; kFaultNotReady: excluded from the scores
};

/// Figures over a set of scored samples and strides. Angles in deg, velocities in deg/s; NaN when
/// there is nothing to score.
struct Scores {
  std::size_t samples = 0;       ///< scored (inside whole strides and ready)
  std::size_t not_ready = 0;     ///< inside whole strides but flagged kFaultNotReady (excluded)
  std::size_t with_faults = 0;   ///< scored samples that carried other fault bits (kept; not kFaultPeriodAssumed)
  std::size_t period_assumed = 0;  ///< scored samples flagged kFaultPeriodAssumed (the start/stop gait values; kept)
  std::size_t strides = 0;       ///< whole strides offered
  std::size_t peak_strides = 0;  ///< strides with every sample ready: the peak figures' strides
  double rmse_deg = std::nan(""), r = std::nan(""), velocity_rmse_degps = std::nan("");
  double peak_error_deg = std::nan(""), peak_abs_error_deg = std::nan("");        ///< estimate - measured
  double timing_error_pct = std::nan(""), timing_abs_error_pct = std::nan("");    ///< % cycle, estimate - measured
  double coverage() const {      ///< scored / (scored + not ready)
    return samples + not_ready ? static_cast<double>(samples) / static_cast<double>(samples + not_ready) : std::nan("");
  }
};

/// Sums from which Scores are computed; add() pools trials, subjects, everything.
class ScoreAccumulator {
 public:
  /// Scores `e` against the trial's measured knee over its whole strides (samples t0 <= t < t1 of
  /// each stride). The peak swing flexion is the largest knee angle of a stride, its timing in % of
  /// the stride's duration; peaks only over strides whose samples are all ready.
  void add(const EvalTrial& trial, const KneeEstimate& e);
  void add(const ScoreAccumulator& other);
  Scores scores() const;

 private:
  std::size_t n_ = 0, not_ready_ = 0, faulty_ = 0, assumed_ = 0, strides_ = 0, peak_strides_ = 0;
  double se_ = 0, sev_ = 0;                             // squared errors, rad^2, (rad/s)^2
  double sx_ = 0, sy_ = 0, sxx_ = 0, syy_ = 0, sxy_ = 0;  // for r (x estimate, y measured, rad)
  double peak_ = 0, peak_abs_ = 0, timing_ = 0, timing_abs_ = 0;
};

/// Whole strides of `trial` normalised to 0..100 % (n points; rows = strides whose samples are all
/// ready), deg: the measured knee and the estimate, for the mean +- sd figures.
struct StrideCurves {
  Eigen::MatrixXd measured, estimated;
  std::vector<std::string> subject;  ///< per row
  void add(const EvalTrial& trial, const KneeEstimate& e, int n = 101);
};

// ---- methods -----------------------------------------------------------------------------------

/// A method trained on one fold (or a fixed parameter file): estimates the knee of a held-out trial.
class FoldEstimator {
 public:
  virtual ~FoldEstimator() = default;
  /// One estimate per output of its method (EvalMethod::outputs), in that order.
  virtual std::vector<KneeEstimate> estimate(const EvalTrial& trial) = 0;
};

/// What a method trains on: every trial of the subjects other than `held_out`.
struct TrainingFold {
  std::string held_out;
  std::vector<const EvalTrial*> train;
  /// The training trials' replay inputs (a copy each), e.g. for a trainer on std::vector<ReplayInputs>.
  std::vector<ReplayInputs> inputs() const;
};

struct MethodOutput {
  std::string key;    ///< column of the tables and the JSON ("clme_kalman")
  std::string label;  ///< for people ("CLME, Kalman (Eq. 1 + filter)")
};

struct EvalMethod {
  std::string id;                     ///< "clme", "mlcm", "mean_curve", a parameter file's name, ...
  std::vector<MethodOutput> outputs;  ///< what one trained estimator gives (CLME: raw and Kalman)
  std::string description;            ///< one paragraph for the page and the docs
  bool fitted = true;                 ///< false: a fixed parameter file, the same in every fold
  /// Trains on the fold; notes (e.g. a fallback) go to `notes`. May throw: the fold then has no
  /// estimate for this method and the reason is reported.
  std::function<std::unique_ptr<FoldEstimator>(const TrainingFold&, std::vector<std::string>& notes)> train;
  /// A fixed parameter file's header (fixed_params_method): a file recorded for one leg is refused
  /// by run_benchmark when a trial side of the other leg is scored (io::check_prosthetic_side).
  std::optional<io::ParamInfo> file = std::nullopt;
};

/// Which Command fields an output reads.
enum class CommandOutput { kReference, kRaw };  ///< ref_angle/ref_velocity, raw_angle/raw_velocity

/// A controller replayed over each held-out trial through the real step() (make_samples,
/// replay_samples), with the inputs of `hip_def`; one KneeEstimate per entry of `outputs`.
std::unique_ptr<FoldEstimator> replay_estimator(std::unique_ptr<Controller<double>> controller,
                                                double transmission_ratio, io::HipAngleDef hip_def,
                                                std::vector<CommandOutput> outputs);

/// The training subjects' mean knee curve over the gait cycle (rad, n points at phase k/n, periodic)
/// from every whole stride of the training trials, pooled over strides, and their mean duration.
struct MeanKneeCycle {
  Eigen::VectorXd knee;     ///< rad at phase k / n, k = 0..n-1
  double period_s = 0;      ///< mean stride duration
  int strides = 0;
  double angle(double phase) const;     ///< rad; phase in [0, 1] (linear interpolation, periodic)
  double slope(double phase) const;     ///< rad per unit phase (periodic central differences, interpolated)
};
MeanKneeCycle mean_knee_cycle(const std::vector<const EvalTrial*>& trials, int n = 100);

/// The oracle baseline: phase = (t - t0) / (t1 - t0) inside each whole stride of the trial (its
/// heel strikes known in advance); velocity = slope / (t1 - t0). Samples outside the strides: not ready.
KneeEstimate oracle_phase_estimate(const MeanKneeCycle& m, const EvalTrial& trial);
/// The causal baseline: phase = (t - t_hs) / T from the last heel strike t_hs of the prosthetic side
/// (events up to t only) and T = the duration of the previous stride of this trial (the one ending at
/// t_hs, when its start is known and it lies within the cycle limits 0.4..3 s), else m.period_s;
/// held at 1 until the next heel strike. Before the first heel strike: not ready.
KneeEstimate causal_phase_estimate(const MeanKneeCycle& m, const EvalTrial& trial);

/// Parameter templates of the fitted methods.
struct MethodTemplates {
  ClmeParams<double> clme;            ///< untrained CLME fields (Kalman q, limits, controller); paper layout
  std::string clme_name;              ///< for the notes
  MlcmParams<double> mlcm;            ///< untrained MLCM fields, ranges and the lag template
  std::string mlcm_name;
  io::HipAngleDef mlcm_hip_def = io::HipAngleDef::kThighInclination;
  int mlcm_samples_per_stride = 100;
  /// untrained fields of the phase estimator (controller, limits, observer constants, load-cell
  /// detector; eval/phase_training.hpp trains the rest), and the thigh input it takes
  PhaseParams<double> phase;
  std::string phase_name;
  io::HipAngleDef phase_hip_def = io::HipAngleDef::kThighInclination;
};

/// The standard methods, in table order: mean_curve (outputs "oracle", "causal"), clme
/// ("clme_raw", "clme_kalman"), mlcm ("mlcm"), phase ("phase").
std::vector<EvalMethod> standard_methods(const MethodTemplates& t);

/// A parameter file (any method) scored on every subject without fitting: outputs "<name>" (for
/// CLME "<name>_raw" and "<name>_kalman"). `key` (default: the file's "name") prefixes the outputs.
EvalMethod fixed_params_method(const std::string& path, const std::string& key = "");

// ---- the benchmark -----------------------------------------------------------------------------

struct BenchmarkOptions {
  std::function<void(std::size_t, std::size_t)> progress;  ///< after each fold (done, total)
  int curve_points = 101;                                  ///< points of the stride curves
};

struct SubjectScores {
  std::string subject;
  std::vector<std::string> trials;     ///< EvalTrial names
  std::size_t strides = 0;
  std::vector<Scores> outputs;         ///< per output, BenchmarkResult::outputs order
};

struct OutputSummary {
  MethodOutput output;
  std::string method;                 ///< EvalMethod::id
  bool fitted = true;
  int subjects_scored = 0;            ///< subjects with at least one scored sample
  /// Mean and sample sd over the scored subjects of each subject's figure (the double fields; the
  /// counts of `mean` are the pooled ones, those of `sd` zero).
  Scores mean, sd;
  Scores pooled;                      ///< over every scored sample and stride of every subject
  StrideCurves curves;                ///< every fully ready stride (for the figures)
};

struct FoldInfo {
  std::string held_out;
  std::vector<std::string> train_subjects;
  std::size_t train_trials = 0, train_strides = 0, test_trials = 0;
  std::vector<std::string> notes;     ///< "<method>: ..." (fallbacks, training failures)
};

struct BenchmarkResult {
  std::vector<std::string> subjects;
  std::vector<OutputSummary> outputs;
  std::vector<SubjectScores> per_subject;
  std::vector<FoldInfo> folds;
  std::vector<std::pair<std::string, double>> method_seconds;  ///< training + estimating, per method
  std::size_t trials = 0, strides = 0;
  std::vector<std::string> notes;     ///< trial notes (strides refused, ...)
  /// Index of an output by key, -1 if absent.
  int output_index(const std::string& key) const;
};

/// Leave one subject out over `trials` (at least 2 subjects) with every method.
BenchmarkResult run_benchmark(const std::vector<EvalTrial>& trials, const std::vector<EvalMethod>& methods,
                              const BenchmarkOptions& options = {});

/// The per-subject and summary tables as text (what `tandem eval` prints).
std::string benchmark_table(const BenchmarkResult& r);

}  // namespace tandem::eval
