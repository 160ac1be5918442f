// CAN actuator backend of `tandem run --backend can` (docs/can.md): a T-Motor AK motor in MIT mode
// as the knee actuator and encoder, on SocketCAN (a real interface) or on the virtual bus with the
// simulated motor (iface "virtual").
//
//  - Joint angle and velocity from the motor's replies through the transmission (the controller's
//    transmission_ratio, a direction and an offset); the MIT position (+-12.5 rad) wraps and is
//    unwrapped reply by reply (valid while the motor turns less than half the range between replies).
//  - Torque: the supervised joint torque / ratio as the MIT feed-forward torque, kp = kd = 0. With
//    motor_kp / motor_kd (impedance mode) the motor's own PD adds that joint stiffness and damping
//    about the state of the last reply (p_des, v_des = the reply): at the measured state the motor
//    gives exactly the supervised torque; between replies its PD reacts at its own rate. The gains
//    are scaled by the supervisor's ramp and are 0 whenever it is not active.
//  - Watchdogs, checked in every begin_tick(): no reply to the previous command (lost or late: MIT
//    replies carry no sequence number, so at that tick the two cannot be told apart), more replies
//    than commands (late ones), bus-off, a send that failed, the temperature above max_temperature_c,
//    a motor error code, the position no longer unwrappable. Each is a device fault (device_faults()):
//    the runtime latches the supervisor's safe state in the same tick. With max_missed_replies = n > 0
//    a missing reply is tolerated for n ticks (the encoder reads NaN), and the next reply is taken as
//    the answer to the latest command. A sample whose position is not from a reply to the previous
//    command gets NaN in the encoder channels (never a stale value).
//  - Start: enter motor mode (and set zero if asked), waiting for the motor's answer (an error if
//    none). End (shutdown(), also from the destructor): zero torque, then exit motor mode.
//
// The other channels (thigh IMU, load cell, observed human joints) have no device driver yet: they
// come from the recorded trial, as in the simulator backend (a bench set-up).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "tandem/core/supervisor.hpp"
#include "tandem/runtime/can_bus.hpp"
#include "tandem/runtime/hal.hpp"
#include "tandem/runtime/sim_motor.hpp"
#include "tandem/runtime/tmotor.hpp"

