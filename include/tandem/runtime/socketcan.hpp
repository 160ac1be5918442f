// Linux SocketCAN transport (docs/can.md): a raw CAN socket (PF_CAN, SOCK_RAW, CAN_RAW) bound to one
// interface, non-blocking, receive timeouts by ppoll(), error frames enabled (CAN_RAW_ERR_FILTER) and
// turned into the bus state (error warning / passive / bus-off, restarted) and counters.
//
// Needs a kernel with CAN support (the can and can_raw modules) and an interface that is up, e.g.
//   ip link set can0 up type can bitrate 1000000      (a real adapter)
//   ip link add dev vcan0 type vcan && ip link set up vcan0   (a virtual one, for tests)
#pragma once

#include <cstdint>
#include <string>

#include "tandem/runtime/can_bus.hpp"

struct can_frame;  // <linux/can.h>

namespace tandem::runtime {

/// What an error frame (CAN_ERR_FLAG) reports, decoded from its class bits (can_id) and data bytes
/// (<linux/can/error.h>).
struct CanErrorInfo {
  bool bus_off = false;        ///< CAN_ERR_BUSOFF
  bool restarted = false;      ///< CAN_ERR_RESTARTED: back on the bus (error-active)
  bool error_passive = false;  ///< CAN_ERR_CRTL_{RX,TX}_PASSIVE
  bool error_warning = false;  ///< CAN_ERR_CRTL_{RX,TX}_WARNING
  bool back_to_active = false; ///< CAN_ERR_CRTL_ACTIVE
  bool rx_overflow = false;    ///< CAN_ERR_CRTL_RX_OVERFLOW (frames were lost)
  bool tx_timeout = false;     ///< CAN_ERR_TX_TIMEOUT
  bool no_ack = false;         ///< CAN_ERR_ACK: nobody acknowledged our frame (motor off or unplugged)
  bool protocol = false;       ///< CAN_ERR_PROT or CAN_ERR_BUSERROR
};
/// Decodes an error frame's identifier (with or without CAN_ERR_FLAG) and its 8 data bytes.
CanErrorInfo parse_error_frame(std::uint32_t can_id, const std::uint8_t data[8]);
/// The bus state after an error frame.
BusState next_bus_state(BusState s, const CanErrorInfo& e);

/// struct can_frame <-> CanFrame (identifier flags CAN_EFF_FLAG / CAN_RTR_FLAG, dlc clamped to 8).
void to_linux(const CanFrame& f, ::can_frame& out);
/// false for an error frame (CAN_ERR_FLAG set): decode it with parse_error_frame().
bool from_linux(const ::can_frame& in, CanFrame& out);

class SocketCanTransport final : public CanTransport {
 public:
  /// Opens and binds the socket. Throws std::runtime_error naming the interface and the cause: the
  /// kernel has no SocketCAN (AF_CAN not supported), no such interface, the interface is down.
  explicit SocketCanTransport(const std::string& iface);
  ~SocketCanTransport() override;
  const char* name() const override { return name_.c_str(); }
  /// write() on the non-blocking socket: kTxFull when the queue is full (EAGAIN/ENOBUFS), kBusOff
  /// when the interface is down (ENETDOWN) or the last error frame said bus-off, kError otherwise.
  CanStatus send(const CanFrame& f) override;
  /// read() of the next data frame; waits with ppoll() up to timeout_ns. Error frames met on the way
  /// update the state and counters. kBusOff while the state is bus-off and nothing arrives.
  CanStatus receive(CanFrame& f, std::int64_t timeout_ns) override;
  BusState state() const override { return state_; }
  const CanCounters& counters() const override { return counters_; }
  std::int64_t now_ns() const override;
  int last_errno() const { return errno_; }
  /// The last error frame's decoded content.
  const CanErrorInfo& last_error() const { return last_error_; }

 private:
  std::string name_;
  int fd_ = -1;
  BusState state_ = BusState::kErrorActive;
  CanCounters counters_;
  CanErrorInfo last_error_;
  int errno_ = 0;
};

/// Probes whether this kernel supports SocketCAN (a PF_CAN raw socket can be created). On false,
/// `why` says what failed (e.g. "Address family not supported by protocol").
bool socketcan_available(std::string* why = nullptr);

}  // namespace tandem::runtime
