// Level-1 closed-loop plant: one prosthetic knee (shank + foot as one rigid body) hanging from a
// thigh whose motion is prescribed from recorded gait, driven by a geared motor. Not real-time code
// (double precision, PC side), deterministic: fixed-step RK4, seeded sensor noise.
//
// Planar frame: x forward, y up. Thigh inclination phi (rad, flexion = thigh forward = positive),
// knee flexion theta (rad, positive = flexed), shank inclination psi = phi - theta.
// Shank centre of mass at distance c below the knee along the shank:
//     r = p_knee + c (sin psi, -cos psi)
// Equation of motion in theta, with the knee pivot accelerating by a_p (from the prescribed thigh),
// the motor's rotor inertia reflected through the transmission, J_r = J_m i^2, viscous and Coulomb
// friction at the joint, the saturated motor torque M (positive flexes) and an external moment
// tau_ext on the shank about the knee (ground reaction in stance, end stops):
//     (I_k + J_r) theta'' = I_k phi'' + m c [(g + a_py) sin psi + a_px cos psi] - tau_ext
//                           + M - b theta' - f_c tanh(theta' / w_c)
// with I_k = I_com + m c^2. With the thigh fixed and M = 0 this is a pendulum of small-angle period
// 2 pi sqrt((I_k + J_r) / (m g c)).
#pragma once

#include <cstdint>
#include <random>

namespace tandem::sim {

struct ShankParams {
  double mass = 3.0;            ///< kg, shank + foot (+ prosthesis below the knee)
  double com_distance = 0.25;   ///< m, knee to centre of mass
  double inertia_com = 0.05;    ///< kg m^2 about the centre of mass
  double length = 0.45;         ///< m, knee to ground contact point
  double thigh_length = 0.42;   ///< m, hip to knee
};

struct ActuatorParams {
  double transmission_ratio = 50;    ///< MLCM: harmonic drive 50:1; CLME: planetary 91:1
  double rotor_inertia = 1.2e-5;     ///< kg m^2 motor side
  double viscous = 0.05;             ///< N m s/rad at the joint
  double coulomb = 0.5;              ///< N m at the joint
  double coulomb_width = 0.01;       ///< rad/s, tanh smoothing of the Coulomb term
  double torque_limit = 80;          ///< N m at the joint (saturation of the drive)
};

struct EndStopParams {
  double min_angle = -0.0872664626;  ///< rad (-5 deg, MLCM hardware range)
  double max_angle = 2.0943951024;   ///< rad (120 deg)
  double stiffness = 2000;           ///< N m/rad beyond the stop
  double damping = 20;               ///< N m s/rad beyond the stop
};

/// Prescribed motion of the thigh at one instant.
struct ThighMotion {
  double phi = 0, dphi = 0, ddphi = 0;  ///< rad, rad/s, rad/s^2
  double hip_ax = 0, hip_ay = 0;        ///< m/s^2, acceleration of the hip joint centre
  double grf_x = 0, grf_y = 0;          ///< N, ground reaction force on the foot (0 in swing)
  /// N m, an external moment on the knee, flexion positive, added to the equation of motion (the
  /// level-1 stance load of run_closed_loop(), knee_load_moment()). 0 by default.
  double knee_moment = 0;
};

struct PlantState {
  double theta = 0, dtheta = 0;  ///< rad, rad/s
  double t = 0;                  ///< s
};

/// Knee-pivot acceleration from the hip's and the thigh's motion (rigid thigh of length L):
/// p_knee = p_hip + L (sin phi, -cos phi).
void knee_pivot_acceleration(const ThighMotion& m, double thigh_length, double& ax, double& ay);

/// theta'' for the given state, thigh motion and commanded joint torque (before saturation).
double knee_acceleration(const ShankParams& s, const ActuatorParams& a, const EndStopParams& e, const ThighMotion& m,
                         double theta, double dtheta, double torque_cmd);

/// One RK4 step of length dt with the thigh motion held at `m` over the step (zero-order hold of
/// the prescription; call at 1 kHz or faster) and the torque command held.
void rk4_step(const ShankParams& s, const ActuatorParams& a, const EndStopParams& e, const ThighMotion& m,
              double torque_cmd, double dt, PlantState& x);

/// Moment about the knee (N m, flexion positive) of an axial leg load F (N) along the line from the
/// foot to the hip, for thigh length l1, shank length l2 and knee flexion theta: F l1 l2 sin(theta) / D
/// with D = |hip - foot| = sqrt(l1^2 + l2^2 + 2 l1 l2 cos theta). The ground reaction directed at the
/// hip (near the body's centre of mass) passes behind a flexed knee and flexes it further.
double knee_load_moment(double F, double theta, double l1, double l2);

/// Mechanical energy of the shank with the thigh fixed (phi = 0, pivot at rest): kinetic + potential.
double pendulum_energy(const ShankParams& s, const ActuatorParams& a, const PlantState& x);

/// Sensor models with seeded noise (deterministic for a seed).
struct SensorParams {
  double encoder_resolution = 0.0017453292519943;  ///< rad at the joint (MLCM paper: +-0.1 deg)
  double imu_noise_sd = 0.0035;                    ///< rad (0.2 deg)
  double imu_bias = 0.0;                           ///< rad
  double load_noise_sd = 5.0;                      ///< N
  double load_offset = 0.0;                        ///< N
  std::uint64_t seed = 1;
};

class Sensors {
 public:
  explicit Sensors(const SensorParams& p) : p_(p), rng_(p.seed) {}
  /// Motor-side encoder reading (rad) of a joint angle: quantised at the joint resolution.
  double encoder_motor_angle(double theta, double ratio) const;
  double imu_thigh_angle(double phi);
  double load_cell(double fz);

 private:
  SensorParams p_;
  std::mt19937_64 rng_;
  std::normal_distribution<double> n_{0.0, 1.0};
};

}  // namespace tandem::sim
