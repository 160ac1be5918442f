// The replay engine (eval/replay.hpp): same numbers as the estimator run directly, no allocation in
// the loop, deterministic, metrics against hand calculations, the CLI writes a readable run.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "io/temp_files.hpp"
#include "tandem/eval/offline.hpp"
#include "tandem/eval/replay_trial.hpp"
#include "tandem/fit/gait.hpp"
#include "tandem/fit/signal.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/table.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

using eval::GaitEvent;
constexpr double kD2R = 3.14159265358979323846 / 180.0;

const std::string kMotion3 = "data/btk_plugingait/PiG_Motion3_FF_angles.csv";

eval::ReplayInputs btk_inputs(char sound = 'R', io::HipAngleDef def = io::HipAngleDef::kHipJoint) {
  eval::ReplayTrialOptions o;
  o.trial = test::repo_path(kMotion3);
  o.sound_side = sound;
  o.hip_angle_def = def;
  return eval::load_replay_trial(o);
}

// ---- metrics on hand-made signals -----------------------------------------------------------

TEST(ReplayMetrics, PerCycleTrackingGivesEachCyclesRmse) {
  const int n = 201;
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, 2.0), meas(n), est(n);
  for (int i = 0; i < n; ++i) {
    meas(i) = std::sin(3.0 * t(i));
    est(i) = meas(i) + (t(i) < 1.0 ? 1.0 : 3.0);  // offset 1 in cycle 1, 3 in cycle 2
  }
  const eval::CycleTracking ct = eval::per_cycle_tracking(t, est, meas, {{0.0, 0.99}, {1.0, 2.0}});
  ASSERT_EQ(ct.cycles, 2);
  EXPECT_NEAR(ct.rmse[0], 1.0, 1e-12);
  EXPECT_NEAR(ct.rmse[1], 3.0, 1e-12);
  EXPECT_NEAR(ct.rmse_mean, 2.0, 1e-12);
  EXPECT_NEAR(ct.rmse_sd, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(ct.correlation_mean, 1.0, 1e-12);
}

TEST(ReplayMetrics, CycleProfileOfAPeriodicSignalHasItsShapeAndNoSpread) {
  const int n = 1001;
  Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(n, 0.0, 2.0), x(n), y(n);
  for (int i = 0; i < n; ++i) {
    x(i) = std::sin(2 * M_PI * t(i));
    y(i) = t(i) < 1.0 ? 1.0 : 3.0;  // constant per cycle: mean 2, sd sqrt(2)
  }
  const eval::CycleProfile p = eval::cycle_profile(t, x, {{0.0, 1.0}, {1.0, 2.0}}, 5);
  ASSERT_EQ(p.cycles, 2);
  for (int k = 0; k < 5; ++k) {
    EXPECT_NEAR(p.mean(k), std::sin(2 * M_PI * 0.25 * k), 1e-5);
    EXPECT_NEAR(p.sd(k), 0.0, 1e-5);
  }
  const eval::CycleProfile q = eval::cycle_profile(t, y, {{0.0, 0.9}, {1.05, 1.95}, {1.5, 2.5}}, 3);
  EXPECT_EQ(q.cycles, 2) << "the cycle outside the data is skipped";
  EXPECT_NEAR(q.mean(1), 2.0, 1e-12);
  EXPECT_NEAR(q.sd(1), std::sqrt(2.0), 1e-12);
}

TEST(ReplayMetrics, SynthesisedLoadFollowsStanceAndSwing) {
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(301, 0.0, 3.0);
  std::vector<GaitEvent> ev = {{0.5, 'L', GaitEvent::kToeOff},    {1.0, 'L', GaitEvent::kHeelStrike},
                               {1.6, 'L', GaitEvent::kToeOff},    {2.0, 'L', GaitEvent::kHeelStrike},
                               {1.2, 'R', GaitEvent::kHeelStrike}};
  const Eigen::VectorXd f = eval::synthesise_load(t, ev, 'L', 700);
  auto at = [&](double q) { return f(static_cast<Eigen::Index>(std::lround(q * 100))); };
  EXPECT_NEAR(at(0.2), 700, 3) << "before the first event, which is a toe off: stance";
  EXPECT_NEAR(at(0.8), 0, 3) << "swing";
  EXPECT_NEAR(at(1.3), 700, 3) << "stance";
  EXPECT_NEAR(at(1.02), 350, 3) << "half-way up the 40 ms ramp";
  EXPECT_NEAR(at(1.8), 0, 3);
  EXPECT_NEAR(at(2.5), 700, 3) << "after the last heel strike: stance";
  EXPECT_GT((f.tail(50).array() - f.tail(50).mean()).abs().maxCoeff(), 0.5) << "ripple: never bit-constant";
}

