#include "tandem/runtime/loop.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <numeric>
#include <random>
#include <thread>

namespace tandem::runtime {
namespace {

TEST(Loop, SlowTaskRunsExactlyEveryNFastTicksAfterTheFastTask) {
  LoopConfig c;
  c.rate_hz = 1000;
  c.duration_s = 0.095;  // 95 ticks
  c.virtual_clock = true;
  Loop loop(c);
  std::vector<std::uint64_t> fast, slow, third;
  std::vector<int> order;
  loop.add_task("joint", 1, [&](const Tick& t) { fast.push_back(t.index); order.push_back(1); return true; });
  loop.add_task("mapping", 10, [&](const Tick& t) { slow.push_back(t.index); order.push_back(10); return true; });
  loop.add_task("other", 7, [&](const Tick& t) { third.push_back(t.index); return true; }, 3);
  const LoopResult r = loop.run();
  ASSERT_EQ(fast.size(), 95u);
  for (std::size_t k = 0; k < fast.size(); ++k) EXPECT_EQ(fast[k], k);
  const std::vector<std::uint64_t> want_slow = {0, 10, 20, 30, 40, 50, 60, 70, 80, 90};
  EXPECT_EQ(slow, want_slow);
  std::vector<std::uint64_t> want_third;
  for (std::uint64_t k = 3; k < 95; k += 7) want_third.push_back(k);
  EXPECT_EQ(third, want_third);
  ASSERT_EQ(r.task_calls.size(), 3u);
  EXPECT_EQ(r.task_calls[0], 95u);
  EXPECT_EQ(r.task_calls[1], 10u);
  EXPECT_EQ(r.task_calls[2], want_third.size());
  // in a tick with both, the fast task (added first) runs first
  EXPECT_EQ(order[0], 1);
  EXPECT_EQ(order[1], 10);
}

TEST(Loop, VirtualClockGivesNominalTimesAndZeroJitter) {
  LoopConfig c;
  c.rate_hz = 400;
  c.duration_s = 2.5;
  c.virtual_clock = true;
  Loop loop(c);
  std::vector<double> ts;
  loop.add_task("t", 1, [&](const Tick& t) { ts.push_back(t.t); return t.latency_ns == 0; });
  const LoopResult r = loop.run();
  ASSERT_EQ(ts.size(), 1000u);
  for (std::size_t k = 0; k < ts.size(); ++k) ASSERT_EQ(ts[k], static_cast<double>(k) / 400.0);
  EXPECT_FALSE(r.stopped_by_task);
  EXPECT_EQ(r.timing.nominal_ns, 2500000);
  EXPECT_EQ(r.timing.ticks, 1000u);
  EXPECT_EQ(r.timing.jitter_max_ns, 0);
  EXPECT_EQ(r.timing.overruns, 0u);
  EXPECT_TRUE(r.warnings.empty()) << "no real-time set-up with the virtual clock";
}

TEST(Loop, TaskReturningFalseStopsAfterThatTick) {
  LoopConfig c;
  c.virtual_clock = true;
  Loop loop(c);
  int n = 0;
  loop.add_task("t", 1, [&](const Tick& t) { ++n; return t.index < 41; });
  const LoopResult r = loop.run();
  EXPECT_EQ(n, 42);
  EXPECT_TRUE(r.stopped_by_task);
}

TEST(Loop, RejectsImpossibleConfiguration) {
  LoopConfig c;
  c.rate_hz = 0;
  EXPECT_THROW(Loop{c}, std::invalid_argument);
  c.rate_hz = std::nan("");
  EXPECT_THROW(Loop{c}, std::invalid_argument);
  c.rate_hz = 1000;
  c.duration_s = -1;
  EXPECT_THROW(Loop{c}, std::invalid_argument);
  c.duration_s = 1;
  Loop loop(c);
  EXPECT_THROW(loop.add_task("x", 0, [](const Tick&) { return true; }), std::invalid_argument);
  EXPECT_THROW(loop.add_task("x", 5, [](const Tick&) { return true; }, 5), std::invalid_argument);
  EXPECT_THROW(loop.add_task("x", 1, Loop::Task{}), std::invalid_argument);
}

// The real clock on a shared machine: only what holds under any load is asserted (the figures are
// reported by `tandem run`, docs/runtime.md).
TEST(Loop, RealClockRunsEveryDeadlineOrCountsItMissedAndDegradesWithoutPrivileges) {
  LoopConfig c;
  c.rate_hz = 1000;
  c.duration_s = 0.05;
  c.rt.cpu = 0;
  Loop loop(c);
  std::uint64_t n = 0, last = 0;
  bool increasing = true;
  loop.add_task("t", 1, [&](const Tick& t) {
    if (n > 0 && t.index <= last) increasing = false;
    last = t.index;
    ++n;
    return true;
  });
  const LoopResult r = loop.run();  // SCHED_FIFO / mlockall refused for a normal user: warnings, no failure
  EXPECT_TRUE(increasing);
  EXPECT_EQ(n + r.timing.missed_deadlines, 50u);
  EXPECT_EQ(r.timing.ticks, n);
  EXPECT_GE(r.timing.latency_p50_ns, 0) << "never woken before the deadline (absolute sleep)";
  for (const std::string& w : r.warnings) std::printf("[ warning ] %s\n", w.c_str());
}

// An overrun near the end: the deadlines it passes after the run's last tick are not "missed".
TEST(Loop, OverrunAtTheEndCountsOnlyDeadlinesWithinTheRun) {
  LoopConfig c;
  c.rate_hz = 1000;
  c.duration_s = 0.02;  // 20 ticks
  c.realtime = false;
  Loop loop(c);
  std::uint64_t n = 0;
  loop.add_task("t", 1, [&](const Tick& t) {
    ++n;
    if (t.index == 17) std::this_thread::sleep_for(std::chrono::milliseconds(12));  // passes ~12 deadlines
    return true;
  });
  const LoopResult r = loop.run();
  EXPECT_EQ(n + r.timing.missed_deadlines, 20u);
  EXPECT_GE(r.timing.missed_deadlines, 2u);  // ticks 18 and 19 at least were missed
}

TEST(TimingStats, SyntheticPeriodSequenceMatchesHandComputedFigures) {
  // 1000 periods around 1 ms: jitters 0, 1, ..., 999 ns, alternately early and late, shuffled.
  const std::int64_t nominal = 1000000;
  std::vector<std::int64_t> periods(1000);
  for (int i = 0; i < 1000; ++i) periods[static_cast<std::size_t>(i)] = nominal + (i % 2 ? i : -i);
  std::mt19937 rng(3);
  std::shuffle(periods.begin(), periods.end(), rng);
  // finish times: 3 ticks end after the next deadline (> nominal), one exactly at it (not an overrun)
  std::vector<std::int64_t> finish(1001, 20000);
  finish[10] = nominal + 1;
  finish[500] = 2 * nominal;
  finish[999] = 5 * nominal;
  finish[7] = nominal;
  std::vector<std::int64_t> lat(1001);
  std::iota(lat.begin(), lat.end(), 0);  // 0..1000 ns
  const TimingStats s = summarize_timing(periods, lat, finish, nominal, 4);
  // nearest rank: the ceil(p n)-th smallest of 0..999 -> index ceil(p n) - 1
  EXPECT_EQ(s.jitter_p50_ns, 499);   // 500th smallest
  EXPECT_EQ(s.jitter_p99_ns, 989);   // 990th
  EXPECT_EQ(s.jitter_p999_ns, 998);  // 999th
  EXPECT_EQ(s.jitter_max_ns, 999);
  EXPECT_EQ(s.overruns, 3u);
  EXPECT_EQ(s.missed_deadlines, 4u);
  EXPECT_EQ(s.ticks, 1001u);
  EXPECT_EQ(s.periods, 1000u);
  EXPECT_EQ(s.period_min_ns, nominal - 998);
  EXPECT_EQ(s.period_max_ns, nominal + 999);
  // mean: sum of (+i for odd i, -i for even i), i < 1000 = 500 -> +0.5 ns
  EXPECT_DOUBLE_EQ(s.period_mean_ns, static_cast<double>(nominal) + 0.5);
  // latency 0..1000 (1001 values): 50% -> ceil(500.5) = 501st = 500; 99% -> ceil(990.99) = 991st = 990
  EXPECT_EQ(s.latency_p50_ns, 500);
  EXPECT_EQ(s.latency_p99_ns, 990);
  EXPECT_EQ(s.latency_p999_ns, 999);  // ceil(999.999) = 1000th smallest = 999
  // histogram: 10 us bins; every period is within 1 us of 1 ms -> bins 99 and 100
  ASSERT_EQ(s.bin_width_ns, 10000);
  ASSERT_EQ(s.histogram.size(), 201u);
  EXPECT_EQ(s.histogram[99], 499u);   // periods below 1 ms: even i > 0
  EXPECT_EQ(s.histogram[100], 501u);  // 1 ms exactly (i = 0) and above
}

TEST(TimingStats, PercentileOfNoValuesIsZeroAndOfOneIsIt) {
  EXPECT_EQ(percentile({}, 99), 0);
  EXPECT_EQ(percentile({42}, 99.9), 42);
  EXPECT_EQ(percentile({5, 1, 3}, 50), 3);
}

}  // namespace
}  // namespace tandem::runtime

namespace tandem::runtime {
namespace {

TEST(RealtimeSetup, ARefusedPartIsAWarningNotAFailure) {
  RtOptions o;
  o.fifo = false;
  o.lock_memory = false;
  o.cpu = 1000;  // no such CPU on this machine (below CPU_SETSIZE): the kernel refuses the pinning
  const std::vector<std::string> w = apply_realtime(o);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_NE(w[0].find("cannot pin to cpu 1000"), std::string::npos) << w[0];
  o.cpu = 1 << 20;  // beyond CPU_SETSIZE
  const std::vector<std::string> w2 = apply_realtime(o);
  ASSERT_EQ(w2.size(), 1u);
  EXPECT_NE(w2[0].find("out of range"), std::string::npos) << w2[0];
  EXPECT_TRUE(apply_realtime(RtOptions{false, 1, false, -1}).empty()) << "nothing requested: nothing to warn about";
}

}  // namespace
}  // namespace tandem::runtime
