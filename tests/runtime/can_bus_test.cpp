// The virtual CAN bus (can_bus.hpp): delivery to the other ports only, frame times on the wire,
// serialisation, overflow, bus-off, and receive timeouts that wait in virtual time.
#include "tandem/runtime/can_bus.hpp"

#include <gtest/gtest.h>

#include <vector>

namespace tandem::runtime {
namespace {

CanFrame frame(std::uint32_t id, std::uint8_t dlc, std::uint8_t first = 0) {
  CanFrame f;
  f.id = id;
  f.dlc = dlc;
  f.data[0] = first;
  return f;
}

TEST(CanFrame, BitsAndTimesIncludeWorstCaseStuffing) {
  // standard 8 bytes: 47 + 64 = 111 bits, (33 + 64) / 4 = 24 stuff bits -> 135 us at 1 Mbit/s
  EXPECT_EQ(frame_bits(frame(1, 8)), 135);
  EXPECT_EQ(frame_time_ns(frame(1, 8), 1e6), 135000);
  EXPECT_EQ(frame_bits(frame(1, 0)), 47 + 8);  // 33 / 4 = 8
  CanFrame e = frame(0x101, 4);
  e.extended = true;  // 67 + 32 + (53 + 32) / 4 = 120
  EXPECT_EQ(frame_bits(e), 120);
  EXPECT_EQ(frame_time_ns(frame(1, 8), 500e3), 270000);
  EXPECT_TRUE(valid_frame(frame(0x7FF, 8)));
  EXPECT_FALSE(valid_frame(frame(0x800, 8)));
  e.id = 0x1FFFFFFF;
  EXPECT_TRUE(valid_frame(e));
  EXPECT_FALSE(valid_frame(frame(1, 9)));
}

TEST(VirtualCanBus, DeliversToTheOtherPortsAfterTheFrameTime) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.add_port("a");
  VirtualCanPort& b = bus.add_port("b");
  VirtualCanPort& c = bus.add_port("c");
  ASSERT_EQ(a.send(frame(5, 8, 42)), CanStatus::kOk);
  CanFrame f;
  EXPECT_EQ(b.receive(f, 0), CanStatus::kTimeout) << "still on the wire at t = 0";
  EXPECT_EQ(a.pending(), 0u) << "never back to the sender";
  bus.advance_to(134999);
  EXPECT_EQ(b.receive(f, 0), CanStatus::kTimeout);
  bus.advance_to(135000);
  ASSERT_EQ(b.receive(f, 0), CanStatus::kOk);
  EXPECT_EQ(f.id, 5u);
  EXPECT_EQ(f.data[0], 42);
  EXPECT_EQ(f.t_ns, 135000);
  ASSERT_EQ(c.receive(f, 0), CanStatus::kOk);
  EXPECT_EQ(b.receive(f, 0), CanStatus::kTimeout);
  EXPECT_EQ(a.counters().sent, 1u);
  EXPECT_EQ(b.counters().received, 1u);
}

TEST(VirtualCanBus, FramesAreSerialisedOnTheWire) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.add_port("a");
  VirtualCanPort& b = bus.add_port("b");
  ASSERT_EQ(a.send(frame(1, 8, 1)), CanStatus::kOk);
  ASSERT_EQ(b.send(frame(2, 8, 2)), CanStatus::kOk);  // same instant: waits for the wire
  bus.advance_to(1000000);
  CanFrame f;
  ASSERT_EQ(b.receive(f, 0), CanStatus::kOk);
  EXPECT_EQ(f.t_ns, 135000);
  ASSERT_EQ(a.receive(f, 0), CanStatus::kOk);
  EXPECT_EQ(f.t_ns, 270000) << "the second frame starts when the first has left the wire";
  // a later send at an explicit time
  ASSERT_EQ(a.send_at(frame(3, 8), 2000000), CanStatus::kOk);
  bus.advance_to(2200000);
  ASSERT_EQ(b.receive(f, 0), CanStatus::kOk);
  EXPECT_EQ(f.t_ns, 2135000);
}