TEST(ReplayMetrics, SlopeOfALine) {
  const Eigen::VectorXd t = Eigen::VectorXd::LinSpaced(11, 1.0, 2.0);
  EXPECT_NEAR(eval::slope(t, (1.3 * t.array() - 4.0).matrix()), 1.3, 1e-12);
}

TEST(ReplayMetrics, RunMetricsFromColumnsMatchHandCalculation) {
  io::RunRecord r;
  r.kind = "replay";
  r.columns = {"t_s", "knee_measured_deg", "knee_measured_velocity_degps", "ref_angle_deg", "ref_velocity_degps",
               "speed_kmh", "heel_strike"};
  const int n = 301;
  r.series.resize(n, 7);
  for (int i = 0; i < n; ++i) {
    const double t = 0.01 * i;
    r.series(i, 0) = t;
    r.series(i, 1) = 30 + 30 * std::sin(2 * M_PI * t);
    r.series(i, 2) = 0;
    r.series(i, 3) = r.series(i, 1) + 2;  // constant 2 deg error
    r.series(i, 4) = 0;
    r.series(i, 5) = i < 100 ? 3.6 : (i < 200 ? 3.6 * 1.1 : 3.6 * 1.3);
    r.series(i, 6) = (i == 50 || i == 150 || i == 250) ? 1 : 0;
  }
  r.metrics["reference_speed_ms"] = 1.0;
  r.metrics["prosthetic_side_left"] = 1;
  r.events = {{0.5, 'L', "heel_strike"}, {1.1, 'L', "toe_off"}, {1.5, 'L', "heel_strike"},
              {2.1, 'L', "toe_off"}, {2.5, 'L', "heel_strike"}};
  eval::add_run_metrics(r);
  EXPECT_NEAR(r.metrics.at("knee_rmse_deg"), 2.0, 1e-9);
  EXPECT_NEAR(r.metrics.at("knee_correlation"), 1.0, 1e-9);
  EXPECT_EQ(r.metrics.at("cycles"), 2);
  EXPECT_NEAR(r.metrics.at("peak_flexion_error_deg"), 2.0, 1e-9);
  EXPECT_NEAR(r.metrics.at("peak_timing_error_pct"), 0.0, 1e-9);
  EXPECT_NEAR(r.metrics.at("knee_cycle_rmse_mean_deg"), 2.0, 1e-9);
  EXPECT_NEAR(r.metrics.at("stance_percent_L"), 60.0, 1e-9);
  EXPECT_NEAR(r.metrics.at("stance_to_swing_L"), 1.5, 1e-9);
  // speed: the estimates at the 2nd and 3rd heel strikes, 1.1 and 1.3 m/s against 1.0
  EXPECT_EQ(r.metrics.at("speed_estimates"), 2);
  EXPECT_NEAR(r.metrics.at("speed_error_mean_abs_ms"), 0.2, 1e-9);
  EXPECT_NEAR(r.metrics.at("speed_error_sd_abs_ms"), std::sqrt(0.02), 1e-9);
}

// ---- the engine ---------------------------------------------------------------------------

template <typename S>
class ReplayEngine : public ::testing::Test {};
TYPED_TEST_SUITE(ReplayEngine, test::Scalars);

TYPED_TEST(ReplayEngine, ClmeReplayEqualsTheEstimatorRunDirectly) {
  using S = TypeParam;
  const std::string params = test::repo_path("params/clme/vallery2009_level.json");
  eval::ReplayController<S> rc = eval::load_replay_controller<S>(params, "clme");
  const eval::ReplayInputs in = btk_inputs('R');
  eval::ReplayMeta meta;
  meta.transmission_ratio = rc.transmission_ratio;
  const io::RunRecord r = eval::replay(*rc.controller, in, meta);
  // the second path: the offline estimator on the same matrix of inputs (offline.hpp)
  const io::LoadedClme<S> l = io::load_clme<S>(params);
  Eigen::MatrixXd H(in.t.size(), 4);
  H << in.sound_hip, in.sound_knee, in.sound_hip_velocity, in.sound_knee_velocity;
  const eval::ClmeOfflineResult off = eval::run_clme_offline(l.params, in.t, H);
  const Eigen::VectorXd ref = r.column("ref_angle_deg") * kD2R, raw = r.column("raw_angle_deg") * kD2R;
  const double tl = test::tol<S>(1e-12, 1e-5);
  for (Eigen::Index i = 0; i < in.t.size(); ++i) {
    ASSERT_NEAR(ref(i), off.filtered(i, 0), tl) << i;
    ASSERT_NEAR(raw(i), off.raw(i, 0), tl) << i;
  }
  // measured knee is the left knee (sound side right)
  EXPECT_NEAR(r.column("knee_measured_deg")(10), in.knee(10) / kD2R, 1e-9);
  EXPECT_EQ(r.controller, "clme");
  EXPECT_NEAR(r.metrics.at("knee_rmse_deg"), fit::rmse(ref, in.knee) / kD2R, 1e-6);
}

