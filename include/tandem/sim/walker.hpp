// Level-2 closed-loop simulation: a planar walker in MuJoCo 2.2.2 (target tandem::sim_mujoco, built
// only when find_package(mujoco CONFIG) succeeds; docs/simulation.md, "Level 2").
//
// Planar model, x forward, z up, every hinge about the y axis (flexion positive: hip flexion = thigh
// forward, knee flexion = shank backward, ankle dorsiflexion = toes up):
//   pelvis (root: slide x, slide z, hinge pitch) -> per leg thigh (hip) -> shank (knee) -> foot (ankle)
//   with heel and toe contact spheres on a ground plane.
// The sound leg's hip/knee/ankle and the prosthetic side's hip and ankle follow a recorded trial through
// PD servos (torque = kp (q_ref - q) + kd (dq_ref - dq); the -kd dq part is MuJoCo's implicit joint
// damping, the rest a motor). The prosthetic knee is driven ONLY by the controller under test through
// the level-1 actuator model: reflected rotor inertia J_m i^2 as joint armature, viscous damping,
// Coulomb friction (frictionloss), saturation (motor with gear i, ctrlrange +-torque_limit / i), end
// stops as the joint range. Sensors in our code (level-1 Sensors: encoder quantisation, IMU noise and
// bias, load cell noise and offset on the foot's contact force), seeded. A pelvis support (PD on the
// root joints, gains in SupportParams, zero = free) is measured and reported every step.
//
// Not real-time code (double precision, PC side); deterministic for the same binary and inputs.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "tandem/core/controller.hpp"
#include "tandem/eval/metrics.hpp"
#include "tandem/sim/knee_plant.hpp"

struct mjModel_;
struct mjData_;

namespace tandem::sim {

/// Recorded sagittal kinematics (rad, flexion positive) of the two legs, at increasing times.
/// `prosthetic_knee` is only the recorded reference for metrics: the simulated knee is the controller's.
/// An empty ankle channel holds that ankle at 0 (neutral).
struct WalkerTrial {
  std::string name;
  Eigen::VectorXd t;  ///< s
  Eigen::VectorXd sound_hip, sound_knee, sound_ankle;
  Eigen::VectorXd prosthetic_hip, prosthetic_knee, prosthetic_ankle;
};

/// A trial from an angle CSV like data/btk_plugingait/ (time_s, hip_flexion_<l|r>_deg,
/// knee_flexion_<l|r>_deg; no ankle: the ankles are held neutral). `prosthetic` is "l" or "r".
WalkerTrial walker_trial_from_angles_csv(const std::string& path, const std::string& prosthetic);

/// A trial from a Vicon Plug-in-Gait C3D (io::plugin_gait_map, with the "V" suffix when the file's
/// angle points carry it, e.g. data/btk_plugingait/PiG_Motion3_FF.c3d): hip, knee **and ankle** of
/// both legs (PiG: dorsiflexion positive), so the feet follow the recorded ankle motion.
WalkerTrial walker_trial_from_c3d(const std::string& path, const std::string& prosthetic);

/// A trial from an OpenSim IK .mot (hip_flexion_*, knee_angle_* (`knee_sign` as io::opensim_ik_map),
/// ankle_angle_*).
WalkerTrial walker_trial_from_opensim_ik(const std::string& path, const std::string& prosthetic, double knee_sign);

/// One segment's inertial properties in its own frame (the joint at the origin, the segment pointing
/// down along -z when the joint is at 0).
struct Segment {
  double length = 0.4;        ///< m, joint to the next joint (foot: ankle to the sole)
  double mass = 1.0;          ///< kg
  double com = 0.2;           ///< m, joint to the centre of mass, along the segment
  double inertia = 0.01;      ///< kg m^2 about the centre of mass, pitch axis
};

/// Body of a 75 kg, 1.75 m subject (segment masses, centres of mass and radii of gyration from
/// Winter, Biomechanics and Motor Control of Human Movement, Table 4.1), the prosthetic shank + foot
/// lighter (a powered knee's shank and a prosthetic foot, ~3 kg like ShankParams).
struct WalkerBody {
  double pelvis_mass = 50.9;          ///< kg, head-arms-trunk + pelvis (0.678 M)
  double pelvis_inertia = 2.0;        ///< kg m^2 about its centre of mass, pitch
  double pelvis_com_height = 0.25;    ///< m above the hip axis
  double hip_width = 0.18;            ///< m, distance of the hip centres along y (no effect in the plane)
  Segment thigh{0.42, 7.5, 0.18, 0.138};
  Segment sound_shank{0.43, 3.49, 0.186, 0.059};
  Segment prosthetic_shank{0.43, 2.2, 0.20, 0.030};
  double sound_foot_mass = 1.09, prosthetic_foot_mass = 0.8;  ///< kg
  double foot_com_x = 0.04;           ///< m, foot centre of mass ahead of the ankle (at half the ankle height)
  double foot_inertia = 0.004;        ///< kg m^2 about the foot's centre of mass
  double ankle_height = 0.07;         ///< m, ankle axis above the sole
  double heel_x = -0.05, toe_x = 0.15;  ///< m, heel and toe contact spheres relative to the ankle (x forward)
  double contact_radius = 0.02;       ///< m
  double friction = 1.0;              ///< ground-foot sliding friction
};

/// PD gains of one servo: torque = kp (q_ref - q) + kd (dq_ref - dq).
struct ServoGains {
  double kp = 0;  ///< N m/rad (N/m for slides)
  double kd = 0;  ///< N m s/rad (N s/m)
};

struct ServoParams {
  ServoGains hip{3000, 60};
  ServoGains knee{3000, 60};   ///< sound knee only
  ServoGains ankle{1000, 5};
};

/// Support of the pelvis: PD servos on the root joints toward a reference (x: forward at `speed`
/// from the start, or free when its gains are 0; z: the initial height; pitch: 0). Every gain 0 = no
/// support at all. The force/torque it applies is in the result (support_fx, support_fz, support_my).
struct SupportParams {
  ServoGains x{0, 0};          ///< N/m, N s/m
  ServoGains z{4000, 400};     ///< N/m, N s/m
  ServoGains pitch{3000, 300}; ///< N m/rad, N m s/rad
  double speed = 0;            ///< m/s, x reference velocity (used only when x gains are non-zero)
};

/// Human joint channels a controller may observe (Sample::human_angle / human_velocity, in order).
enum class WalkerChannel { kSoundHip, kSoundKnee, kSoundAnkle, kProstheticHip };

struct WalkerConfig {
  WalkerBody body;
  ServoParams servos;
  SupportParams support;
  ActuatorParams actuator;     ///< prosthetic knee drive (level 1); coulomb_width is not used (MuJoCo frictionloss)
  EndStopParams stops;         ///< prosthetic knee range (joint limit; stiffness/damping not used: MuJoCo's soft limit)
  SensorParams sensors;
  double timestep = 0.001;     ///< s, physics step (MuJoCo Euler)
  int control_every = 1;       ///< physics steps per control period (10 with 1 ms: the MLCM's 100 Hz)
  std::vector<WalkerChannel> human = {WalkerChannel::kSoundHip, WalkerChannel::kSoundKnee};
  bool thigh_inclination = false;  ///< Sample::thigh_angle: hip joint angle (false) or thigh inclination (pelvis pitch + hip)
  bool fixed_pelvis = false;   ///< no root joints: the pelvis is welded at `fixed_height` (swing and pendulum tests)
  double fixed_height = 2.0;   ///< m, hip axis height when fixed_pelvis
  bool visual_geoms = false;   ///< add capsules for viewing the MJCF (no contact, no mass; slower steps)
  double contact_threshold = 20;  ///< N, foot contact force above which a foot counts as in stance
  double duration = 0;         ///< s, simulated time; 0 = the trial's length (at most 600 s); past its end the trial's last sample holds

