// Complementary Limb Motion Estimation (Vallery et al., paper 1, Sec. II-A and Appendix).
//
// Online part: Eq. (1), (phi_p; dphi_p) = K (phi_h; dphi_h) + k, then one Kalman filter per
// prosthetic joint that merges the regressed angle and velocity, each gated on its own, optionally
// with a velocity-offset state, its state bounded to the joint's range (kalman.hpp), then the joint
// position controller (joint_controller.hpp) on the filtered reference of prosthetic joint 0.
//
// Generic sizes: n observed human joints (angles, velocities and optionally accelerations) to m
// prosthetic joints (angles, velocities and optionally accelerations). Vector layout as in Eq. (1):
//     u = (phi_h[0..n-1], dphi_h[0..n-1], [ddphi_h[0..n-1]])
//     y = (phi_p[0..m-1], dphi_p[0..m-1], [ddphi_p[0..m-1]])
// The paper's case (Eq. 7): n = 2 (sound hip, sound knee), m = 1 (prosthetic knee), orders 2/2.
// The fit of K and k (Eq. 2-6) is in tandem::fit (clme_fit.hpp); it is not real-time code.
#pragma once

#include <Eigen/Core>

#include "tandem/core/joint_controller.hpp"
#include "tandem/core/kalman.hpp"
#include "tandem/core/types.hpp"

namespace tandem {

inline constexpr int kMaxProstheticJoints = 2;
inline constexpr int kMaxRegInputs = 3 * kMaxHumanJoints;
inline constexpr int kMaxRegOutputs = 3 * kMaxProstheticJoints;

template <typename S>
using RegMat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic, 0, kMaxRegOutputs, kMaxRegInputs>;
template <typename S>
using RegInVec = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kMaxRegInputs, 1>;
template <typename S>
using RegOutVec = Eigen::Matrix<S, Eigen::Dynamic, 1, 0, kMaxRegOutputs, 1>;

/// The linear mapping of Eq. (1) with the statistics it was fitted from (SI units).
template <typename S>
struct ClmeMapping {
  int n_human = 2;         ///< observed human joints
  int n_prosthetic = 1;    ///< prosthetic joints
  int input_order = 2;     ///< 2: angles + velocities; 3: + accelerations
  int output_order = 2;    ///< 2: angles + velocities; 3: + accelerations
  RegMat<S> K;             ///< (output_order*m) x (input_order*n)
  RegOutVec<S> k;          ///< output_order*m
  // Statistics of the training data (Eq. 2, 3); informative, not needed online. Empty when unknown.
  RegInVec<S> mean_h, std_h;
  RegOutVec<S> mean_p, std_p;

  int inputs() const { return input_order * n_human; }
  int outputs() const { return output_order * n_prosthetic; }
  Status validate() const;
};

/// Default range of a prosthetic knee's reference (the state and output bounds of its Kalman filter,
/// file fields limits.output_angle_min/max and limits.output_velocity_abs_max): the -5..120 deg end
/// stops of the knees in both papers' set-ups, and 1000 deg/s, above the fastest knee of the bundled
/// and shared recordings (docs/clme.md).
template <typename S>
inline constexpr S kKneeAngleMin = deg2rad(S(-5));
template <typename S>
inline constexpr S kKneeAngleMax = deg2rad(S(120));
template <typename S>
inline constexpr S kKneeVelocityAbsMax = deg2rad(S(1000));

template <typename S>
struct ClmeParams {
  ClmeMapping<S> mapping;
  /// One per prosthetic joint (order = output_order). Their angle_min/angle_max/velocity_abs_max are
  /// the joint's range: the filter state and the reference are bounded to it (kFaultReferenceLimited).
  KalmanParams<S> kalman[kMaxProstheticJoints];

  // Input plausibility, per observed human joint (SI). Samples outside are a fault.
  S angle_min[kMaxHumanJoints];        ///< rad
  S angle_max[kMaxHumanJoints];        ///< rad
  S velocity_abs_max = S(30);          ///< rad/s (about 1700 deg/s)
  S accel_abs_max = S(2000);           ///< rad/s^2

  S max_dt = S(0.05);                  ///< s, a larger gap between samples is stale input
  S velocity_hold_tau = S(0.02);       ///< s, while inputs are invalid the velocity decays with this
  S hold_time = S(0.2);                ///< s of invalid input after which the safe reference is used
  S safe_angle[kMaxProstheticJoints] = {};  ///< rad, safe reference per prosthetic joint
  S safe_tau = S(0.5);                 ///< s, time constant of the approach to the safe angle

  JointControllerParams<S> joint;      ///< position controller of prosthetic joint 0 (the knee)

  ClmeParams() {
    for (int i = 0; i < kMaxHumanJoints; ++i) {
      angle_min[i] = -kPi<S>;
      angle_max[i] = kPi<S>;
    }
    for (int j = 0; j < kMaxProstheticJoints; ++j) {
      kalman[j].angle_min = kKneeAngleMin<S>;
      kalman[j].angle_max = kKneeAngleMax<S>;
      kalman[j].velocity_abs_max = kKneeVelocityAbsMax<S>;
    }
  }
  /// Validates everything and derives the Kalman steady-state quantities. Call once before use.
  Status configure();
};

template <typename S>
struct ClmeState {
  KalmanState<S> kf[kMaxProstheticJoints];
  S t_prev = S(0);
  std::uint32_t seq_prev = 0;
  bool has_prev = false;
  S invalid_time = S(0);     ///< s of continuous invalid input
  FaultCounters counters;
};

/// Result of the estimator part (Eq. 1 + Kalman filter), SI.
template <typename S>
struct ClmeEstimate {
  S angle[kMaxProstheticJoints] = {};         ///< filtered reference angle, rad (inside the joint's range)
  S velocity[kMaxProstheticJoints] = {};      ///< filtered reference velocity, rad/s (bounded)
  S raw_angle[kMaxProstheticJoints] = {};     ///< Eq. (1) output, rad
  S raw_velocity[kMaxProstheticJoints] = {};  ///< Eq. (1) output, rad/s
  std::uint32_t faults = 0;
};

/// Eq. (1): y = K u + k. u and y sized by the mapping. Real-time safe.
template <typename S>
void clme_regress(const ClmeMapping<S>& m, const RegInVec<S>& u, RegOutVec<S>& y);

/// Regression + Kalman filter for one sample. Real-time safe.
template <typename S>
[[nodiscard]] ClmeEstimate<S> clme_estimate(const ClmeParams<S>& p, ClmeState<S>& s, const Sample<S>& in);

/// Estimate + joint position controller of the knee (prosthetic joint 0). Real-time safe.
template <typename S>
[[nodiscard]] Command<S> clme_step(const ClmeParams<S>& p, ClmeState<S>& s, const Sample<S>& in);

template <typename S>
void clme_reset(ClmeState<S>& s) {
  s = ClmeState<S>{};
}

extern template struct ClmeMapping<float>;
extern template struct ClmeMapping<double>;
extern template struct ClmeParams<float>;
extern template struct ClmeParams<double>;

}  // namespace tandem
