// Hardware abstraction (docs/runtime.md, "HAL"): small interfaces for the knee actuator, the joint
// encoder, the thigh IMU, the load cell and the observed human joints (CLME inputs), grouped by a
// Backend. Controllers never see a backend: the runtime turns a backend's readings into a Sample and
// a Command's torque into an actuator call, so a real device backend is one more Backend subclass.
//
// A read that fails returns false; the runtime then puts NaN in that channel, which the controller
// and the supervisor turn into a fault and, if it persists, the safe state (never a silent zero).
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "tandem/core/types.hpp"
#include "tandem/runtime/log.hpp"
#include "tandem/sim/knee_plant.hpp"

namespace tandem::runtime {

/// What the runtime hands an actuator each tick (control_tick.hpp). Only the torque matters to most
/// actuators; one with its own PD loop (the CAN motor's impedance mode) also uses gain_scale.
struct ActuatorCommand {
  double torque = 0;      ///< N m at the joint, already limited by the supervisor
  /// 0..1: 1 while the supervisor is active, its soft-start / fade-out ramp, 0 in every other mode
  /// (disabled, faulted, estop). An actuator scales its own gains by it, so zero torque means zero.
  double gain_scale = 0;
};

class Actuator {
 public:
  virtual ~Actuator() = default;
  /// Joint torque command, N m (already limited by the supervisor).
  virtual void command(double joint_torque) = 0;
  /// The runtime calls this one; by default it is command(c.torque).
  virtual void command_full(const ActuatorCommand& c) { command(c.torque); }
};

class JointEncoder {
 public:
  virtual ~JointEncoder() = default;
  /// Motor-side angle (rad) and velocity (rad/s). false: no valid reading.
  virtual bool read(double& motor_angle, double& motor_velocity) = 0;
};

class Imu {
 public:
  virtual ~Imu() = default;
  /// Prosthetic-side thigh angle, rad. false: no valid reading.
  virtual bool read(double& thigh_angle) = 0;
};

class LoadCell {
 public:
  virtual ~LoadCell() = default;
  /// Axial force, N (compression positive). false: no valid reading.
  virtual bool read(double& fz) = 0;
};

class HumanJoints {
 public:
  virtual ~HumanJoints() = default;
  /// Observed human joint angles (rad) and velocities (rad/s), up to kMaxHumanJoints. Returns the
  /// number of joints written (0: none observed), or -1 when the reading failed.
  virtual int read(double* angle, double* velocity) = 0;
};

class Backend {
 public:
  Backend() = default;
  Backend(const Backend&) = delete;
  Backend& operator=(const Backend&) = delete;
  virtual ~Backend() = default;
  virtual const char* name() const = 0;
  /// Called at the start of each tick with its nominal time (s since the start). The simulator
  /// advances its plant to t; a device would trigger its bus transfer. false: no more data (the
  /// end of a replay), the loop stops.
  virtual bool begin_tick(double t) = 0;
  virtual Actuator& actuator() = 0;
  virtual JointEncoder& encoder() = 0;
  virtual Imu& imu() = 0;
  virtual LoadCell& load_cell() = 0;
  virtual HumanJoints& human() = 0;
  virtual bool estop() { return false; }
  /// Faults the device found in this tick's begin_tick() (tandem fault bits, e.g. kFaultActuator |
  /// kFaultStaleInput for a motor that stopped answering), `value` the offending value for the fault
  /// log. The runtime latches the supervisor's safe state in the same tick when any bit is set
  /// (control_tick.hpp). Default: none.
  virtual std::uint32_t device_faults(double& value) {
    value = 0;
    return 0;
  }
  /// true: at the end of a run (its duration, or a stop request) the runtime fades the torque out
  /// through the supervisor before stopping (a real motor). Default: stop at once.
  virtual bool wants_fade_out() const { return false; }
  /// Called once when the run ends, also after a stop request: the device's own safe stop (the CAN
  /// motor: zero torque and exit motor mode). Never throws. Default: nothing.
  virtual void shutdown() {}
  /// The sample of this tick. The default assembles it from the devices (time t, sequence seq);
  /// the replay backend returns the logged sample exactly.
  virtual Sample<double> read_sample(double t, std::uint32_t seq);
};

/// Level-1 simulator backend: the knee plant of tandem::sim (knee_plant.hpp) with its sensor
/// models, the thigh and the observed human joints following a recorded trial (repeated cyclically
/// when the run is longer than the trial). The stance load on the prosthetic foot is synthesised from
/// the trial's events as `tandem sim` does (sim::stance_load_from_events): the load cell reads it and
/// the plant feels it as the moment about the knee at the recorded knee angle (sim::knee_load_moment).
struct SimBackendConfig {
  std::string trial_csv;           ///< angle CSV as in data/btk_plugingait/ (time_s, hip/knee_flexion_{l,r}_deg)
  /// Its gait events (CSV: time_s, side, event). "": "<stem minus _angles>_events.csv" beside the
  /// trial when that exists; without events the load is 0 N and warnings() says so.
  std::string events_csv;
  double body_mass = 75;           ///< kg, scales the synthesised load (as sim::ScenarioOptions)
  /// The stance load acts on the knee as a moment at the recorded knee angle (a wearer's leg); false:
  /// the load cell still reads the load but the shank swings free (a motor on a test bench).
  bool stance_moment = true;
  io::Side prosthetic_side = io::Side::kRight;  ///< its hip drives the thigh; the other leg is the observed sound side
  double control_dt = 0.001;       ///< s, plant step (the loop period)
  int substeps = 1;                ///< RK4 steps per control period
  sim::ShankParams shank;
  sim::ActuatorParams actuator;    ///< transmission_ratio must match the controller's and supervisor's
  sim::EndStopParams stops;
  sim::SensorParams sensors;
};

class SimBackend final : public Backend {
 public:
  /// Reads and checks the trial (throws io::DataError / std::invalid_argument with the file name).
  explicit SimBackend(const SimBackendConfig& cfg);
  const char* name() const override { return "sim"; }
  bool begin_tick(double t) override;
  Actuator& actuator() override { return act_; }
  JointEncoder& encoder() override { return enc_; }
  Imu& imu() override { return imu_; }
  LoadCell& load_cell() override { return load_; }
  HumanJoints& human() override { return human_; }
  const sim::PlantState& plant() const { return x_; }
  double trial_duration() const { return t_(t_.size() - 1) - t_(0); }
  /// The events file the load came from ("" if none).
  const std::string& events_file() const { return events_; }
  /// The synthesised load on the trial's samples (N).
  const Eigen::VectorXd& load() const { return grf_; }
  /// Set-up warnings (no events file: no load).
  const std::vector<std::string>& warnings() const { return warnings_; }

