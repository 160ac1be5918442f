// The one joint controller of tandem: PD on the reference angle with velocity feedforward and a
// torque limit. It is CLME's position controller (paper 1, Sec. II-A: "The Kalman filter output
// provides the reference for a position controller") and MLCM's torque law (paper 2, Eq. 13):
//     M = Kp (theta_d - theta) + Kd (dtheta_d - dtheta),  theta = theta_M / i,  dtheta = dtheta_M / i
// The Kd * dtheta_d term is the velocity feedforward.
#pragma once

#include "tandem/core/types.hpp"

namespace tandem {

template <typename S>
struct JointControllerParams {
  S kp = S(0);                  ///< N m/rad, >= 0
  S kd = S(0);                  ///< N m s/rad, >= 0
  S torque_limit = S(0);        ///< N m, > 0, symmetric saturation of the command
  S transmission_ratio = S(1);  ///< motor rad per joint rad (MLCM: harmonic drive 50, CLME: planetary 91)

  Status validate() const {
    if (!(is_finite(kp) && kp >= S(0))) return Status::fail("kp: expected a finite value >= 0");
    if (!(is_finite(kd) && kd >= S(0))) return Status::fail("kd: expected a finite value >= 0");
    if (!(is_finite(torque_limit) && torque_limit > S(0)))
      return Status::fail("torque_limit: expected a finite value > 0");
    if (!(is_finite(transmission_ratio) && transmission_ratio != S(0)))
      return Status::fail("transmission_ratio: expected a finite non-zero value");
    return Status::success();
  }
};

/// The stiffness and damping of the torque law a controller used in its last step: the kp and kd of its
/// joint controller (torque = kp (ref - theta) + kd (dref - dtheta) before the torque limit), so that
/// an actuator running its own impedance loop can be given the same law (Controller::gains(), the
/// Python adapter tandem.osl). `valid` is false for a controller without such a law.
template <typename S>
struct JointGains {
  S stiffness = S(0);  ///< N m/rad (kp)
  S damping = S(0);    ///< N m s/rad (kd)
  bool valid = false;
};

template <typename S>
constexpr JointGains<S> gains_of(const JointControllerParams<S>& p) {
  return JointGains<S>{p.kp, p.kd, true};
}

/// Joint angle and velocity from the motor-side encoder (Eq. 13, second line).
template <typename S>
struct JointState {
  S angle = S(0);     ///< rad
  S velocity = S(0);  ///< rad/s
};

template <typename S>
inline JointState<S> joint_from_motor(const JointControllerParams<S>& p, S motor_angle, S motor_velocity) {
  return JointState<S>{motor_angle / p.transmission_ratio, motor_velocity / p.transmission_ratio};
}

/// PD torque with velocity feedforward and saturation. Any non-finite input gives zero torque and
/// kFaultNonFiniteInput; saturation raises kFaultTorqueLimited. Real-time safe.
template <typename S>
inline S joint_torque(const JointControllerParams<S>& p, S ref_angle, S ref_velocity, const JointState<S>& joint,
                      std::uint32_t& faults) {
  if (!(is_finite(ref_angle) && is_finite(ref_velocity) && is_finite(joint.angle) && is_finite(joint.velocity))) {
    faults |= kFaultNonFiniteInput;
    return S(0);
  }
  const S m = p.kp * (ref_angle - joint.angle) + p.kd * (ref_velocity - joint.velocity);
  if (!is_finite(m)) {
    faults |= kFaultNonFiniteOutput;
    return S(0);
  }
  if (m > p.torque_limit || m < -p.torque_limit) {
    faults |= kFaultTorqueLimited;
    return clamp(m, -p.torque_limit, p.torque_limit);
  }
  return m;
}

}  // namespace tandem