namespace tandem::runtime {

/// Why the CAN actuator is not trusted (CanBackend::can_faults(), CanStats::faults_seen).
enum CanFault : std::uint32_t {
  kCanReplyMissing = 1u << 0,     ///< the reply to the previous command did not arrive in time (lost or late)
  kCanReplyLate = 1u << 1,        ///< more replies in a tick than commands sent: some answer older commands
  kCanPositionLost = 1u << 2,     ///< no reply for so long that the wrapped position cannot be unwrapped
  kCanOverTemperature = 1u << 3,  ///< the reported temperature is above max_temperature_c
  kCanMotorError = 1u << 4,       ///< the motor's error code is not 0
  kCanBusOff = 1u << 5,           ///< the bus is off (or the interface down)
  kCanSendFailed = 1u << 6,       ///< the last command could not be sent
};
inline constexpr int kCanFaultCount = 7;
const char* can_fault_name(std::uint32_t single_bit);
/// "reply_missing, bus_off" (empty for 0).
std::string can_fault_names(std::uint32_t bits);

/// A scheduled fault of the simulated motor or the virtual bus (iface "virtual" only).
struct CanInjection {
  enum Kind : std::uint8_t { kLostReply, kLateReply, kBusOff, kOverTemperature, kMotorError };
  Kind kind = kLostReply;
  double t = 0;              ///< s since the start of the run: applies from the first tick at or after t
  double late_s = 0.002;     ///< kLateReply: how much later the reply is sent
  std::uint8_t error = 2;    ///< kMotorError: the code (2: over current)
};
/// "lost-reply@1.5", "late-reply@2", "bus-off@3", "over-temperature@1", "motor-error@0.5";
/// throws std::invalid_argument with the accepted forms.
CanInjection parse_injection(const std::string& s);

struct CanBackendConfig {
  std::string iface = "virtual";   ///< a SocketCAN interface (can0) or "virtual"
  std::string motor = "AK80-9";    ///< tmotor::find_model()
  int id = 1;                      ///< the motor's CAN id, 1..127
  int reply_can_id = -1;           ///< identifier of its replies to accept; -1: any (byte 0 = id decides)
  double transmission_ratio = 1;   ///< module output rad per joint rad (set by run(): the controller's)
  int direction = 1;               ///< +1 / -1: module rotation per joint flexion
  double joint_offset = 0;         ///< rad: the joint angle at which the motor reads 0
  bool set_zero = false;           ///< send set-zero at start (the joint must be at joint_offset)
  double rate_hz = 1000;           ///< control rate (set by run())
  double motor_kp = 0;             ///< N m/rad at the joint, the motor's own PD (impedance mode); 0: torque mode
  double motor_kd = 0;             ///< N m s/rad at the joint
  int max_missed_replies = 0;      ///< consecutive ticks without the reply tolerated (NaN encoder) before a fault
  double max_temperature_c = 80;   ///< deg C (the Open Source Leg's TMotorServoActuator default)
  int temperature_offset_c = 0;    ///< deg C subtracted from the reply's temperature byte (firmware dependent)
  double start_timeout_s = 0.5;    ///< wait for the answer to enter-motor-mode (and set-zero: + 1.5 s)
  double reply_wait_s = 0;         ///< wait at the start of a tick for a missing reply before faulting
  std::string trial_csv;           ///< the recorded trial of the other channels (and of the simulated plant)
  io::Side prosthetic_side = io::Side::kRight;  ///< the leg of the trial the thigh comes from (SimBackendConfig)
  /// virtual: the simulated motor (its model, id, ratio, direction, offset and trial are copied from
  /// here; an internal step left at its default becomes the period split into steps of about 250 us)
  SimMotorConfig sim;
  std::vector<CanInjection> inject;///< virtual: scheduled faults
};

struct CanStats {
  std::uint64_t commands = 0;        ///< MIT command frames sent
  std::uint64_t replies = 0;         ///< replies of the motor accepted
  std::uint64_t missed = 0;          ///< ticks whose reply had not arrived
  std::uint64_t late = 0;            ///< surplus replies (answers to older commands, late)
  std::uint64_t foreign = 0;         ///< other frames on the bus (ignored)
  std::uint64_t send_failed = 0;
  std::uint64_t saturated = 0;       ///< commands whose torque exceeded the motor's range (clamped)
  std::uint64_t short_replies = 0;   ///< 6-byte replies: no temperature, no error code to check
  std::uint64_t fault_ticks = 0;     ///< ticks with a device fault
  std::uint32_t faults_seen = 0;     ///< OR of every CanFault raised
  double first_fault_t = -1;         ///< s, tick time of the first device fault (-1: none)
  int max_temperature_c = 0;         ///< highest temperature reported
  std::uint8_t last_error = 0;       ///< last error code reported
  BusState bus = BusState::kErrorActive;
  bool shutdown_sent = false;        ///< zero torque and exit motor mode were sent
  bool shutdown_acknowledged = false;///< the motor answered the exit frame
};

class CanBackend final : public Backend {
 public:
  /// Builds everything: SocketCAN on cfg.iface, or (iface "virtual") a virtual bus with the
  /// simulated motor; the other channels from cfg.trial_csv. Then starts the motor (enter motor mode,
  /// set zero if asked). Throws std::runtime_error / std::invalid_argument with a clear message.
  explicit CanBackend(const CanBackendConfig& cfg);
  /// Tests and benchmarks: an existing transport (not owned); `inputs` (not owned, may be null: the
  /// channels then read as failed) provides the other channels and is ticked each tick when
  /// tick_inputs; `bus` (not owned, may be null) is advanced to the tick time first.
  CanBackend(const CanBackendConfig& cfg, CanTransport& transport, Backend* inputs, bool tick_inputs,
             VirtualCanBus* bus);
  ~CanBackend() override;

