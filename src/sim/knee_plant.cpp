#include "tandem/sim/knee_plant.hpp"

#include <algorithm>
#include <cmath>

namespace tandem::sim {

namespace {
constexpr double kG = 9.81;
}

void knee_pivot_acceleration(const ThighMotion& m, double L, double& ax, double& ay) {
  // d2/dt2 of L (sin phi, -cos phi) = L (cos phi phi'' - sin phi phi'^2, sin phi phi'' + cos phi phi'^2)
  const double s = std::sin(m.phi), c = std::cos(m.phi);
  ax = m.hip_ax + L * (c * m.ddphi - s * m.dphi * m.dphi);
  ay = m.hip_ay + L * (s * m.ddphi + c * m.dphi * m.dphi);
}

double knee_acceleration(const ShankParams& s, const ActuatorParams& a, const EndStopParams& e, const ThighMotion& m,
                         double theta, double dtheta, double torque_cmd) {
  double ax, ay;
  knee_pivot_acceleration(m, s.thigh_length, ax, ay);
  const double psi = m.phi - theta;
  const double Ik = s.inertia_com + s.mass * s.com_distance * s.com_distance;
  const double Jr = a.rotor_inertia * a.transmission_ratio * a.transmission_ratio;
  // Moment of the ground reaction force on the shank about the knee (counter-clockwise positive):
  // contact point at L (sin psi, -cos psi) from the knee.
  const double tau_grf = s.length * (std::sin(psi) * m.grf_y + std::cos(psi) * m.grf_x);
  // End stops act on theta directly (a moment flexing or extending the joint).
  double stop = 0;
  if (theta < e.min_angle) stop = e.stiffness * (e.min_angle - theta) - e.damping * std::min(dtheta, 0.0);
  if (theta > e.max_angle) stop = -e.stiffness * (theta - e.max_angle) - e.damping * std::max(dtheta, 0.0);
  const double M = std::clamp(std::isfinite(torque_cmd) ? torque_cmd : 0.0, -a.torque_limit, a.torque_limit);
  const double friction = a.viscous * dtheta + a.coulomb * std::tanh(dtheta / a.coulomb_width);
  const double gravity = s.mass * s.com_distance * ((kG + ay) * std::sin(psi) + ax * std::cos(psi));
  // A shank moment tau (increasing psi) decreases theta: it enters with a minus sign.
  return (Ik * m.ddphi + gravity - tau_grf + m.knee_moment + M + stop - friction) / (Ik + Jr);
}

void rk4_step(const ShankParams& s, const ActuatorParams& a, const EndStopParams& e, const ThighMotion& m,
              double torque_cmd, double dt, PlantState& x) {
  auto f = [&](double th, double dth) { return knee_acceleration(s, a, e, m, th, dth, torque_cmd); };
  const double k1x = x.dtheta, k1v = f(x.theta, x.dtheta);
  const double k2x = x.dtheta + 0.5 * dt * k1v, k2v = f(x.theta + 0.5 * dt * k1x, k2x);
  const double k3x = x.dtheta + 0.5 * dt * k2v, k3v = f(x.theta + 0.5 * dt * k2x, k3x);
  const double k4x = x.dtheta + dt * k3v, k4v = f(x.theta + dt * k3x, k4x);
  x.theta += dt / 6.0 * (k1x + 2 * k2x + 2 * k3x + k4x);
  x.dtheta += dt / 6.0 * (k1v + 2 * k2v + 2 * k3v + k4v);
  x.t += dt;
}

double knee_load_moment(double F, double theta, double l1, double l2) {
  const double D = std::sqrt(l1 * l1 + l2 * l2 + 2.0 * l1 * l2 * std::cos(theta));
  return D > 1e-9 ? F * l1 * l2 * std::sin(theta) / D : 0.0;
}

double pendulum_energy(const ShankParams& s, const ActuatorParams& a, const PlantState& x) {
  const double Ik = s.inertia_com + s.mass * s.com_distance * s.com_distance;
  const double Jr = a.rotor_inertia * a.transmission_ratio * a.transmission_ratio;
  // thigh fixed vertical: psi = -theta, height of the COM -c cos(psi)
  return 0.5 * (Ik + Jr) * x.dtheta * x.dtheta + s.mass * kG * s.com_distance * (1.0 - std::cos(x.theta));
}

double Sensors::encoder_motor_angle(double theta, double ratio) const {
  const double q = p_.encoder_resolution;
  return std::round(theta / q) * q * ratio;
}

double Sensors::imu_thigh_angle(double phi) { return phi + p_.imu_bias + p_.imu_noise_sd * n_(rng_); }

double Sensors::load_cell(double fz) { return fz + p_.load_offset + p_.load_noise_sd * n_(rng_); }

}  // namespace tandem::sim