  /// Throws std::invalid_argument naming the field on an impossible value.
  void validate() const;
};

/// The MJCF text of the walker (deterministic for a config).
std::string walker_mjcf(const WalkerConfig& cfg);

/// Indices of the walker's joints in WalkerState (root joints are 0 with fixed_pelvis).
enum WalkerJoint : int {
  kRootX = 0, kRootZ, kRootPitch,
  kSoundHip, kSoundKnee, kSoundAnkle,
  kProstheticHip, kProstheticKnee, kProstheticAnkle,
  kWalkerJoints
};

/// Targets of the servos for one physics step (rad, rad/s; root entries: support references).
struct WalkerTargets {
  double q[kWalkerJoints] = {};
  double dq[kWalkerJoints] = {};
};

/// What the model reports. q, dq: the current state. Contact forces, toe heights, heel positions and
/// the support: of the last forward pass, i.e. the state at the start of the last step (one physics
/// step old after step(); current after set_state()).
struct WalkerState {
  double t = 0;
  double q[kWalkerJoints] = {}, dq[kWalkerJoints] = {};
  double contact_force[2] = {};   ///< N, normal contact force on the sound [0] and prosthetic [1] foot
  double toe_height[2] = {};      ///< m, lowest point of the toe sphere above the ground
  double heel_height[2] = {};     ///< m, lowest point of the heel sphere above the ground
  double heel_x[2] = {};          ///< m, heel sphere centre, forward position
  double support_fx = 0, support_fz = 0, support_my = 0;  ///< N, N, N m applied by the pelvis support
  double knee_torque = 0;         ///< N m, prosthetic knee motor torque at the joint (after saturation)
};

/// The compiled model and its data. Throws std::runtime_error with MuJoCo's message when the model
/// does not compile, std::invalid_argument on an invalid config.
class Walker {
 public:
  explicit Walker(const WalkerConfig& cfg);
  ~Walker();
  Walker(const Walker&) = delete;
  Walker& operator=(const Walker&) = delete;

