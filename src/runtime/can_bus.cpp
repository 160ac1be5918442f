#include "tandem/runtime/can_bus.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace tandem::runtime {

bool valid_frame(const CanFrame& f) {
  if (f.dlc > 8) return false;
  return f.extended ? f.id <= 0x1FFFFFFFu : f.id <= 0x7FFu;
}

int frame_bits(const CanFrame& f) {
  const int n = f.rtr ? 0 : std::min<int>(f.dlc, 8);
  return f.extended ? 67 + 8 * n + (53 + 8 * n) / 4 : 47 + 8 * n + (33 + 8 * n) / 4;
}

std::int64_t frame_time_ns(const CanFrame& f, double bitrate) {
  return static_cast<std::int64_t>(std::llround(static_cast<double>(frame_bits(f)) * 1e9 / bitrate));
}

const char* to_string(CanStatus s) {
  switch (s) {
    case CanStatus::kOk: return "ok";
    case CanStatus::kTimeout: return "timeout";
    case CanStatus::kTxFull: return "transmit queue full";
    case CanStatus::kBusOff: return "bus-off";
    case CanStatus::kError: return "error";
    case CanStatus::kInvalid: return "invalid frame";
  }
  return "unknown";
}

const char* to_string(BusState s) {
  switch (s) {
    case BusState::kErrorActive: return "error-active";
    case BusState::kErrorWarning: return "error-warning";
    case BusState::kErrorPassive: return "error-passive";
    case BusState::kBusOff: return "bus-off";
  }
  return "unknown";
}

// ---- virtual bus ---------------------------------------------------------------------------------

VirtualCanBus::VirtualCanBus() : VirtualCanBus(Config{}) {}

VirtualCanBus::VirtualCanBus(const Config& cfg) : cfg_(cfg) {
  if (!(std::isfinite(cfg.bitrate) && cfg.bitrate > 0)) throw std::invalid_argument("virtual CAN bus: bitrate must be > 0");
  if (cfg.queue < 1) throw std::invalid_argument("virtual CAN bus: queue must hold at least one frame");
}

VirtualCanPort& VirtualCanBus::add_port(const std::string& name) {
  ports_.push_back(std::unique_ptr<VirtualCanPort>(new VirtualCanPort(*this, name, cfg_.queue)));
  return *ports_.back();
}

void VirtualCanBus::add_node(VirtualNode* node) {
  if (!node) throw std::invalid_argument("virtual CAN bus: null node");
  nodes_.push_back(node);
}

void VirtualCanBus::advance_to(std::int64_t t_ns) {
  if (t_ns < now_ || in_advance_) return;
  in_advance_ = true;
  for (VirtualNode* n : nodes_) n->advance_to(t_ns);
  in_advance_ = false;
  now_ = t_ns;
}

void VirtualCanBus::set_bus_off(bool off) {
  if (off && !bus_off_) {
    for (auto& p : ports_) {
      p->head_ = p->count_ = 0;
      ++p->counters_.bus_off_events;
    }
  }
  bus_off_ = off;
}

VirtualCanPort::VirtualCanPort(VirtualCanBus& bus, std::string name, std::size_t capacity)
    : bus_(bus), name_(std::move(name)), ring_(capacity) {}

BusState VirtualCanPort::state() const { return bus_.bus_off_ ? BusState::kBusOff : BusState::kErrorActive; }
std::int64_t VirtualCanPort::now_ns() const { return bus_.now_; }

bool VirtualCanPort::deliver(const CanFrame& f) {
  if (count_ == ring_.size()) {
    ++counters_.rx_overflow;
    return false;
  }
  ring_[(head_ + count_) % ring_.size()] = f;
  ++count_;
  return true;
}

CanStatus VirtualCanPort::send(const CanFrame& f) { return send_at(f, bus_.now_); }

CanStatus VirtualCanPort::send_at(const CanFrame& f, std::int64_t t_send_ns) {
  if (!valid_frame(f)) {
    ++counters_.tx_failed;
    return CanStatus::kInvalid;
  }
  if (bus_.bus_off_) {
    ++counters_.tx_failed;
    return CanStatus::kBusOff;
  }
  const std::int64_t start = std::max(t_send_ns, bus_.wire_free_);
  CanFrame g = f;
  g.t_ns = start + frame_time_ns(f, bus_.cfg_.bitrate);
  bus_.wire_free_ = g.t_ns;
  for (auto& p : bus_.ports_)
    if (p.get() != this) p->deliver(g);
  ++counters_.sent;
  return CanStatus::kOk;
}

CanStatus VirtualCanPort::receive_by(CanFrame& f, std::int64_t t_ns) {
  if (bus_.bus_off_) return CanStatus::kBusOff;
  if (count_ == 0 || ring_[head_].t_ns > std::max(t_ns, bus_.now_)) return CanStatus::kTimeout;
  f = ring_[head_];
  head_ = (head_ + 1) % ring_.size();
  --count_;
  ++counters_.received;
  return CanStatus::kOk;
}

CanStatus VirtualCanPort::receive(CanFrame& f, std::int64_t timeout_ns) {
  constexpr std::int64_t kStep = 50000;  // ns: the nodes' service grid while waiting with nothing on the wire
  const std::int64_t deadline = bus_.now_ + (bus_.in_advance_ ? 0 : std::max<std::int64_t>(timeout_ns, 0));
  for (;;) {
    if (bus_.bus_off_) return CanStatus::kBusOff;
    if (count_ > 0 && ring_[head_].t_ns <= bus_.now_) {
      f = ring_[head_];
      head_ = (head_ + 1) % ring_.size();
      --count_;
      ++counters_.received;
      return CanStatus::kOk;
    }
    if (bus_.now_ >= deadline) return CanStatus::kTimeout;
    std::int64_t next = std::min(bus_.now_ + kStep, deadline);
    if (count_ > 0) next = std::min(next, std::max(ring_[head_].t_ns, bus_.now_ + 1));
    bus_.advance_to(next);
  }
}

}  // namespace tandem::runtime
