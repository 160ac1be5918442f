// CLME on real recorded gait (paper 1, Fig. 2 claim): fit the mapping on one leg's hip and knee
// (the "sound" side) to the other knee, run the real-time estimator over the same recordings, and
// check that the Kalman-filtered angle is closer to the measured knee than the raw regressed angle.
#include <cstdio>

#include "tandem/eval/offline.hpp"
#include "tandem/fit/clme_fit.hpp"
#include "tandem/fit/signal.hpp"
#include "tandem/io/table.hpp"
#include "test_util.hpp"

namespace tandem {
namespace {

constexpr double kD2R = 3.14159265358979323846 / 180.0;

using eval::SagittalTrial;

template <typename S>
ClmeParams<S> params_from_fit(const fit::ClmeFitResult& f, double q_deg2_s3) {
  ClmeParams<S> p;
  p.mapping.n_human = 2;
  p.mapping.n_prosthetic = 1;
  p.mapping.K = f.mapping.K.template cast<S>();
  p.mapping.k = f.mapping.k.template cast<S>();
  p.kalman[0].order = 2;
  p.kalman[0].R = f.residual_cov[0].template cast<S>();
  p.kalman[0].process_noise = S(q_deg2_s3 * kD2R * kD2R);
  p.kalman[0].nominal_dt = S(0.01);
  p.joint.kp = S(50);
  p.joint.kd = S(1);
  p.joint.torque_limit = S(40);
  p.joint.transmission_ratio = S(91);
  EXPECT_TRUE(p.configure().ok());
  return p;
}

template <typename S>
class ClmeRealData : public ::testing::Test {};
TYPED_TEST_SUITE(ClmeRealData, test::Scalars);

TYPED_TEST(ClmeRealData, KalmanFilterImprovesAngleOnBundledPlugInGait) {
  using S = TypeParam;
  std::vector<SagittalTrial> trials;
  for (const char* f : {"data/btk_plugingait/PiG_Motion3_FF_angles.csv", "data/btk_plugingait/PiG_Motion-FlatFoot-Full_angles.csv"}) {
    trials.push_back(eval::sagittal_trial_from_csv(test::repo_path(f), "l"));
    trials.push_back(eval::sagittal_trial_from_csv(test::repo_path(f), "r"));
  }
  Eigen::MatrixXd H, P;
  eval::stack_trials(trials, H, P);
  const fit::ClmeFitResult f = fit::fit_clme(H, P, 2, 2, 1, 2);
  // Paper 1 also observes that its regression reconstructs the velocity better than the angle. On
  // this data it does not (r angle 0.715 > r velocity 0.655), so that is printed, not asserted.
  const Eigen::MatrixXd Rdeg = f.residual_cov[0] / (kD2R * kD2R);
  std::printf("[ CLME fig2 ] pooled fit: residual covariance R = [[%.1f, %.1f], [%.1f, %.1f]] deg^2, deg^2/s, (deg/s)^2\n",
              Rdeg(0, 0), Rdeg(0, 1), Rdeg(1, 0), Rdeg(1, 1));
  // The process noise q of the presets (1e5 deg^2/s^3) was chosen on this data from this grid:
  for (double q : {1e3, 1e4, 1e5, 1e6}) {
    const ClmeParams<S> pq = params_from_fit<S>(f, q);
    double kf = 0;
    for (const SagittalTrial& t : trials) {
      const eval::ClmeOfflineResult r = eval::run_clme_offline(pq, t.t, t.H);
      kf += fit::rmse(r.filtered.col(0), t.P.col(0)) / kD2R / double(trials.size());
    }
    std::printf("[ CLME fig2 ] q = %.0e deg^2/s^3: mean Kalman angle RMSE %.2f deg\n", q, kf);
  }
  const ClmeParams<S> p = params_from_fit<S>(f, 1e5);
  for (const SagittalTrial& t : trials) {
    const eval::ClmeOfflineResult r = eval::run_clme_offline(p, t.t, t.H);
    const double raw = fit::rmse(r.raw.col(0), t.P.col(0)) / kD2R;
    const double kf = fit::rmse(r.filtered.col(0), t.P.col(0)) / kD2R;
    std::printf("[ CLME fig2 ] %-44s raw %.2f deg, Kalman %.2f deg (r angle %.3f, r velocity %.3f)\n", t.name.c_str(),
                raw, kf, f.correlation(0), f.correlation(1));
    EXPECT_LT(kf, raw) << t.name;
    EXPECT_LT(kf, 0.9 * raw) << t.name << ": less than a 10 % improvement";
  }
}

TEST(ClmeRealDataOptional, KalmanFilterImprovesAngleOnLauflabor400Hz) {
  TANDEM_REQUIRE_SHARED(path, "lauflabor_walk_1p5ms/walk_1p5ms_400hz.csv");
  SagittalTrial t = eval::sagittal_trial_from_csv(path, "l");
  // the CSV also holds measured velocities: use them instead of differentiating
  const io::Table tb = io::read_table(path);
  t.H.col(2) = tb.column("hip_flexion_vel_l_degps") * kD2R;
  t.H.col(3) = tb.column("knee_flexion_vel_l_degps") * kD2R;
  t.P.col(1) = tb.column("knee_flexion_vel_r_degps") * kD2R;
  const fit::ClmeFitResult f = fit::fit_clme(t.H, t.P, 2, 2, 1, 2);
  ClmeParams<double> p = params_from_fit<double>(f, 1e5);
  p.kalman[0].nominal_dt = 0.0025;
  p.max_dt = 0.5;  // the recording has step-boundary jumps
  ASSERT_TRUE(p.configure().ok());
  const eval::ClmeOfflineResult r = eval::run_clme_offline(p, t.t, t.H);
  const double raw = fit::rmse(r.raw.col(0), t.P.col(0)) / kD2R;
  const double kf = fit::rmse(r.filtered.col(0), t.P.col(0)) / kD2R;
  std::printf("[ CLME fig2 ] lauflabor 1.5 m/s l->r: raw %.2f deg, Kalman %.2f deg\n", raw, kf);
  EXPECT_LT(kf, raw);
}

}  // namespace
}  // namespace tandem