  /// Sets joint positions and velocities (the root entries are ignored with fixed_pelvis), time 0,
  /// and runs the forward kinematics. Non-finite values throw std::invalid_argument.
  void set_state(const double q[kWalkerJoints], const double dq[kWalkerJoints]);
  /// Pelvis height that puts the lowest contact sphere of the current pose on the ground.
  double standing_height() const;
  /// One physics step: the servos toward `targets`, the prosthetic knee with `knee_torque` (N m at
  /// the joint, saturated at torque_limit; non-finite = 0).
  void step(const WalkerTargets& targets, double knee_torque);
  WalkerState state() const;
  /// MuJoCo's warnings raised so far (bad accelerations, contact overflow, ...; 0 in a sound run).
  int warnings() const;
  /// kg, the whole model.
  double total_mass() const;

  const WalkerConfig& config() const { return cfg_; }
  const mjModel_* model() const { return m_; }
  mjData_* data() { return d_; }

 private:
  WalkerConfig cfg_;
  mjModel_* m_ = nullptr;
  mjData_* d_ = nullptr;
  int qadr_[kWalkerJoints], vadr_[kWalkerJoints], act_[kWalkerJoints];
  std::vector<int> foot_geoms_[2];
  int toe_geom_[2] = {-1, -1}, heel_geom_[2] = {-1, -1};
  double support_[3] = {};
  double knee_torque_ = 0;
};

/// Metrics of one walker run.
struct WalkerMetrics {
  eval::TrackingError knee_vs_recorded;   ///< prosthetic knee vs the trial's recorded knee
  eval::TrackingError knee_vs_reference;  ///< prosthetic knee vs the controller's reference
  eval::StanceSwing stance_swing[2];      ///< sound [0], prosthetic [1], from simulated contact
  double min_toe_clearance[2] = {};       ///< m, minimum toe height in the middle half of each swing (NaN: no swing)
  std::vector<double> stride_length[2];   ///< m, heel displacement between heel strikes of one side
  double mean_stride_length[2] = {};      ///< m (NaN: no complete stride)
  double support_fz_mean = 0, support_fz_peak = 0;  ///< N, mean and peak |vertical support force|
  double support_fx_mean = 0, support_fx_peak = 0;  ///< N
  double support_my_mean = 0, support_my_peak = 0;  ///< N m
  double support_fz_body_weight = 0;      ///< mean vertical support force / body weight (0: legs carry all)
  double max_abs_torque = 0;              ///< N m, prosthetic knee, applied
  double max_abs_torque_command = 0;      ///< N m, commanded by the controller (before the drive's saturation)
  double min_knee = 0, max_knee = 0;      ///< rad
  double min_pelvis_height = 0;           ///< m, hip axis (fallen if far below the standing height)
  bool finite = true;                     ///< every state and command stayed finite, no MuJoCo warning
  int mujoco_warnings = 0;
};

/// Time series of a run (one row per physics step) and its metrics.
struct WalkerResult {
  Eigen::VectorXd t, knee, knee_velocity, ref_angle, ref_velocity, knee_recorded;
  Eigen::VectorXd torque;                 ///< N m, applied at the knee (saturated by the drive; non-finite command = 0)
  Eigen::VectorXd torque_command;         ///< N m, what the controller commanded
  Eigen::VectorXd sound_hip, sound_knee, prosthetic_hip;
  Eigen::VectorXd contact_force[2], toe_height[2], heel_x[2];
  Eigen::VectorXd pelvis_x, pelvis_z, pelvis_pitch;
  Eigen::VectorXd support_fx, support_fz, support_my;
  Eigen::VectorXi faults;
  std::vector<eval::GaitEvent> events;    ///< from simulated contact, side 'S' (sound) / 'P' (prosthetic)
  WalkerMetrics metrics;
};

/// Runs `controller` (through its step(), every control_every physics steps, with the sensor
/// models) on the walker following `trial`. Throws std::invalid_argument on a malformed trial or
/// config, std::runtime_error when MuJoCo fails to compile the model. Set cfg.actuator's
/// transmission_ratio to the controller's (the encoder reading goes through it). Do not call it (or
/// construct a Walker) from several threads at once: MuJoCo 2.2.2's XML loader keeps global state.
WalkerResult simulate_walker(Controller<double>& controller, const WalkerTrial& trial, const WalkerConfig& cfg);

/// Metrics from a result's time series (used by simulate_walker; exposed for tests).
WalkerMetrics walker_metrics(const WalkerResult& r, const WalkerConfig& cfg, double body_weight);

}  // namespace tandem::sim
