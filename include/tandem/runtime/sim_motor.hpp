// A simulated T-Motor AK motor in MIT mode on the virtual CAN bus (docs/can.md): the level-1 knee
// plant of tandem::sim (through SimBackend: the shank on a thigh prescribed from a recorded trial)
// behind the MIT codec, so `tandem run --backend can --iface virtual` runs the whole stack, frames
// and quantisation included, and tests can inject lost, late or faulty replies.
//
// Model (each a stated assumption, not a measured motor):
//  - the motor runs its MIT law tau = kp (p_des - p) + kd (v_des - v) + t_ff, saturated to the
//    model's torque range, on an internal grid of internal_step_ns (the plant is integrated over each
//    step with that torque held); a command takes effect at the first grid point after it arrives;
//  - it answers every frame it acts on with one reply (position, velocity, torque of that grid point,
//    temperature, error code) sent reply_latency_ns later; position wraps around the model's range;
//  - the module output turns transmission_ratio times the joint angle (the controller's ratio),
//    direction +-1, and reads 0 at joint_offset (until a set-zero frame);
//  - no motor mode: no torque, command frames ignored (special frames are answered).
#pragma once

#include <cstdint>
#include <vector>

#include "tandem/runtime/can_bus.hpp"
#include "tandem/runtime/hal.hpp"
#include "tandem/runtime/tmotor.hpp"

namespace tandem::runtime {

struct SimMotorConfig {
  std::string model = "AK80-9";
  int motor_id = 1;
  int reply_can_id = 0;                   ///< identifier of the replies (the AK's master id, 0 by default)
  double transmission_ratio = 1;          ///< module output rad per joint rad
  int direction = 1;                      ///< +1 or -1: module rotation per joint flexion
  double joint_offset = 0;                ///< rad, the joint angle at which the motor reads 0
  std::int64_t internal_step_ns = 250000; ///< the motor's own control step (assumption: 4 kHz)
  std::int64_t reply_latency_ns = 100000; ///< command arrival to the reply's start on the wire (assumption)
  int temperature_raw = 30;               ///< temperature byte of the replies
  SimBackendConfig plant;                 ///< trial, shank, stops, sensors; control_dt is set to the internal step
};

/// Fault injection, counted in replies (each applies to the replies that follow the call).
class SimulatedAkMotor final : public VirtualNode {
 public:
  /// Builds the plant (reads the trial: throws io::DataError / std::invalid_argument) and attaches a
  /// port and itself to the bus.
  SimulatedAkMotor(const SimMotorConfig& cfg, VirtualCanBus& bus);
  void advance_to(std::int64_t t_ns) override;

  // ---- injection ----
  /// The next n replies are not sent (lost frames).
  void drop_replies(int n) { drop_ = n; }
  /// The next n replies are sent extra_ns late.
  void delay_replies(int n, std::int64_t extra_ns) {
    delay_n_ = n;
    delay_ns_ = extra_ns;
  }
  void set_temperature_raw(int t) { temperature_ = t; }
  void set_error(std::uint8_t code) { error_ = code; }

  // ---- observation ----
  const sim::PlantState& plant() const { return inputs_.plant(); }
  /// The other channels (thigh IMU, load cell, observed human joints) of the same simulation.
  SimBackend& inputs() { return inputs_; }
  const tmotor::AkModel& model() const { return *model_; }
  bool motor_mode() const { return motor_mode_; }
  const tmotor::MitCommand& command() const { return cmd_; }
  double applied_torque() const { return tau_; }  ///< N m at the module output, of the last step
  std::uint64_t frames_received() const { return frames_; }
  std::uint64_t replies_sent() const { return replies_; }
  std::uint64_t replies_dropped() const { return dropped_; }
  std::uint64_t exits() const { return exits_; }
  /// The module position the motor would report now (before wrapping), rad.
  double module_position() const;
  /// The frames acted on, oldest first (the last 64).
  std::vector<CanFrame> recent_frames() const;

 private:
  struct Pending {
    std::int64_t t_send;
    CanFrame f;
  };
  void handle(const CanFrame& f, std::int64_t t);
  void schedule_reply(std::int64_t t);
  SimMotorConfig cfg_;
  const tmotor::AkModel* model_;
  SimBackend inputs_;
  VirtualCanPort& port_;
  std::int64_t h_ns_;
  std::int64_t next_step_ = 0;  ///< the next grid point to act at
  bool motor_mode_ = false;
  tmotor::MitCommand cmd_;
  double zero_ = 0;  ///< module rad subtracted from the position (set-zero)
  double tau_ = 0;
  int temperature_;
  std::uint8_t error_ = 0;
  int drop_ = 0, delay_n_ = 0;
  std::int64_t delay_ns_ = 0;
  std::vector<Pending> pending_;  ///< sorted by t_send; capacity reserved at construction
  std::vector<CanFrame> recent_;  ///< ring of the last frames acted on
  std::size_t recent_next_ = 0;
  std::uint64_t frames_ = 0, replies_ = 0, dropped_ = 0, exits_ = 0;
};

}  // namespace tandem::runtime