  const char* name() const override { return "can"; }
  bool begin_tick(double t) override;
  Actuator& actuator() override { return act_; }
  JointEncoder& encoder() override { return enc_; }
  Imu& imu() override;
  LoadCell& load_cell() override;
  HumanJoints& human() override;
  std::uint32_t device_faults(double& value) override;
  bool wants_fade_out() const override { return true; }
  void shutdown() override;

  /// CanFault bits of this tick.
  std::uint32_t can_faults() const { return faults_; }
  const CanStats& stats() const { return stats_; }
  const tmotor::AkModel& model() const { return *model_; }
  const CanBackendConfig& config() const { return cfg_; }
  CanTransport& transport() { return *tr_; }
  /// Virtual interface only (else null).
  SimulatedAkMotor* sim_motor() { return motor_.get(); }
  VirtualCanBus* virtual_bus() { return bus_; }
  /// Module-side gains actually sent in impedance mode (N m/rad, N m s/rad; 0 in torque mode).
  double module_kp() const { return kp_m_; }
  double module_kd() const { return kd_m_; }

 private:
  struct Act final : Actuator {
    CanBackend* b = nullptr;
    void command(double tau) override { command_full({tau, 0.0}); }
    void command_full(const ActuatorCommand& c) override;
  };
  struct Enc final : JointEncoder {
    CanBackend* b = nullptr;
    bool read(double& a, double& v) override;
  };
  struct NoImu final : Imu {
    bool read(double&) override { return false; }
  };
  struct NoLoad final : LoadCell {
    bool read(double&) override { return false; }
  };
  struct NoHuman final : HumanJoints {
    int read(double*, double*) override { return -1; }
  };
  void validate();
  void start();
  bool accept(const CanFrame& f, tmotor::MitReply& r) const;
  void take_reply(const tmotor::MitReply& r, std::int64_t t_ns);
  void reanchor();
  void apply_injections(double t);

  CanBackendConfig cfg_;
  const tmotor::AkModel* model_ = nullptr;
  // owned parts (the first constructor)
  std::unique_ptr<VirtualCanBus> own_bus_;
  std::unique_ptr<SimulatedAkMotor> motor_;
  std::unique_ptr<CanTransport> own_tr_;
  std::unique_ptr<SimBackend> own_inputs_;
  // in use
  CanTransport* tr_ = nullptr;
  Backend* inputs_ = nullptr;
  bool tick_inputs_ = false;
  VirtualCanBus* bus_ = nullptr;
  std::int64_t t0_ns_ = 0;       ///< bus time of tick time 0 (virtual)
  bool started_ = false, shut_down_ = false;

  double kp_m_ = 0, kd_m_ = 0;
  // the last reply
  bool have_reply_ = false;
  tmotor::MitReply last_{};
  std::int64_t last_reply_ns_ = 0;
  double unwrapped_ = 0;          ///< module rad, multi-turn
  bool position_lost_ = false;
  bool fresh_ = false;            ///< this tick's sample has the reply to the previous command
  bool first_tick_ = true;
  std::uint64_t sent_prev_ = 0;   ///< commands sent since the last begin_tick()
  int consecutive_missed_ = 0;
  bool send_failed_ = false;      ///< the last command's send failed (reported at the next tick)
  std::uint32_t faults_ = 0;
  double fault_value_ = 0;
  double t_ = 0;
  std::vector<CanInjection> inject_;
  std::size_t next_inject_ = 0;
  CanStats stats_;
  Act act_;
  Enc enc_;
  NoImu no_imu_;
  NoLoad no_load_;
  NoHuman no_human_;
};

/// Set-up checks of a CAN configuration against the supervisor (run() calls it): an error when the
/// supervisor's velocity limit is beyond what the motor's velocity field can report through the
/// transmission (the feedback would saturate); warnings when the motor cannot give the supervisor's
/// torque limit (it saturates: less torque, never more).
std::vector<std::string> check_can_config(const CanBackendConfig& cfg, const SupervisorParams<double>& sp);

}  // namespace tandem::runtime
