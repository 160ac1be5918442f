// CAN transport (docs/can.md): classic CAN frames (CAN 2.0A/B, up to 8 data bytes), a transport
// interface with a non-blocking send and a receive with a timeout, and an in-process virtual bus for
// tests and simulation. The Linux SocketCAN implementation is in socketcan.hpp.
//
// Not real-time core: the runtime uses it from the control thread. send() and receive() never
// allocate (the virtual bus allocates its queues when a port is added, at set-up).
#pragma once

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace tandem::runtime {

/// One classic CAN frame.
struct CanFrame {
  std::uint32_t id = 0;     ///< 11-bit (standard) or 29-bit (extended) identifier, no flag bits
  bool extended = false;    ///< 29-bit identifier
  bool rtr = false;         ///< remote transmission request (no data)
  std::uint8_t dlc = 0;     ///< data length, 0..8
  std::uint8_t data[8] = {};
  std::int64_t t_ns = 0;    ///< received frames: arrival time on the transport's clock (now_ns())
};

/// An identifier within its range (11 or 29 bits) and dlc <= 8.
bool valid_frame(const CanFrame& f);

/// Bits of a frame on the wire including the worst-case bit stuffing: 47 + 8 n + floor((33 + 8 n) / 4)
/// for an 11-bit identifier, 67 + 8 n + floor((53 + 8 n) / 4) for a 29-bit one (n data bytes; the
/// stuffed part is SOF to the CRC). 135 bits for a standard frame with 8 bytes.
int frame_bits(const CanFrame& f);
/// frame_bits / bitrate, ns (135 us for a standard 8-byte frame at 1 Mbit/s).
std::int64_t frame_time_ns(const CanFrame& f, double bitrate);

enum class CanStatus : std::uint8_t {
  kOk = 0,
  kTimeout,   ///< receive: no frame within the timeout
  kTxFull,    ///< send: the transmit queue is full, the frame was not sent
  kBusOff,    ///< the controller is bus-off (or the interface is down): nothing is sent or received
  kError,     ///< another failure (SocketCAN: the errno is in last_errno())
  kInvalid,   ///< send: not a valid frame (valid_frame())
};
const char* to_string(CanStatus s);

/// The CAN controller's fault confinement state (ISO 11898-1), as far as the transport knows it.
enum class BusState : std::uint8_t {
  kErrorActive = 0,  ///< normal
  kErrorWarning = 1, ///< an error counter reached the warning level (96)
  kErrorPassive = 2, ///< an error counter reached 128: still working, the bus is in trouble
  kBusOff = 3,       ///< transmit error counter above 255: the controller is off the bus
};
const char* to_string(BusState s);

struct CanCounters {
  std::uint64_t sent = 0;          ///< frames handed to the bus
  std::uint64_t received = 0;      ///< data frames returned by receive()
  std::uint64_t tx_failed = 0;     ///< send() calls that did not send (full queue, bus-off, error)
  std::uint64_t rx_overflow = 0;   ///< frames lost because a receive queue was full
  std::uint64_t error_frames = 0;  ///< error frames seen (SocketCAN), consumed by receive()
  std::uint64_t bus_off_events = 0;
};

/// A CAN interface. send() never blocks; receive() waits at most `timeout_ns` (0: returns only what
/// has already arrived). Error frames are consumed by receive(): they update state() and counters()
/// and are never returned as data. Neither call allocates. One thread uses a transport at a time.
class CanTransport {
 public:
  CanTransport() = default;
  CanTransport(const CanTransport&) = delete;
  CanTransport& operator=(const CanTransport&) = delete;
  virtual ~CanTransport() = default;
  virtual const char* name() const = 0;
  virtual CanStatus send(const CanFrame& f) = 0;
  virtual CanStatus receive(CanFrame& f, std::int64_t timeout_ns) = 0;
  virtual BusState state() const = 0;
  virtual const CanCounters& counters() const = 0;
  /// The clock of the frames' t_ns, ns (SocketCAN: CLOCK_MONOTONIC; virtual bus: the bus time).
  virtual std::int64_t now_ns() const = 0;
};

class VirtualCanBus;

/// Something on the virtual bus that acts in time (a simulated motor): advance_to(t) processes the
/// frames that arrived up to bus time t, its own dynamics, and sends what it sends up to t.
class VirtualNode {
 public:
  virtual ~VirtualNode() = default;
  virtual void advance_to(std::int64_t t_ns) = 0;
};

/// One endpoint on a VirtualCanBus. A frame sent on a port is delivered to every other port (never
/// back to its sender, as SocketCAN without CAN_RAW_RECV_OWN_MSGS), arriving frame_time_ns() after
/// the wire is free (frames are serialised on the bus in the order they are sent).
class VirtualCanPort final : public CanTransport {
 public:
  const char* name() const override { return name_.c_str(); }
  /// Sends at the bus's current time.
  CanStatus send(const CanFrame& f) override;
  /// Sends at bus time t_send (>= the last send time on the bus; a node sending from advance_to()).
  CanStatus send_at(const CanFrame& f, std::int64_t t_send_ns);
  /// The oldest frame that has arrived by now. With timeout_ns > 0 and nothing there yet, the bus
  /// time is advanced (its nodes serviced) up to now + timeout_ns until a frame arrives: waiting in
  /// virtual time. Inside a node's advance_to() the timeout is ignored (no recursion).
  CanStatus receive(CanFrame& f, std::int64_t timeout_ns) override;
  /// The oldest frame that has arrived by bus time t (>= now): for a node inside its advance_to(t),
  /// which acts at times the bus has not reached yet. kTimeout when none.
  CanStatus receive_by(CanFrame& f, std::int64_t t_ns);
  BusState state() const override;
  const CanCounters& counters() const override { return counters_; }
  std::int64_t now_ns() const override;
  /// Frames waiting (arrived or still on the wire).
  std::size_t pending() const { return count_; }

 private:
  friend class VirtualCanBus;
  VirtualCanPort(VirtualCanBus& bus, std::string name, std::size_t capacity);
  bool deliver(const CanFrame& f);  // into this port's queue; false (counted) when full
  VirtualCanBus& bus_;
  std::string name_;
  std::vector<CanFrame> ring_;
  std::size_t head_ = 0, count_ = 0;
  CanCounters counters_;
};

/// In-process CAN bus for tests and simulation. Time is the bus's own (ns, starting at 0), advanced
/// by advance_to() (the CAN backend advances it to the loop's nominal tick time), so a simulation on
/// it is deterministic with both loop clocks. Single-threaded; ports and nodes are added at set-up.
class VirtualCanBus {
 public:
  struct Config {
    double bitrate = 1e6;       ///< bit/s, for the frame times
    std::size_t queue = 256;    ///< frames per port
  };
  VirtualCanBus();
  explicit VirtualCanBus(const Config& cfg);
  VirtualCanBus(const VirtualCanBus&) = delete;
  VirtualCanBus& operator=(const VirtualCanBus&) = delete;

  /// A new endpoint, owned by the bus (set-up only: allocates its queue).
  VirtualCanPort& add_port(const std::string& name);
  /// A node serviced by advance_to() (not owned; set-up only).
  void add_node(VirtualNode* node);
  std::int64_t now_ns() const { return now_; }
  /// Moves the bus time to t (never backwards) and services every node up to t.
  void advance_to(std::int64_t t_ns);
  /// Fault injection: while set, every port is bus-off (send and receive return kBusOff, nothing is
  /// delivered; frames already queued are dropped when it is set).
  void set_bus_off(bool off);
  bool bus_off() const { return bus_off_; }
  const Config& config() const { return cfg_; }

 private:
  friend class VirtualCanPort;
  Config cfg_;
  std::int64_t now_ = 0;
  std::int64_t wire_free_ = 0;  ///< the end of the last frame on the wire
  bool bus_off_ = false;
  bool in_advance_ = false;
  std::vector<std::unique_ptr<VirtualCanPort>> ports_;
  std::vector<VirtualNode*> nodes_;
};

}  // namespace tandem::runtime