TEST(VirtualCanBus, ReceiveTimeoutWaitsInVirtualTimeAndServicesNodes) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.add_port("a");
  VirtualCanPort& node_port = bus.add_port("node");
  // a node that answers a frame 100 us after it arrived
  struct Echo final : VirtualNode {
    VirtualCanPort* p = nullptr;
    bool holding = false;
    CanFrame held;
    void advance_to(std::int64_t t) override {
      if (!holding && p->receive_by(held, t) == CanStatus::kOk) holding = true;
      if (holding && held.t_ns + 100000 <= t) {
        held.data[0] = 99;
        p->send_at(held, held.t_ns + 100000);
        holding = false;
      }
    }
  } echo;
  echo.p = &node_port;
  bus.add_node(&echo);
  ASSERT_EQ(a.send(frame(7, 8)), CanStatus::kOk);  // arrives 135 us, answered at 235 us, back at 370 us
  CanFrame f;
  EXPECT_EQ(a.receive(f, 100000), CanStatus::kTimeout) << "nothing within 100 us";
  EXPECT_EQ(bus.now_ns(), 100000);
  ASSERT_EQ(a.receive(f, 5000000), CanStatus::kOk);
  EXPECT_EQ(f.data[0], 99);
  EXPECT_EQ(f.t_ns, 370000);
  EXPECT_LE(bus.now_ns(), 420000) << "the wait ends soon after the answer arrives";
  EXPECT_GE(bus.now_ns(), 370000);
}

TEST(VirtualCanBus, QueueOverflowIsCountedNotSilent) {
  VirtualCanBus::Config cfg;
  cfg.queue = 4;
  VirtualCanBus bus(cfg);
  VirtualCanPort& a = bus.add_port("a");
  VirtualCanPort& b = bus.add_port("b");
  for (int i = 0; i < 6; ++i) ASSERT_EQ(a.send(frame(1, 1, static_cast<std::uint8_t>(i))), CanStatus::kOk);
  bus.advance_to(10000000);
  EXPECT_EQ(b.counters().rx_overflow, 2u);
  std::vector<int> got;
  CanFrame f;
  while (b.receive(f, 0) == CanStatus::kOk) got.push_back(f.data[0]);
  EXPECT_EQ(got, (std::vector<int>{0, 1, 2, 3})) << "the oldest are kept, in order";
}

TEST(VirtualCanBus, BusOffStopsEverythingUntilCleared) {
  VirtualCanBus bus;
  VirtualCanPort& a = bus.add_port("a");
  VirtualCanPort& b = bus.add_port("b");
  ASSERT_EQ(a.send(frame(1, 8)), CanStatus::kOk);
  bus.set_bus_off(true);
  EXPECT_EQ(a.state(), BusState::kBusOff);
  EXPECT_EQ(a.send(frame(1, 8)), CanStatus::kBusOff);
  bus.advance_to(1000000);
  CanFrame f;
  EXPECT_EQ(b.receive(f, 0), CanStatus::kBusOff);
  EXPECT_EQ(b.receive(f, 1000000), CanStatus::kBusOff) << "no waiting on a dead bus";
  EXPECT_EQ(a.counters().tx_failed, 1u);
  EXPECT_EQ(b.counters().bus_off_events, 1u);
  bus.set_bus_off(false);
  EXPECT_EQ(b.receive(f, 0), CanStatus::kTimeout) << "the frame on the wire at bus-off was lost";
  ASSERT_EQ(a.send(frame(1, 8)), CanStatus::kOk);
  bus.advance_to(2000000);
  EXPECT_EQ(b.receive(f, 0), CanStatus::kOk);
  EXPECT_EQ(a.send(frame(0x800, 8)), CanStatus::kInvalid);
}

}  // namespace
}  // namespace tandem::runtime
