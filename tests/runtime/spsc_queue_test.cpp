#include "tandem/runtime/spsc_queue.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <thread>
#include <vector>

namespace tandem::runtime {
namespace {

TEST(SpscQueue, ProducerConsumerThreadsLoseNothingAndKeepOrder) {
  constexpr std::uint64_t kN = 500000;
  SpscQueue<std::uint64_t> q(256);  // small: the producer hits "full" often
  std::uint64_t full_events = 0;
  std::vector<std::uint64_t> got;
  got.reserve(kN);
  std::thread consumer([&] {
    std::uint64_t v;
    while (got.size() < kN)
      if (q.pop(v)) got.push_back(v);
  });
  for (std::uint64_t i = 0; i < kN; ++i)
    while (!q.push(i)) ++full_events;  // the caller decides to retry; push itself never waits
  consumer.join();
  ASSERT_EQ(got.size(), kN);
  for (std::uint64_t i = 0; i < kN; ++i) ASSERT_EQ(got[i], i) << "lost or reordered at " << i;
  EXPECT_EQ(q.dropped(), full_events) << "every refused push is counted";
  EXPECT_EQ(q.pushed(), kN);
  EXPECT_EQ(q.size(), 0u);
}

TEST(SpscQueue, FullQueueDropsAndCountsInsteadOfBlocking) {
  SpscQueue<int> q(5);  // rounded up to 8
  ASSERT_EQ(q.capacity(), 8u);
  for (int i = 0; i < 8; ++i) EXPECT_TRUE(q.push(i));
  EXPECT_FALSE(q.push(100));  // returns at once: no consumer is running
  EXPECT_FALSE(q.push(101));
  EXPECT_EQ(q.dropped(), 2u);
  int v = -1;
  ASSERT_TRUE(q.pop(v));
  EXPECT_EQ(v, 0);
  EXPECT_TRUE(q.push(8));  // room again
  for (int want = 1; want <= 8; ++want) {
    ASSERT_TRUE(q.pop(v));
    EXPECT_EQ(v, want) << "the dropped elements 100, 101 must not appear";
  }
  EXPECT_FALSE(q.pop(v));
}

TEST(SpscQueue, RejectsImpossibleCapacity) {
  EXPECT_THROW(SpscQueue<int>(0), std::invalid_argument);
  EXPECT_THROW(SpscQueue<int>(1), std::invalid_argument);
}

}  // namespace
}  // namespace tandem::runtime
