// Runtime costs: the loop's own overhead per tick (virtual clock, empty task), one SPSC queue push
// of a log record, and one full simulated tick (sim backend + supervised CLME + log push).
#include <benchmark/benchmark.h>

#include <atomic>
#include <thread>

#include "tandem/runtime/log.hpp"
#include "tandem/runtime/loop.hpp"
#include "tandem/runtime/runner.hpp"

namespace {
using namespace tandem::runtime;

void BM_LoopOverheadPerTickVirtualClock(benchmark::State& st) {
  std::uint64_t ticks = 0;
  for (auto _ : st) {
    LoopConfig c;
    c.rate_hz = 1000;
    c.duration_s = 10;  // 10000 ticks
    c.virtual_clock = true;
    Loop loop(c);
    std::uint64_t n = 0;
    loop.add_task("fast", 1, [&](const Tick& t) { n += t.index; return true; });
    loop.add_task("slow", 10, [&](const Tick&) { ++n; return true; });
    benchmark::DoNotOptimize(loop.run());
    benchmark::DoNotOptimize(n);
    ticks += 10000;
  }
  st.SetItemsProcessed(static_cast<std::int64_t>(ticks));
  st.counters["ns_per_tick"] =
      benchmark::Counter(static_cast<double>(ticks), benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_LoopOverheadPerTickVirtualClock)->Unit(benchmark::kMillisecond);

void BM_SpscQueuePushLogRecord(benchmark::State& st) {
  SpscQueue<LogRecord> q(1 << 16);
  std::atomic<bool> stop{false};
  std::thread consumer([&] {
    LogRecord r;
    while (!stop.load(std::memory_order_relaxed))
      while (q.pop(r)) benchmark::DoNotOptimize(r);
  });
  LogRecord r;
  std::uint64_t refused = 0;
  for (auto _ : st) {
    r.tick++;
    if (!q.push(r)) ++refused;
  }
  stop = true;
  consumer.join();
  st.counters["refused"] = static_cast<double>(refused);
}
BENCHMARK(BM_SpscQueuePushLogRecord);

// push + pop of one 312-byte record on one thread: the cost without contention or a full queue
void BM_SpscQueuePushPopSameThread(benchmark::State& st) {
  SpscQueue<LogRecord> q(1 << 10);
  LogRecord r, out;
  for (auto _ : st) {
    r.tick++;
    benchmark::DoNotOptimize(q.push(r));
    benchmark::DoNotOptimize(q.pop(out));
  }
}
BENCHMARK(BM_SpscQueuePushPopSameThread);

void BM_SimulatedSupervisedClmeTick(benchmark::State& st) {
  auto stack = make_controller_stack(TANDEM_SOURCE_DIR "/params/clme/vallery2009_level.json", 1000);
  stack->supervised.enable();
  SimBackendConfig sc;
  sc.trial_csv = TANDEM_SOURCE_DIR "/data/btk_plugingait/PiG_Motion3_FF_angles.csv";
  sc.actuator.transmission_ratio = stack->transmission_ratio;
  SimBackend be(sc);
  std::uint32_t k = 0;
  for (auto _ : st) {
    const double t = static_cast<double>(k) * 1e-3;
    be.begin_tick(t);
    const tandem::Sample<double> in = be.read_sample(t, k++);
    const tandem::Command<double> c = stack->supervised.step(in);
    be.actuator().command(c.torque);
    benchmark::DoNotOptimize(c);
  }
}
BENCHMARK(BM_SimulatedSupervisedClmeTick);

}  // namespace
