// SocketCAN transport (socketcan.hpp). The frame conversion and the error-frame decoding are checked
// everywhere (against the constants of <linux/can.h> and <linux/can/error.h>); the socket itself
// needs a kernel with AF_CAN and a vcan0 interface, and the test says why it skips when either is
// missing (this project's development machine has neither).
#include "tandem/runtime/socketcan.hpp"

#include <gtest/gtest.h>
#include <linux/can.h>
#include <linux/can/error.h>

#include <cstring>
#include <string>

namespace tandem::runtime {
namespace {

TEST(SocketCanFrames, ConvertsIdentifiersAndFlags) {
  CanFrame f;
  f.id = 0x123;
  f.dlc = 3;
  f.data[0] = 1;
  f.data[2] = 3;
  ::can_frame cf;
  to_linux(f, cf);
  EXPECT_EQ(cf.can_id, 0x123u);
  EXPECT_EQ(cf.can_dlc, 3);
  EXPECT_EQ(cf.data[2], 3);
  f.extended = true;
  f.id = 0x1ABCDEF0;
  f.rtr = true;
  to_linux(f, cf);
  EXPECT_EQ(cf.can_id, 0x1ABCDEF0u | CAN_EFF_FLAG | CAN_RTR_FLAG);
  CanFrame g;
  ASSERT_TRUE(from_linux(cf, g));
  EXPECT_TRUE(g.extended);
  EXPECT_TRUE(g.rtr);
  EXPECT_EQ(g.id, 0x1ABCDEF0u);
  EXPECT_EQ(g.dlc, 3);
  cf.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  EXPECT_FALSE(from_linux(cf, g)) << "error frames are not data";
  cf.can_id = 0x7FF;
  cf.can_dlc = 15;  // a driver bug must not overflow data[]
  ASSERT_TRUE(from_linux(cf, g));
  EXPECT_EQ(g.dlc, 8);
}

TEST(SocketCanErrors, DecodesErrorFramesIntoTheBusState) {
  std::uint8_t d[8] = {};
  CanErrorInfo e = parse_error_frame(CAN_ERR_FLAG | CAN_ERR_BUSOFF, d);
  EXPECT_TRUE(e.bus_off);
  EXPECT_EQ(next_bus_state(BusState::kErrorActive, e), BusState::kBusOff);

  d[1] = CAN_ERR_CRTL_TX_PASSIVE;
  e = parse_error_frame(CAN_ERR_FLAG | CAN_ERR_CRTL, d);
  EXPECT_TRUE(e.error_passive);
  EXPECT_FALSE(e.bus_off);
  EXPECT_EQ(next_bus_state(BusState::kErrorActive, e), BusState::kErrorPassive);

  d[1] = CAN_ERR_CRTL_RX_WARNING;
  e = parse_error_frame(CAN_ERR_CRTL, d);  // without the flag bit too
  EXPECT_TRUE(e.error_warning);
  EXPECT_EQ(next_bus_state(BusState::kErrorActive, e), BusState::kErrorWarning);
  EXPECT_EQ(next_bus_state(BusState::kErrorPassive, e), BusState::kErrorPassive) << "a warning does not improve passive";

  d[1] = CAN_ERR_CRTL_ACTIVE;
  e = parse_error_frame(CAN_ERR_CRTL, d);
  EXPECT_EQ(next_bus_state(BusState::kErrorPassive, e), BusState::kErrorActive);

  d[1] = 0;
  e = parse_error_frame(CAN_ERR_RESTARTED, d);
  EXPECT_TRUE(e.restarted);
  EXPECT_EQ(next_bus_state(BusState::kBusOff, e), BusState::kErrorActive) << "restarted after bus-off";

  d[1] = CAN_ERR_CRTL_RX_OVERFLOW;
  e = parse_error_frame(CAN_ERR_CRTL | CAN_ERR_ACK | CAN_ERR_TX_TIMEOUT | CAN_ERR_PROT, d);
  EXPECT_TRUE(e.rx_overflow);
  EXPECT_TRUE(e.no_ack);
  EXPECT_TRUE(e.tx_timeout);
  EXPECT_TRUE(e.protocol);
  EXPECT_EQ(next_bus_state(BusState::kErrorActive, e), BusState::kErrorActive) << "no state change";
}

TEST(SocketCan, OpeningSaysClearlyWhatIsMissing) {
  std::string why;
  if (!socketcan_available(&why)) {
    try {
      SocketCanTransport t("can0");
      FAIL() << "opened a CAN socket although AF_CAN is not available";
    } catch (const std::runtime_error& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("SocketCAN is not available"), std::string::npos) << m;
      EXPECT_NE(m.find("AF_CAN"), std::string::npos) << m;
      EXPECT_NE(m.find("--iface virtual"), std::string::npos) << m;
    }
    return;
  }
  try {
    SocketCanTransport t("tandem_nonexistent0");
    FAIL() << "opened an interface that does not exist";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("tandem_nonexistent0"), std::string::npos) << e.what();
  }
}

TEST(SocketCan, ExchangesFramesOnVcan0) {
  std::string why;
  if (!socketcan_available(&why))
    GTEST_SKIP() << "SocketCAN is not available in this kernel (" << why
                 << "): the socket test needs AF_CAN and a vcan0 interface";
  std::unique_ptr<SocketCanTransport> a, b;
  try {
    a = std::make_unique<SocketCanTransport>("vcan0");
    b = std::make_unique<SocketCanTransport>("vcan0");
  } catch (const std::runtime_error& e) {
    GTEST_SKIP() << "no vcan0 (" << e.what()
                 << "); create it with: modprobe vcan && ip link add dev vcan0 type vcan && ip link set up vcan0";
  }
  CanFrame f;
  EXPECT_EQ(b->receive(f, 0), CanStatus::kTimeout) << "nothing yet";
  const std::int64_t t0 = b->now_ns();
  EXPECT_EQ(b->receive(f, 20000000), CanStatus::kTimeout);
  EXPECT_GE(b->now_ns() - t0, 19000000) << "the timeout was waited";
  CanFrame s;
  s.id = 0x141;
  s.dlc = 8;
  for (int i = 0; i < 8; ++i) s.data[i] = static_cast<std::uint8_t>(i * 17);
  ASSERT_EQ(a->send(s), CanStatus::kOk);
  ASSERT_EQ(b->receive(f, 100000000), CanStatus::kOk);
  EXPECT_EQ(f.id, 0x141u);
  EXPECT_EQ(f.dlc, 8);
  EXPECT_EQ(std::memcmp(f.data, s.data, 8), 0);
  EXPECT_EQ(a->receive(f, 0), CanStatus::kTimeout) << "a socket does not receive its own frames";
  s.extended = true;
  s.id = 0x2901;
  ASSERT_EQ(a->send(s), CanStatus::kOk);
  ASSERT_EQ(b->receive(f, 100000000), CanStatus::kOk);
  EXPECT_TRUE(f.extended);
  EXPECT_EQ(f.id, 0x2901u);
  EXPECT_EQ(a->state(), BusState::kErrorActive);
}

}  // namespace
}  // namespace tandem::runtime
