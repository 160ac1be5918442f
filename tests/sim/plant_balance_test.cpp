// Energy and momentum balances of the level-1 knee plant (thigh fixed, pivot at rest), and the stance
// load moment against a hand calculation.
#include <cmath>

#include "tandem/sim/knee_plant.hpp"
#include "test_util.hpp"

namespace tandem::sim {
namespace {

constexpr double kG = 9.81;

double inertia(const ShankParams& s, const ActuatorParams& a) {
  return s.inertia_com + s.mass * s.com_distance * s.com_distance +
         a.rotor_inertia * a.transmission_ratio * a.transmission_ratio;
}

TEST(KneePlantBalance, FrictionWorkEqualsTheEnergyLost) {
  const ShankParams s;
  ActuatorParams a;  // viscous 0.05 N m s/rad, Coulomb 0.5 N m (smoothed)
  const EndStopParams e{-3.0, 3.0, 2000, 20};
  PlantState x;
  x.theta = 0.8;
  const double E0 = pendulum_energy(s, a, x);
  const double dt = 1e-4;
  double dissipated = 0;
  auto power = [&](double w) { return a.viscous * w * w + a.coulomb * std::tanh(w / a.coulomb_width) * w; };
  for (int i = 0; i < 30000; ++i) {  // 3 s
    const double p0 = power(x.dtheta);
    rk4_step(s, a, e, ThighMotion{}, 0.0, dt, x);
    dissipated += 0.5 * dt * (p0 + power(x.dtheta));  // trapezoid
  }
  const double E = pendulum_energy(s, a, x);
  ASSERT_LT(E, 0.9 * E0);  // a real loss, not a trivial check
  EXPECT_NEAR(E0 - E, dissipated, 2e-3 * (E0 - E)) << "E0 " << E0 << " E " << E;
}

TEST(KneePlantBalance, ViscousDampingAloneDecaysEnergyMonotonically) {
  const ShankParams s;
  ActuatorParams a;
  a.coulomb = 0;
  a.viscous = 0.5;
  const EndStopParams e{-3.0, 3.0, 2000, 20};
  PlantState x;
  x.theta = 1.0;
  double last = pendulum_energy(s, a, x);
  const double E0 = last;
  for (int i = 0; i < 5000; ++i) {
    rk4_step(s, a, e, ThighMotion{}, 0.0, 1e-3, x);
    const double En = pendulum_energy(s, a, x);
    ASSERT_LE(En, last + 1e-12) << "step " << i;
    last = En;
  }
  EXPECT_LT(last, 0.2 * E0);
}

TEST(KneePlantBalance, MotorWorkMinusFrictionEqualsTheEnergyGained) {
  const ShankParams s;
  ActuatorParams a;
  const EndStopParams e{-3.0, 3.0, 2000, 20};
  PlantState x;
  const double M = 5.0, dt = 1e-4;
  double work = 0, lost = 0;
  auto power = [&](double w) { return a.viscous * w * w + a.coulomb * std::tanh(w / a.coulomb_width) * w; };
  for (int i = 0; i < 10000; ++i) {
    const double w0 = x.dtheta, p0 = power(w0);
    rk4_step(s, a, e, ThighMotion{}, M, dt, x);
    work += 0.5 * dt * M * (w0 + x.dtheta);
    lost += 0.5 * dt * (p0 + power(x.dtheta));
  }
  const double E = pendulum_energy(s, a, x);
  ASSERT_GT(work, 0.1);
  EXPECT_NEAR(E, work - lost, 2e-3 * work);
}

TEST(KneePlantBalance, AngularImpulseEqualsTheChangeOfAngularMomentum) {
  // Frictionless, thigh fixed: (I_k + J_r) dtheta'' = M - m g c sin(theta) (psi = -theta).
  const ShankParams s;
  ActuatorParams a;
  a.viscous = 0;
  a.coulomb = 0;
  const EndStopParams e{-3.0, 3.0, 2000, 20};
  PlantState x;
  x.theta = 0.3;
  const double J = inertia(s, a), M = 12.0, dt = 1e-4;
  auto moment = [&](double th) { return M - s.mass * kG * s.com_distance * std::sin(th); };
  double impulse = 0;
  const double L0 = J * x.dtheta;
  for (int i = 0; i < 2000; ++i) {  // 0.2 s, away from the end stops
    const double m0 = moment(x.theta);
    rk4_step(s, a, e, ThighMotion{}, M, dt, x);
    impulse += 0.5 * dt * (m0 + moment(x.theta));
  }
  ASSERT_GT(std::fabs(J * x.dtheta - L0), 0.1);
  ASSERT_LT(x.theta, 2.5);
  EXPECT_NEAR(J * x.dtheta - L0, impulse, 1e-4 * std::fabs(impulse));
}

TEST(KneePlantBalance, StanceLoadMomentMatchesTheHandCalculation) {
  // F = 800 N along the foot-hip line, knee 15 deg, thigh 0.42 m, shank 0.45 m:
  // D = sqrt(0.42^2 + 0.45^2 + 2 0.42 0.45 cos 15deg) = 0.86257 m; M = 800 0.189 sin 15deg / D = 45.37 N m
  EXPECT_NEAR(knee_load_moment(800, 15 * M_PI / 180, 0.42, 0.45), 45.37, 0.01);
  EXPECT_DOUBLE_EQ(knee_load_moment(800, 0.0, 0.42, 0.45), 0.0);  // straight knee: the line passes through it
  // It enters the equation of motion as a flexing moment.
  const ShankParams s;
  const ActuatorParams a;
  const EndStopParams e;
  ThighMotion m;
  const double base = knee_acceleration(s, a, e, m, 0.3, 0.0, 0.0);
  m.knee_moment = 20;
  EXPECT_NEAR(knee_acceleration(s, a, e, m, 0.3, 0.0, 0.0) - base, 20 / inertia(s, a), 1e-12);
}

}  // namespace
}  // namespace tandem::sim
