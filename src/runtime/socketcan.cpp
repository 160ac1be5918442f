#include "tandem/runtime/socketcan.hpp"

#include <fcntl.h>
#include <linux/can.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

namespace tandem::runtime {

namespace {
std::int64_t monotonic_ns() {
  timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}
std::string errno_text(int e) { return std::string(std::strerror(e)); }
}  // namespace

CanErrorInfo parse_error_frame(std::uint32_t can_id, const std::uint8_t data[8]) {
  CanErrorInfo e;
  const std::uint32_t cls = can_id & CAN_ERR_MASK;
  e.bus_off = (cls & CAN_ERR_BUSOFF) != 0;
  e.restarted = (cls & CAN_ERR_RESTARTED) != 0;
  e.tx_timeout = (cls & CAN_ERR_TX_TIMEOUT) != 0;
  e.no_ack = (cls & CAN_ERR_ACK) != 0;
  e.protocol = (cls & (CAN_ERR_PROT | CAN_ERR_BUSERROR)) != 0;
  if (cls & CAN_ERR_CRTL) {
    const std::uint8_t c = data[1];
    e.rx_overflow = (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0;
    e.error_warning = (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
    e.error_passive = (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
    e.back_to_active = (c & CAN_ERR_CRTL_ACTIVE) != 0;
  }
  return e;
}

BusState next_bus_state(BusState s, const CanErrorInfo& e) {
  if (e.bus_off) return BusState::kBusOff;
  if (e.restarted || e.back_to_active) s = BusState::kErrorActive;
  if (e.error_passive) return BusState::kErrorPassive;
  if (e.error_warning && s != BusState::kErrorPassive && s != BusState::kBusOff) return BusState::kErrorWarning;
  return s;
}

void to_linux(const CanFrame& f, ::can_frame& out) {
  std::memset(&out, 0, sizeof(out));
  out.can_id = f.extended ? ((f.id & CAN_EFF_MASK) | CAN_EFF_FLAG) : (f.id & CAN_SFF_MASK);
  if (f.rtr) out.can_id |= CAN_RTR_FLAG;
  out.can_dlc = f.dlc > 8 ? 8 : f.dlc;
  std::memcpy(out.data, f.data, 8);
}

bool from_linux(const ::can_frame& in, CanFrame& out) {
  if (in.can_id & CAN_ERR_FLAG) return false;
  out = CanFrame{};
  out.extended = (in.can_id & CAN_EFF_FLAG) != 0;
  out.rtr = (in.can_id & CAN_RTR_FLAG) != 0;
  out.id = out.extended ? (in.can_id & CAN_EFF_MASK) : (in.can_id & CAN_SFF_MASK);
  out.dlc = in.can_dlc > 8 ? 8 : in.can_dlc;
  std::memcpy(out.data, in.data, 8);
  return true;
}

bool socketcan_available(std::string* why) {
  const int fd = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd < 0) {
    if (why) *why = errno_text(errno);
    return false;
  }
  ::close(fd);
  return true;
}

SocketCanTransport::SocketCanTransport(const std::string& iface) : name_(iface) {
  if (iface.empty() || iface.size() >= IFNAMSIZ)
    throw std::runtime_error("SocketCAN: invalid interface name '" + iface + "'");
  fd_ = ::socket(PF_CAN, SOCK_RAW, CAN_RAW);
  if (fd_ < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT)
      throw std::runtime_error("SocketCAN is not available: this kernel does not support AF_CAN (" + errno_text(e) +
                               "); load the can and can_raw modules (modprobe can_raw) or use --iface virtual");
    throw std::runtime_error("SocketCAN: cannot open a CAN socket for " + iface + ": " + errno_text(e));
  }
  auto fail = [&](const std::string& what) {
    const int e = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("SocketCAN " + iface + ": " + what + ": " + errno_text(e));
  };
  ifreq ifr;
  std::memset(&ifr, 0, sizeof(ifr));
  std::memcpy(ifr.ifr_name, iface.c_str(), iface.size());
  if (::ioctl(fd_, SIOCGIFINDEX, &ifr) < 0)
    fail("no such CAN interface (bring it up with: ip link set " + iface + " up type can bitrate 1000000)");
  const can_err_mask_t err_mask = CAN_ERR_TX_TIMEOUT | CAN_ERR_CRTL | CAN_ERR_PROT | CAN_ERR_ACK | CAN_ERR_BUSOFF |
                                  CAN_ERR_BUSERROR | CAN_ERR_RESTARTED;
  if (::setsockopt(fd_, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &err_mask, sizeof(err_mask)) < 0)
    fail("cannot enable error frames");
  sockaddr_can addr;
  std::memset(&addr, 0, sizeof(addr));
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) fail("cannot bind");
  const int flags = ::fcntl(fd_, F_GETFL, 0);
  if (flags < 0 || ::fcntl(fd_, F_SETFL, flags | O_NONBLOCK) < 0) fail("cannot make the socket non-blocking");
}

SocketCanTransport::~SocketCanTransport() {
  if (fd_ >= 0) ::close(fd_);
}

std::int64_t SocketCanTransport::now_ns() const { return monotonic_ns(); }

CanStatus SocketCanTransport::send(const CanFrame& f) {
  if (!valid_frame(f)) {
    ++counters_.tx_failed;
    return CanStatus::kInvalid;
  }
  ::can_frame cf;
  to_linux(f, cf);
  const ssize_t n = ::write(fd_, &cf, sizeof(cf));
  if (n == static_cast<ssize_t>(sizeof(cf))) {
    ++counters_.sent;
    return CanStatus::kOk;
  }
  errno_ = n < 0 ? errno : EIO;
  ++counters_.tx_failed;
  if (errno_ == EAGAIN || errno_ == EWOULDBLOCK || errno_ == ENOBUFS) return CanStatus::kTxFull;
  if (errno_ == ENETDOWN || state_ == BusState::kBusOff) return CanStatus::kBusOff;
  return CanStatus::kError;
}

CanStatus SocketCanTransport::receive(CanFrame& f, std::int64_t timeout_ns) {
  const std::int64_t deadline = monotonic_ns() + (timeout_ns > 0 ? timeout_ns : 0);
  for (;;) {
    ::can_frame cf;
    const ssize_t n = ::read(fd_, &cf, sizeof(cf));
    if (n == static_cast<ssize_t>(sizeof(cf))) {
      if (from_linux(cf, f)) {
        f.t_ns = monotonic_ns();
        ++counters_.received;
        return CanStatus::kOk;
      }
      ++counters_.error_frames;
      last_error_ = parse_error_frame(cf.can_id, cf.data);
      const BusState before = state_;
      state_ = next_bus_state(state_, last_error_);
      if (state_ == BusState::kBusOff && before != BusState::kBusOff) ++counters_.bus_off_events;
      if (last_error_.rx_overflow) ++counters_.rx_overflow;
      continue;
    }
    if (n < 0 && errno != EAGAIN && errno != EWOULDBLOCK && errno != EINTR) {
      errno_ = errno;
      return errno_ == ENETDOWN ? CanStatus::kBusOff : CanStatus::kError;
    }
    const std::int64_t left = deadline - monotonic_ns();
    if (left <= 0) return state_ == BusState::kBusOff ? CanStatus::kBusOff : CanStatus::kTimeout;
    pollfd p{fd_, POLLIN, 0};
    timespec ts{static_cast<time_t>(left / 1000000000LL), static_cast<long>(left % 1000000000LL)};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r < 0 && errno != EINTR) {
      errno_ = errno;
      return CanStatus::kError;
    }
  }
}

}  // namespace tandem::runtime