TYPED_TEST(ReplayEngine, LoopDoesNotAllocateForAnyController) {
  using S = TypeParam;
  for (const char* p : {"params/clme/vallery2009_level.json", "params/mlcm/lv2024_subject1.json", "params/fsm/default_knee.json"}) {
    eval::ReplayController<S> rc = eval::load_replay_controller<S>(test::repo_path(p));
    const std::vector<Sample<S>> in = eval::make_samples<S>(btk_inputs(), rc.transmission_ratio);
    std::vector<Command<S>> out(in.size());
    test::AllocationCounter count;
    eval::replay_samples(*rc.controller, in, out);
    EXPECT_EQ(count.count(), 0u) << p;
  }
}

TYPED_TEST(ReplayEngine, ReplayIsDeterministicAndResetsTheController) {
  using S = TypeParam;
  eval::ReplayController<S> rc = eval::load_replay_controller<S>(test::repo_path("params/mlcm/lv2024_subject1.json"));
  const std::vector<Sample<S>> in = eval::make_samples<S>(btk_inputs(), rc.transmission_ratio);
  std::vector<Command<S>> a(in.size()), b(in.size());
  eval::replay_samples(*rc.controller, in, a);
  eval::replay_samples(*rc.controller, in, b);  // same controller again: reset() first
  for (std::size_t i = 0; i < in.size(); ++i) {
    ASSERT_EQ(a[i].torque, b[i].torque) << i;
    ASSERT_EQ(a[i].ref_angle, b[i].ref_angle) << i;
    ASSERT_EQ(a[i].faults, b[i].faults) << i;
  }
}

TEST(ReplayEngine, MlcmDetectsTheSynthesisedHeelStrikesAtTheEvents) {
  eval::ReplayController<double> rc = eval::load_replay_controller<double>(test::repo_path("params/mlcm/lv2024_subject1.json"));
  const eval::ReplayInputs in = btk_inputs('R', io::HipAngleDef::kThighInclination);
  const io::RunRecord r = eval::replay(*rc.controller, in, {});
  const Eigen::VectorXd t = r.column("t_s"), hs = r.column("heel_strike");
  std::vector<double> detected, expected;
  for (Eigen::Index i = 0; i < t.size(); ++i)
    if (hs(i) > 0.5) detected.push_back(t(i));
  // The preset's start-up Fz0 calibration sees the synthesised stance load at once (spread > 40 N)
  // and ends there with the configured Fz0: every heel strike after an unloaded phase is detected,
  // also those in the first second of the recording.
  bool early = false;
  for (const auto& e : in.events)
    if (e.side == 'L' && e.kind == GaitEvent::kHeelStrike && e.t > t(0)) {
      expected.push_back(e.t);
      early = early || e.t < t(0) + 1.0;
    }
  EXPECT_TRUE(early) << "the trial has a heel strike in its first second";
  ASSERT_FALSE(expected.empty());
  ASSERT_EQ(detected.size(), expected.size());
  for (std::size_t k = 0; k < expected.size(); ++k) EXPECT_NEAR(detected[k], expected[k], 0.035) << k;
  bool synth_note = false;
  for (const auto& n : r.notes) synth_note = synth_note || n.find("SYNTHESISED") != std::string::npos;
  EXPECT_TRUE(synth_note) << "a synthesised load must be said in the notes";
}

TEST(ReplayEngine, BadInputsAreRejectedWithTheField) {
  eval::ReplayInputs in = btk_inputs();
  in.knee(5) = std::nan("");
  try {
    in.validate();
    FAIL() << "expected an error";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("knee"), std::string::npos) << e.what();
  }
  EXPECT_THROW(eval::load_replay_controller<double>(test::repo_path("params/fsm/default_knee.json"), "clme"), io::ParamError);
}

