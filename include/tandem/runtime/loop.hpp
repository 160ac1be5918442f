// Fixed-rate control loop (docs/runtime.md, "The loop"). Not part of the real-time core: it uses
// POSIX threads and clocks. One thread runs every task of the loop; task i runs on the ticks with
// tick % divider_i == phase_i, in the order the tasks were added (e.g. the joint controller at 1 kHz,
// divider 1, and a mapping at 100 Hz, divider 10).
//
//  - Real clock: absolute deadlines (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME)), so the phase
//    never drifts. A tick whose work ends after the next deadline is an overrun; deadlines missed
//    entirely are skipped (counted) and the tick index jumps by as many periods, so tasks and the
//    samples' timestamps see the real gap.
//  - Virtual clock: the same loop without sleeping or reading a clock: tick k has time k / rate and
//    every timing figure is nominal. As fast as possible and deterministic (tests, simulation).
//  - Real-time set-up (SCHED_FIFO, mlockall, CPU affinity) is optional and each part degrades to a
//    warning when not permitted (a normal user, a container): the loop still runs.
//  - Timing statistics are data (TimingStats): period histogram, p50/p99/p99.9/max jitter, wake-up
//    latency percentiles, overrun and missed-deadline counts.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace tandem::runtime {

struct RtOptions {
  bool fifo = true;        ///< request SCHED_FIFO
  int priority = 80;       ///< SCHED_FIFO priority (1..99)
  bool lock_memory = true; ///< mlockall(MCL_CURRENT | MCL_FUTURE)
  int cpu = -1;            ///< pin the loop thread to this CPU (-1: no pinning)
};

/// Applies the options to the calling thread. Returns one warning per part that was not permitted
/// or failed (empty: all applied); `applied`, if given, gets one line per part that took effect.
/// Never throws for a permission problem.
std::vector<std::string> apply_realtime(const RtOptions& o, std::vector<std::string>* applied = nullptr);

struct TimingStats {
  std::int64_t nominal_ns = 0;
  std::uint64_t ticks = 0;             ///< ticks run
  std::uint64_t periods = 0;           ///< measured periods (ticks - 1 when none skipped)
  std::uint64_t overruns = 0;          ///< ticks whose work ended after the next deadline
  std::uint64_t missed_deadlines = 0;  ///< deadlines skipped entirely (real clock only)
  // |period - nominal|, ns (nearest-rank percentiles: the ceil(p n)-th smallest)
  std::int64_t jitter_p50_ns = 0, jitter_p99_ns = 0, jitter_p999_ns = 0, jitter_max_ns = 0;
  std::int64_t period_min_ns = 0, period_max_ns = 0;
  double period_mean_ns = 0;
  // wake-up time - deadline, ns
  std::int64_t latency_p50_ns = 0, latency_p99_ns = 0, latency_p999_ns = 0, latency_max_ns = 0;
  // period histogram: bins of bin_width_ns from 0; the last bin holds everything >= its start
  std::int64_t bin_width_ns = 0;
  std::vector<std::uint64_t> histogram;
};

/// Nearest-rank percentile (p in (0, 100]) of the values; 0 for none. Sorts a copy.
std::int64_t percentile(std::vector<std::int64_t> values, double p);

/// Statistics of measured periods, wake-up latencies and finish times (end of a tick's work relative
/// to its deadline; > nominal is an overrun). `missed` is passed through. Histogram: 200 bins of
/// nominal/100 ns plus an overflow bin.
TimingStats summarize_timing(const std::vector<std::int64_t>& periods_ns, const std::vector<std::int64_t>& latencies_ns,
                             const std::vector<std::int64_t>& finish_ns, std::int64_t nominal_ns, std::uint64_t missed);

/// Text report (one block, the figures of docs/runtime.md).
std::string format_timing(const TimingStats& s);

struct Tick {
  std::uint64_t index = 0;     ///< tick number (jumps when deadlines were skipped)
  double t = 0;                ///< s, index / rate: the nominal time of this tick since the start
  std::int64_t latency_ns = 0; ///< wake-up - deadline (0 with the virtual clock)
  std::int64_t prev_finish_ns = 0;  ///< end of the previous tick's work - its deadline
};

struct LoopConfig {
  double rate_hz = 1000;       ///< > 0
  double duration_s = 1;       ///< >= 0; ticks = round(duration * rate)
  bool virtual_clock = false;
  bool realtime = true;        ///< apply `rt` (real clock only)
  RtOptions rt;
};

struct LoopResult {
  TimingStats timing;
  std::vector<std::uint64_t> task_calls;  ///< per task
  std::vector<std::string> warnings;      ///< real-time set-up that degraded
  std::vector<std::string> applied;       ///< real-time set-up that took effect
  bool stopped_by_task = false;           ///< a task returned false (e.g. end of a replay)
};

class Loop {
 public:
  /// A task returns false to stop the loop after the current tick.
  using Task = std::function<bool(const Tick&)>;

  /// Throws std::invalid_argument on a non-finite or non-positive rate, a negative duration, or more
  /// than 2^32 ticks.
  explicit Loop(const LoopConfig& cfg);

  /// Adds a task run when tick % divider == phase. divider >= 1, 0 <= phase < divider. Before run().
  void add_task(const std::string& name, int divider, Task fn, int phase = 0);

  /// Runs on the calling thread until the duration is over, a task returns false, or stop().
  LoopResult run();
  /// From any thread (e.g. a signal-watching thread): stop after the current tick.
  void stop() { stop_.store(true, std::memory_order_relaxed); }

  std::uint64_t planned_ticks() const { return ticks_; }
  std::int64_t period_ns() const { return period_ns_; }

 private:
  struct Entry {
    std::string name;
    int divider, phase;
    Task fn;
  };
  bool run_tasks(const Tick& tk, std::vector<std::uint64_t>& calls);
  LoopConfig cfg_;
  std::uint64_t ticks_ = 0;
  std::int64_t period_ns_ = 0;
  std::vector<Entry> tasks_;
  std::atomic<bool> stop_{false};
};

}  // namespace tandem::runtime