 private:
  sim::ThighMotion motion(double t) const;
  double wrap(double t) const;
  struct Act final : Actuator {
    double torque = 0;
    void command(double tau) override { torque = tau; }
  };
  struct Enc final : JointEncoder {
    SimBackend* b = nullptr;
    bool read(double& a, double& v) override;
  };
  struct ImuS final : Imu {
    SimBackend* b = nullptr;
    bool read(double& phi) override;
  };
  struct Load final : LoadCell {
    SimBackend* b = nullptr;
    bool read(double& fz) override;
  };
  struct Human final : HumanJoints {
    SimBackend* b = nullptr;
    int read(double* angle, double* velocity) override;
  };
  SimBackendConfig cfg_;
  Eigen::VectorXd t_, phi_, dphi_, ddphi_, grf_, knee_;
  std::string events_;
  std::vector<std::string> warnings_;
  std::vector<Eigen::VectorXd> h_angle_, h_vel_;
  sim::Sensors sensors_;
  sim::PlantState x_;
  double t_now_ = 0;  ///< s since the start
  Act act_;
  Enc enc_;
  ImuS imu_;
  Load load_;
  Human human_;
};

/// Replay backend: feeds the tick samples of a log (read_log) in order, bit-exactly; records the
/// torques commanded back so they can be compared with the logged ones.
class ReplayBackend final : public Backend {
 public:
  explicit ReplayBackend(const std::string& log_path);
  explicit ReplayBackend(Log log);
  const char* name() const override { return "replay"; }
  bool begin_tick(double t) override;
  Sample<double> read_sample(double t, std::uint32_t seq) override;
  Actuator& actuator() override { return act_; }
  JointEncoder& encoder() override { return enc_; }
  Imu& imu() override { return imu_; }
  LoadCell& load_cell() override { return load_; }
  HumanJoints& human() override { return human_; }
  bool estop() override { return cur_ && cur_->estop != 0; }

  const Log& log() const { return log_; }
  std::size_t samples() const { return ticks_.size(); }
  /// Ticks so far whose commanded torque differs (bitwise) from the logged one, and the first one.
  std::uint64_t mismatches() const { return mismatches_; }
  std::int64_t first_mismatch() const { return first_mismatch_; }

 private:
  struct Act final : Actuator {
    ReplayBackend* b = nullptr;
    void command(double tau) override;
  };
  struct Enc final : JointEncoder {
    ReplayBackend* b = nullptr;
    bool read(double& a, double& v) override;
  };
  struct ImuS final : Imu {
    ReplayBackend* b = nullptr;
    bool read(double& phi) override;
  };
  struct Load final : LoadCell {
    ReplayBackend* b = nullptr;
    bool read(double& fz) override;
  };
  struct Human final : HumanJoints {
    ReplayBackend* b = nullptr;
    int read(double* angle, double* velocity) override;
  };
  void wire();
  Log log_;
  std::vector<const LogRecord*> ticks_;
  std::size_t next_ = 0;
  const LogRecord* cur_ = nullptr;
  std::uint64_t mismatches_ = 0;
  std::int64_t first_mismatch_ = -1;
  Act act_;
  Enc enc_;
  ImuS imu_;
  Load load_;
  Human human_;
};

}  // namespace tandem::runtime
