#include "tandem/runtime/can_backend.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <stdexcept>

#include "tandem/runtime/socketcan.hpp"

namespace tandem::runtime {

namespace {
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kRadToDeg = 180.0 / 3.14159265358979323846;

std::string num(double x) {
  char b[64];
  std::snprintf(b, sizeof(b), "%.6g", x);
  return b;
}
}  // namespace

const char* can_fault_name(std::uint32_t bit) {
  switch (bit) {
    case kCanReplyMissing: return "reply_missing";
    case kCanReplyLate: return "reply_late";
    case kCanPositionLost: return "position_lost";
    case kCanOverTemperature: return "over_temperature";
    case kCanMotorError: return "motor_error";
    case kCanBusOff: return "bus_off";
    case kCanSendFailed: return "send_failed";
    default: return "unknown";
  }
}

std::string can_fault_names(std::uint32_t bits) {
  std::string s;
  for (int b = 0; b < kCanFaultCount; ++b)
    if (bits & (1u << b)) s += (s.empty() ? "" : ", ") + std::string(can_fault_name(1u << b));
  return s;
}

CanInjection parse_injection(const std::string& s) {
  const auto at = s.find('@');
  const std::string forms = "expected KIND@SECONDS with KIND lost-reply, late-reply, bus-off, over-temperature or motor-error";
  if (at == std::string::npos) throw std::invalid_argument("fault injection '" + s + "': " + forms);
  const std::string kind = s.substr(0, at), when = s.substr(at + 1);
  CanInjection inj;
  if (kind == "lost-reply") inj.kind = CanInjection::kLostReply;
  else if (kind == "late-reply") inj.kind = CanInjection::kLateReply;
  else if (kind == "bus-off") inj.kind = CanInjection::kBusOff;
  else if (kind == "over-temperature") inj.kind = CanInjection::kOverTemperature;
  else if (kind == "motor-error") inj.kind = CanInjection::kMotorError;
  else throw std::invalid_argument("fault injection '" + s + "': unknown kind '" + kind + "'; " + forms);
  std::size_t used = 0;
  double t = kNaN;
  try {
    t = std::stod(when, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != when.size() || !std::isfinite(t) || t < 0)
    throw std::invalid_argument("fault injection '" + s + "': time '" + when + "' is not a number of seconds >= 0");
  inj.t = t;
  return inj;
}

std::vector<std::string> check_can_config(const CanBackendConfig& cfg, const SupervisorParams<double>& sp) {
  const tmotor::AkModel* m = tmotor::find_model(cfg.motor);
  if (!m) throw std::invalid_argument("can backend: unknown motor '" + cfg.motor + "' (known: " + tmotor::model_names() + ")");
  const double r = cfg.transmission_ratio;
  const double v_joint = std::min(std::fabs(m->mit.v_min), std::fabs(m->mit.v_max)) / r;
  if (sp.velocity_limit > v_joint)
    throw std::invalid_argument(
        "can backend: the supervisor's velocity_limit " + num(sp.velocity_limit * kRadToDeg) + " deg/s is beyond what the " +
        m->name + " reports through the transmission " + num(r) + " (+-" + num(m->mit.v_max) + " rad/s at the motor, +-" +
        num(v_joint * kRadToDeg) + " deg/s at the joint): the velocity feedback would saturate");
  std::vector<std::string> w;
  const double t_joint = std::min(std::fabs(m->mit.t_min), std::fabs(m->mit.t_max)) * r;
  if (sp.torque_limit > t_joint)
    w.push_back(std::string("the ") + m->name + " gives at most " + num(t_joint) + " N m at the joint through the transmission " +
                num(r) + "; the supervisor's torque_limit " + num(sp.torque_limit) +
                " N m is above it, larger commands saturate at the motor");
  return w;
}

// ---- construction ----------------------------------------------------------------------------------

CanBackend::CanBackend(const CanBackendConfig& cfg) : cfg_(cfg) {
  validate();
  const std::int64_t period_ns = std::llround(1e9 / cfg_.rate_hz);
  if (cfg_.iface == "virtual") {
    own_bus_ = std::make_unique<VirtualCanBus>();
    SimMotorConfig sc = cfg_.sim;
    sc.model = model_->name;
    sc.motor_id = cfg_.id;
    sc.transmission_ratio = cfg_.transmission_ratio;
    sc.direction = cfg_.direction;
    sc.joint_offset = cfg_.joint_offset;
    sc.plant.trial_csv = cfg_.trial_csv;
    sc.plant.prosthetic_side = cfg_.prosthetic_side;
    // the motor's internal step: the period split into steps of about 250 us (4 kHz at 1 kHz)
    const std::int64_t n = std::max<std::int64_t>(1, std::llround(static_cast<double>(period_ns) / 250000.0));
    if (sc.internal_step_ns == SimMotorConfig{}.internal_step_ns) sc.internal_step_ns = std::max<std::int64_t>(1, period_ns / n);
    motor_ = std::make_unique<SimulatedAkMotor>(sc, *own_bus_);
    tr_ = &own_bus_->add_port("tandem");
    inputs_ = &motor_->inputs();
    tick_inputs_ = false;  // the motor steps its plant (and with it the trial's time)
    bus_ = own_bus_.get();
  } else {
    if (!cfg_.inject.empty()) throw std::invalid_argument("can backend: fault injection needs --iface virtual");
    // The other channels from the trial; its plant is stepped with zero torque and not used.
    SimBackendConfig ic;
    ic.trial_csv = cfg_.trial_csv;
    ic.prosthetic_side = cfg_.prosthetic_side;
    ic.control_dt = 1.0 / cfg_.rate_hz;
    ic.actuator.transmission_ratio = cfg_.transmission_ratio;
    own_inputs_ = std::make_unique<SimBackend>(ic);
    own_tr_ = std::make_unique<SocketCanTransport>(cfg_.iface);
    tr_ = own_tr_.get();
    inputs_ = own_inputs_.get();
    tick_inputs_ = true;
  }
  act_.b = this;
  enc_.b = this;
  inject_ = cfg_.inject;
  std::stable_sort(inject_.begin(), inject_.end(), [](const CanInjection& a, const CanInjection& b) { return a.t < b.t; });
  start();
}

CanBackend::CanBackend(const CanBackendConfig& cfg, CanTransport& transport, Backend* inputs, bool tick_inputs,
                       VirtualCanBus* bus)
    : cfg_(cfg), tr_(&transport), inputs_(inputs), tick_inputs_(tick_inputs), bus_(bus) {
  validate();
  if (!cfg_.inject.empty()) throw std::invalid_argument("can backend: fault injection needs the backend's own virtual bus");
  act_.b = this;
  enc_.b = this;
  start();
}

CanBackend::~CanBackend() { shutdown(); }

void CanBackend::validate() {
  model_ = tmotor::find_model(cfg_.motor);
  if (!model_)
    throw std::invalid_argument("can backend: unknown motor '" + cfg_.motor + "' (known: " + tmotor::model_names() + ")");
  if (cfg_.id < 1 || cfg_.id > 255) throw std::invalid_argument("can backend: motor id must be in 1..255, got " + std::to_string(cfg_.id));
  if (cfg_.reply_can_id < -1 || cfg_.reply_can_id > 0x7FF)
    throw std::invalid_argument("can backend: reply_can_id must be -1 (any) or 0..2047");
  if (!(std::isfinite(cfg_.transmission_ratio) && cfg_.transmission_ratio > 0))
    throw std::invalid_argument("can backend: transmission ratio must be a finite value > 0");
  if (cfg_.direction != 1 && cfg_.direction != -1) throw std::invalid_argument("can backend: direction must be +1 or -1");
  if (!std::isfinite(cfg_.joint_offset)) throw std::invalid_argument("can backend: joint offset must be finite");
  if (!(std::isfinite(cfg_.rate_hz) && cfg_.rate_hz > 0)) throw std::invalid_argument("can backend: rate must be > 0 Hz");
  if (!(std::isfinite(cfg_.motor_kp) && cfg_.motor_kp >= 0 && std::isfinite(cfg_.motor_kd) && cfg_.motor_kd >= 0))
    throw std::invalid_argument("can backend: motor kp and kd must be finite values >= 0");
  const tmotor::MitRanges& r = model_->mit;
  const double r2 = cfg_.transmission_ratio * cfg_.transmission_ratio;
  kp_m_ = cfg_.motor_kp / r2;
  kd_m_ = cfg_.motor_kd / r2;
  const double kp_lsb = (r.kp_max - r.kp_min) / 4096.0, kd_lsb = (r.kd_max - r.kd_min) / 4096.0;
  if (kp_m_ > r.kp_max || kd_m_ > r.kd_max)
    throw std::invalid_argument("can backend: motor kp " + num(cfg_.motor_kp) + " N m/rad / kd " + num(cfg_.motor_kd) +
                                " N m s/rad at the joint are " + num(kp_m_) + " / " + num(kd_m_) + " at the " + model_->name +
                                " (transmission " + num(cfg_.transmission_ratio) + "), beyond its ranges " + num(r.kp_max) +
                                " / " + num(r.kd_max));
  if ((cfg_.motor_kp > 0 && kp_m_ < kp_lsb) || (cfg_.motor_kd > 0 && kd_m_ < kd_lsb))
    throw std::invalid_argument("can backend: motor kp / kd at the joint are below one step of the " +
                                std::string(model_->name) + "'s 12-bit gain fields through the transmission " +
                                num(cfg_.transmission_ratio) + " (" + num(kp_lsb * r2) + " N m/rad, " + num(kd_lsb * r2) +
                                " N m s/rad at the joint): they would be sent as 0");
  if (cfg_.max_missed_replies < 0 || cfg_.max_missed_replies > 100)
    throw std::invalid_argument("can backend: max missed replies must be in 0..100");
  // the position must stay unwrappable across the tolerated gap
  const double vmax = std::max(std::fabs(r.v_min), std::fabs(r.v_max)), span = r.p_max - r.p_min;
  if (vmax * (cfg_.max_missed_replies + 1) / cfg_.rate_hz >= span / 2)
    throw std::invalid_argument("can backend: at this rate the motor can turn half its position range between replies");
  if (!std::isfinite(cfg_.max_temperature_c)) throw std::invalid_argument("can backend: max temperature must be finite");
  if (!(std::isfinite(cfg_.start_timeout_s) && cfg_.start_timeout_s > 0))
    throw std::invalid_argument("can backend: start timeout must be > 0 s");
  if (!(std::isfinite(cfg_.reply_wait_s) && cfg_.reply_wait_s >= 0 && cfg_.reply_wait_s < 1.0 / cfg_.rate_hz))
    throw std::invalid_argument("can backend: reply wait must be in [0, one period)");
}

bool CanBackend::accept(const CanFrame& f, tmotor::MitReply& r) const {
  if (f.extended || f.rtr) return false;
  if (cfg_.reply_can_id >= 0 && f.id != static_cast<std::uint32_t>(cfg_.reply_can_id)) return false;
  if (!tmotor::unpack_reply(model_->mit, f, r)) return false;
  return r.motor_id == cfg_.id;
}

void CanBackend::start() {
  // forget whatever was waiting (answers to an earlier program)
  CanFrame f;
  while (tr_->receive(f, 0) == CanStatus::kOk) {
  }
  const std::int64_t timeout = std::llround(cfg_.start_timeout_s * 1e9);
  auto ask = [&](tmotor::Special s, std::int64_t wait, const char* what) {
    const CanFrame q = tmotor::special_frame(cfg_.id, s);
    for (int attempt = 0; attempt < 3; ++attempt) {
      const CanStatus st = tr_->send(q);
      if (st != CanStatus::kOk)
        throw std::runtime_error("can backend " + std::string(tr_->name()) + ": cannot send " + what + ": " + to_string(st));
      const std::int64_t end = tr_->now_ns() + wait / 3;
      tmotor::MitReply r;
      for (;;) {
        const std::int64_t left = end - tr_->now_ns();
        if (left <= 0) break;
        if (tr_->receive(f, left) != CanStatus::kOk) break;
        if (accept(f, r)) {
          take_reply(r, f.t_ns);
          if (attempt > 0) {  // an earlier attempt may still be answered: take those answers now
            const std::int64_t settle = tr_->now_ns() + 50000000;
            while (settle - tr_->now_ns() > 0 && tr_->receive(f, settle - tr_->now_ns()) == CanStatus::kOk)
              if (accept(f, r)) take_reply(r, f.t_ns);
          }
          return;
        }
        ++stats_.foreign;
      }
    }
    throw std::runtime_error("can backend " + std::string(tr_->name()) + ": the " + model_->name + " with id " +
                             std::to_string(cfg_.id) + " did not answer " + what + " within " + num(wait * 1e-9) +
                             " s (check power, wiring, termination, the id and the bitrate: 1 Mbit/s)");
  };
  ask(tmotor::Special::kEnterMotorMode, timeout, "enter-motor-mode");
  started_ = true;  // from here on, shutdown() sends exit-motor-mode
  if (last_.error != 0) {
    const std::string e = tmotor::error_name(last_.error);
    shutdown();
    throw std::runtime_error("can backend " + std::string(tr_->name()) + ": the motor reports error code " +
                             std::to_string(last_.error) + " (" + e + ")");
  }
  if (cfg_.set_zero) {
    try {
      ask(tmotor::Special::kSetZero, timeout + 1500000000LL, "set-zero");
    } catch (...) {
      shutdown();  // the constructor fails: no destructor will run
      throw;
    }
    unwrapped_ = last_.position;
  }
  faults_ = 0;  // the start's replies are not a tick
  sent_prev_ = 0;
  first_tick_ = true;
  if (bus_) {
    const std::int64_t period_ns = std::llround(1e9 / cfg_.rate_hz);
    t0_ns_ = ((tr_->now_ns() + period_ns - 1) / period_ns) * period_ns;  // the first tick on a period boundary
  }
}

// ---- the tick ------------------------------------------------------------------------------------

void CanBackend::take_reply(const tmotor::MitReply& r, std::int64_t t_ns) {
  const tmotor::MitRanges& m = model_->mit;
  const double span = m.p_max - m.p_min;
  if (have_reply_) {
    const double vmax = std::max(std::fabs(m.v_min), std::fabs(m.v_max));
    if (static_cast<double>(t_ns - last_reply_ns_) * 1e-9 * vmax >= span / 2) position_lost_ = true;
    double d = r.position - last_.position;
    d -= span * std::round(d / span);
    unwrapped_ += d;
  } else {
    unwrapped_ = r.position;
  }
  last_ = r;
  last_reply_ns_ = t_ns;
  have_reply_ = true;
  ++stats_.replies;
  if (!r.has_status) ++stats_.short_replies;
  if (r.has_status) {
    const int temp = r.temperature_raw - cfg_.temperature_offset_c;
    stats_.max_temperature_c = std::max(stats_.max_temperature_c, temp);
    if (temp > cfg_.max_temperature_c) {
      faults_ |= kCanOverTemperature;
      fault_value_ = temp;
    }
    stats_.last_error = r.error;
    if (r.error != 0) {
      faults_ |= kCanMotorError;
      fault_value_ = r.error;
    }
  }
}

void CanBackend::apply_injections(double t) {
  while (next_inject_ < inject_.size() && inject_[next_inject_].t <= t + 1e-12) {
    const CanInjection& j = inject_[next_inject_++];
    if (!motor_) continue;
    switch (j.kind) {
      case CanInjection::kLostReply: motor_->drop_replies(1); break;
      case CanInjection::kLateReply: motor_->delay_replies(1, std::llround(j.late_s * 1e9)); break;
      case CanInjection::kBusOff: bus_->set_bus_off(true); break;
      case CanInjection::kOverTemperature:
        motor_->set_temperature_raw(static_cast<int>(std::ceil(cfg_.max_temperature_c)) + cfg_.temperature_offset_c + 10);
        break;
      case CanInjection::kMotorError: motor_->set_error(j.error); break;
    }
  }
}

void CanBackend::reanchor() {
  // The loop started long after the answer to enter-motor-mode (more than the time in which the
  // motor could turn half its range): read the state again and take the position as at the start
  // (within the first turn of the range) instead of unwrapping across the gap.
  const tmotor::MitRanges& m = model_->mit;
  const double vmax = std::max(std::fabs(m.v_min), std::fabs(m.v_max)), span = m.p_max - m.p_min;
  if (!have_reply_ || static_cast<double>(tr_->now_ns() - last_reply_ns_) * 1e-9 * vmax < span / 2) return;
  CanFrame f;
  tmotor::MitReply r;
  if (tr_->send(tmotor::special_frame(cfg_.id, tmotor::Special::kEnterMotorMode)) == CanStatus::kOk) {
    const std::int64_t end = tr_->now_ns() + std::llround(cfg_.start_timeout_s * 1e9);
    while (end - tr_->now_ns() > 0 && tr_->receive(f, end - tr_->now_ns()) == CanStatus::kOk) {
      if (!accept(f, r)) continue;
      have_reply_ = false;  // anchor, do not unwrap
      take_reply(r, f.t_ns);
      return;
    }
  }
  position_lost_ = true;
}

bool CanBackend::begin_tick(double t) {
  t_ = t;
  apply_injections(t);
  if (bus_) bus_->advance_to(t0_ns_ + std::llround(t * 1e9));
  if (inputs_ && tick_inputs_) inputs_->begin_tick(t);
  if (first_tick_) reanchor();
  faults_ = 0;
  fault_value_ = 0;
  fresh_ = false;
  if (send_failed_) {
    faults_ |= kCanSendFailed;
    send_failed_ = false;
  }
  // the motor answers every command once; replies carry no sequence number, so they are counted:
  // none after a command is a missing reply, more than the commands of the last tick are late ones
  CanFrame f;
  tmotor::MitReply r;
  std::uint64_t got = 0;
  std::int64_t wait = sent_prev_ > 0 ? std::llround(cfg_.reply_wait_s * 1e9) : 0;
  for (;;) {
    const CanStatus st = tr_->receive(f, wait);
    if (st != CanStatus::kOk) {
      if (st == CanStatus::kBusOff) faults_ |= kCanBusOff;
      break;
    }
    if (!accept(f, r)) {
      ++stats_.foreign;
      continue;
    }
    take_reply(r, f.t_ns);
    ++got;
    wait = 0;
  }
  stats_.bus = tr_->state();
  if (stats_.bus == BusState::kBusOff) faults_ |= kCanBusOff;
  const bool first = first_tick_;
  first_tick_ = false;
  if (got > sent_prev_) {
    stats_.late += got - sent_prev_;
    faults_ |= kCanReplyLate;
    fault_value_ = static_cast<double>(got - sent_prev_);
  } else if (sent_prev_ > 0 && got == 0) {
    ++stats_.missed;
    if (++consecutive_missed_ > cfg_.max_missed_replies) {
      faults_ |= kCanReplyMissing;
      fault_value_ = static_cast<double>(consecutive_missed_);
    }
  } else if (got > 0) {
    consecutive_missed_ = 0;
    fresh_ = true;
  } else {
    fresh_ = first && have_reply_;  // the first tick uses the answer to enter-motor-mode
  }
  sent_prev_ = 0;
  if (position_lost_) {
    faults_ |= kCanPositionLost;
    fresh_ = false;
  }
  if (faults_) {
    ++stats_.fault_ticks;
    stats_.faults_seen |= faults_;
    if (stats_.first_fault_t < 0) stats_.first_fault_t = t;
  }
  return true;
}

std::uint32_t CanBackend::device_faults(double& value) {
  value = fault_value_;
  if (faults_ == 0) return 0;
  std::uint32_t bits = kFaultActuator;
  if (faults_ & (kCanReplyMissing | kCanReplyLate | kCanPositionLost)) bits |= kFaultStaleInput;
  return bits;
}

bool CanBackend::Enc::read(double& a, double& v) {
  if (!b->fresh_) return false;
  a = b->cfg_.transmission_ratio * b->cfg_.joint_offset + b->cfg_.direction * b->unwrapped_;
  v = b->cfg_.direction * b->last_.velocity;
  return std::isfinite(a) && std::isfinite(v);
}

Imu& CanBackend::imu() { return inputs_ ? inputs_->imu() : static_cast<Imu&>(no_imu_); }
LoadCell& CanBackend::load_cell() { return inputs_ ? inputs_->load_cell() : static_cast<LoadCell&>(no_load_); }
HumanJoints& CanBackend::human() { return inputs_ ? inputs_->human() : static_cast<HumanJoints&>(no_human_); }

void CanBackend::Act::command_full(const ActuatorCommand& c) {
  CanBackend& s = *b;
  const tmotor::MitRanges& r = s.model_->mit;
  const double tau_j = std::isfinite(c.torque) ? c.torque : 0.0;
  tmotor::MitCommand m;
  m.t_ff = s.cfg_.direction * tau_j / s.cfg_.transmission_ratio;
  if (m.t_ff > r.t_max || m.t_ff < r.t_min) ++s.stats_.saturated;
  const double g = std::isfinite(c.gain_scale) ? std::clamp(c.gain_scale, 0.0, 1.0) : 0.0;
  if ((s.kp_m_ > 0 || s.kd_m_ > 0) && g > 0 && s.fresh_) {
    // the motor's PD about the state of the last reply: at that state it adds nothing
    m.kp = s.kp_m_ * g;
    m.kd = s.kd_m_ * g;
    m.p_des = s.last_.position;
    m.v_des = s.last_.velocity;
  }
  const CanStatus st = s.tr_->send(tmotor::command_frame(r, s.cfg_.id, m));
  if (st == CanStatus::kOk) {
    ++s.stats_.commands;
    ++s.sent_prev_;
  } else {
    ++s.stats_.send_failed;
    s.send_failed_ = true;
  }
}

void CanBackend::shutdown() {
  if (!started_ || shut_down_) return;
  shut_down_ = true;
  const bool zero_ok = tr_->send(tmotor::command_frame(model_->mit, cfg_.id, tmotor::MitCommand{})) == CanStatus::kOk;
  const bool exit_ok = tr_->send(tmotor::special_frame(cfg_.id, tmotor::Special::kExitMotorMode)) == CanStatus::kOk;
  stats_.shutdown_sent = zero_ok && exit_ok;
  if (!stats_.shutdown_sent) return;
  // wait (at most 20 ms) for the answers to every frame still unanswered, these two included (a reply
  // lost earlier makes this report "not acknowledged": it cannot be told from a missing answer)
  const std::uint64_t needed = sent_prev_ + 2;
  const std::int64_t end = tr_->now_ns() + 20000000;
  std::uint64_t answers = 0;
  CanFrame f;
  tmotor::MitReply r;
  while (answers < needed) {
    const std::int64_t left = end - tr_->now_ns();
    if (left <= 0 || tr_->receive(f, left) != CanStatus::kOk) break;
    if (accept(f, r)) {
      ++answers;
      last_ = r;
    }
  }
  stats_.shutdown_acknowledged = answers >= needed;
}

}  // namespace tandem::runtime
