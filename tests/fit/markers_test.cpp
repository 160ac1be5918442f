// Sagittal angles from marker trajectories (fit/markers.hpp) and MLCM stride groups from them
// (fit/mlcm_strides.hpp): a synthetic planar leg with known angles is recovered exactly; on the
// vendored Schreiber 2019 trial the marker angles are checked against the OpenSim IK of the same
// trial (an independent method) and the speed against the IK pelvis progression. The reading of the
// markers out of a C3D file is tested in tests/io/markers_test.cpp.
#include "tandem/fit/markers.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/temp_files.hpp"
#include "synthetic_leg.hpp"
#include "tandem/fit/cross_validation.hpp"
#include "tandem/fit/mlcm_fit.hpp"
#include "tandem/fit/mlcm_strides.hpp"
#include "tandem/io/c3d.hpp"
#include "tandem/io/markers.hpp"
#include "tandem/io/opensim.hpp"
#include "tandem/io/params_mlcm.hpp"
#include "test_util.hpp"

namespace tandem::fit {
namespace {

using io::Joint;
using io::Side;
using test::SyntheticLeg;
constexpr double kPiD = 3.14159265358979323846;

TEST(SagittalMarkers, SyntheticLegAnglesAndSpeedAreRecoveredExactly) {
  const SyntheticLeg leg;
  const SagittalKinematics k = sagittal_from_markers(leg.markers());
  EXPECT_NEAR(k.up.z(), 1.0, 0.0);
  EXPECT_NEAR(k.forward.x(), -1.0, 1e-12);
  ASSERT_EQ(k.trial.time.size(), leg.frames);
  EXPECT_EQ(k.trial.source, "synthetic.c3d");
  double worst = 0;
  for (int s = 0; s < 2; ++s) {
    const Side side = s == 0 ? Side::kLeft : Side::kRight;
    const auto& th = k.trial.get(Joint::kThigh, side).values;
    const auto& kn = k.trial.get(Joint::kKnee, side).values;
    const auto& hp = k.trial.get(Joint::kHip, side).values;
    for (Eigen::Index i = 0; i < th.size(); ++i) {
      const double t = k.trial.time(i);
      worst = std::max({worst, std::abs(th(i) - leg.thigh(s, t)), std::abs(kn(i) - leg.knee(s, t)),
                        std::abs(hp(i) - (leg.thigh(s, t) - leg.tilt(t)))});
    }
  }
  const auto& tilt = k.trial.get(Joint::kPelvisTilt, Side::kNone).values;
  for (Eigen::Index i = 0; i < tilt.size(); ++i) worst = std::max(worst, std::abs(tilt(i) - leg.tilt(k.trial.time(i))));
  EXPECT_LT(worst, 1e-12);
  EXPECT_NEAR(progression_speed(k, 0.2, 1.2), leg.v, 1e-12);
  EXPECT_NEAR(k.progression_m(100) - k.progression_m(0), leg.v * 1.0, 1e-12);  // m, 100 frames = 1 s
  EXPECT_EQ(k.trial.get(Joint::kKnee, Side::kLeft).source, "L_FTC-L_FLE-L_FAL");
  EXPECT_TRUE(k.trial.events.empty());  // events are the reader's (io::sagittal_from_markers)
  // the unit only scales the progression: the same drawing in m gives the same angles
  SagittalMarkers m = leg.markers();
  m.unit_m = 1;
  for (auto* t : {&m.hip[0], &m.knee[0], &m.ankle[0], &m.hip[1], &m.knee[1], &m.ankle[1]}) t->position *= 1e-3;
  for (auto& t : m.pelvis_anterior) t.position *= 1e-3;
  for (auto& t : m.pelvis_posterior) t.position *= 1e-3;
  const SagittalKinematics km = sagittal_from_markers(m);
  EXPECT_LT((km.trial.get(Joint::kKnee, Side::kRight).values - k.trial.get(Joint::kKnee, Side::kRight).values)
                .cwiseAbs()
                .maxCoeff(),
            1e-12);
  EXPECT_LT((km.progression_m - k.progression_m).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SagittalMarkers, StandingIsADataErrorAndBadArraysAreInvalidArguments) {
  const SyntheticLeg leg;
  SyntheticLeg still = leg;
  still.v = 0.05;  // 0.125 m over 2.5 s: standing or a treadmill
  test::expect_error<io::DataError>([&] { (void)sagittal_from_markers(still.markers()); },
                                    {"synthetic.c3d", "pelvis moves 0.12", "overground walking"});
  // the message of the std::invalid_argument for the drawing changed by `change` ("" if none)
  auto refusal = [&](auto change) -> std::string {
    SagittalMarkers m = leg.markers();
    change(m);
    try {
      (void)sagittal_from_markers(m);
    } catch (const std::invalid_argument& e) {
      return e.what();
    }
    return "";
  };
  auto has = [](const std::string& msg, std::initializer_list<const char*> words) {
    for (const char* w : words) EXPECT_NE(msg.find(w), std::string::npos) << "\"" << w << "\" not in: " << msg;
  };
  has(refusal([](SagittalMarkers& m) { m.knee[1].position(7, 2) = std::nan(""); }), {"synthetic.c3d", "R_FLE", "non-finite"});
  has(refusal([](SagittalMarkers& m) { m.ankle[0].position.conservativeResize(10, 3); }), {"L_FAL", "10 frames", "250"});
  has(refusal([](SagittalMarkers& m) { m.pelvis_posterior.clear(); }), {"posterior pelvis"});
  has(refusal([](SagittalMarkers& m) { m.time(5) = m.time(4); }), {"time not increasing at frame 5"});
  has(refusal([](SagittalMarkers& m) { m.unit_m = 0; }), {"unit_m"});
  has(refusal([](SagittalMarkers& m) {
        m.time.conservativeResize(2);
        for (auto* t : {&m.hip[0], &m.knee[0], &m.ankle[0], &m.hip[1], &m.knee[1], &m.ankle[1]})
          t->position.conservativeResize(2, 3);
      }),
      {"fewer than 3 frames"});
}

SagittalKinematics synthetic_with_events(const SyntheticLeg& leg) {
  SagittalKinematics k = sagittal_from_markers(leg.markers());
  k.trial.events = leg.events();
  io::canonical_event_labels(k.trial.events);
  return k;
}

TEST(SagittalMarkers, StrideGroupsHaveTheEventPeriodTheSpeedAndTheResampledAngles) {
  const SyntheticLeg leg;
  const SagittalKinematics k = synthetic_with_events(leg);
  MlcmStrideOptions o;
  o.samples_per_cycle = 100;  // = frames per stride: the resampled points fall on frames
  std::vector<std::string> rejected;
  const auto groups = mlcm_groups_from_strides(k, o, &rejected);
  ASSERT_EQ(groups.size(), 3u) << (rejected.empty() ? "" : rejected[0]);  // L 0.7-1.7; R 0.2-1.2, 1.2-2.2
  EXPECT_TRUE(rejected.empty());
  EXPECT_EQ(groups[0].label, "synthetic:L1");
  EXPECT_EQ(groups[1].label, "synthetic:R1");
  EXPECT_EQ(groups[2].label, "synthetic:R2");
  const double starts[3] = {0.7, 0.2, 1.2};
  for (int g = 0; g < 3; ++g) {
    EXPECT_NEAR(groups[g].period_s, 1.0, 1e-12);
    EXPECT_NEAR(groups[g].speed_ms, leg.v, 1e-12);
    ASSERT_EQ(groups[g].hip_rad.size(), 100);
    const int s = g == 0 ? 0 : 1;
    for (int i = 0; i < 100; i += 7) {
      EXPECT_NEAR(groups[g].hip_rad(i), leg.thigh(s, starts[g] + i * 0.01), 1e-9);
      EXPECT_NEAR(groups[g].knee_rad(i), leg.knee(s, starts[g] + i * 0.01), 1e-9);
    }
  }
  // hip joint angle instead of the thigh inclination
  o.hip = Joint::kHip;
  const auto hj = mlcm_groups_from_strides(k, o);
  EXPECT_NEAR(hj[1].hip_rad(10), leg.thigh(1, 0.3) - leg.tilt(0.3), 1e-9);
  // a stride that ends after the markers is reported, not silently dropped
  SagittalKinematics k2 = k;
  k2.trial.events.push_back({2.45, Side::kLeft, io::kFootOff});
  k2.trial.events.push_back({2.70, Side::kLeft, io::kFootStrike});
  io::sort_events(k2.trial.events);
  rejected.clear();
  EXPECT_EQ(mlcm_groups_from_strides(k2, {}, &rejected).size(), 3u);
  ASSERT_EQ(rejected.size(), 1u);
  EXPECT_NE(rejected[0].find("synthetic:L2: stride 1.7-2.7 s is not inside the marker record"), std::string::npos)
      << rejected[0];
  // refusals name the file
  o.hip = Joint::kKnee;
  test::expect_error<io::DataError>([&] { (void)mlcm_groups_from_strides(k, o); }, {"synthetic.c3d", "MLCM hip input"});
  o.hip = Joint::kThigh;
  o.samples_per_cycle = 9;
  test::expect_error<io::DataError>([&] { (void)mlcm_groups_from_strides(k, o); }, {"synthetic.c3d", "10 samples"});
}

TEST(SagittalMarkers, ProgressionSpeedIsTheLeastSquaresSlopeOverTheInterval) {
  // a progression with a known slope over [0.5, 1.5] s and a different one elsewhere
  SagittalKinematics k;
  k.trial.source = "hand.c3d";
  const int n = 300;
  k.trial.time = Eigen::VectorXd::LinSpaced(n, 0.0, 2.99);
  k.progression_m.resize(n);
  for (int i = 0; i < n; ++i) {
    const double t = k.trial.time(i);
    k.progression_m(i) = t < 0.5 ? 9 * t : t <= 1.5 + 1e-12 ? 4.5 + 1.3 * (t - 0.5) + 0.01 * (i % 2) : 0;
  }
  // hand: slope of y = 1.3 x + 0.01 (i odd) over 101 samples at 0.01 s spacing, x from the first one
  double st = 0, sp = 0, stt = 0, stp = 0;
  for (int i = 50; i <= 150; ++i) {
    const double x = k.trial.time(i) - 0.5, y = k.progression_m(i);
    st += x, sp += y, stt += x * x, stp += x * y;
  }
  EXPECT_EQ(progression_speed(k, 0.5, 1.5), (101 * stp - st * sp) / (101 * stt - st * st));
  EXPECT_NEAR(progression_speed(k, 0.5, 1.5), 1.3, 1e-3);
  test::expect_error<io::DataError>([&] { (void)progression_speed(k, 0.501, 0.515); }, {"hand.c3d", "fewer than 3"});
}

// ---- the vendored Schreiber & Moissenet 2019 trial against its OpenSim IK ---------------------

double rms(const Eigen::VectorXd& e) { return std::sqrt(e.squaredNorm() / static_cast<double>(e.size())); }
double corr(const Eigen::VectorXd& a, const Eigen::VectorXd& b) {
  const Eigen::VectorXd x = a.array() - a.mean(), y = b.array() - b.mean();
  return x.dot(y) / std::sqrt(x.squaredNorm() * y.squaredNorm());
}

TEST(SagittalMarkersSchreiber, MarkerAnglesAgreeWithTheOpenSimIkOfTheSameTrial) {
  const SagittalKinematics k = io::sagittal_from_markers(io::read_c3d(test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d")));
  const io::StorageFile ik = io::read_storage(test::repo_path("data/schreiber2019_subset/2014001_C4_05_ik.mot"));
  const Eigen::VectorXd t = ik.table.column("time");
  const double d2r = kPiD / 180;
  const double i0 = std::round(t(0) * 100);  // IK rows are marker frames at 100 Hz (same clock as the events)
  ASSERT_NEAR(k.trial.time(static_cast<Eigen::Index>(i0)), t(0), 1e-9);
  const Eigen::Index n = t.size();
  Eigen::VectorXd mk_knee(n), mk_thigh(n), ik_knee(n), ik_thigh(n);
  for (const char* side : {"r", "l"}) {
    const Side s = side[0] == 'r' ? Side::kRight : Side::kLeft;
    const Eigen::VectorXd kn = ik.table.column(std::string("knee_angle_") + side) * d2r;
    const Eigen::VectorXd th = (ik.table.column(std::string("hip_flexion_") + side) + ik.table.column("pelvis_tilt")) * d2r;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Eigen::Index j = static_cast<Eigen::Index>(i0) + i;
      mk_knee(i) = k.trial.get(Joint::kKnee, s).values(j);
      mk_thigh(i) = k.trial.get(Joint::kThigh, s).values(j);
    }
    ik_knee = kn;
    ik_thigh = th;
    // Measured (this test prints them): knee r 0.9986 / 0.9997, RMS 1.8 / 3.2 deg; thigh r 0.9994 /
    // 0.9989, RMS 1.7 / 2.7 deg (right / left). Marker lines are not the model's bone axes.
    const double rk = corr(mk_knee, ik_knee), rt = corr(mk_thigh, ik_thigh);
    const double ek = rms(mk_knee - ik_knee) / d2r, et = rms(mk_thigh - ik_thigh) / d2r;
    std::printf("side %s (%ld IK rows): knee r %.4f RMS %.2f deg; thigh r %.4f RMS %.2f deg\n", side, static_cast<long>(n),
                rk, ek, rt, et);
    EXPECT_GT(rk, 0.99) << side;
    EXPECT_GT(rt, 0.99) << side;
    EXPECT_LT(ek, 4.5) << side;
    EXPECT_LT(et, 4.5) << side;
  }
  // Speed: the marker pelvis against the model's pelvis_tx over the IK window (least-squares slopes).
  const Eigen::VectorXd tx = ik.table.column("pelvis_tx");
  const double tm = t.mean();
  const double slope_ik = ((t.array() - tm) * (tx.array() - tx.mean())).sum() / (t.array() - tm).square().sum();
  const double v = progression_speed(k, t(0), t(n - 1));
  std::printf("speed over the IK window: markers %.4f m/s, IK pelvis_tx %.4f m/s\n", v, std::abs(slope_ik));
  EXPECT_NEAR(v, std::abs(slope_ik), 0.02);
}

TEST(SagittalMarkersSchreiber, StrideGroupsOfTheVendoredTrialsHaveTheEventPeriods) {
  // 2014001_C4_05 events (PROVENANCE.md): right strikes 0.05 and 1.01 s, left 0.53 and 1.50 s.
  const SagittalKinematics k = io::sagittal_from_markers(io::read_c3d(test::repo_path("data/schreiber2019_subset/2014001_C4_05.c3d")));
  std::vector<std::string> rejected;
  const auto g = mlcm_groups_from_strides(k, {}, &rejected);
  ASSERT_EQ(g.size(), 2u);
  EXPECT_NEAR(g[0].period_s, 1.50 - 0.53, 1e-6);
  EXPECT_NEAR(g[1].period_s, 1.01 - 0.05, 1e-6);
  for (const auto& x : g) {
    EXPECT_GT(x.speed_ms, 1.3);  // C4 of this subject: 1.38 m/s by the IK pelvis (previous test)
    EXPECT_LT(x.speed_ms, 1.5);
    const MlcmLagSearch s = search_lag(x, MlcmRanges{});
    const double pct = 100 * s.lag_s / x.period_s;
    EXPECT_GT(pct, 15) << x.label;  // Moissenet's normative cycles: 20-23 % (docs/training.md)
    EXPECT_LT(pct, 30) << x.label;
    EXPECT_GT(s.correlation, 0.95) << x.label;
  }
}

TEST(SagittalMarkersSchreiberShared, AllTwentyTrialsFitWithLeaveOneSubjectOutKneeErrorUnderTenPointFiveDegrees) {
  TANDEM_REQUIRE_SHARED(root, "schreiber2019_subset");
  std::vector<MlcmGroup> groups;
  std::vector<std::string> subjects;  // fold keys: leave one subject (its 4 strides) out
  for (const auto& subject : std::filesystem::directory_iterator(root)) {
    if (!subject.is_directory()) continue;
    for (const auto& f : std::filesystem::directory_iterator(subject.path() / "dynamic")) {
      if (f.path().extension() != ".c3d") continue;
      std::vector<std::string> rejected;
      auto g = mlcm_groups_from_strides(io::sagittal_from_markers(io::read_c3d(f.path().string())), {}, &rejected);
      EXPECT_TRUE(rejected.empty()) << f.path() << ": " << rejected.front();
      groups.insert(groups.end(), g.begin(), g.end());
      subjects.insert(subjects.end(), g.size(), subject.path().filename().string());
    }
  }
  ASSERT_EQ(groups.size(), 40u);  // 10 subjects x (C4, C5) x (left, right), one stride each
  const MlcmFitResult r = fit_mlcm(groups, MlcmRanges{});
  for (const auto& g : r.groups) {
    const double pct = 100 * g.search.lag_s / g.period_s;
    EXPECT_GT(pct, 18) << g.label;  // measured 20-25 %
    EXPECT_LT(pct, 27) << g.label;
    EXPECT_GT(g.search.correlation, 0.94) << g.label;
  }
  const MlcmCvResult cv = cross_validate_mlcm(groups, MlcmRanges{}, {}, &subjects);
  std::printf("40 strides: in-sample knee RMSE %.2f deg, leave-one-subject-out %.2f deg; Eq. 9 RMSE %.4f s\n",
              r.rmse_deg, cv.rmse_deg, r.lag_rmse_s);
  EXPECT_LT(r.rmse_deg, 9.5);   // measured 8.62
  EXPECT_GE(cv.rmse_deg, r.rmse_deg);
  EXPECT_LT(cv.rmse_deg, 10.5);  // measured 9.76
}

#ifdef TANDEM_CLI
TEST(SagittalMarkersSchreiber, FitMlcmFromThreeVendoredC3dFiles) {
  test::TempDir dir;
  const std::string d = test::repo_path("data/schreiber2019_subset/");
  const std::string files = " --c3d " + d + "2014001_C4_05.c3d --c3d " + d + "2014001_C5_01.c3d --c3d " + d + "2014004_C4_02.c3d";
  const std::string out = dir.path("fit.json"), stdout_path = dir.path("stdout.json");
  const std::string cmd = std::string(TANDEM_CLI) + " fit mlcm" + files +
                          " --hip-angle-def thigh_inclination --no-lag-model --json --output " + out + " > " + stdout_path;
  ASSERT_EQ(std::system(cmd.c_str()), 0) << cmd;
  const std::string js = test::slurp(stdout_path);
  EXPECT_NE(js.find("\"2014001_C5_01:R1\""), std::string::npos) << js;
  EXPECT_NE(js.find("\"2014004_C4_02:L1\""), std::string::npos) << js;
  const io::LoadedMlcm<double> m = io::load_mlcm<double>(out);
  EXPECT_EQ(m.info.hip_angle_def, io::HipAngleDef::kThighInclination);
  // errors: --c3d without --hip-angle-def, with a CSV column option, and together with --input
  auto fails = [&](const std::string& args) {
    return std::system((std::string(TANDEM_CLI) + " fit mlcm" + args + " >/dev/null 2>&1").c_str()) != 0;
  };
  EXPECT_TRUE(fails(files));
  EXPECT_TRUE(fails(files + " --hip-angle-def thigh_inclination --hip-column hip"));
  EXPECT_TRUE(fails(files + " --hip-angle-def thigh_inclination --input " + d + "manifest.json"));
  EXPECT_TRUE(fails(" --c3d " + d + "2014001_C4_05.c3d --hip-angle-def thigh_inclination"));  // 2 groups < 3
  // another marker set: the Plug-in-Gait trial has no L_FTC, but LTHI/LKNE/LANK and L/RASI, L/RPSI
  const std::string pig = " --c3d " + test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d") +
                          " --hip-angle-def thigh_inclination";
  EXPECT_TRUE(fails(pig));
  EXPECT_FALSE(fails(pig + " --leg-markers THI,KNE,ANK --side-prefixes L,R --pelvis-markers LASI,RASI,LPSI,RPSI"));
  EXPECT_TRUE(fails(pig + " --leg-markers THI,KNE --side-prefixes L,R"));  // three names expected
  EXPECT_TRUE(fails(" --input " + d + "manifest.json --leg-markers THI,KNE,ANK"));  // marker options need --c3d
}
#endif

}  // namespace
}  // namespace tandem::fit
