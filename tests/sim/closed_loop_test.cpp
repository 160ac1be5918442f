#include "tandem/sim/closed_loop.hpp"

#include <cmath>

#include "tandem/eval/offline.hpp"
#include "tandem/fit/clme_fit.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/table.hpp"
#include "test_util.hpp"

namespace tandem::sim {
namespace {

// CLME fitted on a bundled trial (left side sound) drives the simulated right knee, whose thigh
// follows the recorded right hip angle (the BTK CSV has no pelvis tilt: the hip joint angle stands in
// for the thigh inclination here).
struct Fixture {
  Scenario sc;
  ClmeParams<double> params;
};

Fixture make_fixture() {
  const eval::SagittalTrial tr =
      eval::sagittal_trial_from_csv(test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv"), "l");
  const fit::ClmeFitResult f = fit::fit_clme(tr.H, tr.P, 2, 2, 1, 2);
  Fixture fx;
  fx.params = io::load_clme<double>(test::repo_path("params/clme/vallery2009_level.json")).params;
  fx.params.mapping.K = f.mapping.K;
  fx.params.mapping.k = f.mapping.k;
  fx.params.kalman[0].R = f.residual_cov[0];
  fx.params.kalman[0].velocity_bias = false;  // a mapping fitted on this trial: its velocity is unbiased here
  fx.params.joint.kp = 200;  // N m/rad
  fx.params.joint.kd = 8;
  fx.params.joint.transmission_ratio = 91;
  EXPECT_TRUE(fx.params.configure().ok());
  const io::Table tb = io::read_table(test::repo_path("data/btk_plugingait/PiG_Motion3_FF_angles.csv"));
  fx.sc.name = "btk PiG_Motion3_FF";
  fx.sc.t = tr.t;
  fx.sc.thigh = tb.column("hip_flexion_r_deg") * (M_PI / 180);
  fx.sc.human = tr.H;
  fx.sc.knee_recorded = tr.P.col(0);
  return fx;
}

TEST(ClosedLoop, ClmeDrivesTheKneePlantWithinLimitsAndTracksItsReference) {
  Fixture fx = make_fixture();
  ClmeController<double> ctl(fx.params);
  SimConfig cfg;
  cfg.actuator.transmission_ratio = 91;  // CLME hardware: planetary 91:1
  cfg.initial_knee = fx.sc.knee_recorded(0);
  const SimResult r = simulate(ctl, fx.sc, cfg);
  EXPECT_TRUE(r.finite);
  EXPECT_LE(r.max_abs_torque, fx.params.joint.torque_limit + 1e-12);
  EXPECT_GE(r.min_theta, cfg.stops.min_angle - 0.05);
  EXPECT_LE(r.max_theta, cfg.stops.max_angle + 0.05);
  EXPECT_LT(r.ref_rmse, 5.0 * M_PI / 180) << "knee does not follow the CLME reference";
  std::printf("[ sim L1 ] CLME closed loop: knee vs reference %.2f deg, vs recorded knee %.2f deg, max |M| %.1f N m\n",
              r.ref_rmse * 180 / M_PI, r.knee_rmse * 180 / M_PI, r.max_abs_torque);
  // Deterministic: the same run twice gives identical results.
  ClmeController<double> ctl2(fx.params);
  const SimResult r2 = simulate(ctl2, fx.sc, cfg);
  EXPECT_EQ(r.theta, r2.theta);
  EXPECT_EQ(r.torque, r2.torque);
}

TEST(ClosedLoop, MalformedScenarioIsRejected) {
  Fixture fx = make_fixture();
  ClmeController<double> ctl(fx.params);
  Scenario bad = fx.sc;
  bad.thigh(10) = std::nan("");
  EXPECT_THROW(simulate(ctl, bad, SimConfig{}), std::invalid_argument);
  bad = fx.sc;
  bad.t(5) = bad.t(4);
  EXPECT_THROW(simulate(ctl, bad, SimConfig{}), std::invalid_argument);
}

}  // namespace
}  // namespace tandem::sim
