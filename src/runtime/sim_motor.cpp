#include "tandem/runtime/sim_motor.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tandem::runtime {

namespace {
constexpr std::size_t kPendingCapacity = 64;
constexpr std::size_t kRecent = 64;

const tmotor::AkModel& model_or_throw(const std::string& name) {
  const tmotor::AkModel* m = tmotor::find_model(name);
  if (!m) throw std::invalid_argument("simulated motor: unknown model '" + name + "' (known: " + tmotor::model_names() + ")");
  return *m;
}

SimBackendConfig plant_config(const SimMotorConfig& c, const tmotor::AkModel& m) {
  if (!(std::isfinite(c.transmission_ratio) && c.transmission_ratio > 0))
    throw std::invalid_argument("simulated motor: transmission_ratio must be > 0");
  if (c.direction != 1 && c.direction != -1) throw std::invalid_argument("simulated motor: direction must be +1 or -1");
  if (c.internal_step_ns <= 0) throw std::invalid_argument("simulated motor: internal_step_ns must be > 0");
  if (c.reply_latency_ns < 0) throw std::invalid_argument("simulated motor: reply_latency_ns must be >= 0");
  SimBackendConfig p = c.plant;
  p.control_dt = static_cast<double>(c.internal_step_ns) * 1e-9;
  p.substeps = 1;
  p.stance_moment = false;  // the simulated motor is a bench test: the shank swings free of a wearer's load
  p.actuator.transmission_ratio = c.transmission_ratio;
  // the motor saturates itself (the model's torque range); the plant must not clip below that
  p.actuator.torque_limit = c.transmission_ratio * std::max(std::fabs(m.mit.t_min), std::fabs(m.mit.t_max));
  return p;
}
}  // namespace

SimulatedAkMotor::SimulatedAkMotor(const SimMotorConfig& cfg, VirtualCanBus& bus)
    : cfg_(cfg),
      model_(&model_or_throw(cfg.model)),
      inputs_(plant_config(cfg, *model_)),
      port_(bus.add_port("sim-" + cfg.model)),
      h_ns_(cfg.internal_step_ns),
      temperature_(cfg.temperature_raw) {
  pending_.reserve(kPendingCapacity);
  recent_.resize(kRecent);
  next_step_ = ((bus.now_ns() + h_ns_ - 1) / h_ns_) * h_ns_;
  bus.add_node(this);
}

double SimulatedAkMotor::module_position() const {
  return cfg_.direction * cfg_.transmission_ratio * (inputs_.plant().theta - cfg_.joint_offset);
}

std::vector<CanFrame> SimulatedAkMotor::recent_frames() const {
  std::vector<CanFrame> out;
  const std::size_t n = std::min<std::uint64_t>(frames_, kRecent);
  for (std::size_t i = 0; i < n; ++i) out.push_back(recent_[(recent_next_ + kRecent - n + i) % kRecent]);
  return out;
}

void SimulatedAkMotor::handle(const CanFrame& f, std::int64_t) {
  if (f.extended || f.rtr || f.id != static_cast<std::uint32_t>(cfg_.motor_id)) return;  // not for this motor
  tmotor::Special s;
  bool act = false;
  if (tmotor::is_special(f, &s)) {
    act = true;
    if (s == tmotor::Special::kEnterMotorMode) {
      motor_mode_ = true;
      cmd_ = {};
    } else if (s == tmotor::Special::kExitMotorMode) {
      motor_mode_ = false;
      cmd_ = {};
      ++exits_;
    } else {
      zero_ = module_position();
    }
  } else if (motor_mode_) {
    act = tmotor::unpack_command(model_->mit, f, cmd_);
  }
  if (!act) return;
  ++frames_;
  recent_[recent_next_] = f;
  recent_next_ = (recent_next_ + 1) % kRecent;
}

void SimulatedAkMotor::schedule_reply(std::int64_t t) {
  if (drop_ > 0) {
    --drop_;
    ++dropped_;
    return;
  }
  std::int64_t t_send = t + cfg_.reply_latency_ns;
  if (delay_n_ > 0) {
    --delay_n_;
    t_send += delay_ns_;
  }
  if (pending_.size() == kPendingCapacity) {  // never reached at one command per period
    ++dropped_;
    return;
  }
  const tmotor::MitRanges& r = model_->mit;
  const double span = r.p_max - r.p_min;
  const double x = module_position() - zero_;
  const double p = x - span * std::floor((x - r.p_min) / span);  // wrapped into [p_min, p_max)
  const double v = cfg_.direction * cfg_.transmission_ratio * inputs_.plant().dtheta;
  Pending e{t_send, tmotor::reply_frame(r, cfg_.reply_can_id, cfg_.motor_id, p, v, tau_, temperature_, error_)};
  auto it = std::upper_bound(pending_.begin(), pending_.end(), t_send,
                             [](std::int64_t a, const Pending& b) { return a < b.t_send; });
  pending_.insert(it, e);
}

void SimulatedAkMotor::advance_to(std::int64_t t_ns) {
  const tmotor::MitRanges& r = model_->mit;
  const double span = r.p_max - r.p_min;
  while (next_step_ < t_ns) {  // grid points before t: the plant ends exactly at t
    const std::int64_t b = next_step_;
    // the frames that arrived by this grid point act now; each is answered with the state at b
    int answers = 0;
    CanFrame f;
    while (port_.receive_by(f, b) == CanStatus::kOk) {
      const std::uint64_t before = frames_;
      handle(f, b);
      if (frames_ != before) ++answers;
    }
    // the MIT law on the motor's own (wrapped) position and velocity
    if (motor_mode_) {
      const double x = module_position() - zero_;
      const double p = x - span * std::floor((x - r.p_min) / span);
      const double v = cfg_.direction * cfg_.transmission_ratio * inputs_.plant().dtheta;
      const double tau = cmd_.kp * (cmd_.p_des - p) + cmd_.kd * (cmd_.v_des - v) + cmd_.t_ff;
      tau_ = std::clamp(tau, r.t_min, r.t_max);
    } else {
      tau_ = 0;
    }
    for (int i = 0; i < answers; ++i) schedule_reply(b);
    inputs_.actuator().command(cfg_.direction * cfg_.transmission_ratio * tau_);
    inputs_.begin_tick(static_cast<double>(b + h_ns_) * 1e-9);
    next_step_ = b + h_ns_;
  }
  std::size_t sent = 0;
  while (sent < pending_.size() && pending_[sent].t_send <= t_ns) {
    if (port_.send_at(pending_[sent].f, pending_[sent].t_send) == CanStatus::kOk) ++replies_;
    ++sent;
  }
  pending_.erase(pending_.begin(), pending_.begin() + static_cast<std::ptrdiff_t>(sent));
}

}  // namespace tandem::runtime