TEST(ReplayEngine, SchreiberTrialUsesGrfLoadAndPelvisSpeed) {
  eval::ReplayTrialOptions o;
  o.trial = test::repo_path("data/schreiber2019_subset/2014001_C4_05_ik.mot");
  o.sound_side = 'R';
  o.hip_angle_def = io::HipAngleDef::kThighInclination;
  const eval::ReplayInputs in = eval::load_replay_trial(o);
  EXPECT_GT(in.load.maxCoeff(), 400) << "vertical GRF of a stance on the plate";
  ASSERT_TRUE(std::isfinite(in.reference_speed));
  EXPECT_GT(in.reference_speed, 0.7);
  EXPECT_LT(in.reference_speed, 1.5);  // README: C4 speeds 0.76..1.41 m/s
  EXPECT_FALSE(in.events.empty());
}

// A marker-only C3D (no model angle points) replays through the marker-angle code of `fit mlcm --c3d`:
// the inputs are exactly its channels, the hip input follows the parameters' hip_angle_def, and the
// knee agrees with the OpenSim IK of the same trial (an independent computation) over its window.
TEST(ReplayEngine, MarkerOnlyC3dUsesTheMarkerAngles) {
  const std::string c3d = test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d");
  const fit::SagittalKinematics k = io::sagittal_from_markers(io::read_c3d(c3d));
  for (const auto def : {io::HipAngleDef::kThighInclination, io::HipAngleDef::kHipJoint}) {
    eval::ReplayTrialOptions o;
    o.trial = c3d;
    o.sound_side = 'R';
    o.hip_angle_def = def;
    const eval::ReplayInputs in = eval::load_replay_trial(o);
    ASSERT_EQ(in.t.size(), k.trial.time.size());
    EXPECT_EQ(in.prosthetic_side, 'L');
    EXPECT_EQ((in.knee - k.trial.get(io::Joint::kKnee, io::Side::kLeft).values).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ((in.sound_hip - k.trial.get(io::Joint::kHip, io::Side::kRight).values).cwiseAbs().maxCoeff(), 0.0);
    const io::Joint hip = def == io::HipAngleDef::kThighInclination ? io::Joint::kThigh : io::Joint::kHip;
    EXPECT_EQ((in.thigh - k.trial.get(hip, io::Side::kLeft).values).cwiseAbs().maxCoeff(), 0.0);
    EXPECT_EQ(in.progression.size(), in.t.size());
    EXPECT_GT(in.reference_speed, 1.2);  // IK pelvis_tx slope of this trial: 1.385 m/s
    EXPECT_LT(in.reference_speed, 1.55);
    EXPECT_FALSE(in.events.empty());
  }
  // Knee against the IK's knee_angle_l on the IK window (marker-line angles: a few degrees apart).
  eval::ReplayTrialOptions ik;
  ik.trial = test::repo_path("data/schreiber2019_subset/2014001_C4_05_ik.mot");
  ik.sound_side = 'R';
  const eval::ReplayInputs a = eval::load_replay_trial(ik);
  eval::ReplayTrialOptions mk;
  mk.trial = c3d;
  mk.sound_side = 'R';
  const eval::ReplayInputs b = eval::load_replay_trial(mk);
  const Eigen::VectorXd mk_on_ik = fit::interpolate(b.t, b.knee, a.t);
  const eval::TrackingError e = eval::tracking_error(mk_on_ik, a.knee);
  EXPECT_GT(e.correlation, 0.99);
  EXPECT_LT(e.rmse, 4.0 * kD2R);
}

TEST(ReplayCli, WritesARunDirectoryThatReadsBack) {
  test::TempDir dir;
  const std::string out = dir.path("run");
  const std::string cmd = std::string(TANDEM_CLI) + " replay --params " + test::repo_path("params/fsm/default_knee.json") +
                          " --trial " + test::repo_path(kMotion3) + " --prosthetic-side left --out " + out + " --json > " +
                          dir.path("stdout.json");
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const io::RunRecord r = io::read_run(out);
  EXPECT_EQ(r.controller, "fsm");
  EXPECT_EQ(r.kind, "replay");
  EXPECT_EQ(r.params_hash, io::file_hash(test::repo_path("params/fsm/default_knee.json")));
  EXPECT_NE(r.command.find("replay"), std::string::npos);
  EXPECT_GE(r.column_index("phase"), 0);
  EXPECT_GT(r.series.rows(), 200);
  const std::string bad = std::string(TANDEM_CLI) + " replay --controller clme --params " +
                          test::repo_path("params/fsm/default_knee.json") + " --trial " + test::repo_path(kMotion3) +
                          " --out " + dir.path("bad") + " 2> " + dir.path("stderr.txt");
  EXPECT_NE(std::system(bad.c_str()), 0);
  EXPECT_NE(test::slurp(dir.path("stderr.txt")).find("method"), std::string::npos);
}

// Table III style on real data: MLCM's speed estimate on the 400 Hz treadmill recording at 1.5 m/s
// (../shared/data, not vendored). The recording has no events and no load: heel strikes are the
// step boundaries (step_index; the touching-down leg is the one with the more flexed hip), toe offs
// are ASSUMED 10 % of the median stride after the other leg's heel strike; decimated to 100 Hz.
TEST(ReplayOptional, MlcmSpeedErrorOnLauflabor) {
  TANDEM_REQUIRE_SHARED(path, "lauflabor_walk_1p5ms/walk_1p5ms_400hz.csv");
  const io::Table tb = io::read_table(path);
  const Eigen::VectorXd t = tb.column("time_s"), step = tb.column("step_index");
  const Eigen::VectorXd hl = tb.column("hip_flexion_l_deg"), hr = tb.column("hip_flexion_r_deg");
  test::TempDir dir;
  std::string csv = "time_s,hip_flexion_l_deg,knee_flexion_l_deg,hip_flexion_r_deg,knee_flexion_r_deg\n";
  const Eigen::VectorXd kl = tb.column("knee_flexion_l_deg"), kr = tb.column("knee_flexion_r_deg");
  for (Eigen::Index i = 0; i < t.size(); i += 4) {
    char b[160];
    std::snprintf(b, sizeof b, "%.4f,%.5f,%.5f,%.5f,%.5f\n", t(i), hl(i), kl(i), hr(i), kr(i));
    csv += b;
  }
  std::vector<std::pair<double, char>> hs;
  for (Eigen::Index i = 1; i < t.size(); ++i)
    if (step(i) != step(i - 1)) hs.emplace_back(t(i), hl(i) > hr(i) ? 'L' : 'R');
  std::vector<double> strides;
  for (std::size_t k = 2; k < hs.size(); ++k) strides.push_back(hs[k].first - hs[k - 2].first);
  std::sort(strides.begin(), strides.end());
  const double T = strides[strides.size() / 2];
  std::string ev = "time_s,side,event\n";
  for (std::size_t k = 0; k < hs.size(); ++k) {
    char b[96];
    std::snprintf(b, sizeof b, "%.4f,%s,Foot Strike\n", hs[k].first, hs[k].second == 'L' ? "Left" : "Right");
    ev += b;
    std::snprintf(b, sizeof b, "%.4f,%s,Foot Off\n", hs[k].first + 0.1 * T, hs[k].second == 'L' ? "Right" : "Left");
    ev += b;
  }
  eval::ReplayController<double> rc = eval::load_replay_controller<double>(test::repo_path("params/mlcm/lv2024_subject1.json"));
  eval::ReplayTrialOptions o;
  o.trial = dir.write("lauflabor_100hz.csv", csv);
  o.events = dir.write("lauflabor_events.csv", ev);
  o.sound_side = 'R';
  o.hip_angle_def = rc.info.hip_angle_def;
  o.reference_speed = 1.5;
  const io::RunRecord r = eval::replay(*rc.controller, eval::load_replay_trial(o), {});
  const auto& m = r.metrics;
  ASSERT_TRUE(m.count("speed_error_mean_abs_ms"));
  std::printf("[ Table III ] lauflabor 1.5 m/s (5.4 km/h), MLCM lv2024_subject1 (leg 1.0 m): %g estimates, mean %.3f km/h, "
              "|error| %.3f +- %.3f km/h; stride %.3f s\n",
              m.at("speed_estimates"), 3.6 * m.at("speed_estimate_mean_ms"), 3.6 * m.at("speed_error_mean_abs_ms"),
              3.6 * m.at("speed_error_sd_abs_ms"), T);
  EXPECT_GE(m.at("speed_estimates"), 8);
  // Eq. 10-12 clamp v to 1.5..4.5 km/h (Sec. III-A.3): 5.4 km/h is above the range, so the error is
  // at least 0.9 km/h; it must not be larger than the range itself.
  EXPECT_GE(3.6 * m.at("speed_error_mean_abs_ms"), 0.9 - 1e-9);
  EXPECT_LE(3.6 * m.at("speed_error_mean_abs_ms"), 3.9);
}

}  // namespace
}  // namespace tandem
