// Level-2 walker (MuJoCo 2.2.2): model, physics sanity, agreement with level 1, closed-loop walking.
#include "tandem/sim/walker.hpp"

#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <vector>

#include "tandem/eval/offline.hpp"
#include "tandem/fit/clme_fit.hpp"
#include "tandem/io/params.hpp"
#include "tandem/io/params_fsm.hpp"
#include "tandem/sim/closed_loop.hpp"
#include "test_util.hpp"

namespace tandem::sim {
namespace {

const char* kBtk = "data/btk_plugingait/PiG_Motion3_FF_angles.csv";

/// Torque profile behind the controller interface (open loop, plus an optional spring-damper about
/// 0.3 rad on the encoder reading); records what it was given.
class ProfileController final : public Controller<double> {
 public:
  double amplitude = 0, period = 1, kp = 0, kd = 0, ratio = 50;
  std::vector<Sample<double>> seen;
  const char* name() const override { return "profile"; }
  void reset() override { seen.clear(); }
  Command<double> step(const Sample<double>& in) override {
    seen.push_back(in);
    Command<double> c;
    c.torque = amplitude * std::sin(2 * M_PI * in.t / period) + kp * (0.3 - in.motor_angle / ratio) -
               kd * in.motor_velocity / ratio;
    return c;
  }
  const FaultCounters& counters() const override { return counters_; }

