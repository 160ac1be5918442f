#include "tandem/sim/knee_plant.hpp"

#include <cmath>

#include "test_util.hpp"

namespace tandem::sim {
namespace {

ActuatorParams frictionless() {
  ActuatorParams a;
  a.viscous = 0;
  a.coulomb = 0;
  return a;
}

TEST(KneePlant, FreePendulumMatchesSmallAnglePeriod) {
  const ShankParams s;
  const ActuatorParams a = frictionless();
  const EndStopParams e{-1.0, 1.0, 2000, 20};
  const double Ik = s.inertia_com + s.mass * s.com_distance * s.com_distance;
  const double Jr = a.rotor_inertia * a.transmission_ratio * a.transmission_ratio;
  const double T = 2 * M_PI * std::sqrt((Ik + Jr) / (s.mass * 9.81 * s.com_distance));
  PlantState x;
  x.theta = 0.02;  // small swing (1.1 deg)
  const double dt = 1e-4;
  std::vector<double> crossings;  // downward zero crossings of theta
  double prev = x.theta;
  while (x.t < 5 * T) {
    rk4_step(s, a, e, ThighMotion{}, 0.0, dt, x);
    if (prev > 0 && x.theta <= 0) crossings.push_back(x.t - dt * x.theta / (x.theta - prev));
    prev = x.theta;
  }
  ASSERT_GE(crossings.size(), 4u);
  const double measured = (crossings.back() - crossings.front()) / double(crossings.size() - 1);
  EXPECT_NEAR(measured, T, 1e-4 * T) << "analytic " << T << " s";
}

TEST(KneePlant, EnergyIsConservedWithoutFrictionAndDissipatedWithIt) {
  const ShankParams s;
  const EndStopParams e{-3.0, 3.0, 2000, 20};
  PlantState x;
  x.theta = 0.8;  // large swing: energy check of the full non-linear model
  const ActuatorParams a = frictionless();
  const double E0 = pendulum_energy(s, a, x);
  for (int i = 0; i < 20000; ++i) rk4_step(s, a, e, ThighMotion{}, 0.0, 1e-3, x);
  EXPECT_NEAR(pendulum_energy(s, a, x), E0, 1e-6 * E0);
  ActuatorParams af;  // with viscous and Coulomb friction
  PlantState y;
  y.theta = 0.8;
  double last = pendulum_energy(s, af, y);
  for (int i = 0; i < 2000; ++i) {
    rk4_step(s, af, e, ThighMotion{}, 0.0, 1e-3, y);
    const double En = pendulum_energy(s, af, y);
    ASSERT_LE(En, last + 1e-9);
    last = En;
  }
  EXPECT_LT(last, 0.5 * E0);
}

TEST(KneePlant, TorqueSaturatesAndEndStopsHold) {
  const ShankParams s;
  ActuatorParams a;
  a.torque_limit = 10;
  const EndStopParams e;
  // A huge command is the saturated one: same acceleration as 10 N m.
  EXPECT_DOUBLE_EQ(knee_acceleration(s, a, e, ThighMotion{}, 0.3, 0.0, 1e6),
                   knee_acceleration(s, a, e, ThighMotion{}, 0.3, 0.0, 10.0));
  EXPECT_DOUBLE_EQ(knee_acceleration(s, a, e, ThighMotion{}, 0.3, 0.0, std::nan("")),
                   knee_acceleration(s, a, e, ThighMotion{}, 0.3, 0.0, 0.0));
  PlantState x;
  x.theta = 0.5;
  for (int i = 0; i < 3000; ++i) rk4_step(s, a, e, ThighMotion{}, 10.0, 1e-3, x);  // flex into the stop
  EXPECT_LT(x.theta, e.max_angle + 0.05);
  EXPECT_GT(x.theta, e.max_angle - 0.01);
}

TEST(KneePlant, PivotAccelerationOfARotatingThigh) {
  ThighMotion m;
  m.phi = 0.0;
  m.dphi = 2.0;
  m.ddphi = 5.0;
  double ax, ay;
  knee_pivot_acceleration(m, 0.4, ax, ay);
  EXPECT_NEAR(ax, 0.4 * 5.0, 1e-12);  // tangential
  EXPECT_NEAR(ay, 0.4 * 4.0, 1e-12);  // centripetal, towards the hip (up)
}

TEST(KneeSensors, EncoderQuantisesAtTheJointResolutionAndNoiseIsSeeded) {
  SensorParams p;
  p.encoder_resolution = 0.1 * M_PI / 180;
  Sensors a(p), b(p);
  const double th = 10.04 * M_PI / 180;
  EXPECT_NEAR(a.encoder_motor_angle(th, 50) / 50, 10.0 * M_PI / 180, 1e-12);
  for (int i = 0; i < 10; ++i) EXPECT_EQ(a.imu_thigh_angle(0.1), b.imu_thigh_angle(0.1));
  p.seed = 2;
  Sensors c(p);
  EXPECT_NE(a.load_cell(100), c.load_cell(100));
}

}  // namespace
}  // namespace tandem::sim