 private:
  FaultCounters counters_;
};

ClmeParams<double> fitted_clme() {
  // CLME fitted on the bundled trial with the left leg sound (as the level-1 closed-loop test).
  const eval::SagittalTrial tr = eval::sagittal_trial_from_csv(test::repo_path(kBtk), "l");
  const fit::ClmeFitResult f = fit::fit_clme(tr.H, tr.P, 2, 2, 1, 2);
  ClmeParams<double> p = io::load_clme<double>(test::repo_path("params/clme/vallery2009_level.json")).params;
  p.mapping.K = f.mapping.K;
  p.mapping.k = f.mapping.k;
  p.kalman[0].R = f.residual_cov[0];
  p.joint.kp = 200;  // N m/rad
  p.joint.kd = 8;
  p.joint.transmission_ratio = 91;
  EXPECT_TRUE(p.configure().ok());
  return p;
}

void print_metrics(const char* what, const WalkerResult& r) {
  const WalkerMetrics& m = r.metrics;
  std::printf("[ sim L2 ] %s: knee vs recorded %.1f deg, vs reference %.1f deg, max |M| %.1f N m (commanded %.1f), knee %.0f..%.0f deg\n",
              what, m.knee_vs_recorded.rmse * 180 / M_PI, m.knee_vs_reference.rmse * 180 / M_PI, m.max_abs_torque,
              m.max_abs_torque_command,
              m.min_knee * 180 / M_PI, m.max_knee * 180 / M_PI);
  std::printf("[ sim L2 ]   stance/swing sound %.2f prosthetic %.2f, MTC %.3f / %.3f m, stride %.2f / %.2f m\n",
              m.stance_swing[0].stance_to_swing, m.stance_swing[1].stance_to_swing, m.min_toe_clearance[0],
              m.min_toe_clearance[1], m.mean_stride_length[0], m.mean_stride_length[1]);
  std::printf("[ sim L2 ]   pelvis height min %.3f m, MuJoCo warnings %d\n", m.min_pelvis_height, m.mujoco_warnings);
  std::printf("[ sim L2 ]   support: Fz mean %.0f N (%.1f%% BW) peak %.0f N, Fx mean %.0f peak %.0f N, My mean %.0f peak %.0f N m\n",
              m.support_fz_mean, 100 * m.support_fz_body_weight, m.support_fz_peak, m.support_fx_mean, m.support_fx_peak,
              m.support_my_mean, m.support_my_peak);
}

TEST(Walker, ModelCompilesAndSteps) {
  WalkerConfig cfg;
  const std::string xml = walker_mjcf(cfg);
  EXPECT_NE(xml.find("name=\"prosthetic_knee\" type=\"hinge\" axis=\"0 1 0\" limited=\"true\""), std::string::npos);
  Walker w(cfg);
  double q[kWalkerJoints] = {}, dq[kWalkerJoints] = {};
  q[kRootZ] = 1.0;
  w.set_state(q, dq);
  // straight legs, neutral ankles: the soles are ankle_height + shank + thigh below the hip
  const WalkerBody& b = cfg.body;
  EXPECT_NEAR(w.standing_height(), b.thigh.length + b.sound_shank.length + b.ankle_height, 1e-12);
  WalkerTargets tg;
  tg.q[kRootZ] = w.standing_height();      // support reference: just standing
  q[kRootZ] = w.standing_height() + 0.05;  // dropped from 5 cm
  w.set_state(q, dq);
  for (int i = 0; i < 500; ++i) w.step(tg, 0.0);
  const WalkerState s = w.state();
  EXPECT_EQ(w.warnings(), 0);
  for (int j = 0; j < kWalkerJoints; ++j) EXPECT_TRUE(std::isfinite(s.q[j]));
  EXPECT_NEAR(s.t, 0.5, 1e-9);
  // standing on both feet: the ground and the support together carry the weight
  const double W = w.total_mass() * 9.81;
  EXPECT_GT(s.contact_force[0] + s.contact_force[1], 0.2 * W);
  EXPECT_NEAR(s.contact_force[0] + s.contact_force[1] + s.support_fz, W, 0.1 * W);
}

TEST(Walker, InvalidConfigIsRejected) {
  WalkerConfig cfg;
  cfg.timestep = -1;
  EXPECT_THROW(Walker{cfg}, std::invalid_argument);
  cfg = WalkerConfig{};
  cfg.actuator.torque_limit = std::nan("");
  EXPECT_THROW(walker_mjcf(cfg), std::invalid_argument);
  cfg = WalkerConfig{};
  cfg.stops.min_angle = 1;
  cfg.stops.max_angle = 0;
  EXPECT_THROW(walker_mjcf(cfg), std::invalid_argument);
  cfg = WalkerConfig{};
  cfg.control_every = 0;
  EXPECT_THROW(walker_mjcf(cfg), std::invalid_argument);
}

// The level-1 actuator parameters land in the model: reflected inertia as armature, viscous damping,
// Coulomb friction, gear ratio and saturation; the knee range as the joint limit.
TEST(Walker, KneeDriveIsTheLevel1ActuatorAndSaturates) {
  WalkerConfig cfg;
  cfg.fixed_pelvis = true;
  cfg.actuator.transmission_ratio = 91;
  cfg.actuator.rotor_inertia = 2e-5;
  cfg.actuator.viscous = 0.3;
  cfg.actuator.coulomb = 1.5;
  cfg.actuator.torque_limit = 60;
  Walker w(cfg);
  const mjModel* m = reinterpret_cast<const mjModel*>(w.model());
  const int j = mj_name2id(m, mjOBJ_JOINT, "prosthetic_knee");
  const int a = mj_name2id(m, mjOBJ_ACTUATOR, "knee_motor");
  ASSERT_GE(j, 0);
  ASSERT_GE(a, 0);
  const int v = m->jnt_dofadr[j];
  EXPECT_DOUBLE_EQ(m->dof_armature[v], 2e-5 * 91 * 91);
  EXPECT_DOUBLE_EQ(m->dof_damping[v], 0.3);
  EXPECT_DOUBLE_EQ(m->dof_frictionloss[v], 1.5);
  EXPECT_DOUBLE_EQ(m->actuator_gear[6 * a], 91);
  EXPECT_DOUBLE_EQ(m->actuator_ctrlrange[2 * a + 1] * 91, 60);
  EXPECT_EQ(m->jnt_limited[j], 1);
  EXPECT_DOUBLE_EQ(m->jnt_range[2 * j], cfg.stops.min_angle);
  EXPECT_DOUBLE_EQ(m->jnt_range[2 * j + 1], cfg.stops.max_angle);
  WalkerTargets tg;
  w.step(tg, 1e6);
  EXPECT_DOUBLE_EQ(w.state().knee_torque, 60);
  EXPECT_NEAR(w.data()->actuator_force[a] * 91, 60, 1e-9);  // MuJoCo applies the saturated torque
  w.step(tg, -1e6);
  EXPECT_DOUBLE_EQ(w.state().knee_torque, -60);
  w.step(tg, std::nan(""));
  EXPECT_DOUBLE_EQ(w.state().knee_torque, 0);
  w.step(tg, std::numeric_limits<double>::infinity());
  EXPECT_DOUBLE_EQ(w.state().knee_torque, 0);
  EXPECT_EQ(w.warnings(), 0);
}

// Everything but the prosthetic knee held (pelvis welded, hips and ankles on their servos at 0),
// no friction, no torque: the shank + foot swing as a compound pendulum about the knee with the
// small-angle period 2 pi sqrt((I_knee + J_m i^2) / (m g r)) from the segment parameters by hand.
TEST(Walker, FreeKneePendulumMatchesAnalyticSmallAnglePeriod) {
  WalkerConfig cfg;
  cfg.fixed_pelvis = true;
  cfg.actuator.viscous = 0;
  cfg.actuator.coulomb = 0;
  cfg.stops.min_angle = -1;
  cfg.stops.max_angle = 1;
  Walker w(cfg);
  const WalkerBody& b = cfg.body;
  const Segment& sh = b.prosthetic_shank;
  const double mf = b.prosthetic_foot_mass, fx = b.foot_com_x, fz = sh.length + 0.5 * b.ankle_height;
  const double m = sh.mass + mf;
  const double Ik = sh.inertia + sh.mass * sh.com * sh.com + b.foot_inertia + mf * (fx * fx + fz * fz);
  const double r = std::hypot(mf * fx, sh.mass * sh.com + mf * fz) / m;
  const double Jr = cfg.actuator.rotor_inertia * std::pow(cfg.actuator.transmission_ratio, 2);
  const double T = 2 * M_PI * std::sqrt((Ik + Jr) / (m * 9.81 * r));
  const double eq = std::atan2(mf * fx, sh.mass * sh.com + mf * fz);  // the foot's centre of mass is ahead
  double q[kWalkerJoints] = {}, dq[kWalkerJoints] = {};
  q[kProstheticKnee] = eq + 0.02;  // 1.1 deg from the equilibrium
  w.set_state(q, dq);
  WalkerTargets tg;
  std::vector<double> crossings;  // downward crossings of the equilibrium
  double prev = q[kProstheticKnee] - eq, tprev = 0;
  while (w.state().t < 6 * T) {
    w.step(tg, 0.0);
    const WalkerState s = w.state();
    const double x = s.q[kProstheticKnee] - eq;
    if (prev > 0 && x <= 0) crossings.push_back(tprev + (s.t - tprev) * prev / (prev - x));
    prev = x;
    tprev = s.t;
  }
  ASSERT_GE(crossings.size(), 5u);
  const double measured = (crossings.back() - crossings.front()) / double(crossings.size() - 1);
  // 0.5 %: the held joints are servos (hip and ankle give a little), not welds.
  EXPECT_NEAR(measured, T, 5e-3 * T) << "analytic " << T << " s";
  EXPECT_EQ(w.warnings(), 0);
  std::printf("[ sim L2 ] free knee pendulum: period %.4f s, analytic %.4f s\n", measured, T);
}

// The same swing in both models: pelvis fixed (level 1: hip at rest), the prosthetic thigh swinging
// 0.35 rad at 1 Hz on its servo, the foot's centre of mass on the shank axis (level 1's rigid shank +
// foot), the level-1 ShankParams from the same segments, the same knee torque law (open-loop profile +
// spring-damper on the same quantised encoder) through the
// same actuator (viscous friction, reflected inertia; no Coulomb friction: MuJoCo's frictionloss is a
// constraint, level 1's a tanh). Level 1 gets the thigh angle MuJoCo's servo actually produced.
TEST(Walker, Level1AndLevel2AgreeOnTheSameSwing) {
  WalkerConfig cfg;
  cfg.fixed_pelvis = true;
  cfg.body.foot_com_x = 0;
  cfg.actuator.coulomb = 0;
  cfg.stops.min_angle = -2.5;  // far away: both models' stops differ (MuJoCo's soft constraint vs a spring)
  cfg.stops.max_angle = 2.5;
  cfg.duration = 3.0;
  WalkerTrial tr;
  const int n = 301;
  tr.t = Eigen::VectorXd::LinSpaced(n, 0, 3);
  tr.prosthetic_hip = (2 * M_PI * 1.0 * tr.t.array()).sin() * 0.35;
  tr.sound_hip = tr.sound_knee = tr.prosthetic_knee = Eigen::VectorXd::Zero(n);
  ProfileController ctl;
  ctl.amplitude = 2;
  ctl.period = 0.7;
  ctl.kp = 20;  // N m/rad on the (quantised) encoder: keeps the swing gait-like
  ctl.kd = 0.5;
  const WalkerResult r2 = simulate_walker(ctl, tr, cfg);
  ASSERT_TRUE(r2.metrics.finite);

  const WalkerBody& b = cfg.body;
  const Segment& sh = b.prosthetic_shank;
  const double mf = b.prosthetic_foot_mass, fz = sh.length + 0.5 * b.ankle_height;
  ShankParams s;
  s.mass = sh.mass + mf;
  s.com_distance = (sh.mass * sh.com + mf * fz) / s.mass;
  s.inertia_com = sh.inertia + sh.mass * std::pow(sh.com - s.com_distance, 2) + b.foot_inertia +
                  mf * std::pow(fz - s.com_distance, 2);
  s.thigh_length = b.thigh.length;
  Scenario sc;
  sc.t = r2.t;
  sc.thigh = r2.prosthetic_hip;
  SimConfig c1;
  c1.shank = s;
  c1.actuator = cfg.actuator;
  c1.sensors = cfg.sensors;
  c1.stops.min_angle = cfg.stops.min_angle;
  c1.stops.max_angle = cfg.stops.max_angle;
  const SimResult r1 = simulate(ctl, sc, c1);
  ASSERT_EQ(r1.theta.size(), r2.knee.size());
  const double range = r1.theta.maxCoeff() - r1.theta.minCoeff();
  const eval::TrackingError e = eval::tracking_error(r2.knee, r1.theta);
  std::printf("[ sim L2 ] same swing: L2 vs L1 knee RMS %.3f deg, max %.3f deg (knee range %.1f deg)\n",
              e.rmse * 180 / M_PI, e.max_abs * 180 / M_PI, range * 180 / M_PI);
  EXPECT_GT(range, 0.3);  // a real swing (> 17 deg)
  // Tolerance: 0.5 deg RMS, 1.5 deg max over 3 s. The models differ in the integrator (RK4 vs
  // MuJoCo's semi-implicit Euler at 1 ms, first order), the ankle (a stiff servo, not a weld: the foot
  // mode near 60 Hz is excited by the thigh), and the thigh derivatives (level 1 differentiates the
  // realised thigh angle sampled at 1 ms).
  EXPECT_LT(e.rmse, 0.5 * M_PI / 180);
  EXPECT_LT(e.max_abs, 1.5 * M_PI / 180);
  EXPECT_GT(e.correlation, 0.999);
}

TEST(Walker, ControllerRunsAtAMultipleOfThePhysicsStepWithTheDeviceSensors) {
  WalkerTrial tr = walker_trial_from_angles_csv(test::repo_path(kBtk), "r");
  WalkerConfig cfg;
  cfg.control_every = 10;  // 100 Hz control, 1 kHz physics
  cfg.duration = 1.0;
  cfg.sensors.load_noise_sd = 0;
  cfg.sensors.imu_noise_sd = 0;
  ProfileController ctl;
  const WalkerResult r = simulate_walker(ctl, tr, cfg);
  ASSERT_EQ(r.t.size(), 1000);
  ASSERT_EQ(ctl.seen.size(), 100u);
  for (std::size_t i = 0; i < ctl.seen.size(); ++i) {
    const Sample<double>& s = ctl.seen[i];
    const auto k = static_cast<Eigen::Index>(10 * i);
    EXPECT_EQ(s.seq, i);
    EXPECT_NEAR(s.t, r.t(k), 1e-12);
    // encoder: the simulated knee, quantised at the joint resolution, on the motor side
    const double q = cfg.sensors.encoder_resolution;
    EXPECT_NEAR(s.motor_angle / cfg.actuator.transmission_ratio, std::round(r.knee(k) / q) * q, 1e-12);
    // load cell: the prosthetic foot's contact force of the previous physics step (no noise here)
    EXPECT_DOUBLE_EQ(s.load_fz, k == 0 ? 0.0 : r.contact_force[1](k - 1));
    // human channels: the simulated sound hip and knee (default channels)
    EXPECT_DOUBLE_EQ(s.human_angle[0], r.sound_hip(k));
    EXPECT_DOUBLE_EQ(s.human_angle[1], r.sound_knee(k));
    EXPECT_DOUBLE_EQ(s.thigh_angle, r.prosthetic_hip(k));
  }
  double max_load = 0;
  for (const auto& s : ctl.seen) max_load = std::max(max_load, s.load_fz);
  EXPECT_GT(max_load, 200) << "the prosthetic foot never loaded";
}

TEST(Walker, RepeatRunsAreBitIdentical) {
  WalkerTrial tr = walker_trial_from_angles_csv(test::repo_path(kBtk), "r");
  WalkerConfig cfg;
  cfg.duration = 1.5;
  const ClmeParams<double> p = fitted_clme();
  ClmeController<double> a(p), b(p);  // CLME reads the (noisy) sound-leg IMUs
  const WalkerResult r1 = simulate_walker(a, tr, cfg);
  const WalkerResult r2 = simulate_walker(b, tr, cfg);
  EXPECT_EQ(r1.knee, r2.knee);
  EXPECT_EQ(r1.torque, r2.torque);
  EXPECT_EQ(r1.contact_force[1], r2.contact_force[1]);
  EXPECT_EQ(r1.pelvis_x, r2.pelvis_x);
  cfg.sensors.seed = 7;  // another noise realisation changes the run
  const WalkerResult r3 = simulate_walker(a, tr, cfg);
  EXPECT_NE(r1.knee, r3.knee);
}

// CLME (fitted on the bundled trial, left leg sound) drives the right knee of the walker.
TEST(Walker, ClmeWalksTheBundledTrialWithBoundedTorque) {
  WalkerTrial tr = walker_trial_from_angles_csv(test::repo_path(kBtk), "r");
  const ClmeParams<double> p = fitted_clme();
  ClmeController<double> ctl(p);
  WalkerConfig cfg;
  cfg.actuator.transmission_ratio = 91;  // CLME hardware: planetary 91:1
  const WalkerResult r = simulate_walker(ctl, tr, cfg);
  const WalkerMetrics& m = r.metrics;
  print_metrics("CLME", r);
  ASSERT_TRUE(m.finite);
  ASSERT_EQ(r.t.size(), static_cast<Eigen::Index>(std::floor((tr.t(tr.t.size() - 1) - tr.t(0)) / 0.001 + 1e-9)));
  EXPECT_LE(m.max_abs_torque_command, p.joint.torque_limit + 1e-9);  // the controller's own limit (40 N m)
  EXPECT_LE(m.max_abs_torque, m.max_abs_torque_command + 1e-12);
  EXPECT_GE(m.min_knee, cfg.stops.min_angle - 0.05);
  EXPECT_LE(m.max_knee, cfg.stops.max_angle + 0.05);
  EXPECT_GT(m.min_pelvis_height, 0.7) << "the walker fell";
  // it walks: both legs have stance and swing, strides of a plausible length
  EXPECT_GE(m.stance_swing[0].cycles, 1);
  EXPECT_GE(m.stance_swing[1].cycles, 1);
  EXPECT_GT(m.mean_stride_length[1], 0.5);
  EXPECT_LT(m.mean_stride_length[1], 2.0);
  EXPECT_TRUE(std::isfinite(m.min_toe_clearance[1]));
  // the knee follows the controller's reference
  EXPECT_LT(m.knee_vs_reference.rmse, 10 * M_PI / 180);
}

TEST(Walker, FsmWalksAndThePelvisSupportIsReported) {
  WalkerTrial tr = walker_trial_from_angles_csv(test::repo_path(kBtk), "r");
  auto ctl = io::load_controller<double>(test::repo_path("params/fsm/default_knee.json"));
  WalkerConfig cfg;
  cfg.control_every = 1;
  const WalkerResult r = simulate_walker(*ctl, tr, cfg);
  print_metrics("FSM", r);
  const WalkerMetrics& m = r.metrics;
  ASSERT_TRUE(m.finite);
  const double fsm_limit = io::load_fsm<double>(test::repo_path("params/fsm/default_knee.json")).params.joint.torque_limit;
  EXPECT_LE(m.max_abs_torque_command, fsm_limit + 1e-9);          // the FSM's own limit (110 N m)
  EXPECT_LE(m.max_abs_torque, cfg.actuator.torque_limit + 1e-9);  // the drive saturates lower (80 N m)
  // the support is measured: its series is the PD law on the pelvis, the metrics its mean and peak
  EXPECT_GT(m.support_fz_peak, 0);
  EXPECT_NEAR(m.support_fz_mean, r.support_fz.cwiseAbs().mean(), 1e-9);
  EXPECT_NEAR(m.support_my_peak, r.support_my.cwiseAbs().maxCoeff(), 1e-9);
  const Eigen::Index k = r.t.size() / 2;
  const double z0 = r.pelvis_z(0);
  // support_fz(k) = kp (z0 - z) - kd vz at step k
  const double vz = (r.pelvis_z(k) - r.pelvis_z(k - 1)) / cfg.timestep;  // semi-implicit Euler: z_k = z_k-1 + dt v_k
  EXPECT_NEAR(r.support_fz(k), cfg.support.z.kp * (z0 - r.pelvis_z(k)) - cfg.support.z.kd * vz,
              0.5 + 0.05 * std::abs(r.support_fz(k)));
  // Without any support the series are exactly zero (and the walker still runs to the end).
  cfg.support = SupportParams{};
  cfg.support.z = ServoGains{0, 0};
  cfg.support.pitch = ServoGains{0, 0};
  const WalkerResult u = simulate_walker(*ctl, tr, cfg);
  print_metrics("FSM, no support", u);
  EXPECT_EQ(u.metrics.support_fz_peak, 0);
  EXPECT_EQ(u.metrics.support_my_peak, 0);
  EXPECT_EQ(u.metrics.support_fx_peak, 0);
}

TEST(Walker, MalformedTrialIsRejected) {
  ProfileController ctl;
  WalkerTrial tr = walker_trial_from_angles_csv(test::repo_path(kBtk), "r");
  WalkerTrial bad = tr;
  bad.sound_knee(10) = std::nan("");
  EXPECT_THROW(simulate_walker(ctl, bad, WalkerConfig{}), std::invalid_argument);
  bad = tr;
  bad.t(5) = bad.t(4);
  EXPECT_THROW(simulate_walker(ctl, bad, WalkerConfig{}), std::invalid_argument);
  bad = tr;
  bad.prosthetic_hip.conservativeResize(10);
  EXPECT_THROW(simulate_walker(ctl, bad, WalkerConfig{}), std::invalid_argument);
  EXPECT_THROW(walker_trial_from_angles_csv(test::repo_path(kBtk), "x"), std::invalid_argument);
}

TEST(Walker, OpenSimTrialLoadsWithAnkles) {
  const WalkerTrial tr =
      walker_trial_from_opensim_ik(test::repo_path("data/schreiber2019_subset/2014001_C4_05_ik.mot"), "r", 1.0);
  ASSERT_EQ(tr.t.size(), 53);
  EXPECT_NEAR(tr.prosthetic_knee(0), 24.75314783 * M_PI / 180, 1e-9);
  EXPECT_NEAR(tr.prosthetic_ankle(0), -6.31398366 * M_PI / 180, 1e-9);
  EXPECT_NEAR(tr.sound_hip(0), -8.21971913 * M_PI / 180, 1e-9);
}

TEST(Walker, PlugInGaitC3dTrialEqualsItsCsvExportAndAddsTheAnkles) {
  // The bundled trial's angle CSV was exported from this C3D (data/btk_plugingait/PROVENANCE.md).
  const WalkerTrial c = walker_trial_from_c3d(test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d"), "r");
  const WalkerTrial v = walker_trial_from_angles_csv(test::repo_path(kBtk), "r");
  ASSERT_EQ(c.t.size(), v.t.size());
  EXPECT_NEAR(c.t(0), 7.24, 1e-9);  // first frame 725 at 100 Hz
  const double tol = 1e-4 * M_PI / 180;  // the CSV has 4 decimals of a degree
  EXPECT_LT((c.t - v.t).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_LT((c.sound_hip - v.sound_hip).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((c.sound_knee - v.sound_knee).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((c.prosthetic_hip - v.prosthetic_hip).cwiseAbs().maxCoeff(), tol);
  EXPECT_LT((c.prosthetic_knee - v.prosthetic_knee).cwiseAbs().maxCoeff(), tol);
  // the CSV has no ankles (held neutral); the C3D's RAnkleAnglesV.X spans -14.68..15.13 deg
  EXPECT_EQ(v.prosthetic_ankle.size(), 0);
  ASSERT_EQ(c.prosthetic_ankle.size(), c.t.size());
  EXPECT_NEAR(c.prosthetic_ankle.minCoeff() * 180 / M_PI, -14.6761, 1e-3);
  EXPECT_NEAR(c.prosthetic_ankle.maxCoeff() * 180 / M_PI, 15.1271, 1e-3);
  EXPECT_EQ(c.sound_ankle.size(), c.t.size());
  EXPECT_THROW(walker_trial_from_c3d(test::repo_path("data/btk_plugingait/PiG_Motion3_FF.c3d"), "x"), std::invalid_argument);
}

}  // namespace
}  // namespace tandem::sim
